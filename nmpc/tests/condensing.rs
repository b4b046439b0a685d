//! Full, partial and no condensing are one QP: the same solution to 1e-6.

mod common;

use common::*;
use nalgebra::{SVector, vector};
use nmpc::{Condensing, Nmpc, Reference, SqpMode, TickStatus};

fn solve(condensing: Condensing, x0: &X, refs: &[X], inputs: &[U]) -> (Vec<U>, f64) {
    solve_with(config(inputs.len(), condensing), x0, refs, inputs).0
}

/// One QP from the cold plan; returns the inputs, the QP cost and the plan's states.
fn solve_with(
    cfg: nmpc::NmpcConfig<6, 2, 2, 1>,
    x0: &X,
    refs: &[X],
    inputs: &[U],
) -> ((Vec<U>, f64), Vec<X>) {
    let n = inputs.len();
    let mut cfg = cfg;
    cfg.sqp.cold = SqpMode::RealTime;
    let mut c = Nmpc::new(Planar, cfg, X::zeros(), hover()).unwrap();
    for k in 1..=n {
        // Stay at most 0.3 m below the reference altitude: active mid-horizon.
        c.set_soft_bounds(k, SVector::from([-0.3]), SVector::from([f64::INFINITY]))
            .unwrap();
    }
    let out = c
        .tick(
            x0,
            &Reference {
                states: refs,
                inputs,
            },
        )
        .unwrap();
    assert!(
        matches!(
            out.status,
            TickStatus::Solved | TickStatus::SolvedInaccurate
        ),
        "{:?}",
        out.status
    );
    let mut dx = vec![SVector::zeros(); n + 1];
    let du: Vec<U> = c
        .predicted_inputs()
        .iter()
        .zip(inputs)
        .map(|(u, h)| u - h)
        .collect();
    c.last_qp().rollout(&du, &mut dx);
    (
        (c.predicted_inputs().to_vec(), c.last_qp().cost(&dx, &du)),
        c.predicted_states().to_vec(),
    )
}

#[test]
fn all_condensing_modes_give_the_same_qp_solution() {
    let n = 30;
    // Start 2 m to the side and 1 m low, tilted: thrust and rotor limits bind.
    let x0 = vector![-2.0, -1.0, 0.3, 0.5, 0.0, 0.0];
    let refs = vec![X::zeros(); n + 1];
    let inputs = vec![hover(); n];
    let (u_none, j_none) = solve(Condensing::None, &x0, &refs, &inputs);
    let alloc = |u: &U| (0.5 * u[0] - 0.5 / ARM * u[1], 0.5 * u[0] + 0.5 / ARM * u[1]);
    let active = u_none.iter().filter(|u| {
        let (t1, t2) = alloc(u);
        t1.min(t2) < 0.5 + 1e-6 || t1.max(t2) > 8.0 - 1e-6
    });
    assert!(
        active.count() >= 3,
        "rotor limits must bind for this test to mean something"
    );
    for mode in [
        Condensing::Partial(1),
        Condensing::Partial(4),
        Condensing::Partial(7),
        Condensing::Full,
    ] {
        let (u, j) = solve(mode, &x0, &refs, &inputs);
        for (a, b) in u.iter().zip(&u_none) {
            approx::assert_abs_diff_eq!(a, b, epsilon = 1e-6);
        }
        approx::assert_relative_eq!(j, j_none, max_relative = 1e-6);
    }
}

#[test]
fn riccati_backend_gives_the_same_qp_solution_with_soft_constraints_active() {
    let n = 30;
    let x0 = vector![-2.0, -1.0, 0.3, 0.5, 0.0, 0.0];
    let refs = vec![X::zeros(); n + 1];
    let inputs = vec![hover(); n];
    let (u_ref, j_ref) = solve(Condensing::None, &x0, &refs, &inputs);
    let mut cfg = config(n, Condensing::None);
    cfg.backend = nmpc::Backend::Riccati;
    cfg.solver.primal_tolerance = 1e-12;
    cfg.solver.complementarity_tolerance = 1e-12;
    let ((u, j), plan) = solve_with(cfg, &x0, &refs, &inputs);
    // The plan starts 1 m low: the soft altitude bound (-0.3 m) cannot hold
    // at once, so slacks are positive on the first stages.
    assert!(
        plan[1..].iter().any(|x| x[1] < -0.3 - 1e-3),
        "the soft constraint must be violated somewhere"
    );
    for (a, b) in u.iter().zip(&u_ref) {
        approx::assert_abs_diff_eq!(a, b, epsilon = 1e-6);
    }
    approx::assert_relative_eq!(j, j_ref, max_relative = 1e-6);
}

//! The SQP iterated to convergence solves the NLP: it agrees with IPOPT
//! (golden/planar_n30.txt, made by golden/make_golden.py with CasADi) and
//! satisfies the first-order optimality conditions.

mod common;

use common::*;
use nalgebra::{SVector, Vector2, vector};
use nmpc::{Condensing, DiscreteModel, Nmpc, Reference, SqpMode, TickStatus};

const N: usize = 30;

fn x0() -> X {
    vector![-2.0, -1.0, 0.3, 0.5, 0.0, 0.0]
}

/// The NLP's objective for inputs `u` (single shooting, slack at its optimum).
fn nlp_cost(u: &[U]) -> f64 {
    let cfg = config(N, Condensing::None);
    let mut x = x0();
    let mut j = 0.0;
    for k in 0..N {
        let du = u[k] - hover();
        j += du.dot(&(cfg.input_weight * du));
        x = Planar.step(&x, &u[k]);
        let w = if k + 1 == N {
            cfg.terminal_weight
        } else {
            cfg.state_weight
        };
        j += x.dot(&(w * x));
        let s = (-0.3 - x[1]).max(0.0);
        j += 100.0 * s + 100.0 * s * s;
    }
    j
}

fn converged() -> Vec<U> {
    let mut cfg = config(N, Condensing::Partial(5));
    cfg.sqp.cold = SqpMode::Converge {
        max_iterations: 100,
        tol: 1e-11,
    };
    let mut c = Nmpc::new(Planar, cfg, X::zeros(), hover()).unwrap();
    for k in 1..=N {
        c.set_soft_bounds(k, SVector::from([-0.3]), SVector::from([f64::INFINITY]))
            .unwrap();
    }
    let refs = vec![X::zeros(); N + 1];
    let inputs = vec![hover(); N];
    let out = c
        .tick(
            &x0(),
            &Reference {
                states: &refs,
                inputs: &inputs,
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
    assert!(
        out.sqp_iterations > 1 && out.sqp_iterations < 100,
        "{} iterations",
        out.sqp_iterations
    );
    c.predicted_inputs().to_vec()
}

#[test]
fn converged_sqp_agrees_with_ipopt() {
    let golden = include_str!("../golden/planar_n30.txt");
    let mut ipopt = Vec::new();
    let mut cost = f64::NAN;
    for line in golden.lines().filter(|l| !l.starts_with('#')) {
        let parts: Vec<&str> = line.split_whitespace().collect();
        if parts[0] == "cost" {
            cost = parts[1].parse().unwrap();
        } else {
            ipopt.push(Vector2::new(
                parts[1].parse().unwrap(),
                parts[2].parse().unwrap(),
            ));
        }
    }
    let u = converged();
    // IPOPT relaxes bounds by 1e-8 relative (1.5e-7 N at 15 N) and stops at
    // 1e-12: agreement to 1e-5 in the inputs. The relaxation buys IPOPT a
    // cost lower by (multiplier ~ 50) x 1.5e-7 N x (~15 active stages) ~ 1e-4:
    // 1e-7 relative, and ours may only be the higher one.
    for (k, (a, b)) in u.iter().zip(&ipopt).enumerate() {
        assert!((a - b).amax() < 1e-5, "stage {k}: {a:?} vs {b:?}");
    }
    let ours = nlp_cost(&u);
    approx::assert_relative_eq!(ours, cost, max_relative = 1e-7);
    assert!(ours >= cost);
}

#[test]
fn converged_sqp_satisfies_first_order_optimality() {
    let u = converged();
    // Projected gradient of the NLP cost (by central differences of the
    // single-shooting objective): zero along every direction that stays
    // feasible, i.e. on inputs away from their bounds.
    let lim = |u: &U| {
        let t1 = 0.5 * u[0] - 0.5 / ARM * u[1];
        let t2 = 0.5 * u[0] + 0.5 / ARM * u[1];
        [
            u[0],
            15.0 - u[0],
            u[1] + 2.0,
            2.0 - u[1],
            t1 - 0.5,
            8.0 - t1,
            t2 - 0.5,
            8.0 - t2,
        ]
    };
    let h = 1e-6;
    let mut free = 0;
    for k in 0..N {
        if lim(&u[k]).iter().any(|&m| m < 1e-4) {
            continue;
        }
        free += 1;
        for i in 0..2 {
            let (mut up, mut dn) = (u.clone(), u.clone());
            up[k][i] += h;
            dn[k][i] -= h;
            let g = (nlp_cost(&up) - nlp_cost(&dn)) / (2.0 * h);
            // Cost ~4.5e3: central-difference rounding ~1e-16 * 4.5e3 / 1e-6 ~ 5e-7.
            assert!(g.abs() < 1e-4, "stage {k} input {i}: gradient {g}");
        }
    }
    assert!(
        free >= 5,
        "too few unconstrained stages ({free}) for the test to mean anything"
    );
}

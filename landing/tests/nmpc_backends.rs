//! The Riccati interior-point backend against Clarabel on the quadrotor's
//! QPs: random initial states with the rotor limits active, and closed loop.

use landing::control::{QuadNmpcModel, paper_nmpc_config, reference_state};
use nalgebra::Vector3;
use nmpc::{Backend, Condensing, Nmpc, Reference, SqpMode, TickStatus};
use proptest::prelude::*;
use quad_model::{Plant, PlantConfig, QUAT, QuadParams, Quadrotor, RATE, State, VEL, quat};

/// The Riccati backend at its default tolerances; Clarabel, the reference,
/// as tight as it goes, with iterative refinement, and for the comparisons
/// of one QP on the fully condensed QP (inputs only; it fails on the cold
/// converged solve of the closed loop, which takes the sparse one). Its
/// criteria are relative to the data's norms (gradients near 1e4 here): at
/// a gap tolerance of 1e-12 its inputs were measured 1.8e-7 of their range
/// off the answer it gives at 1e-14, and on the sparse QP, where a state far
/// off leaves a nearly flat valley in the cost, it stopped 2e-6 of the range
/// away from an answer that the Riccati backend reproduced to 1e-13 at dual
/// tolerances from 1e-6 to 1e-8 and condensed Clarabel to 7e-8. `cold` is
/// the first tick's SQP.
fn controller(
    n: usize,
    backend: Backend,
    cold: SqpMode,
    condensing: Condensing,
) -> Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0> {
    let quad = Quadrotor::new(QuadParams::paper()).unwrap();
    let mut config = paper_nmpc_config(&quad, n, condensing);
    config.backend = backend;
    if backend == Backend::Clarabel {
        config.solver.primal_tolerance = 1e-12;
        config.solver.complementarity_tolerance = 1e-14;
        config.solver.iterative_refinement = true;
        config.solver.max_iterations = 200;
    }
    config.sqp.cold = cold;
    // Tests are not optimised to release level: no real-time deadline here.
    config.solver.time_limit_s = 10.0;
    config.sqp.tick_time_limit_s = 10.0;
    let hover = quad.hover_input();
    Nmpc::new(
        QuadNmpcModel::new(quad, 0.01),
        config,
        Quadrotor::hover_state(&Vector3::zeros()),
        hover,
    )
    .unwrap()
}

/// How far the Riccati backend's plan `b` is from Clarabel's `a`: the
/// largest input difference as a fraction of that input's range (46 N of
/// thrust, 7.8 N m of roll/pitch, 0.7 N m of yaw torque), the relative
/// difference of the QP costs, and the largest distance from its bound of
/// a rotor row that Clarabel has on it (within 1e-9 N), N.
fn distance(
    a: &Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>,
    b: &Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>,
) -> (f64, f64, f64) {
    let cfg = a.config();
    let range = cfg.input_max - cfg.input_min;
    let mut inputs: f64 = 0.0;
    let mut off_bound: f64 = 0.0;
    let quad = &a.model().quad;
    let (lo, hi) = quad.allocation().rotor_thrust_limits_n();
    for (ua, ub) in a.predicted_inputs().iter().zip(b.predicted_inputs()) {
        inputs = (0..4).fold(inputs, |m, i| m.max((ua[i] - ub[i]).abs() / range[i]));
        let (ta, tb) = (quad.allocation().thrusts(ua), quad.allocation().thrusts(ub));
        for r in 0..4 {
            for bound in [lo, hi] {
                if (ta[r] - bound).abs() <= 1e-9 {
                    off_bound = off_bound.max((tb[r] - bound).abs());
                }
            }
        }
    }
    let cost = |c: &Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>| {
        // Both planned from the same cold start: the QP data are identical
        // and its solution is the plan's step from the reference inputs.
        let hover = c.model().quad.hover_input();
        let du: Vec<_> = c.predicted_inputs().iter().map(|u| u - hover).collect();
        let mut dx = vec![nalgebra::SVector::<f64, 12>::zeros(); du.len() + 1];
        c.last_qp().rollout(&du, &mut dx);
        c.last_qp().cost(&dx, &du)
    };
    let (ja, jb) = (cost(a), cost(b));
    (inputs, (ja - jb).abs() / ja.abs().max(1.0), off_bound)
}

/// At its default settings the Riccati backend matches the reference: inputs
/// to 1e-7 of their range, costs to 1e-9 relative, active rotor rows on
/// their bounds to 1e-8 N (the solver's criterion holds a row with a
/// multiplier of at least one within 1e-10 N, a weakly binding one only to
/// `lam t <= 1e-10`: a drawn case had a row 3e-9 N off, its inputs 1e-10
/// of their range from the reference's). Where the cost is flat in some
/// direction of the inputs the plan is fixed only as far as the cost is:
/// inputs to 1e-6 when the costs agree to 1e-12 (a drawn case had them
/// 2e-7 apart at a cost difference of 1.5e-13).
fn agree(
    a: &Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>,
    b: &Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>,
) -> bool {
    let (inputs, cost, off_bound) = distance(a, b);
    let inputs_agree = inputs <= 1e-7 || (inputs <= 1e-6 && cost <= 1e-12);
    inputs_agree && cost <= 1e-9 && off_bound <= 1e-8
}

fn rotor_active(c: &Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>) -> usize {
    let quad = &c.model().quad;
    let (lo, hi) = quad.allocation().rotor_thrust_limits_n();
    c.predicted_inputs()
        .iter()
        .filter(|u| {
            quad.allocation()
                .thrusts(u)
                .iter()
                .any(|&t| t < lo + 1e-4 || t > hi - 1e-4)
        })
        .count()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn riccati_equals_clarabel_on_random_quadrotor_qps(
        p in prop::array::uniform3(-3.0f64..3.0),
        att in prop::array::uniform3(-0.6f64..0.6),
        v in prop::array::uniform3(-2.0f64..2.0),
        w in prop::array::uniform3(-2.0f64..2.0),
    ) {
        let n = 30;
        let mut x0 = Quadrotor::hover_state(&Vector3::from(p));
        x0.fixed_rows_mut::<4>(QUAT).copy_from(&quat::from_euler(att[0], att[1], att[2]));
        x0.fixed_rows_mut::<3>(VEL).copy_from(&Vector3::from(v));
        x0.fixed_rows_mut::<3>(RATE).copy_from(&Vector3::from(w));
        let states = vec![reference_state(&Vector3::zeros(), &Vector3::zeros()); n + 1];
        let hover = Quadrotor::new(QuadParams::paper()).unwrap().hover_input();
        let inputs = vec![hover; n];
        let r = Reference { states: &states, inputs: &inputs };
        let mut a = controller(n, Backend::Clarabel, SqpMode::RealTime, Condensing::Full);
        let mut b = controller(n, Backend::Riccati, SqpMode::RealTime, Condensing::None);
        let oa = a.tick(&x0, &r).unwrap();
        let ob = b.tick(&x0, &r).unwrap();
        // Clarabel may call its answer at 1e-14 "almost solved": the
        // agreement below is what is asked of it.
        prop_assert!(matches!(oa.status, TickStatus::Solved | TickStatus::SolvedInaccurate), "{:?}", oa.status);
        // The Riccati backend at its defaults must reach them.
        prop_assert_eq!(ob.status, TickStatus::Solved);
        prop_assert!(agree(&a, &b), "(inputs, cost, rows off bound) {:?}", distance(&a, &b));
    }
}

#[test]
fn rotor_limits_bind_in_the_comparison() {
    // A state far off, tilted and spinning: the plan saturates rotors.
    let n = 30;
    let mut x0 = Quadrotor::hover_state(&Vector3::new(3.0, -2.0, 1.0));
    x0.fixed_rows_mut::<4>(QUAT)
        .copy_from(&quat::from_euler(0.5, -0.4, 0.2));
    x0.fixed_rows_mut::<3>(RATE)
        .copy_from(&Vector3::new(2.0, -1.5, 1.0));
    let states = vec![reference_state(&Vector3::zeros(), &Vector3::zeros()); n + 1];
    let hover = Quadrotor::new(QuadParams::paper()).unwrap().hover_input();
    let inputs = vec![hover; n];
    let r = Reference {
        states: &states,
        inputs: &inputs,
    };
    let mut a = controller(n, Backend::Clarabel, SqpMode::RealTime, Condensing::Full);
    let mut b = controller(n, Backend::Riccati, SqpMode::RealTime, Condensing::None);
    a.tick(&x0, &r).unwrap();
    b.tick(&x0, &r).unwrap();
    assert!(
        rotor_active(&a) >= 3,
        "rotor limits must bind: {} stages",
        rotor_active(&a)
    );
    assert!(
        agree(&a, &b),
        "{:?} vs {:?}",
        a.predicted_inputs()[0],
        b.predicted_inputs()[0]
    );
}

#[test]
fn closed_loops_with_either_backend_are_indistinguishable() {
    let n = 40;
    let quad = Quadrotor::new(QuadParams::paper()).unwrap();
    let hover = quad.hover_input();
    let run = |backend| {
        let cold = SqpMode::Converge {
            max_iterations: 10,
            tol: 1e-8,
        };
        let mut c = controller(n, backend, cold, Condensing::None);
        let mut plant = Plant::new(
            quad.clone(),
            Quadrotor::hover_state(&Vector3::zeros()),
            PlantConfig::default(),
        )
        .unwrap();
        let mut states = vec![State::zeros(); n + 1];
        let inputs = vec![hover; n];
        let mut track = Vec::new();
        for k in 0..200 {
            for (j, s) in states.iter_mut().enumerate() {
                let t = (k + j) as f64 * 0.01;
                *s = reference_state(
                    &Vector3::new(2.0 + 0.5 * t, 0.0, -1.0),
                    &Vector3::new(0.5, 0.0, 0.0),
                );
            }
            let out = c
                .tick(
                    plant.state(),
                    &Reference {
                        states: &states,
                        inputs: &inputs,
                    },
                )
                .unwrap();
            assert!(
                matches!(
                    out.status,
                    TickStatus::Solved | TickStatus::SolvedInaccurate
                ),
                "{backend:?} tick {k}: {:?}",
                out.status
            );
            plant
                .step(&quad.allocation().saturate(&out.input).thrusts_n, 0.01)
                .unwrap();
            track.push(plant.state().fixed_rows::<3>(0).into_owned());
        }
        track
    };
    let a = run(Backend::Clarabel);
    let b = run(Backend::Riccati);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "trajectories differ by {worst} m");
}

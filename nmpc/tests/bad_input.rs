//! Bad input gives typed errors and changes nothing; solver trouble gives a
//! fallback input, never NaN.

mod common;

use approx::assert_relative_eq;
use common::*;
use nalgebra::{SMatrix, SVector, Vector2, vector};
use nmpc::{
    Condensing, DiscreteModel, Fallback, Nmpc, NmpcError, Reference, SolverSettings, TickStatus,
};
use proptest::prelude::*;

const N: usize = 10;

fn controller() -> Nmpc<Planar, 6, 6, 2, 2, 1> {
    Nmpc::new(Planar, config(N, Condensing::None), X::zeros(), hover()).unwrap()
}

#[test]
fn invalid_configurations_are_rejected() {
    let new = |c| Nmpc::new(Planar, c, X::zeros(), hover()).err();
    let mut c = config(N, Condensing::None);
    c.horizon = 0;
    assert_eq!(new(c), Some(NmpcError::EmptyHorizon(0)));
    let mut c = config(N, Condensing::None);
    c.state_weight[(0, 0)] = -1.0;
    assert!(matches!(new(c), Some(NmpcError::InvalidWeight(_))));
    let mut c = config(N, Condensing::None);
    c.input_weight = SMatrix::zeros();
    assert!(matches!(new(c), Some(NmpcError::InvalidWeight(_))));
    let mut c = config(N, Condensing::None);
    c.terminal_weight[(0, 1)] = 5.0;
    assert!(matches!(new(c), Some(NmpcError::InvalidWeight(_))));
    let mut c = config(N, Condensing::None);
    c.input_min[0] = 20.0;
    assert!(matches!(new(c), Some(NmpcError::InvalidConstraint(_))));
    let mut c = config(N, Condensing::None);
    c.input_constraint.upper[1] = f64::NAN;
    assert!(matches!(new(c), Some(NmpcError::InvalidConstraint(_))));
    assert!(matches!(
        new(config(N, Condensing::Partial(0))),
        Some(NmpcError::InvalidSetting(_))
    ));
    assert!(matches!(
        new(config(N, Condensing::Partial(N + 1))),
        Some(NmpcError::InvalidSetting(_))
    ));
    // Time limits, tolerances and shedding: each refused on its own.
    let settings: [fn(&mut nmpc::NmpcConfig<6, 2, 2, 1>); 6] = [
        |c| c.sqp.tick_time_limit_s = 0.0,
        |c| c.solver.time_limit_s = f64::NAN,
        |c| c.solver.dual_tolerance = 0.0,
        |c| c.solver.complementarity_tolerance = f64::INFINITY,
        |c| c.shedding.min_horizon = 0,
        |c| c.shedding.restore_fraction = c.shedding.shed_fraction,
    ];
    for (i, set) in settings.iter().enumerate() {
        let mut c = config(N, Condensing::None);
        set(&mut c);
        assert!(
            matches!(new(c), Some(NmpcError::InvalidSetting(_))),
            "setting {i}"
        );
    }
    assert!(
        Nmpc::new(
            Planar,
            config(N, Condensing::None),
            X::repeat(f64::NAN),
            hover()
        )
        .is_err()
    );
}

#[test]
fn bad_ticks_are_errors_that_change_nothing() {
    let mut c = controller();
    let refs = vec![X::zeros(); N + 1];
    let inputs = vec![hover(); N];
    let ok = Reference {
        states: &refs,
        inputs: &inputs,
    };
    c.tick(&vector![0.5, 0.0, 0.0, 0.0, 0.0, 0.0], &ok).unwrap();
    let plan = c.predicted_inputs().to_vec();
    assert!(matches!(
        c.tick(&X::repeat(f64::NAN), &ok),
        Err(NmpcError::NonFinite(_))
    ));
    let short = Reference {
        states: &refs[..N],
        inputs: &inputs,
    };
    assert!(matches!(
        c.tick(&X::zeros(), &short),
        Err(NmpcError::WrongLength { .. })
    ));
    let mut bad = refs.clone();
    bad[3][1] = f64::INFINITY;
    assert!(matches!(
        c.tick(
            &X::zeros(),
            &Reference {
                states: &bad,
                inputs: &inputs
            }
        ),
        Err(NmpcError::NonFinite(_))
    ));
    assert_eq!(c.predicted_inputs(), &plan[..]);
    assert!(
        c.set_soft_bounds(0, SVector::from([0.0]), SVector::from([1.0]))
            .is_err()
    );
    assert!(
        c.set_soft_bounds(2, SVector::from([1.0]), SVector::from([0.0]))
            .is_err()
    );
}

#[test]
fn a_controller_always_late_holds_the_vehicle_by_its_lqr() {
    let refs = vec![X::zeros(); N + 1];
    let inputs = vec![hover(); N];
    let r = Reference {
        states: &refs,
        inputs: &inputs,
    };
    // An impossible 1 ns QP budget: every tick falls back.
    let mut cfg = config(N, Condensing::None);
    cfg.solver = SolverSettings {
        time_limit_s: 1e-9,
        ..cfg.solver
    };
    let mut late = Nmpc::new(Planar, cfg, X::zeros(), hover()).unwrap();
    let mut x = vector![0.5, -0.3, 0.1, 0.0, 0.2, 0.0];
    let out = late.tick(&x, &r).unwrap();
    assert_eq!(out.status, TickStatus::Fallback(Fallback::Limit));
    assert_relative_eq!(out.input, hover() + late.lqr_gain() * x, epsilon = 1e-12);
    // The LQR about the reference alone brings the vehicle back.
    for _ in 0..500 {
        let out = late.tick(&x, &r).unwrap();
        assert!(matches!(out.status, TickStatus::Fallback(_)));
        x = Planar.step(&x, &out.input);
    }
    assert!(x.norm() < 1e-3, "{x:?}");
    // A state so far off that the QP breaks down: the LQR's input, inside
    // the input box, never NaN.
    let mut c = controller();
    c.tick(&vector![0.5, 0.0, 0.0, 0.0, 0.0, 0.0], &r).unwrap();
    let out = c
        .tick(&vector![1e308, 0.0, 0.0, 1e308, 0.0, 0.0], &r)
        .unwrap();
    assert!(
        matches!(out.status, TickStatus::Fallback(_)),
        "{:?}",
        out.status
    );
    let cfg = c.config();
    assert!((0..2).all(|i| out.input[i] >= cfg.input_min[i] && out.input[i] <= cfg.input_max[i]));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_states_never_panic_or_output_nan(
        x in prop::array::uniform6(prop_oneof![-1e3f64..1e3, Just(f64::NAN), Just(1e300), -1.0f64..1.0]),
        r in prop::array::uniform2(-50.0f64..50.0),
    ) {
        let mut c = controller();
        let refs = vec![X::zeros(); N + 1];
        let inputs = vec![Vector2::new(r[0].abs(), r[1] / 25.0); N];
        match c.tick(&X::from(x), &Reference { states: &refs, inputs: &inputs }) {
            Ok(out) => prop_assert!(out.input.iter().all(|v| v.is_finite())),
            Err(e) => prop_assert!(matches!(e, NmpcError::NonFinite(_))),
        }
    }
}

//! The autopilot inner loop: its thrust curve, its mixer's priorities, and
//! the rate response it gives a plant.

use approx::assert_relative_eq;
use nalgebra::{Vector3, Vector4};
use proptest::prelude::*;
use quad_model::autopilot::{
    Autopilot, RateLoopConfig, RateSetpoint, thrust_curve, thrust_curve_inverse,
};
use quad_model::{Input, Plant, PlantConfig, QuadParams, Quadrotor, RATE};

proptest! {
    #[test]
    fn the_curve_inverse_inverts_it(u in 0.0f64..=1.0, k in 0.0f64..=1.0) {
        let y = thrust_curve(u, k);
        prop_assert!((0.0..=1.0).contains(&y));
        prop_assert!((thrust_curve_inverse(y, k) - u).abs() < 1e-9);
    }
}

fn autopilot(config: RateLoopConfig) -> (Autopilot, Quadrotor) {
    let quad = Quadrotor::new(QuadParams::paper()).unwrap();
    (Autopilot::new(quad.clone(), config).unwrap(), quad)
}

/// Inside the rotor limits the mixer reproduces the wrench the PID asks for.
#[test]
fn unsaturated_the_mixer_gives_the_wrench() {
    let (mut ap, quad) = autopilot(RateLoopConfig::with_time_constant(0.05));
    let sp = RateSetpoint {
        body_rate_flu_radps: Vector3::new(0.2, -0.1, 0.05),
        thrust: 0.5,
    };
    let t = ap.rotor_thrusts_n(&sp, &Vector3::zeros(), 1e-3);
    let w = quad.allocation().wrench(&t);
    let j = QuadParams::paper().inertia_kgm2;
    // First step: P and one step of I, no derivative history.
    let c = ap.config();
    let e = sp.body_rate_flu_radps;
    let alpha = c.p_gain_per_s.component_mul(&e) + c.i_gain_per_s2.component_mul(&e) * 1e-3;
    assert_relative_eq!(
        w,
        Input::new(23.0, 0.0, 0.0, 0.0) + (j * alpha).insert_row(0, 0.0),
        epsilon = 1e-9
    );
}

/// Landed, a rate error the ground holds does not wind the integrator up:
/// after two seconds of it the torque is the proportional term's alone, as
/// on the first step less its one step of integral; flying, the same error
/// winds it up.
#[test]
fn landed_the_integrator_holds() {
    let config = RateLoopConfig::with_time_constant(0.05);
    let sp = RateSetpoint {
        body_rate_flu_radps: Vector3::new(0.2, -0.1, 0.0),
        thrust: 0.5,
    };
    let torque_after = |landed: bool| {
        let (mut ap, quad) = autopilot(config);
        ap.set_landed(landed);
        for _ in 0..2000 {
            ap.rotor_thrusts_n(&sp, &Vector3::zeros(), 1e-3);
        }
        ap.set_landed(false);
        let t = ap.rotor_thrusts_n(&sp, &Vector3::zeros(), 1e-3);
        quad.allocation().wrench(&t).fixed_rows::<3>(1).into_owned()
    };
    let (mut fresh, quad) = autopilot(config);
    let first = quad
        .allocation()
        .wrench(&fresh.rotor_thrusts_n(&sp, &Vector3::zeros(), 1e-3))
        .fixed_rows::<3>(1)
        .into_owned();
    assert_relative_eq!(torque_after(true), first, epsilon = 1e-9);
    assert!(torque_after(false).norm() > 2.0 * first.norm());
}

/// At full thrust a roll command is kept by lowering the collective, and
/// yaw gives way before roll does.
#[test]
fn saturated_the_mixer_keeps_roll_before_thrust_and_yaw() {
    let (mut ap, quad) = autopilot(RateLoopConfig::with_time_constant(0.05));
    let (lo, hi) = quad.allocation().rotor_thrust_limits_n();
    let sp = RateSetpoint {
        body_rate_flu_radps: Vector3::new(1.0, 0.0, 5.0),
        thrust: 1.0,
    };
    let t = ap.rotor_thrusts_n(&sp, &Vector3::zeros(), 1e-3);
    assert!(t.iter().all(|x| (lo..=hi).contains(x)));
    let w = quad.allocation().wrench(&t);
    let asked = QuadParams::paper().inertia_kgm2
        * (ap
            .config()
            .p_gain_per_s
            .component_mul(&sp.body_rate_flu_radps));
    // Roll as asked (to the integrator's millisecond), collective under full.
    assert_relative_eq!(w[1], asked[0], max_relative = 0.01);
    assert!(w[0] < 4.0 * hi - 1.0, "collective {}", w[0]);
    // Yaw cut, in the asked direction.
    assert!(
        w[3] > 0.0 && w[3] < asked[2],
        "yaw {} of {}",
        w[3],
        asked[2]
    );
}

/// Flown on a plant with fast motors, the rates follow a step with the
/// configured time constant: 63 % of it after one time constant, within
/// what the motors' lag and the integrator add.
#[test]
fn the_rate_loop_follows_with_its_time_constant() {
    for tau in [0.03, 0.1] {
        let mut params = QuadParams::paper();
        params.motor_time_constant_s = 0.005;
        let quad = Quadrotor::new(params.clone()).unwrap();
        let mut ap = Autopilot::new(quad.clone(), RateLoopConfig::with_time_constant(tau)).unwrap();
        let mut plant = Plant::new(
            quad.clone(),
            Quadrotor::hover_state(&Vector3::new(0.0, 0.0, 10.0)),
            PlantConfig::default(),
        )
        .unwrap();
        let hover = quad.hover_thrust_n() / (4.0 * params.rotor_thrust_max_n);
        let sp = RateSetpoint {
            body_rate_flu_radps: Vector3::new(0.5, 0.0, 0.0),
            thrust: hover,
        };
        let h = 1e-3;
        let steps = (tau / h).round() as usize;
        for _ in 0..steps {
            let rate = plant.state().fixed_rows::<3>(RATE).into_owned();
            let t = ap.rotor_thrusts_n(&sp, &rate, h);
            plant.step(&t, h).unwrap();
        }
        let reached = plant.state()[RATE] / 0.5;
        assert!((0.55..0.72).contains(&reached), "tau {tau}: {reached}");
        for _ in 0..(4 * steps) {
            let rate = plant.state().fixed_rows::<3>(RATE).into_owned();
            let t = ap.rotor_thrusts_n(&sp, &rate, h);
            plant.step(&t, h).unwrap();
        }
        assert_relative_eq!(plant.state()[RATE], 0.5, max_relative = 0.05);
    }
}

/// The mixer inverts its own thrust model: with the motors' curve matched
/// the thrust is linear in the setpoint; mismatched it is not.
#[test]
fn the_thrust_model_is_inverted_when_it_matches() {
    let mut params = QuadParams::paper();
    params.thrust_model_factor = 0.4;
    let quad = Quadrotor::new(params.clone()).unwrap();
    let full = 4.0 * params.rotor_thrust_max_n;
    let collective = |model_factor: f64| {
        let config = RateLoopConfig {
            thrust_model_factor: model_factor,
            ..RateLoopConfig::default()
        };
        let mut ap = Autopilot::new(quad.clone(), config).unwrap();
        let sp = RateSetpoint {
            body_rate_flu_radps: Vector3::zeros(),
            thrust: 0.5,
        };
        ap.rotor_thrusts_n(&sp, &Vector3::zeros(), 1e-3).sum()
    };
    assert_relative_eq!(collective(0.4), 0.5 * full, epsilon = 1e-9);
    // The autopilot thinks the motors linear: the motors make less.
    let low = collective(0.0) / full;
    assert_relative_eq!(low, thrust_curve(0.5, 0.4), epsilon = 1e-9);
    assert!(low < 0.45);
}

#[test]
fn bad_input_commands_idle_and_bad_gains_are_refused() {
    let (mut ap, _) = autopilot(RateLoopConfig::default());
    let sp = RateSetpoint {
        body_rate_flu_radps: Vector3::new(f64::NAN, 0.0, 0.0),
        thrust: 0.5,
    };
    assert_eq!(
        ap.rotor_thrusts_n(&sp, &Vector3::zeros(), 1e-3),
        Vector4::zeros()
    );
    let quad = Quadrotor::new(QuadParams::paper()).unwrap();
    let mut bad = RateLoopConfig::default();
    bad.p_gain_per_s[1] = 0.0;
    assert!(Autopilot::new(quad.clone(), bad).is_err());
    bad = RateLoopConfig::default();
    bad.thrust_model_factor = 2.0;
    assert!(Autopilot::new(quad, bad).is_err());
}

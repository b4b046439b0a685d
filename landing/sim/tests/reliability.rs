//! Bad input across the public API and the NMPC deadline: no panic, typed
//! errors, and never a non-finite command.

use landing::config::ThrustMap;
use landing::estimator::EstimatorConfig;
use landing::{Lander, LanderConfig, LanderError, LanderInput, LanderOutput, Phase, SampleTimes};
use landing_sim::{PlatformMotion, Scenario, Simulation};
use nalgebra::{Vector2, Vector3, Vector4};
use proptest::prelude::*;
use quad_model::{ImuSample, QuadParams, Quadrotor};

fn finite_command(out: &LanderOutput) -> bool {
    out.command.is_finite()
}

/// Any f64 at all, with the awkward ones well represented.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -100.0..100.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-1e-300),
        1 => Just(1e300),
        1 => any::<f64>(),
    ]
}

fn small() -> LanderConfig {
    {
        let mut c = LanderConfig::default();
        c.horizon = 10;
        c.solver_time_limit_s = 1.0;
        c.tick_time_limit_s = 1.0;
        c
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Constructors take any numbers: they build or refuse, never panic.
    #[test]
    fn constructors_never_panic(v in prop::collection::vec(wild(), 24)) {
        let mut c = small();
        c.control_period_s = v[0];
        c.solver_time_limit_s = v[1];
        c.tick_time_limit_s = v[1];
        c.approach.tracking_height_m = v[2];
        c.approach.approach_speed_mps = v[3];
        c.approach.dwell_s = v[4];
        c.descent.duration_s = v[5];
        c.descent.gear_height_m = v[6];
        c.descent.sink_rate_mps = v[7];
        c.descent.tilt_max_rad = v[8];
        c.touchdown.clearance_m = v[9];
        c.touchdown.confirm_s = v[0];
        c.abort.platform_timeout_s = v[10];
        c.abort.tilt_max_rad = v[11];
        c.thrust_map = ThrustMap { max_thrust_n: v[12], model_factor: v[13] };
        c.estimator.vehicle_position_sigma_m = v[14];
        c.estimator.platform_manoeuvre_sigma = v[15];
        c.estimator.nominal_dt_s = v[16];
        c.vehicle.mass_kg = v[17];
        c.input_weight[(0, 0)] = v[18];
        c.state_weight[(0, 0)] = v[19];
        let _ = Lander::new(c);
        let q = Quadrotor::new(QuadParams::paper()).unwrap();
        let e = {
let mut c = EstimatorConfig::default();
c.initial_velocity_sigma_mps = v[20];
c
};
        let _ = landing::estimator::Estimator::new(&q, &e, &Vector3::new(v[21], v[22], v[23]), &Vector4::new(v[20], v[21], v[22], v[23]), &Vector3::repeat(v[0]));
        let _ = ThrustMap::from_hover_throttle(v[1], v[2]);
        let mut s = Scenario::paper_like(1);
        s.max_time_s = v[3];
        s.vehicle_start_m = Vector3::new(v[4], v[5], v[6]);
        let _ = Simulation::new(small(), s);
    }

    /// A tick takes any numbers: a bad one is a typed error that changes
    /// nothing; a good one commands finite values.
    #[test]
    fn ticks_never_panic_and_never_output_nan(
        steps in prop::collection::vec((wild(), prop::array::uniform10(wild()), 0u16..8192), 1..80),
        imu_prediction in any::<bool>(),
        deck in any::<bool>(),
    ) {
        let mut config = small();
        if imu_prediction {
            config.estimator.prediction = landing::estimator::Prediction::Imu;
        }
        if deck {
            config.estimator.deck = Some(Default::default());
        }
        let mut lander = Lander::new(config).unwrap();
        let mut t = 0.0;
        for (dt, v, mask) in steps {
            // Mostly sensible time steps, sometimes wild ones.
            t = if dt.is_finite() && dt.abs() < 1.0 { t + dt.abs().max(1e-4) } else { dt };
            let input = LanderInput {
                time_s: t,
                vehicle_position_m: (mask & 1 != 0).then(|| Vector3::new(v[0], v[1], v[2])),
                vehicle_attitude: (mask & 2 != 0).then(|| Vector4::new(v[3], v[4], v[5], v[6])),
                platform_position_m: (mask & 4 != 0).then(|| Vector3::new(v[7], v[8], v[9])),
                platform_velocity_mps: (mask & 8 != 0).then(|| Vector3::new(v[9], v[0], v[5])),
                // Sample times from just before the tick to anything at all.
                sample_times: SampleTimes {
                    vehicle_position_s: (mask & 16 != 0).then(|| t - v[1].abs().min(1.0)),
                    platform_position_s: (mask & 32 != 0).then_some(v[8]),
                    ..SampleTimes::default()
                },
                // Any integrals over any interval: most out of range.
                imu: (mask & 64 != 0).then(|| ImuSample {
                    interval_s: v[2].abs().min(1.0),
                    delta_angle_rad: Vector3::new(v[4], v[5], v[6]) * 1e-3,
                    delta_velocity_mps: Vector3::new(v[7], v[8], v[9]) * 1e-2,
                }),
                pad_in_camera_m: (mask & 128 != 0).then(|| Vector3::new(v[1], v[3], v[5])),
                range_m: (mask & 256 != 0).then_some(v[4]),
                platform_attitude: (mask & 512 != 0).then(|| Vector4::new(v[6], v[7], v[8], v[9])),
                platform_rates_radps: (mask & 1024 != 0).then(|| Vector3::new(v[2], v[3], v[4])),
                // Reported accuracies, with or without their samples.
                vehicle_position_accuracy_m: (mask & 2048 != 0).then(|| Vector2::new(v[3], v[6])),
                platform_position_accuracy_m: (mask & 4096 != 0).then(|| Vector2::new(v[5], v[1])),
            };
            match lander.tick(&input) {
                Ok(out) => prop_assert!(finite_command(&out), "{out:?}"),
                Err(LanderError::TimeNotIncreasing { .. } | LanderError::BadMeasurement(_)
                    | LanderError::ImplausibleMeasurement { .. }
                    | LanderError::BadSampleTime { .. } | LanderError::BadImu(_)
                    | LanderError::AccuracyWithoutSample(_)
                    | LanderError::NotInitialised) => {}
                Err(e) => prop_assert!(false, "unexpected error {e}"),
            }
        }
    }
}

/// A seeded random-sequence run of the tick harness: the stable-toolchain
/// stand-in for a coverage-guided fuzz target, long enough to reach every
/// phase's code with garbage interleaved.
#[test]
fn seeded_random_sequences_through_a_whole_landing() {
    let mut rng = landing_sim::Rng::new(2024);
    let config = {
        let mut c = small();
        c.horizon = 30;
        c
    };
    let flight = Simulation::new(
        config.clone(),
        Scenario::with_motion(4, PlatformMotion::Stationary),
    )
    .unwrap()
    .run()
    .unwrap();
    assert_eq!(flight.final_phase, Phase::Landed, "{:?}", flight.phases);
    let mut lander = Lander::new(config).unwrap();
    let mut phases = Vec::new();
    for row in &flight.log {
        // Garbage first (refused), then the real tick.
        for _ in 0..2 {
            let pick = |rng: &mut landing_sim::Rng| match rng.next_u64() % 5 {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => rng.range(-1e6, 1e6),
                3 => -0.0,
                _ => rng.normal(),
            };
            let garbage = LanderInput {
                time_s: if rng.chance(0.5) {
                    row.time_s - rng.uniform()
                } else {
                    pick(&mut rng)
                },
                vehicle_position_m: Some(Vector3::new(pick(&mut rng), f64::NAN, 0.0)),
                vehicle_attitude: row.input.vehicle_attitude,
                platform_position_m: row.input.platform_position_m,
                platform_velocity_mps: Some(Vector3::new(0.0, pick(&mut rng), 0.0)),
                pad_in_camera_m: None,
                range_m: None,
                platform_attitude: Some(Vector4::new(pick(&mut rng), 0.0, 0.0, 0.0)),
                platform_rates_radps: Some(Vector3::new(pick(&mut rng), 0.0, 0.0)),
                sample_times: SampleTimes {
                    platform_position_s: Some(pick(&mut rng)),
                    ..row.input.sample_times
                },
                imu: Some(ImuSample {
                    interval_s: pick(&mut rng),
                    delta_angle_rad: Vector3::new(pick(&mut rng), 0.0, 0.0),
                    delta_velocity_mps: Vector3::new(0.0, 0.0, pick(&mut rng)),
                }),
                vehicle_position_accuracy_m: Some(Vector2::new(pick(&mut rng), 0.02)),
                platform_position_accuracy_m: None,
            };
            if let Ok(out) = lander.tick(&garbage) {
                assert!(finite_command(&out));
            }
        }
        let out = lander.tick(&row.input).unwrap();
        assert!(finite_command(&out));
        if phases.last() != Some(&out.phase) {
            phases.push(out.phase);
        }
    }
    assert!(phases.contains(&Phase::Landed), "{phases:?}");
}

/// An NMPC that can never meet its deadline: every tick falls back, the
/// commands stay finite, and a descent would be abandoned for controller
/// failures rather than flown blind.
#[test]
fn a_missed_deadline_falls_back_to_a_finite_command() {
    let config = {
        let mut c = LanderConfig::default();
        c.horizon = 10;
        c.solver_time_limit_s = 1e-9;
        c.tick_time_limit_s = 1e-9;
        c
    };
    let mut lander = Lander::new(config).unwrap();
    let mut fallbacks = 0;
    for k in 0..100 {
        let out = lander
            .tick(&LanderInput {
                time_s: k as f64 * 0.01,
                vehicle_position_m: Some(Vector3::new(2.0, 2.0, 2.0)),
                vehicle_attitude: Some(Vector4::new(1.0, 0.0, 0.0, 0.0)),
                platform_position_m: Some(Vector3::new(4.0, 6.0, 0.1)),
                ..LanderInput::default()
            })
            .unwrap();
        assert!(finite_command(&out));
        if matches!(
            out.telemetry.solver.status,
            Some(nmpc::TickStatus::Fallback(_))
        ) {
            fallbacks += 1;
        }
    }
    assert!(fallbacks > 0, "the deadline never fired");
}

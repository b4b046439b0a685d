//! The per-tick API: validation, bad input, errors that change nothing,
//! commands that are never NaN, frames and the thrust map.

use approx::assert_relative_eq;
use landing::config::ThrustMap;
use landing::frames::{
    attitude_enu_flu_to_ned_frd, attitude_ned_frd_to_enu_flu, attitude_target, enu_to_ned,
    flu_to_frd,
};
use landing::{Lander, LanderConfig, LanderError, LanderInput, LanderOutput, Phase, SampleTimes};
use nalgebra::{Vector2, Vector3, Vector4};
use proptest::prelude::*;
use quad_model::{ImuSample, quat};

/// A short horizon keeps these tests fast; the logic under test does not depend on it.
fn config() -> LanderConfig {
    {
        let mut c = LanderConfig::default();
        c.horizon = 20;
        c.solver_time_limit_s = 1.0;
        c.tick_time_limit_s = 1.0;
        c
    }
}

fn input(t: f64) -> LanderInput {
    LanderInput {
        time_s: t,
        vehicle_position_m: Some(Vector3::new(2.0, 2.0, 2.0)),
        vehicle_attitude: Some(quat::identity()),
        platform_position_m: Some(Vector3::new(4.0, 6.0, 0.1)),
        platform_velocity_mps: None,
        pad_in_camera_m: None,
        range_m: None,
        platform_attitude: None,
        platform_rates_radps: None,
        sample_times: Default::default(),
        imu: None,
        vehicle_position_accuracy_m: None,
        platform_position_accuracy_m: None,
    }
}

fn assert_finite(out: &LanderOutput) {
    let c = &out.command;
    assert!(c.is_finite(), "non-finite command {c:?}");
    assert!((0.0..=1.0).contains(&c.throttle));
}

/// The check the other tests rely on: one non-finite number anywhere in a
/// command makes it fail.
#[test]
fn is_finite_sees_every_field() {
    let mut lander = Lander::new(config()).unwrap();
    let good = lander.tick(&input(0.0)).unwrap().command;
    assert!(good.is_finite());
    let breakers: [fn(&mut landing::Command); 7] = [
        |c| c.thrust_n = f64::NAN,
        |c| c.throttle = f64::INFINITY,
        |c| c.torque_nm[2] = f64::NAN,
        |c| c.rotor_thrusts_n[3] = f64::NEG_INFINITY,
        |c| c.body_rate_flu_radps[0] = f64::NAN,
        |c| c.body_rate_frd_radps[1] = f64::NAN,
        |c| c.body_rate_frd_radps[2] = f64::INFINITY,
    ];
    for (i, breaker) in breakers.iter().enumerate() {
        let mut c = good;
        breaker(&mut c);
        assert!(!c.is_finite(), "field {i} not checked");
    }
}

#[test]
fn bad_configuration_is_refused_by_name() {
    type Breaker = fn(&mut LanderConfig);
    let cases: [(&str, Breaker); 31] = [
        ("control_period_s", |c| c.control_period_s = 0.0),
        ("horizon", |c| c.horizon = 1),
        ("descent.duration_s", |c| c.descent.duration_s = f64::NAN),
        ("approach.tracking_height_m", |c| {
            c.approach.tracking_height_m = 0.05
        }),
        ("descent.thrust_margin", |c| c.descent.thrust_margin = 1.5),
        ("thrust_map.max_thrust_n", |c| {
            c.thrust_map.max_thrust_n = -1.0
        }),
        ("touchdown.max_noise_ratio", |c| {
            c.touchdown.max_noise_ratio = f64::NAN
        }),
        ("touchdown.min_noisy_sigma_m", |c| {
            c.touchdown.min_noisy_sigma_m = -0.01
        }),
        ("estimator.min_reported_position_sigma_m", |c| {
            c.estimator.min_reported_position_sigma_m = 0.0
        }),
        ("abort.lateral_gate_m", |c| c.abort.lateral_gate_m = 0.0),
        ("abort.max_sink_ahead_m", |c| {
            c.abort.max_sink_ahead_m = f64::INFINITY
        }),
        ("settle_s", |c| c.settle_s = -1.0),
        ("estimator.vehicle_position_sigma_m", |c| {
            c.estimator.vehicle_position_sigma_m = 0.0
        }),
        ("estimator.measurement_delay_s", |c| {
            c.estimator.measurement_delay_s = 0.6
        }),
        ("estimator.platform_vertical_manoeuvre_sigma", |c| {
            c.estimator.platform_vertical_manoeuvre_sigma = f64::NAN
        }),
        ("estimator.platform_regime_switch_rate_hz", |c| {
            c.estimator.platform_regime_switch_rate_hz = 0.0
        }),
        ("estimator.platform_manoeuvre_sigma", |c| {
            // A manoeuvring model quieter than the steady one.
            c.estimator.platform_model = landing::estimator::PlatformModel::SteadyOrManoeuvring;
            c.estimator.platform_manoeuvre_sigma = 1.0;
        }),
        ("estimator.deck.longest_period_s", |c| {
            let mut deck = landing::estimator::DeckPredictorConfig::default();
            deck.longest_period_s = 1.0;
            c.estimator.deck = Some(deck);
        }),
        ("descent.touchdown_search_s", |c| {
            // More candidates than a tick may check.
            c.descent.touchdown_search_s = 100.0;
        }),
        ("descent.heave_ride_s", |c| c.descent.heave_ride_s = 0.0),
        ("descent.flare_sigmas", |c| c.descent.flare_sigmas = -1.0),
        ("estimator.platform_manoeuvre_detection", |c| {
            let mut d = landing::estimator::ManoeuvreDetection::default();
            d.memory_s = 0.0;
            c.estimator.platform_manoeuvre_detection = Some(d);
        }),
        ("approach.deck_top_sigmas", |c| {
            c.approach.deck_top_sigmas = -1.0
        }),
        ("approach.max_relative_acceleration_mps2", |c| {
            c.approach.max_relative_acceleration_mps2 = 0.0
        }),
        ("floor.height_m", |c| {
            let mut floor = landing::config::FloorConfig::default();
            floor.height_m = f64::NAN;
            c.floor = Some(floor);
        }),
        ("floor.clearance_m", |c| {
            let mut floor = landing::config::FloorConfig::default();
            floor.clearance_m = -0.1;
            c.floor = Some(floor);
        }),
        ("floor.descent_sigmas", |c| {
            let mut floor = landing::config::FloorConfig::default();
            floor.descent_sigmas = f64::NAN;
            c.floor = Some(floor);
        }),
        ("approach.camera_search.half_fov_rad", |c| {
            let mut search = landing::config::CameraSearch::default();
            search.half_fov_rad = std::f64::consts::FRAC_PI_2;
            c.approach.camera_search = Some(search);
        }),
        ("approach.camera_search.max_height_m", |c| {
            // Lower than the tracking point it would raise.
            let mut search = landing::config::CameraSearch::default();
            search.max_height_m = 0.5 * c.approach.tracking_height_m;
            c.approach.camera_search = Some(search);
        }),
        ("approach.camera_search.sigmas", |c| {
            let mut search = landing::config::CameraSearch::default();
            search.sigmas = 0.0;
            c.approach.camera_search = Some(search);
        }),
        ("approach.camera_search.height_rate_mps", |c| {
            let mut search = landing::config::CameraSearch::default();
            search.height_rate_mps = -1.0;
            c.approach.camera_search = Some(search);
        }),
    ];
    for (field, break_it) in cases {
        let mut c = config();
        break_it(&mut c);
        // The same answer before a lander is built, and from building one.
        match c.validate() {
            Err(LanderError::InvalidConfig { name, .. }) => assert_eq!(name, field),
            other => panic!("{field}: validate gave {other:?}"),
        }
        match Lander::new(c) {
            Err(LanderError::InvalidConfig { name, .. }) => assert_eq!(name, field),
            other => panic!(
                "{field}: expected InvalidConfig, got {:?}",
                other.map(|_| ())
            ),
        }
    }
    let mut c = config();
    c.vehicle.mass_kg = -1.0;
    assert!(matches!(Lander::new(c), Err(LanderError::Vehicle(_))));
}

/// The flare deepens with the relative height's uncertainty: the
/// configured height for a well-known height (and a sigma that is not a
/// number), three sigmas beyond it, never longer than half the descent.
#[test]
fn the_flare_is_as_deep_as_the_height_is_uncertain() {
    let d = LanderConfig::default().descent;
    assert_eq!(d.flare_height_for_m(0.01), d.flare_height_m);
    assert_eq!(d.flare_height_for_m(f64::NAN), d.flare_height_m);
    assert_relative_eq!(d.flare_height_for_m(0.03), 0.09, epsilon = 1e-12);
    let longest_m = 0.5 * d.duration_s * d.sink_rate_mps;
    assert_relative_eq!(d.flare_height_for_m(1.0), longest_m, epsilon = 1e-12);
    let mut off = d;
    off.flare_sigmas = 0.0;
    assert_eq!(off.flare_height_for_m(0.03), d.flare_height_m);
}

/// A vehicle and configuration that cannot land together are refused with
/// the reason and the numbers, before any flight; the same vehicle with a
/// descent it can fly is accepted.
#[test]
fn a_configuration_that_cannot_land_is_refused_with_the_reason() {
    let refused = |c: &LanderConfig| match c.validate() {
        Err(LanderError::CannotLand {
            reason,
            value,
            limit,
            ..
        }) => (reason, value, limit),
        other => panic!("expected CannotLand, got {other:?}"),
    };
    // 5 kg on the paper's 46 N of rotors.
    let mut heavy = config();
    heavy.vehicle.mass_kg = 5.0;
    let (reason, value, limit) = refused(&heavy);
    assert!(reason.contains("weight"), "{reason}");
    assert!(value > limit);
    // Thrust-to-weight 1.2: the default descent (0.95 m in 1.25 s) needs
    // about 1.3 times the weight, its band gives 1.16.
    let mut weak = config();
    weak.vehicle.rotor_thrust_max_n = 1.2 * weak.vehicle.mass_kg * weak.vehicle.gravity_mps2 / 4.0;
    let (reason, value, limit) = refused(&weak);
    assert!(reason.contains("more collective thrust"), "{reason}");
    let weight = weak.vehicle.mass_kg * weak.vehicle.gravity_mps2;
    assert!(
        (1.25..1.4).contains(&(value / weight)),
        "{}",
        value / weight
    );
    assert!((limit / weight - 1.16).abs() < 1e-9, "{}", limit / weight);
    assert!(matches!(
        Lander::new(weak.clone()),
        Err(LanderError::CannotLand { .. })
    ));
    weak.descent.duration_s = 3.0;
    weak.validate().unwrap();
    // Thrust-to-weight 10 hovers at a tenth of its range: the band is
    // centred on hover, so its floor is under hover, not above it.
    let mut strong = config();
    strong.vehicle.rotor_thrust_max_n =
        10.0 * strong.vehicle.mass_kg * strong.vehicle.gravity_mps2 / 4.0;
    let limits = strong.descent_limits().unwrap();
    let weight = strong.vehicle.mass_kg * strong.vehicle.gravity_mps2;
    assert!(limits.thrust_min_n < weight && weight < limits.thrust_max_n);
    strong.validate().unwrap();
}

#[test]
fn first_tick_needs_all_three_measurements() {
    let mut lander = Lander::new(config()).unwrap();
    let partial = LanderInput {
        platform_position_m: None,
        ..input(0.0)
    };
    assert_eq!(lander.tick(&partial), Err(LanderError::NotInitialised));
    // Refused without a trace: the same time stamp is accepted next.
    let out = lander.tick(&input(0.0)).unwrap();
    assert_eq!(out.phase, Phase::Settle);
    assert_finite(&out);
    // Settling, level and at rest: hover thrust, nothing to correct.
    assert_relative_eq!(out.command.body_rate_flu_radps.norm(), 0.0);
    assert_relative_eq!(out.command.torque_nm.norm(), 0.0);
}

/// A vehicle rolled and yawed while settling is levelled, its yaw kept:
/// torque and rate setpoint about body x against the roll, none about z.
#[test]
fn settling_levels_the_vehicle_and_keeps_its_yaw() {
    let mut lander = Lander::new(config()).unwrap();
    let rolled = quat::from_euler(0.1, 0.0, 1.0);
    let out = lander
        .tick(&LanderInput {
            vehicle_attitude: Some(rolled),
            ..input(0.0)
        })
        .unwrap();
    assert_eq!(out.phase, Phase::Settle);
    let (t, w) = (out.command.torque_nm, out.command.body_rate_flu_radps);
    assert!(t.x < 0.0 && w.x < 0.0, "torque {t:?}, rate {w:?}");
    assert!(
        t.y.abs() < 1e-3 * t.x.abs() && t.z.abs() < 1e-3 * t.x.abs(),
        "{t:?}"
    );
}

#[test]
fn bad_ticks_are_errors_that_change_nothing() {
    // Two landers see the same good ticks; one also gets bad ones in between.
    let mut clean = Lander::new(config()).unwrap();
    let mut probed = Lander::new(config()).unwrap();
    for k in 0..60 {
        let t = k as f64 * 0.01;
        if k > 0 {
            let nan = LanderInput {
                vehicle_position_m: Some(Vector3::new(f64::NAN, 0.0, 0.0)),
                ..input(t)
            };
            assert_eq!(
                probed.tick(&nan),
                Err(LanderError::BadMeasurement("vehicle position"))
            );
            let zero_q = LanderInput {
                vehicle_attitude: Some(Vector4::zeros()),
                ..input(t)
            };
            assert_eq!(
                probed.tick(&zero_q),
                Err(LanderError::BadMeasurement("vehicle attitude"))
            );
            let inf = LanderInput {
                platform_position_m: Some(Vector3::new(0.0, f64::INFINITY, 0.0)),
                ..input(t)
            };
            assert_eq!(
                probed.tick(&inf),
                Err(LanderError::BadMeasurement("platform position"))
            );
            let nan_v = LanderInput {
                platform_velocity_mps: Some(Vector3::new(0.0, 0.0, f64::NAN)),
                pad_in_camera_m: None,
                range_m: None,
                ..input(t)
            };
            assert_eq!(
                probed.tick(&nan_v),
                Err(LanderError::BadMeasurement("platform velocity"))
            );
            let blind = LanderInput {
                pad_in_camera_m: Some(Vector3::new(0.0, f64::NAN, 1.0)),
                ..input(t)
            };
            assert_eq!(
                probed.tick(&blind),
                Err(LanderError::BadMeasurement("pad in camera"))
            );
            for range in [-0.5, 0.0, f64::INFINITY] {
                let under = LanderInput {
                    range_m: Some(range),
                    ..input(t)
                };
                assert_eq!(
                    probed.tick(&under),
                    Err(LanderError::BadMeasurement("range"))
                );
            }
            for bad_time in [t + 0.01, f64::NAN, f64::NEG_INFINITY] {
                let future = LanderInput {
                    sample_times: SampleTimes {
                        platform_position_s: Some(bad_time),
                        ..SampleTimes::default()
                    },
                    ..input(t)
                };
                assert!(matches!(
                    probed.tick(&future),
                    Err(LanderError::BadSampleTime {
                        sensor: "platform position",
                        ..
                    })
                ));
            }
            for bad in [f64::NAN, 0.0, -0.1, f64::INFINITY] {
                let reported = LanderInput {
                    vehicle_position_accuracy_m: Some(Vector2::new(0.02, bad)),
                    ..input(t)
                };
                assert_eq!(
                    probed.tick(&reported),
                    Err(LanderError::BadMeasurement("vehicle position accuracy"))
                );
                let reported = LanderInput {
                    platform_position_accuracy_m: Some(Vector2::new(bad, 0.02)),
                    ..input(t)
                };
                assert_eq!(
                    probed.tick(&reported),
                    Err(LanderError::BadMeasurement("platform position accuracy"))
                );
            }
            let kilometres = LanderInput {
                vehicle_position_accuracy_m: Some(Vector2::new(1.0e6, 0.02)),
                ..input(t)
            };
            assert!(matches!(
                probed.tick(&kilometres),
                Err(LanderError::ImplausibleMeasurement {
                    sensor: "vehicle position accuracy",
                    ..
                })
            ));
            let orphan = LanderInput {
                platform_position_m: None,
                platform_position_accuracy_m: Some(Vector2::new(0.02, 0.03)),
                ..input(t)
            };
            assert_eq!(
                probed.tick(&orphan),
                Err(LanderError::AccuracyWithoutSample(
                    "platform position accuracy"
                ))
            );
            let back = input((k - 1) as f64 * 0.01);
            assert!(matches!(
                probed.tick(&back),
                Err(LanderError::TimeNotIncreasing { .. })
            ));
            assert!(matches!(
                probed.tick(&input(f64::NAN)),
                Err(LanderError::TimeNotIncreasing { .. })
            ));
        }
        let a = clean.tick(&input(t)).unwrap();
        let b = probed.tick(&input(t)).unwrap();
        // Identical except the solve time, which is measured.
        assert_eq!(a.command, b.command, "tick {k}");
        assert_eq!(a.phase, b.phase);
        assert_eq!(a.telemetry.vehicle, b.telemetry.vehicle);
    }
}

/// A deck's attitude and rates: a quaternion that is not finite or has no
/// length, rates not finite or faster than any platform turns, and their
/// times after the tick are errors that change nothing; good ones are
/// fused into the deck's tilt.
#[test]
fn bad_deck_attitudes_are_errors_that_change_nothing() {
    let config = {
        let mut c = config();
        c.estimator.deck = Some(Default::default());
        c
    };
    // A deck pitched 3 degrees, still.
    let pitched = quat::from_euler(0.0, 3f64.to_radians(), 0.0);
    let good = |t: f64| LanderInput {
        platform_attitude: Some(pitched),
        platform_rates_radps: Some(Vector3::zeros()),
        ..input(t)
    };
    let mut clean = Lander::new(config.clone()).unwrap();
    let mut probed = Lander::new(config).unwrap();
    let over = landing::MAX_PLATFORM_RATE_RADPS * 1.01;
    for k in 0..40 {
        let t = k as f64 * 0.01;
        if k > 0 {
            let attitudes = [
                Vector4::zeros(),
                Vector4::new(f64::NAN, 0.0, 0.0, 0.0),
                Vector4::new(1.0, f64::INFINITY, 0.0, 0.0),
            ];
            for q in attitudes {
                let bad = LanderInput {
                    platform_attitude: Some(q),
                    ..good(t)
                };
                let e = probed.tick(&bad);
                assert_eq!(e, Err(LanderError::BadMeasurement("platform attitude")));
            }
            let nan = LanderInput {
                platform_rates_radps: Some(Vector3::new(0.0, f64::NAN, 0.0)),
                ..good(t)
            };
            let e = probed.tick(&nan);
            assert_eq!(e, Err(LanderError::BadMeasurement("platform rates")));
            let spinning = LanderInput {
                platform_rates_radps: Some(Vector3::new(0.0, 0.0, over)),
                ..good(t)
            };
            assert!(matches!(
                probed.tick(&spinning),
                Err(LanderError::ImplausibleMeasurement {
                    sensor: "platform rates",
                    ..
                })
            ));
            let future = LanderInput {
                sample_times: SampleTimes {
                    platform_rates_s: Some(t + 0.01),
                    ..SampleTimes::default()
                },
                ..good(t)
            };
            assert!(matches!(
                probed.tick(&future),
                Err(LanderError::BadSampleTime {
                    sensor: "platform rates",
                    ..
                })
            ));
        }
        let a = clean.tick(&good(t)).unwrap();
        let b = probed.tick(&good(t)).unwrap();
        assert_eq!(a.command, b.command, "tick {k}");
        assert_eq!(a.telemetry.platform_tilt_rad, b.telemetry.platform_tilt_rad);
    }
    let tilt = clean
        .tick(&good(0.4))
        .unwrap()
        .telemetry
        .platform_tilt_rad
        .unwrap();
    // The attitude's noise is 0.3 degrees: 40 samples find 3 degrees within a few tenths.
    assert!(
        (tilt.to_degrees() - 3.0).abs() < 0.3,
        "tilt {} deg",
        tilt.to_degrees()
    );
}

/// Under the IMU's prediction: an IMU sample that is not finite, covers no
/// time, or shows a rate or specific force no IMU measures is an error that
/// changes nothing; an IMU that stops delivering is a vehicle lost.
#[test]
fn bad_imu_samples_are_errors_that_change_nothing() {
    let config = {
        let mut c = config();
        c.estimator.prediction = landing::estimator::Prediction::Imu;
        c
    };
    let g = config.vehicle.gravity_mps2;
    let level = |t: f64| LanderInput {
        imu: (t > 0.0)
            .then(|| ImuSample::constant(&Vector3::zeros(), &Vector3::new(0.0, 0.0, g), 0.01)),
        ..input(t)
    };
    let mut clean = Lander::new(config.clone()).unwrap();
    let mut probed = Lander::new(config).unwrap();
    for k in 0..40 {
        let t = k as f64 * 0.01;
        if k > 0 {
            let ok = level(t).imu.unwrap();
            let mut nan = ok;
            nan.delta_angle_rad[1] = f64::NAN;
            let mut empty = ok;
            empty.interval_s = 0.0;
            let mut spinning = ok;
            spinning.delta_angle_rad[2] = 0.5;
            let mut slammed = ok;
            slammed.delta_velocity_mps[0] = 40.0;
            for bad in [nan, empty, spinning, slammed] {
                let tick = LanderInput {
                    imu: Some(bad),
                    ..level(t)
                };
                assert!(
                    matches!(probed.tick(&tick), Err(LanderError::BadImu(_))),
                    "{bad:?}"
                );
            }
        }
        let a = clean.tick(&level(t)).unwrap();
        let b = probed.tick(&level(t)).unwrap();
        assert_eq!(a.command, b.command, "tick {k}");
        assert_eq!(a.telemetry.vehicle, b.telemetry.vehicle);
    }
    // The IMU goes quiet: the vehicle is lost after the vehicle timeout.
    let timeout = clean.config().abort.vehicle_timeout_s;
    let mut t = 0.4;
    let mut out = None;
    while t < 0.4 + timeout + 0.05 {
        t += 0.01;
        out = Some(clean.tick(&input(t)).unwrap());
    }
    let out = out.unwrap();
    assert_eq!(
        out.telemetry.last_abort,
        Some(landing::AbortReason::VehicleLost)
    );
}

/// A lander that has flown half a second on every measurement, and the
/// time of its next tick.
fn flown_half_a_second() -> (Lander, f64) {
    let mut lander = Lander::new(config()).unwrap();
    let mut t = 0.0;
    for _ in 0..50 {
        lander.tick(&input(t)).unwrap();
        t += 0.01;
    }
    (lander, t)
}

#[test]
fn platform_lost_makes_the_lander_hold() {
    let (mut lander, mut t) = flown_half_a_second();
    let timeout = lander.config().abort.platform_timeout_s;
    let blind = |t| LanderInput {
        platform_position_m: None,
        ..input(t)
    };
    let mut out = lander.tick(&blind(t)).unwrap();
    let lost_at = t;
    while t < lost_at + timeout + 0.05 {
        t += 0.01;
        out = lander.tick(&blind(t)).unwrap();
        assert_finite(&out);
    }
    assert_eq!(out.phase, Phase::Hold);
    assert_eq!(
        out.telemetry.last_abort,
        Some(landing::AbortReason::PlatformLost)
    );
    // Seen again: back to the approach.
    t += 0.01;
    assert_eq!(lander.tick(&input(t)).unwrap().phase, Phase::Approach);
}

/// The camera's sighting of the pad is a platform measurement: a slow or
/// lost platform link does not make the lander hold while the camera sees
/// the pad.
#[test]
fn a_camera_sighting_keeps_the_platform_in_sight() {
    let (mut lander, mut t) = flown_half_a_second();
    let timeout = lander.config().abort.platform_timeout_s;
    let end = t + 3.0 * timeout;
    while t < end {
        t += 0.01;
        let out = lander
            .tick(&LanderInput {
                platform_position_m: None,
                pad_in_camera_m: Some(Vector3::new(-4.0, 2.0, 1.9)),
                ..input(t)
            })
            .unwrap();
        assert_finite(&out);
        assert_ne!(
            out.phase,
            Phase::Hold,
            "at {t} s: {:?}",
            out.telemetry.last_abort
        );
    }
}

/// The lift of the camera search's station over the pad estimate, m.
fn search_lift_m(lander: &Lander, out: &LanderOutput) -> f64 {
    lander.platform_prediction()[0].position_m[2] - out.telemetry.platform.position_m[2]
}

/// With the pad known to a metre at 2 Hz, the camera search raises the station the
/// vehicle waits over until the camera's footprint covers two sigmas of
/// the relative position, no faster than its rate and no higher than its
/// top; fixes of a centimetre bring it back down at the same rate, to the
/// tracking height itself. Without a search the station is the pad.
#[test]
fn the_camera_search_rises_while_the_pad_is_uncertain() {
    let mut c = config();
    c.estimator.platform_position_sigma_m = 1.0;
    c.abort.platform_timeout_s = 1.0;
    let search = landing::config::CameraSearch::default();
    c.approach.camera_search = Some(search);
    let tracking_m = c.approach.tracking_height_m;
    let top_m = search.max_height_m - tracking_m;
    let step_m = search.height_rate_mps * c.control_period_s + 1e-9;
    let mut lander = Lander::new(c.clone()).unwrap();
    c.approach.camera_search = None;
    let mut plain = Lander::new(c).unwrap();
    let (mut last_m, mut highest_m) = (None, 0.0f64);
    let mut wanted_range_m = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..1200 {
        let t = k as f64 * 0.01;
        // Coarse fixes at 2 Hz for six seconds, then centimetre ones.
        let fine = t >= 6.0;
        let sample = LanderInput {
            platform_position_m: (fine || k % 50 == 0).then(|| Vector3::new(4.0, 6.0, 0.1)),
            platform_position_accuracy_m: fine.then(|| Vector2::new(0.01, 0.01)),
            ..input(t)
        };
        let out = lander.tick(&sample).unwrap();
        let plain_out = plain.tick(&sample).unwrap();
        assert_eq!(search_lift_m(&plain, &plain_out), 0.0);
        if out.phase == Phase::Settle {
            // Settling on the pad estimate itself, not yet over a station.
            continue;
        }
        let lift_m = search_lift_m(&lander, &out);
        let last = last_m.unwrap_or(lift_m);
        assert!(
            (lift_m - last).abs() <= step_m,
            "{lift_m} after {last} at {t} s"
        );
        assert!((0.0..=top_m + 1e-9).contains(&lift_m), "{lift_m} at {t} s");
        let sigma = out.telemetry.relative_sigma_m;
        let covering_m = search.covering_height_m(sigma[0].max(sigma[1]));
        let wanted_m = (covering_m.min(search.max_height_m) - tracking_m).max(0.0);
        if (4.0..6.0).contains(&t) {
            // The wanted lift swings with each coarse fix; the lift follows
            // within that swing.
            wanted_range_m = (
                wanted_range_m.0.min(wanted_m),
                wanted_range_m.1.max(wanted_m),
            );
            let (lo, hi) = wanted_range_m;
            let inside = lift_m >= lo - step_m && lift_m <= hi + step_m;
            assert!(t < 5.0 || inside, "{lift_m} for {lo}..{hi} at {t} s");
        }
        highest_m = highest_m.max(lift_m);
        last_m = Some(lift_m);
    }
    assert!(highest_m > 1.0, "{highest_m}");
    assert_eq!(last_m, Some(0.0));
}

/// Over a platform estimate far under the floor (a sinking fix, the vehicle
/// at its tracking point over it), no reference of the approach, the
/// tracking or the hold takes the skids within the floor's clearance.
#[test]
fn no_reference_goes_under_the_floor() {
    let mut c = config();
    let floor = landing::config::FloorConfig::default();
    c.floor = Some(floor);
    let lowest_m = floor.height_m + floor.clearance_m + c.descent.gear_height_m;
    let mut lander = Lander::new(c).unwrap();
    let mut phases = Vec::new();
    for k in 0..600 {
        let t = k as f64 * 0.01;
        let out = lander
            .tick(&LanderInput {
                vehicle_position_m: Some(Vector3::new(4.0, 6.0, -1.9)),
                platform_position_m: Some(Vector3::new(4.0, 6.0, -3.0)),
                ..input(t)
            })
            .unwrap();
        assert_finite(&out);
        phases.push(out.phase);
        if matches!(out.phase, Phase::Approach | Phase::Track | Phase::Hold) {
            for r in lander.reference_states() {
                assert!(
                    r[2] >= lowest_m - 1e-12,
                    "{:?} at {t} s: {}",
                    out.phase,
                    r[2]
                );
            }
        }
    }
    assert!(phases.contains(&Phase::Track), "{phases:?}");
}

/// The approach's reference turns at a bounded acceleration whatever the
/// platform's estimate does: a platform velocity that jumps by 3 m/s moves
/// the first stage's reference velocity, tick to tick, by no more than the
/// approach's relative acceleration allows in one control period.
#[test]
fn a_jump_of_the_platforms_velocity_is_not_a_step_of_the_approach_reference() {
    let (mut lander, mut t) = flown_half_a_second();
    let c = lander.config();
    let allowed_mps = c.approach.max_relative_acceleration_mps2 * c.control_period_s;
    let first_velocity = |l: &Lander| {
        l.reference_states()[0]
            .fixed_rows::<3>(quad_model::VEL)
            .into_owned()
    };
    assert_eq!(lander.phase(), Phase::Approach);
    let mut last = first_velocity(&lander);
    for _ in 0..30 {
        let out = lander
            .tick(&LanderInput {
                platform_velocity_mps: Some(Vector3::new(3.0, -1.0, 0.0)),
                ..input(t)
            })
            .unwrap();
        t += 0.01;
        assert_eq!(out.phase, Phase::Approach);
        let first = first_velocity(&lander);
        let step_mps = (first - last).xy().norm();
        assert!(step_mps <= allowed_mps + 1e-9, "{step_mps} m/s at {t} s");
        last = first;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Whatever finite measurements arrive, in whatever pattern, the command is finite.
    #[test]
    fn commands_are_never_nan(
        samples in prop::collection::vec(
            (prop::array::uniform3(-50.0..50.0f64), prop::array::uniform4(-1.0..1.0f64),
             prop::array::uniform3(-50.0..50.0f64), 0u8..16, prop::array::uniform2(1e-4..2.0f64)),
            30..60,
        ),
    ) {
        let mut lander = Lander::new(config()).unwrap();
        for (k, (p, q, pp, mask, accuracy)) in samples.into_iter().enumerate() {
            let vehicle_position_m = (k == 0 || mask & 1 != 0).then(|| Vector3::from(p));
            let platform_position_m = (k == 0 || mask & 4 != 0).then(|| Vector3::from(pp));
            // Reported accuracies, from a tenth of a millimetre to 2 m, with
            // every other sample.
            let report = |sample: &Option<Vector3<f64>>| {
                (k % 2 == 0 && sample.is_some()).then(|| Vector2::from(accuracy))
            };
            let inp = LanderInput {
                time_s: k as f64 * 0.01,
                vehicle_position_accuracy_m: report(&vehicle_position_m),
                platform_position_accuracy_m: report(&platform_position_m),
                vehicle_position_m,
                vehicle_attitude: (k == 0 || mask & 2 != 0).then(|| Vector4::from(q) + Vector4::new(1.5, 0.0, 0.0, 0.0)),
                platform_position_m,
                platform_velocity_mps: (mask & 8 != 0).then(|| Vector3::from(pp) * 0.1),
                pad_in_camera_m: None,
                range_m: None,
                platform_attitude: None,
                platform_rates_radps: None,
                sample_times: Default::default(),
                imu: None,
            };
            let out = lander.tick(&inp).unwrap();
            assert_finite(&out);
        }
    }
}

#[test]
fn frame_conversions() {
    let v = Vector3::new(1.0, 2.0, 3.0);
    assert_eq!(flu_to_frd(&v), Vector3::new(1.0, -2.0, -3.0));
    assert_eq!(flu_to_frd(&flu_to_frd(&v)), v);
    assert_eq!(enu_to_ned(&v), Vector3::new(2.0, 1.0, -3.0));
    // A vehicle yawed 90 deg in ENU (nose north) has NED yaw 0 (nose north):
    // its FRD body x maps to NED x, body y (right) to east, body z to down.
    let q = quat::from_euler(0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let q_ned = attitude_enu_flu_to_ned_frd(&q);
    let r = quat::rotation_matrix(&q_ned);
    assert_relative_eq!(r, nalgebra::Matrix3::identity(), epsilon = 1e-12);
    // Consistent with the vector maps, for any attitude.
    let q = quat::from_euler(0.3, -0.2, 1.1);
    let body = Vector3::new(0.4, -0.7, 0.2);
    let in_enu = quat::rotation_matrix(&q) * body;
    let in_ned = quat::rotation_matrix(&attitude_enu_flu_to_ned_frd(&q)) * flu_to_frd(&body);
    assert_relative_eq!(in_ned, enu_to_ned(&in_enu), epsilon = 1e-12);
    let back = attitude_ned_frd_to_enu_flu(&attitude_enu_flu_to_ned_frd(&q));
    assert_relative_eq!(quat::boxminus(&back, &q).norm(), 0.0, epsilon = 1e-12);
}

#[test]
fn take_off_is_refused_unless_landed_and_changes_nothing() {
    let mut lander = Lander::new(config()).unwrap();
    let mut twin = Lander::new(config()).unwrap();
    for k in 0..5 {
        let t = 0.01 * k as f64;
        let a = lander.tick(&input(t)).unwrap();
        assert!(matches!(
            lander.take_off(),
            Err(LanderError::NotLanded(Phase::Settle))
        ));
        let b = twin.tick(&input(t)).unwrap();
        assert_eq!(a.command, b.command);
        assert_eq!(a.phase, b.phase);
    }
}

#[test]
fn the_px4_setpoint_is_the_command_in_ned_frd() {
    let mut lander = Lander::new(config()).unwrap();
    let out = lander.tick(&input(0.0)).unwrap();
    let q = quat::from_euler(0.1, -0.05, 0.7);
    let target = attitude_target(&out.command, &q);
    assert_eq!(target.body_rate_frd_radps, out.command.body_rate_frd_radps);
    assert_eq!(
        target.body_rate_frd_radps,
        flu_to_frd(&out.command.body_rate_flu_radps)
    );
    assert_eq!(target.thrust, out.command.throttle);
    assert!(target.thrust > 0.0 && target.thrust < 1.0);
    assert_eq!(target.attitude_ned_frd, attitude_enu_flu_to_ned_frd(&q));
    // Motors off: nothing that could spin a rotor.
    let mut off = out.command;
    off.motors_off = true;
    off.body_rate_frd_radps = Vector3::new(0.3, 0.0, 0.0);
    let target = attitude_target(&off, &q);
    assert_eq!(target.thrust, 0.0);
    assert_eq!(target.body_rate_frd_radps, Vector3::zeros());
}

#[test]
fn thrust_map_is_px4s_model() {
    for k in [0.0, 0.3, 1.0] {
        let map = ThrustMap {
            max_thrust_n: 40.0,
            model_factor: k,
        };
        map.validate().unwrap();
        let mut last = -1.0;
        for i in 0..=40 {
            let f = i as f64;
            let x = map.throttle(f);
            assert!(x > last, "monotone");
            last = x;
            assert_relative_eq!(map.thrust_n(x), f, epsilon = 1e-9);
        }
        assert_eq!(map.throttle(-5.0), 0.0);
        assert_eq!(map.throttle(100.0), 1.0);
        assert_eq!(map.throttle(f64::NAN), 0.0);
    }
    let hover = ThrustMap::from_hover_throttle(0.5, 22.54).unwrap();
    assert_relative_eq!(hover.throttle(22.54), 0.5, epsilon = 1e-12);
    assert!(ThrustMap::from_hover_throttle(0.0, 22.0).is_err());
}

/// Samples later than the fusion horizon are refused and counted, and a
/// sensor whose every sample is refused is a lost sensor: the lander holds.
/// Within the horizon the same samples are fused.
#[test]
fn samples_older_than_the_fusion_horizon_are_counted_and_not_trusted() {
    let fly = |horizon_s: f64| {
        let mut c = config();
        c.estimator.fusion_horizon_s = horizon_s;
        let mut lander = Lander::new(c).unwrap();
        lander.tick(&input(0.0)).unwrap();
        let mut out = None;
        for k in 1..=100 {
            let t = k as f64 * 0.01;
            let late = LanderInput {
                sample_times: SampleTimes {
                    // None taken before the first tick.
                    vehicle_position_s: Some((t - 0.05).max(0.0)),
                    ..SampleTimes::default()
                },
                ..input(t)
            };
            out = Some(lander.tick(&late).unwrap());
        }
        out.unwrap()
    };
    let refused = fly(0.03);
    // All but those of the first ticks, while the filter was still within 0.03 s.
    assert!(
        refused.telemetry.late_samples >= 95,
        "{:?}",
        refused.telemetry.late_samples
    );
    assert_eq!(refused.phase, Phase::Hold);
    assert_eq!(
        refused.telemetry.last_abort,
        Some(landing::AbortReason::VehicleLost)
    );
    let fused = fly(0.06);
    assert_eq!(fused.telemetry.late_samples, 0);
    assert_ne!(fused.phase, Phase::Hold);
}

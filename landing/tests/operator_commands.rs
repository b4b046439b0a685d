//! Operator commands: each valid from its phases, a typed error that
//! changes nothing elsewhere, and the phase it leads to.

use landing::{AbortReason, Lander, LanderConfig, LanderError, LanderInput, Phase};
use nalgebra::Vector3;
use quad_model::quat;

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

const PAD_M: Vector3<f64> = Vector3::new(4.0, 6.0, 0.1);

/// The vehicle measured at `vehicle_m` over a platform at rest.
fn at(t: f64, vehicle_m: Vector3<f64>) -> LanderInput {
    LanderInput {
        time_s: t,
        vehicle_position_m: Some(vehicle_m),
        vehicle_attitude: Some(quat::identity()),
        platform_position_m: Some(PAD_M),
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

/// Ticks `lander` at 100 Hz from `*t` until `phase` (at most `max_s`).
fn tick_until(lander: &mut Lander, t: &mut f64, vehicle_m: Vector3<f64>, phase: Phase, max_s: f64) {
    let end = *t + max_s;
    while lander.phase() != phase {
        assert!(*t < end, "no {phase:?} by {t} s (in {:?})", lander.phase());
        let out = lander.tick(&at(*t, vehicle_m)).unwrap();
        assert!(out.command.is_finite());
        *t += 0.01;
    }
}

/// The tracking point over the pad: measured there at rest, the lander
/// tracks, dwells and descends.
fn over_the_pad(lander: &Lander) -> Vector3<f64> {
    PAD_M + Vector3::new(0.0, 0.0, lander.config().approach.tracking_height_m)
}

#[test]
fn abort_goes_around_from_a_descent_and_is_refused_elsewhere() {
    let mut lander = Lander::new(config()).unwrap();
    let mut twin = Lander::new(config()).unwrap();
    let over = over_the_pad(&lander);
    let mut t = 0.0;
    // Refused before and while tracking, and the lander is as its twin.
    for _ in 0..20 {
        let (a, b) = (
            lander.tick(&at(t, over)).unwrap(),
            twin.tick(&at(t, over)).unwrap(),
        );
        assert_eq!(a.command, b.command);
        t += 0.01;
        assert_eq!(
            lander.abort(),
            Err(LanderError::CommandRefused {
                command: "abort",
                phase: a.phase
            })
        );
    }
    tick_until(&mut lander, &mut t, over, Phase::Descend, 10.0);
    lander.abort().unwrap();
    assert_eq!(lander.phase(), Phase::GoAround);
    let out = lander.tick(&at(t, over)).unwrap();
    assert_eq!(out.telemetry.last_abort, Some(AbortReason::Operator));
    assert_eq!(out.telemetry.go_arounds, 1);
    assert_eq!(out.telemetry.touchdown_time_s, None);
}

#[test]
fn an_operator_hold_stays_until_resumed() {
    let mut lander = Lander::new(config()).unwrap();
    // Not before the first measurements: there is nothing to hold on.
    assert!(matches!(
        lander.hold(),
        Err(LanderError::CommandRefused {
            command: "hold",
            ..
        })
    ));
    assert_eq!(
        lander.resume(),
        Err(LanderError::CommandRefused {
            command: "resume",
            phase: Phase::Settle
        })
    );
    let far = PAD_M + Vector3::new(3.0, -2.0, 2.0);
    let mut t = 0.0;
    tick_until(&mut lander, &mut t, far, Phase::Approach, 1.0);
    lander.hold().unwrap();
    // Every measurement arrives, and still it holds (an automatic hold
    // would leave for the approach).
    for _ in 0..100 {
        let out = lander.tick(&at(t, far)).unwrap();
        assert_eq!(out.phase, Phase::Hold);
        assert_eq!(out.telemetry.last_abort, Some(AbortReason::Operator));
        assert!(out.command.is_finite() && !out.command.motors_off);
        t += 0.01;
    }
    lander.resume().unwrap();
    assert_eq!(lander.phase(), Phase::Approach);
    assert_eq!(lander.tick(&at(t, far)).unwrap().phase, Phase::Approach);
}

#[test]
fn motors_off_stops_the_motors_in_any_phase_until_take_off() {
    let mut lander = Lander::new(config()).unwrap();
    let over = over_the_pad(&lander);
    let mut t = 0.0;
    tick_until(&mut lander, &mut t, over, Phase::Track, 5.0);
    lander.motors_off();
    for _ in 0..20 {
        let out = lander.tick(&at(t, over)).unwrap();
        assert_eq!(out.phase, Phase::MotorsOff);
        let c = out.command;
        assert!(c.motors_off && c.thrust_n == 0.0 && c.throttle == 0.0);
        assert_eq!(c.rotor_thrusts_n.norm(), 0.0);
        t += 0.01;
    }
    // Stopped, nothing to hold or resume.
    assert!(lander.hold().is_err() && lander.resume().is_err() && lander.abort().is_err());
    lander.take_off().unwrap();
    let out = lander.tick(&at(t, PAD_M)).unwrap();
    assert_eq!(out.phase, Phase::TakeOff);
    assert!(!out.command.motors_off && out.command.thrust_n > 0.0);
}

/// A go-around ordered while the vehicle stands on the pad: while it may
/// still be on it (the first tenth of a second, whatever the thrust, which
/// the pad holds down here), the disturbances stay what they were before
/// the contact; once it is measured clear of the pad, they are estimated
/// again.
#[test]
fn a_go_around_from_the_pad_holds_the_disturbances_until_clear_of_it() {
    let mut c = config();
    c.estimator.estimate_disturbance = true;
    let mut lander = Lander::new(c).unwrap();
    let (mut t, over) = (0.0, over_the_pad(&lander));
    tick_until(&mut lander, &mut t, over, Phase::Descend, 10.0);
    // Down on the descent's own reference, to a hand's width over the pad.
    let on_pad = PAD_M + Vector3::new(0.0, 0.0, lander.config().descent.gear_height_m);
    let mut here = over;
    while here[2] > on_pad[2] + 0.05 {
        here = lander
            .tick(&at(t, here))
            .unwrap()
            .telemetry
            .reference_position_m;
        assert_eq!(lander.phase(), Phase::Descend, "at {t} s");
        t += 0.01;
    }
    // On the pad until the estimate has it there too.
    while lander.tick(&at(t, on_pad)).unwrap().telemetry.vehicle[2] > on_pad[2] + 0.01 {
        assert_eq!(lander.phase(), Phase::Descend, "at {t} s");
        t += 0.01;
    }
    t += 0.01;
    lander.abort().unwrap();
    let first = lander.tick(&at(t, on_pad)).unwrap().telemetry;
    for _ in 0..10 {
        t += 0.01;
        let now = lander.tick(&at(t, on_pad)).unwrap().telemetry;
        assert_eq!(now.disturbance_mps2, first.disturbance_mps2, "at {t} s");
        assert_eq!(
            now.angular_disturbance_radps2,
            first.angular_disturbance_radps2
        );
    }
    let clear = on_pad + Vector3::new(0.0, 0.0, 1.0);
    for _ in 0..50 {
        t += 0.01;
        lander.tick(&at(t, clear)).unwrap();
    }
    let later = lander.tick(&at(t + 0.01, clear)).unwrap().telemetry;
    assert_ne!(later.disturbance_mps2, first.disturbance_mps2);
}

//! Sensor suites: what the GNSS suite draws, a radio link that delivers
//! each sample with its time, landings on RTK GNSS, with the IMU's
//! prediction and without, through a rate loop and on the rotors, and on a
//! camera over coarse fixes.

use landing::estimator::Prediction;
use landing::{LanderConfig, Phase};
use landing_sim::trial::TrialSpec;
use landing_sim::{PlatformMotion, ScenarioRanges, SensorSuite, Simulation};

fn gnss() -> TrialSpec {
    TrialSpec {
        sensors: SensorSuite::Gnss,
        no_deadline: true,
        ..TrialSpec::default()
    }
}

#[test]
fn the_gnss_suite_draws_its_ranges_over_the_same_flight() {
    let mut ranges = ScenarioRanges::full();
    for seed in 1..=50 {
        ranges.sensors = SensorSuite::Mocap;
        let mocap = ranges.sample(seed);
        ranges.sensors = SensorSuite::Gnss;
        let s = ranges.sample(seed);
        // The same motion, wind and vehicle: only the sensors differ.
        assert_eq!(s.platform, mocap.platform);
        assert_eq!(s.wind, mocap.wind);
        assert_eq!(s.vehicle, mocap.vehicle);
        let (v, p) = (s.vehicle_position, s.platform_position);
        assert!((5.0..=20.0).contains(&v.rate_hz), "{v:?}");
        assert!((0.02..=0.06).contains(&v.latency_s), "{v:?}");
        assert!((5.0..=10.0).contains(&p.rate_hz), "{p:?}");
        assert!((0.05..=0.15).contains(&p.latency_s), "{p:?}");
        assert!((0.0..=0.15).contains(&p.latency_jitter_s), "{p:?}");
        let velocity = s.platform_velocity.expect("GNSS velocity");
        assert_eq!(velocity.latency_s, p.latency_s);
        assert!(s.platform_latency_s() > s.vehicle_latency_s());
        let imu = s.imu.expect("an IMU");
        assert!((200.0..=1000.0).contains(&imu.rate_hz()), "{imu:?}");
        assert!((0.0005..=0.003).contains(&imu.gyro_noise_radps_per_sqrt_hz));
        assert!(imu.gyro_bias_radps.amax() <= 0.01 && imu.accel_bias_mps2.amax() <= 0.1);
        assert!(imu.lever_arm_m.norm() <= 0.05);
        assert_eq!(mocap.imu, None);
    }
}

#[test]
fn a_radio_link_delivers_each_sample_with_its_time_none_too_late() {
    let spec = gnss();
    // The first seed whose link's jitter exceeds its sample spacing.
    let (scenario, _) = (1..200)
        .map(|seed| spec.scenario(seed))
        .find(|(s, _)| s.platform_position.latency_jitter_s > 1.0 / s.platform_position.rate_hz)
        .unwrap();
    let link = scenario.platform_position;
    let latest_s = link.latency_s + link.latency_jitter_s + 0.01;
    let config = spec.config(LanderConfig::robust(), &scenario);
    let r = Simulation::new(config, scenario).unwrap().run().unwrap();
    let mut delivered = 0;
    for row in &r.log {
        let Some(taken) = row.input.sample_times.platform_position_s else {
            continue;
        };
        assert!(taken <= row.time_s && taken >= row.time_s - latest_s - 1e-9);
        delivered += 1;
    }
    assert!(delivered > 20);
    // None of them too late for the lander, told the link's latency.
    let last = r.log.last().unwrap();
    assert_eq!(last.output.telemetry.late_samples, 0);
}

/// On the rotor model (the vehicle's IMU left out): one landing, within
/// 0.1 m.
#[test]
fn lands_on_rtk_gnss_with_the_platforms_fix_over_a_radio_link() {
    let spec = gnss();
    let (mut scenario, _) = spec.scenario(4);
    let mut config = spec.config(LanderConfig::robust(), &scenario);
    scenario.imu = None;
    config.estimator.prediction = Prediction::RotorModel;
    let r = Simulation::new(config, scenario).unwrap().run().unwrap();
    let c = r.contact.expect("a contact");
    assert!(r.final_phase == Phase::Landed && c.on_pad, "{:?}", r.phases);
    assert!(c.distance_m < 0.1, "{c:?}");
}

/// With the suite's IMU driving the prediction: eight landings, every one
/// on the pad, their touchdown error 0.08 m on average at most (the
/// 200-trial campaign's is 0.053 m, its spread over eight trials 0.013),
/// and the contact within 0.05 s of its prescribed time on average. These
/// eight meet their time to 0.037 s with the IMU's input weight
/// (`LanderConfig::with_imu`) and to 0.061 s with the paper's, whose
/// vehicle flies centimetres off its reference as it brakes.
#[test]
fn lands_on_rtk_gnss_and_an_imu() {
    let spec = gnss();
    let trials: Vec<_> = (1..=8).map(|seed| spec.fly(seed)).collect();
    for t in &trials {
        assert!(t.landed(), "{t:?}");
    }
    let mean = |f: fn(&landing_sim::trial::Trial) -> f64| {
        trials.iter().map(f).sum::<f64>() / trials.len() as f64
    };
    let error_m = mean(|t| t.touchdown_error_m.unwrap());
    assert!(error_m < 0.08, "mean touchdown error {error_m} m");
    let late_s = mean(|t| t.time_error_s.unwrap().abs());
    assert!(late_s < 0.05, "mean touchdown time error {late_s} s");
}

/// RTK GNSS and an IMU on a vehicle whose rotors the lander drives: the
/// IMU's reading of the angular disturbance wanders by a few rad/s^2 at
/// 10, and a dwell that restarted on a change the descent would tolerate
/// never let the descent start (6 of these 8 landed, the rest tracking
/// until the time ran out).
#[test]
fn lands_on_rtk_gnss_driving_the_rotors() {
    let spec = TrialSpec {
        actuation: Some(landing_sim::trial::Drive::RotorThrusts),
        ..gnss()
    };
    let trials: Vec<_> = (1..=8).map(|seed| spec.fly(seed)).collect();
    let landed = trials.iter().filter(|t| t.landed()).count();
    assert!(landed >= 7, "{landed} of 8 landed: {trials:?}");
}

/// On the vision suite's coarse fixes (0.3-1 m, the platform's at 1-5 Hz
/// over a radio link) the camera gives the pad to centimetres while it sees
/// it: every stationary pad among its first 20 trials lands. The vehicle
/// must not follow the fixes' wandering pad into the ground, hold between
/// a slow link's samples while the camera sees the pad, nor go around when
/// the estimate shifts as a whole in the descent's last instants.
#[test]
fn lands_on_a_camera_over_coarse_fixes() {
    let spec = TrialSpec {
        sensors: SensorSuite::Vision,
        no_deadline: true,
        ..TrialSpec::default()
    };
    let seeds: Vec<u64> = (1..=20)
        .filter(|&seed| spec.scenario(seed).0.platform == PlatformMotion::Stationary)
        .collect();
    assert!(seeds.len() >= 4, "{seeds:?}");
    for seed in seeds {
        let t = spec.fly(seed);
        assert!(t.landed(), "{t:?}");
    }
}

//! Sensor suites: what the GNSS suite draws, a radio link that delivers
//! each sample with its time, and a landing on RTK GNSS alone.

use landing::LanderConfig;
use landing_sim::trial::TrialSpec;
use landing_sim::{ScenarioRanges, SensorSuite, Simulation};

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

#[test]
fn lands_on_rtk_gnss_with_the_platforms_fix_over_a_radio_link() {
    let t = gnss().fly(4);
    assert!(t.landed(), "{t:?}");
    assert!(t.touchdown_error_m.unwrap() < 0.1, "{t:?}");
}

//! Configurations and telemetry through serde: `cargo test -p landing
//! --features serde --test config_file` (`.ci/run` does).
#![cfg(feature = "serde")]

use landing::config::DescentConfig;
use landing::estimator::PlatformModel;
use landing::{Lander, LanderConfig, LanderError, LanderInput, Phase};
use nalgebra::Vector3;
use quad_model::quat;

#[test]
fn configurations_round_trip_through_json() {
    for config in [
        LanderConfig::default(),
        LanderConfig::robust(),
        LanderConfig::ship(),
    ] {
        let text = serde_json::to_string_pretty(&config).unwrap();
        let back: LanderConfig = serde_json::from_str(&text).unwrap();
        assert_eq!(back, config);
    }
}

#[test]
fn a_partial_file_changes_only_what_it_names() {
    let text = r#"{
        "horizon": 40,
        "descent": { "duration_s": 2.5 },
        "estimator": { "platform_model": "ConstantAcceleration" }
    }"#;
    let config: LanderConfig = serde_json::from_str(text).unwrap();
    assert_eq!(config.horizon, 40);
    assert_eq!(config.descent.duration_s, 2.5);
    assert_eq!(
        config.estimator.platform_model,
        PlatformModel::ConstantAcceleration
    );
    // Everything else is the default.
    let defaults = LanderConfig::default();
    assert_eq!(
        config.descent.sink_rate_mps,
        DescentConfig::default().sink_rate_mps
    );
    assert_eq!(config.vehicle, defaults.vehicle);
    assert_eq!(config.abort, defaults.abort);
    assert!(Lander::new(config).is_ok());
}

#[test]
fn a_file_with_bad_values_is_refused_by_the_lander_not_by_serde() {
    let config: LanderConfig = serde_json::from_str(r#"{ "control_period_s": -0.01 }"#).unwrap();
    assert!(matches!(
        Lander::new(config),
        Err(LanderError::InvalidConfig {
            name: "control_period_s",
            ..
        })
    ));
    // A malformed file is serde's error, with its position.
    let err = serde_json::from_str::<LanderConfig>(r#"{ "horizon": "long" }"#).unwrap_err();
    assert!(err.to_string().contains("line 1"), "{err}");
}

#[test]
fn each_tick_output_serialises_for_logging() {
    let mut lander = Lander::new({
        let mut c = LanderConfig::default();
        c.horizon = 20;
        c
    })
    .unwrap();
    let out = lander
        .tick(&LanderInput {
            time_s: 0.0,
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
        })
        .unwrap();
    assert_eq!(out.phase, Phase::Settle);
    let json = serde_json::to_value(out).unwrap();
    assert_eq!(json["phase"], "Settle");
    assert!(json["command"]["thrust_n"].as_f64().unwrap() > 0.0);
    assert!(json["telemetry"]["vehicle"].is_array());
}

/// A logged input reads back as it was, and one written before the
/// accuracy fields existed reads with none reported.
#[test]
fn inputs_round_trip_and_older_logs_still_read() {
    let input = LanderInput {
        time_s: 1.5,
        vehicle_position_m: Some(Vector3::new(2.0, 2.0, 2.0)),
        vehicle_position_accuracy_m: Some(nalgebra::Vector2::new(0.02, 0.04)),
        ..LanderInput::default()
    };
    let text = serde_json::to_string(&input).unwrap();
    assert_eq!(serde_json::from_str::<LanderInput>(&text).unwrap(), input);
    let older = r#"{ "time_s": 1.5, "vehicle_position_m": [2.0, 2.0, 2.0],
        "vehicle_attitude": null, "platform_position_m": null,
        "platform_velocity_mps": null }"#;
    let read: LanderInput = serde_json::from_str(older).unwrap();
    assert_eq!(read.vehicle_position_accuracy_m, None);
    assert_eq!(read.vehicle_position_m, input.vehicle_position_m);
}

//! Sensor suites: the sensors a drawn scenario's vehicle and platform
//! carry, each with its rate, noise, latency and losses drawn from the
//! ranges such sensors have.

use nalgebra::Vector3;

use super::{ImuSpec, Rng, Scenario, SensorSpec};

/// The sensors of a drawn scenario ([`crate::ScenarioRanges::sensors`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum SensorSuite {
    /// Motion capture: both positions at 100 Hz with the ranges' noise and
    /// one latency for every sensor (the paper's setting).
    #[default]
    Mocap,
    /// RTK GNSS on both. The vehicle's fix at 5-20 Hz, 1-3 cm, 20-60 ms late
    /// (up to 5 ms of jitter), up to 5 % lost; its attitude from the
    /// autopilot's estimator at 100 Hz, 5-15 ms late. The platform's fix at
    /// 5-10 Hz, 1-3 cm, and its GNSS velocity, 2-5 cm/s, over a radio link:
    /// 50-150 ms late plus up to 150 ms of jitter (a sample may come after
    /// the next), 2-10 % lost. An IMU on the vehicle, 200-1000 Hz, with
    /// the noise, biases and mounting of a flight controller's, drives the
    /// lander's prediction ([`landing::estimator::Prediction::Imu`]).
    Gnss,
}

impl SensorSuite {
    /// Its name on a command line (`--sensors gnss`).
    pub fn name(&self) -> &'static str {
        match self {
            SensorSuite::Mocap => "mocap",
            SensorSuite::Gnss => "gnss",
        }
    }

    /// Fits `scenario` (drawn with motion capture) with this suite, drawing
    /// from `r` after everything else, so that the same seed flies the same
    /// motion, wind and vehicle under every suite.
    pub(crate) fn fit(&self, scenario: &mut Scenario, r: &mut Rng) {
        if *self == SensorSuite::Mocap {
            return;
        }
        let vehicle = SensorSpec {
            rate_hz: r.range(5.0, 20.0),
            latency_s: r.range(0.02, 0.06),
            latency_jitter_s: 0.005,
            dropout_probability: r.range(0.0, 0.05),
            ..SensorSpec::gaussian(r.range(0.01, 0.03))
        };
        let attitude = SensorSpec {
            latency_s: r.range(0.005, 0.015),
            ..scenario.vehicle_attitude
        };
        let platform = SensorSpec {
            rate_hz: r.range(5.0, 10.0),
            latency_s: r.range(0.05, 0.15),
            latency_jitter_s: r.range(0.0, 0.15),
            dropout_probability: r.range(0.02, 0.1),
            ..SensorSpec::gaussian(r.range(0.01, 0.03))
        };
        scenario.vehicle_position = vehicle;
        scenario.vehicle_attitude = attitude;
        scenario.platform_position = platform;
        scenario.platform_velocity = Some(scenario.platform_velocity_sensor(r.range(0.02, 0.05)));
        scenario.imu = Some(draw_imu(r));
    }
}

/// A flight controller's IMU: 200-1000 Hz; noise densities of MEMS parts
/// in flight, vibration included; biases left after calibration, up to
/// 0.01 rad/s and 0.1 m/s^2 an axis, drifting; mounted within 5 cm of the
/// centre of mass.
fn draw_imu(r: &mut Rng) -> ImuSpec {
    let mut axes =
        |max: f64| Vector3::new(r.range(-max, max), r.range(-max, max), r.range(-max, max));
    let (gyro_bias, accel_bias, lever_arm) = (axes(0.01), axes(0.1), axes(0.05 / 3f64.sqrt()));
    ImuSpec {
        steps_per_sample: [1, 2, 4, 5][(r.range(0.0, 4.0) as usize).min(3)],
        gyro_noise_radps_per_sqrt_hz: r.range(0.0005, 0.003),
        accel_noise_mps2_per_sqrt_hz: r.range(0.01, 0.05),
        gyro_bias_radps: gyro_bias,
        accel_bias_mps2: accel_bias,
        gyro_bias_walk_radps_per_sqrt_s: r.range(1e-5, 1e-4),
        accel_bias_walk_mps2_per_sqrt_s: r.range(1e-4, 1e-3),
        lever_arm_m: lever_arm,
    }
}

impl Scenario {
    /// The largest delay from sampling to delivery of the vehicle's own
    /// sensors, s: how far behind the lander's estimator must fuse
    /// ([`landing::estimator::EstimatorConfig::fusion_horizon_s`]).
    pub fn vehicle_latency_s(&self) -> f64 {
        latest([self.vehicle_position, self.vehicle_attitude])
    }

    /// The largest delay from sampling to delivery of the platform's
    /// sensors, s.
    pub fn platform_latency_s(&self) -> f64 {
        latest(
            [Some(self.platform_position), self.platform_velocity]
                .into_iter()
                .flatten(),
        )
    }
}

fn latest(sensors: impl IntoIterator<Item = SensorSpec>) -> f64 {
    sensors
        .into_iter()
        .map(|s| s.latency_s + s.latency_jitter_s)
        .fold(0.0, f64::max)
}

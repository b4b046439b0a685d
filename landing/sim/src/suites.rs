//! Sensor suites: the sensors a drawn scenario's vehicle and platform
//! carry, each with its rate, noise, latency and losses drawn from the
//! ranges such sensors have.

use super::{Rng, Scenario, SensorSpec};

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
    /// the next), 2-10 % lost.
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

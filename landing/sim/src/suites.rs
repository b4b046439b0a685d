//! Sensor suites: the sensors a drawn scenario's vehicle and platform
//! carry, each with its rate, noise, latency and losses drawn from the
//! ranges such sensors have.

use nalgebra::Vector3;

use super::{CameraSpec, ImuSpec, NoiseSigma, RangefinderSpec, Rng, Scenario, SensorSpec};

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
    /// Each receiver reports each fix's accuracy
    /// ([`landing::LanderInput::vehicle_position_accuracy_m`]) at 0.8 to 1.5
    /// times its real noise, blind to noise bursts.
    Gnss,
    /// A vehicle that finds the pad with its own camera: a downward camera
    /// on a fiducial (20-30 Hz, 30-80 ms late, its noise 0.5 % to 1 % of
    /// the range, lost outside a 35-45 degree half field of view, beyond
    /// 5-8 m and within 0.3-0.5 m), a rangefinder (20-100 Hz, 1-3 cm, 1 %
    /// outliers, 8-12 m), the gnss suite's IMU and attitude; only coarse
    /// positions: the vehicle's from GNSS without RTK (0.3-1 m, 5-10 Hz),
    /// the platform's (0.5-1.5 m, 1-5 Hz) over the radio link, each
    /// reporting its accuracy as the gnss suite's receivers do.
    Vision,
}

impl SensorSuite {
    /// Its name on a command line (`--sensors gnss`).
    pub fn name(&self) -> &'static str {
        match self {
            SensorSuite::Mocap => "mocap",
            SensorSuite::Gnss => "gnss",
            SensorSuite::Vision => "vision",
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
        if *self == SensorSuite::Vision {
            fit_vision(scenario, r);
        }
        // Each receiver's estimate of its own accuracy, off by a factor of
        // its own (drawn last: everything else as drawn before).
        for sensor in [
            &mut scenario.vehicle_position,
            &mut scenario.platform_position,
        ] {
            sensor.accuracy_report = Some(r.range(0.8, 1.5));
        }
    }
}

/// The vision suite on top of the gnss one's: coarse positions, no
/// platform velocity, a camera and a rangefinder.
fn fit_vision(scenario: &mut Scenario, r: &mut Rng) {
    scenario.vehicle_position = SensorSpec {
        rate_hz: r.range(5.0, 10.0),
        ..SensorSpec::gaussian(r.range(0.3, 1.0))
    }
    .with_link_of(&scenario.vehicle_position);
    scenario.platform_position = SensorSpec {
        rate_hz: r.range(1.0, 5.0),
        ..SensorSpec::gaussian(r.range(0.5, 1.5))
    }
    .with_link_of(&scenario.platform_position);
    scenario.platform_velocity = None;
    let per_m = r.range(0.005, 0.01);
    scenario.camera = Some(CameraSpec {
        sensor: SensorSpec {
            rate_hz: r.range(20.0, 30.0),
            latency_s: r.range(0.03, 0.08),
            sigma: NoiseSigma::DistanceRamp {
                near: 0.005,
                far: 0.005 + per_m * 10.0,
                near_m: 0.0,
                far_m: 10.0,
            },
            ..SensorSpec::gaussian(0.0)
        },
        half_fov_rad: r.range(35.0, 45.0).to_radians(),
        min_range_m: r.range(0.3, 0.5),
        max_range_m: r.range(5.0, 8.0),
        detection_probability: r.range(0.9, 0.98),
    });
    scenario.rangefinder = Some(RangefinderSpec {
        sensor: SensorSpec {
            rate_hz: r.range(20.0, 100.0),
            latency_s: r.range(0.005, 0.02),
            dropout_probability: 0.02,
            outlier_probability: 0.01,
            outlier_magnitude: 1.0,
            ..SensorSpec::gaussian(r.range(0.01, 0.03))
        },
        max_range_m: r.range(8.0, 12.0),
    });
}

impl SensorSpec {
    /// This sensor's noise and rate over `link`'s latency, jitter and losses.
    fn with_link_of(self, link: &SensorSpec) -> SensorSpec {
        SensorSpec {
            latency_s: link.latency_s,
            latency_jitter_s: link.latency_jitter_s,
            dropout_probability: link.dropout_probability,
            ..self
        }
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
        let relative = [
            self.camera.map(|c| c.sensor),
            self.rangefinder.map(|r| r.sensor),
        ];
        latest(
            [Some(self.vehicle_position), Some(self.vehicle_attitude)]
                .into_iter()
                .chain(relative)
                .flatten(),
        )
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

//! The error type of this crate.

use thiserror::Error;

/// What a [`crate::Lander`] refuses. After an error from
/// [`crate::Lander::tick`] the lander is exactly as it was before the call.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LanderError {
    /// A configuration value is out of its range.
    #[error("invalid configuration `{name}`: {reason}")]
    InvalidConfig {
        /// The field.
        name: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The vehicle and the configuration cannot land together (see
    /// [`crate::LanderConfig::validate`]).
    #[error(
        "this configuration cannot land the vehicle: {reason}: {value:.3} against a limit of {limit:.3}; {fix}"
    )]
    CannotLand {
        /// What fails, with its unit.
        reason: &'static str,
        /// The value that fails.
        value: f64,
        /// The limit it fails against.
        limit: f64,
        /// What to change.
        fix: &'static str,
    },
    /// The vehicle parameters were refused.
    #[error("invalid vehicle: {0}")]
    Vehicle(#[from] quad_model::ModelError),
    /// The estimator refused its configuration or its first measurements.
    #[error("estimator: {0}")]
    Estimator(#[from] aukf::FilterError),
    /// The controller refused its configuration.
    #[error("controller: {0}")]
    Controller(#[from] nmpc::NmpcError),
    /// A timestamp was not finite, or not later than the previous tick's.
    #[error("tick time {now_s} s is not after the previous tick's {previous_s} s")]
    TimeNotIncreasing {
        /// This tick's time, s.
        now_s: f64,
        /// The previous tick's time, s.
        previous_s: f64,
    },
    /// A measurement held NaN or infinity (or a quaternion of zero length).
    #[error("the {0} measurement is not finite (or not a rotation)")]
    BadMeasurement(&'static str),
    /// A sample's reported accuracy
    /// ([`crate::LanderInput::vehicle_position_accuracy_m`]) came without
    /// the sample.
    #[error("the {0} came without its sample")]
    AccuracyWithoutSample(&'static str),
    /// A measurement was finite but beyond any physical range (a
    /// platform turning faster than [`crate::MAX_PLATFORM_RATE_RADPS`], an
    /// accuracy over [`crate::MAX_POSITION_ACCURACY_M`]).
    #[error("the {sensor} measurement {value} is beyond any physical range (at most {limit})")]
    ImplausibleMeasurement {
        /// Which measurement.
        sensor: &'static str,
        /// Its size, in its unit.
        value: f64,
        /// The largest it may be.
        limit: f64,
    },
    /// The IMU sample ([`crate::LanderInput::imu`]) was not finite, had no
    /// interval, or showed a rate or specific force no IMU measures.
    #[error("the IMU sample is refused: {0}")]
    BadImu(quad_model::ModelError),
    /// A sample's time ([`crate::SampleTimes`]) was not finite or after the tick's.
    #[error(
        "the {sensor} sample's time {time_s} s is not finite or after the tick's time {now_s} s"
    )]
    BadSampleTime {
        /// Which sample.
        sensor: &'static str,
        /// Its time, s.
        time_s: f64,
        /// The tick's time, s.
        now_s: f64,
    },
    /// No estimate yet: the vehicle's position, its attitude and the
    /// platform's position have not all arrived (each may come in its own
    /// tick; the estimate starts on the first vehicle position after the
    /// other two).
    /// and attitude and the platform's position.
    #[error(
        "not initialised: no vehicle position after a vehicle attitude and a platform position yet"
    )]
    NotInitialised,
    /// [`crate::Lander::take_off`] was asked for in a phase other than
    /// [`crate::Phase::Landed`].
    #[error("take-off requested in phase {0:?}: only a landed vehicle takes off")]
    NotLanded(crate::Phase),
    /// An operator command ([`crate::Lander::abort`], [`crate::Lander::hold`],
    /// [`crate::Lander::resume`]) in a phase it has no meaning in.
    #[error("`{command}` refused in phase {phase:?}")]
    CommandRefused {
        /// The command.
        command: &'static str,
        /// The phase the lander was in.
        phase: crate::Phase,
    },
}

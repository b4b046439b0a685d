//! What goes into a tick and what comes out.

use nalgebra::{Vector2, Vector3, Vector4};
use nmpc::TickStatus;
use quad_model::State;

use crate::{NoiseEstimates, PlatformEstimate};

/// One tick's input: a timestamp and whatever measurements arrived since
/// the last tick (each optional, each at its own rate).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LanderInput {
    /// Time of this tick, s, strictly increasing.
    pub time_s: f64,
    /// Vehicle position, ENU, m.
    pub vehicle_position_m: Option<Vector3<f64>>,
    /// Vehicle attitude, Hamilton `[w, x, y, z]`, body FLU to ENU (need not
    /// be normalised).
    pub vehicle_attitude: Option<Vector4<f64>>,
    /// Platform (pad centre) position, ENU, m.
    pub platform_position_m: Option<Vector3<f64>>,
    /// The vehicle position's one-sigma accuracy `[horizontal, vertical]`,
    /// m, as its sensor reports it for this sample: a GNSS receiver's `eph`
    /// and `epv` (PX4's `SensorGps`), a visual odometry's covariance.
    /// Optional: the sample is then fused at this accuracy (at least
    /// [`crate::estimator::EstimatorConfig::min_reported_position_sigma_m`],
    /// at most [`MAX_POSITION_ACCURACY_M`]),
    /// the noise adaptation learning how far the reports are off, in place
    /// of the configured sigma; without it, at the configured sigma.
    #[cfg_attr(feature = "serde", serde(default))]
    pub vehicle_position_accuracy_m: Option<Vector2<f64>>,
    /// The platform position's reported accuracy, as
    /// [`Self::vehicle_position_accuracy_m`] is the vehicle's.
    #[cfg_attr(feature = "serde", serde(default))]
    pub platform_position_accuracy_m: Option<Vector2<f64>>,
    /// Platform velocity, ENU, m/s, if the platform sends its own (wheel
    /// odometry, GNSS velocity, a deck's inertial navigation): optional,
    /// and never needed to start. It shows a platform that brakes or
    /// accelerates at once, where its position shows it only as
    /// `a t^2 / 2` under the position noise.
    pub platform_velocity_mps: Option<Vector3<f64>>,
    /// The platform's attitude, Hamilton `[w, x, y, z]`, from its frame
    /// (FLU: x forward, y left, z up along the pad's normal) to ENU, from
    /// its own navigation system (a ship's INS; need not be normalised).
    /// Optional: with [`crate::estimator::EstimatorConfig::deck`] the
    /// deck's tilt is predicted from it and the touchdown time chosen where
    /// the deck is level as well as still; otherwise it is checked and not
    /// used.
    #[cfg_attr(feature = "serde", serde(default))]
    pub platform_attitude: Option<Vector4<f64>>,
    /// The platform's angular velocity, its frame FLU, rad/s, from the same
    /// navigation system: the tilt's rate, which its attitude shows late
    /// (used with an attitude, at most [`MAX_PLATFORM_RATE_RADPS`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub platform_rates_radps: Option<Vector3<f64>>,
    /// The pad centre seen by a camera on the vehicle, in the camera's
    /// optical frame (x right, y down, z along the optical axis), m: a
    /// fiducial detector's output
    /// ([`crate::estimator::EstimatorConfig::camera`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub pad_in_camera_m: Option<Vector3<f64>>,
    /// A rangefinder's range along the body's down axis, m, to the pad or
    /// the ground beside it ([`crate::estimator::EstimatorConfig::rangefinder`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub range_m: Option<f64>,
    /// When each sample was taken, where its sensor says.
    #[cfg_attr(feature = "serde", serde(default))]
    pub sample_times: SampleTimes,
    /// What the IMU measured since the previous tick: its delta angle and
    /// delta velocity, body FLU, summed over its samples (PX4's
    /// `vehicle_imu`). Under
    /// [`crate::estimator::Prediction::Imu`] it predicts the vehicle's
    /// motion; otherwise it is checked and not used.
    #[cfg_attr(feature = "serde", serde(default))]
    pub imu: Option<quad_model::ImuSample>,
}

/// When each of a tick's samples was taken, s, on the clock of
/// [`LanderInput::time_s`]: at most the tick's time. A sample without one
/// was taken [`crate::estimator::EstimatorConfig::measurement_delay_s`]
/// before the tick. The estimator fuses each at the step it was taken in,
/// however late it arrives and in whatever order, within its fusion
/// horizon ([`crate::estimator::EstimatorConfig::fusion_horizon_s`]); an
/// older sample is refused and counted ([`Telemetry::late_samples`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SampleTimes {
    /// Of the vehicle position, s.
    pub vehicle_position_s: Option<f64>,
    /// Of the vehicle attitude, s.
    pub vehicle_attitude_s: Option<f64>,
    /// Of the platform position, s.
    pub platform_position_s: Option<f64>,
    /// Of the platform velocity, s.
    pub platform_velocity_s: Option<f64>,
    /// Of the camera's view of the pad (the frame's exposure), s.
    pub pad_in_camera_s: Option<f64>,
    /// Of the range, s.
    pub range_s: Option<f64>,
    /// Of the platform's attitude, s.
    pub platform_attitude_s: Option<f64>,
    /// Of the platform's angular velocity, s.
    pub platform_rates_s: Option<f64>,
}

impl SampleTimes {
    /// All of them in the estimator's sensor order
    /// ([`crate::estimator::Measurement::sensor`]).
    pub fn as_array(&self) -> [Option<f64>; crate::estimator::SENSORS] {
        [
            self.vehicle_position_s,
            self.vehicle_attitude_s,
            self.platform_position_s,
            self.platform_velocity_s,
            self.pad_in_camera_s,
            self.range_s,
        ]
    }
}

/// Fastest a platform's reported angular velocity may be, rad/s: no deck,
/// truck or ground robot a vehicle lands on turns faster than about one and
/// a half turns a second; a larger rate is a broken sensor or a unit error.
pub const MAX_PLATFORM_RATE_RADPS: f64 = 10.0;

/// Largest position accuracy a sample may report, m
/// ([`LanderInput::vehicle_position_accuracy_m`]): far beyond any receiver's
/// report (a u-blox receiver's `hAcc` tops out at 4.3 km); a larger one is a
/// unit error or a broken driver.
pub const MAX_POSITION_ACCURACY_M: f64 = 1.0e5;

/// Where the landing is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Phase {
    /// The estimator converges from its first measurements for
    /// [`crate::LanderConfig::settle_s`]: the command is hover thrust and
    /// the torque (and body-rate setpoint) that levels the vehicle and
    /// stops its rates ([`crate::LanderConfig::settle_attitude_bandwidth_radps`]).
    Settle,
    /// Flying to the tracking point above the platform.
    Approach,
    /// Holding the tracking point over the moving platform; the descent
    /// starts after the dwell.
    Track,
    /// Following the fixed-time minimum-jerk descent.
    Descend,
    /// Motors off on the pad, settling.
    Touchdown,
    /// Down. Motors stay off.
    Landed,
    /// Climbing back to the tracking point after an abandoned descent.
    GoAround,
    /// Holding position: measurements lost, too many go-arounds, or the
    /// operator's [`crate::Lander::hold`]. Leaves for approach when the
    /// measurements are back, unless the go-arounds are used up or the
    /// operator asked for it: then only on [`crate::Lander::resume`].
    Hold,
    /// Climbing off the pad to the tracking point on a minimum-jerk profile
    /// that rides on the platform's motion, after [`crate::Lander::take_off`];
    /// then track, and land again.
    TakeOff,
    /// Motors stopped by [`crate::Lander::motors_off`], until
    /// [`crate::Lander::take_off`].
    MotorsOff,
}

/// Why a descent was abandoned or the lander holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum AbortReason {
    /// No platform measurement for longer than the timeout.
    PlatformLost,
    /// No vehicle position for longer than the timeout.
    VehicleLost,
    /// The vehicle strayed from the descent reference beyond the bound.
    TrackingError,
    /// The replanned descent failed its feasibility check.
    InfeasibleDescent,
    /// The NMPC failed to solve too many ticks in a row.
    ControllerFailures,
    /// The vehicle tilted beyond the limit.
    Tilt,
    /// The prescribed touchdown time passed without touchdown.
    MissedTouchdown,
    /// The estimated unmodelled angular acceleration changed by more than
    /// the bound during the descent: a rotor losing thrust, most likely,
    /// which the descent was not planned for.
    DisturbanceChange,
    /// Low over the platform, the vehicle was further from the pad's
    /// centre than the touchdown allows.
    NotOverPad,
    /// A position sensor's adapted noise rose over
    /// [`crate::config::TouchdownConfig::max_noise_ratio`] times its
    /// configured sigma (or its samples' reported accuracy) and over
    /// [`crate::config::TouchdownConfig::min_noisy_sigma_m`] during the
    /// descent: the relative estimate the descent flies on is no longer
    /// trusted.
    NoisyMeasurements,
    /// Go-arounds used up.
    TooManyGoArounds,
    /// The operator asked for it ([`crate::Lander::abort`],
    /// [`crate::Lander::hold`]).
    Operator,
}

/// The command for the vehicle, in every form a middleware might want.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Command {
    /// Collective thrust along body z, N.
    pub thrust_n: f64,
    /// Body torque, FLU, N m.
    pub torque_nm: Vector3<f64>,
    /// Rotor thrusts (quad-model's rotor order), N, inside the rotor limits.
    pub rotor_thrusts_n: Vector4<f64>,
    /// Body-rate setpoint, FLU, rad/s: `w + J^-1 (tau - w x J w) tau_r`, the
    /// paper's `w_d` with the rate loop's time constant `tau_r`
    /// ([`crate::config::RateLoopModel`]) for its control period.
    pub body_rate_flu_radps: Vector3<f64>,
    /// The same setpoint in PX4's FRD body frame, rad/s.
    pub body_rate_frd_radps: Vector3<f64>,
    /// Collective thrust through the configured [`crate::config::ThrustMap`], in [0, 1].
    pub throttle: f64,
    /// Stop the motors (touchdown and landed): thrusts and throttle are zero.
    pub motors_off: bool,
}

impl Command {
    /// Whether every number in the command is finite. The lander never
    /// outputs anything else (its tests and fuzz target hold it to that); a
    /// middleware may check again before anything reaches the motors.
    pub fn is_finite(&self) -> bool {
        [self.thrust_n, self.throttle]
            .into_iter()
            .chain(self.torque_nm.iter().copied())
            .chain(self.rotor_thrusts_n.iter().copied())
            .chain(self.body_rate_flu_radps.iter().copied())
            .chain(self.body_rate_frd_radps.iter().copied())
            .all(f64::is_finite)
    }
}

/// Which measurements of this tick the innovation gate rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rejected {
    /// The vehicle position.
    pub vehicle_position: bool,
    /// The vehicle attitude.
    pub vehicle_attitude: bool,
    /// The platform position.
    pub platform_position: bool,
    /// The platform velocity.
    pub platform_velocity: bool,
    /// The platform's attitude or angular velocity (the deck's tilt).
    #[cfg_attr(feature = "serde", serde(default))]
    pub platform_attitude: bool,
    /// The camera's view of the pad.
    #[cfg_attr(feature = "serde", serde(default))]
    pub pad_in_camera: bool,
    /// The range (also one not fused: no return, or a ray near the pad's edge).
    #[cfg_attr(feature = "serde", serde(default))]
    pub range: bool,
}

impl Rejected {
    /// Whether any measurement was rejected.
    pub fn any(&self) -> bool {
        self.vehicle_position
            || self.vehicle_attitude
            || self.platform_position
            || self.platform_velocity
            || self.platform_attitude
            || self.pad_in_camera
            || self.range
    }
}

/// What the NMPC did this tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SolverReport {
    /// Its status, `None` when it did not run (settling, motors off).
    pub status: Option<TickStatus>,
    /// QP iterations.
    pub qp_iterations: u32,
    /// Wall-clock time of the tick, s.
    pub solve_time_s: f64,
    /// The horizon the NMPC solved, stages: shorter than the configured
    /// one while ticks run late ([`crate::LanderConfig::load_shedding`]).
    pub horizon: usize,
    /// The tick ran the converged cold solve, without a deadline
    /// ([`nmpc::Nmpc::warm_up`]): the first tick the controller acts, and
    /// the first after a take-off.
    pub warm_up: bool,
}

/// Standard deviations of the platform estimate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlatformSigma {
    /// Position, ENU, m.
    pub position_m: Vector3<f64>,
    /// Velocity, ENU, m/s.
    pub velocity_mps: Vector3<f64>,
}

/// What the lander knows and did this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Telemetry {
    /// Vehicle state estimate.
    pub vehicle: State,
    /// Platform estimate.
    pub platform: PlatformEstimate,
    /// Standard deviations of the platform estimate.
    pub platform_sigma: PlatformSigma,
    /// The deck's estimated tilt, rad: with
    /// [`crate::estimator::EstimatorConfig::deck`], once its attitude
    /// ([`LanderInput::platform_attitude`]) has arrived.
    #[cfg_attr(feature = "serde", serde(default))]
    pub platform_tilt_rad: Option<f64>,
    /// Standard deviations of the vehicle's position relative to the
    /// platform, ENU, m.
    pub relative_sigma_m: Vector3<f64>,
    /// Measurement-noise estimates.
    pub noise: NoiseEstimates,
    /// Estimated unmodelled acceleration of the vehicle, ENU, m/s^2 (zero
    /// unless [`crate::estimator::EstimatorConfig::estimate_disturbance`]).
    pub disturbance_mps2: Vector3<f64>,
    /// Estimated unmodelled angular acceleration of the vehicle, body FLU,
    /// rad/s^2 (zero unless [`crate::estimator::EstimatorConfig::estimate_disturbance`]):
    /// at the hover thrust where it follows the thrust
    /// ([`crate::estimator::EstimatorConfig::torque_follows_thrust`]), so
    /// that a centre of mass off the rotors' centre reads the same whatever
    /// the thrust.
    pub angular_disturbance_radps2: Vector3<f64>,
    /// Estimated unmodelled acceleration along the thrust axis, m/s^2
    /// (negative: the thrust falls short; zero unless
    /// [`crate::estimator::ImuConfig::read_along_thrust`]). Far from zero
    /// at hover, the configured mass or thrust map is off.
    pub along_thrust_mps2: f64,
    /// Reference position for this instant, ENU, m.
    pub reference_position_m: Vector3<f64>,
    /// Reference velocity for this instant, ENU, m/s.
    pub reference_velocity_mps: Vector3<f64>,
    /// What the NMPC did.
    pub solver: SolverReport,
    /// Prescribed touchdown time of the current descent, s (also while
    /// touching down and landed).
    pub touchdown_time_s: Option<f64>,
    /// Go-arounds flown so far.
    pub go_arounds: u32,
    /// The most recent abort or hold reason.
    pub last_abort: Option<AbortReason>,
    /// Measurements the innovation gate rejected this tick.
    pub rejected: Rejected,
    /// Estimator steps refused so far (numerical failure; the estimate was kept).
    pub estimator_faults: u32,
    /// Samples refused so far as older than the estimator's fusion horizon
    /// (or with its queue full): a sensor later than the configuration
    /// says ([`crate::estimator::EstimatorConfig::fusion_horizon_s`]).
    pub late_samples: u32,
    /// Sudden torques (a rotor losing thrust) the estimator has declared
    /// so far ([`crate::estimator::EstimatorConfig::angular_fault_detection`]).
    pub angular_faults: u32,
    /// Platform manoeuvres (braking, accelerating, swerving beyond its
    /// model's noise) the estimator has declared so far
    /// ([`crate::estimator::EstimatorConfig::platform_manoeuvre_detection`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub platform_manoeuvres: u32,
    /// Descent plans the feasibility check refused in a row (a descent
    /// that would start, or a replan during one): a lander that tracks and
    /// never descends shows here why.
    pub descent_refusals: u32,
    /// While [`Self::descent_refusals`] is not zero: the verdict on the
    /// last refused plan, which limit it broke, by how much and when.
    pub descent_refusal: Option<mjt::Verdict>,
}

/// One tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LanderOutput {
    /// The command (never NaN).
    pub command: Command,
    /// The phase after this tick.
    pub phase: Phase,
    /// What the lander knows.
    pub telemetry: Telemetry,
}

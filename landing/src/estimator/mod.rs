//! The paper's joint vehicle-platform estimator on `aukf`.

mod deck;
mod fault;
mod forecast;
mod imu;
mod model;
mod regime;
mod relative;
mod tilt;
mod timing;

pub use deck::{
    DECK_OSCILLATORS, DeckPrediction, DeckPredictor, DeckPredictorConfig, HEAVE_PEAK_FACTOR, Heave,
};
pub use fault::{AngularFaultDetection, ManoeuvreDetection};
pub use forecast::{FORECAST_LAGS, FORECAST_NODES, Forecast, ForecastConfig};
pub use imu::{ImuConfig, Prediction};
pub use model::{
    JointInput, JointLayout, JointModel, PadInCamera, PadSupport, PlatformPosition,
    PlatformVelocity, RangeToSurface, VehicleAttitude, VehiclePosition,
};
pub use relative::{CameraConfig, MAX_MOUNT_OFFSET_M, RangefinderConfig};
pub use tilt::DeckTilt;
pub use timing::{Deferred, Fusion, Measurement, PositionFix, SENSORS};

use aukf::{
    Adaptation, Filter, FilterConfig, FilterError, Gate, MeasurementModel, Method, ProcessModel,
    Sensor, SigmaParams, UpdateReport,
};
use std::cell::Cell;
use std::collections::VecDeque;

use nalgebra::{Matrix2, SMatrix, SVector, Vector2, Vector3, Vector4};
use quad_model::{ImuSample, Input, Quadrotor, State};

use crate::LanderError;
use fault::{ATTITUDE_NIS_MEAN, NisMonitor, PLATFORM_NIS_MEAN, weight_after};
use imu::ImuReading;
use model::{
    angular_disturbance, disturbance, implied_turn_rate, imu_biases, joint_input, platform,
    platform_step, vehicle,
};
use regime::{RegimeDetector, RegimeSettings};
use timing::Pending;

/// How the platform is assumed to move between measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum PlatformModel {
    /// Constant velocity, driven by white acceleration (the paper's; 18-dim
    /// joint covariance). The default.
    #[default]
    ConstantVelocity,
    /// Constant acceleration, driven by white jerk (21-dim joint covariance):
    /// follows turning platforms with less lag, at more noise.
    ConstantAcceleration,
    /// Coordinated turn (21-dim joint covariance): the velocity turns at an
    /// estimated turn rate, a random walk
    /// ([`EstimatorConfig::platform_turn_rate_sigma_radps2`]), and changes
    /// speed and height at estimated tangential and vertical accelerations
    /// (white jerk, [`EstimatorConfig::platform_manoeuvre_sigma`]), plus a
    /// small white acceleration
    /// ([`EstimatorConfig::platform_residual_acceleration_sigma_mps2`]). A
    /// vehicle or ship that drives a curve turns at a rate that changes
    /// slowly; its acceleration vector turns with it, which the
    /// constant-acceleration model sees only late, through noisy positions.
    CoordinatedTurn,
    /// Steady or manoeuvring (21-dim joint covariance, the
    /// constant-acceleration state): a platform that holds its course (a
    /// straight line or a steady turn, its acceleration turning with its
    /// velocity, under [`EstimatorConfig::platform_steady_jerk_sigma_mps3`])
    /// or one that manoeuvres (constant acceleration under
    /// [`EstimatorConfig::platform_manoeuvre_sigma`]). The probability of
    /// each comes from a two-model interacting multiple model on the
    /// platform's position samples, and the joint filter blends the two
    /// steps and noises by it. Either model alone trails the other's
    /// motions: a constant-acceleration filter quiet enough for a straight
    /// line trails a 1.4 m/s circle by 0.1 m/s; a turning one overshoots
    /// the reversals of a figure-eight.
    SteadyOrManoeuvring,
}

/// How a platform sample later than the filter's time
/// ([`EstimatorConfig::max_platform_shift_s`]) is fused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum LatePlatformSamples {
    /// Against the platform's state predicted back to when the sample was
    /// taken ([`PlatformPosition::age_s`]): the update weighs what a late
    /// sample says of the velocity and acceleration as a filter that waited
    /// for it would, leaving out only the process noise over its age
    /// (Bar-Shalom's retrodicted out-of-sequence update, without the
    /// state-noise cross-covariance). The default.
    #[default]
    Retrodicted,
    /// Moved to the filter's time along the platform's estimated motion
    /// and fused there as a sample taken then. The move feeds the
    /// estimate's own velocity and acceleration back into every sample:
    /// over a slow link a platform that brakes is followed past its stop,
    /// and fixes configured at millimetres make the estimate swing.
    Shifted,
}

/// The estimator's settings. Noise figures are standard deviations; the
/// process noise is built from them for the nominal time step (piecewise
/// constant white acceleration / jerk, Bar-Shalom's discrete model).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct EstimatorConfig {
    /// Unscented (default: [`SigmaParams::default`]) or extended. The paper
    /// uses [`SigmaParams::paper`], whose central weight is strongly
    /// negative at n = 18 (paper-notes, erratum 2).
    pub method: Method,
    /// Noise adaptation. Default: fading memory ([`Adaptation::default`]).
    pub adaptation: Adaptation,
    /// Platform motion model. Default constant velocity.
    pub platform_model: PlatformModel,
    /// What predicts the vehicle's motion: the rotor model (default) or an
    /// IMU ([`Prediction::Imu`], [`Estimator::predict_with_imu`]).
    pub prediction: Prediction,
    /// The IMU, for [`Prediction::Imu`].
    pub imu: ImuConfig,
    /// The camera that sees the pad ([`Measurement::PadInCamera`]), if
    /// its samples are given.
    pub camera: CameraConfig,
    /// The rangefinder ([`Measurement::Range`]), if its samples are given.
    pub rangefinder: RangefinderConfig,
    /// Estimate the unmodelled accelerations of the vehicle, each as a
    /// random walk, and hand them to the controller, which then has no
    /// steady-state offset: linear (steady wind on the airframe, drag, a
    /// payload's pull; ENU) and angular (a rotor that lost thrust, an
    /// off-centre payload; body frame). Adds 6 states. Default false (the
    /// paper's filter); on in [`crate::LanderConfig::robust`].
    pub estimate_disturbance: bool,
    /// Random-walk rate of the unmodelled acceleration, m/s^2 per sqrt(s).
    /// Default 0.15: fast enough to follow a rotor losing a fifth of its
    /// thrust (0.5 m/s^2) within a second; much faster puts position noise
    /// into the command.
    pub disturbance_drift_sigma: f64,
    /// Initial uncertainty of the unmodelled acceleration, m/s^2. Default 0.5.
    pub initial_disturbance_sigma_mps2: f64,
    /// Random-walk rate of the unmodelled angular acceleration, rad/s^2 per
    /// sqrt(s). Default 1.0: follows a rotor losing a fifth of its thrust
    /// (7-10 rad/s^2 on the paper's vehicle) before the attitude estimate
    /// falls far behind.
    pub angular_disturbance_drift_sigma: f64,
    /// Read the angular disturbance as one rotor's lost thrust
    /// ([`quad_model::Quadrotor::rotor_loss`]), and take that thrust off the
    /// collective in the filter's model and the controller's: the torque is
    /// seen within a tenth of a second through the attitude, the lost thrust
    /// alone under position noise only after a second. Only with
    /// [`Self::estimate_disturbance`]. Default true. Nothing is read under
    /// [`quad_model::ROTOR_LOSS_DEAD_BAND_RADPS2`]. Turn it off when steady
    /// torques of other causes (an off-centre payload) are large. Over its
    /// horizon the controller lets the loss follow that rotor's thrust
    /// ([`quad_model::WeakRotor`]).
    pub rotor_loss_thrust: bool,
    /// Read the unmodelled angular acceleration as what acts at the hover
    /// thrust, growing in proportion to the collective thrust the rotors
    /// produce: a centre of mass off the rotors' centre, a rotor or
    /// propeller that makes a share less than its model, a motor's reaction
    /// torque off its model are each a torque that follows the thrust.
    /// Held constant, the torque read at hover falls behind the braking at
    /// a descent's end (a centre of mass 2 cm off is 0.3 N m more at 1.6
    /// times the hover thrust) and tips a vehicle whose rotors are
    /// commanded directly at contact. Default true.
    pub torque_follows_thrust: bool,
    /// Initial uncertainty of the unmodelled angular acceleration, rad/s^2.
    /// Default 5: a centre of mass 1 cm off the rotors' centre is 5 to 10
    /// rad/s^2 on a 0.5 to 2.5 kg vehicle, and a filter sure of less takes
    /// so long to see it, attitude alone, that a vehicle whose rotors are
    /// commanded directly has tipped over by then.
    pub initial_angular_disturbance_sigma_radps2: f64,
    /// Re-open the angular disturbance's uncertainty when the attitude
    /// innovations say a torque appeared (a rotor lost thrust), while
    /// [`Estimator::watch_angular_faults`] allows it. Only with
    /// [`Self::estimate_disturbance`]. Default on
    /// ([`AngularFaultDetection::default`]); `None` leaves the take-up of a
    /// new torque to the random walk.
    pub angular_fault_detection: Option<AngularFaultDetection>,
    /// Time step the process noise is built for, s. Default 0.01 (100 Hz).
    pub nominal_dt_s: f64,
    /// Vehicle position measurement noise, m. Default 0.1 (the paper's
    /// N(0, 0.01 m^2)).
    pub vehicle_position_sigma_m: f64,
    /// Vehicle attitude measurement noise, rad. Default 0.01.
    pub vehicle_attitude_sigma_rad: f64,
    /// Platform position measurement noise, m. Default 0.1.
    pub platform_position_sigma_m: f64,
    /// Platform velocity measurement noise, m/s, for a platform that sends
    /// its own velocity ([`Estimator::update_platform_velocity`]). Default
    /// 0.1 (wheel odometry, GNSS velocity). Not adapted: configure it at
    /// the sensor's real noise.
    pub platform_velocity_sigma_mps: f64,
    /// Smallest sigma a position sample's reported accuracy is taken at, m
    /// ([`PositionFix::accuracy_m`], `LanderInput`'s
    /// `vehicle_position_accuracy_m` and `platform_position_accuracy_m`).
    /// Default 0.005: no RTK or motion-capture fix is better than half a
    /// centimetre, and a filter told it is would take one sample for the truth.
    pub min_reported_position_sigma_m: f64,
    /// Largest factor by which noise adaptation may raise a position
    /// sensor's variance over the configured one (vehicle and platform).
    /// Default 100 (sigma x 10): room for noise bursts, not for a filter
    /// that has stopped believing its sensors
    /// ([`aukf::Sensor::with_noise_ceiling`]).
    pub max_position_noise_inflation: f64,
    /// The same for the attitude sensor. Default 4 (sigma x 2): an attitude
    /// from an IMU hardly gets noisier, and when the model stops matching the
    /// vehicle (a rotor losing thrust) an unbounded estimate would follow the
    /// growing residuals until the filter ignores the attitude.
    pub max_attitude_noise_inflation: f64,
    /// Unmodelled vehicle acceleration (motor lag, wind, drag), m/s^2. Default 0.3.
    pub vehicle_acceleration_sigma_mps2: f64,
    /// Unmodelled vehicle angular acceleration, rad/s^2. Default 2.
    pub vehicle_angular_acceleration_sigma_radps2: f64,
    /// Platform manoeuvre noise, horizontal: white acceleration (m/s^2)
    /// for the constant-velocity model, white jerk (m/s^3) for constant
    /// acceleration, for the coordinated turn's tangential acceleration
    /// and for [`PlatformModel::SteadyOrManoeuvring`]'s manoeuvring model
    /// (at least its steady one's). Default 0.5. On the velocity and
    /// acceleration chains it is piecewise constant (held over each
    /// [`Self::nominal_dt_s`], Bar-Shalom's discrete white noise): a
    /// continuous intensity of `sigma^2 nominal_dt_s`, so that 2 m/s^3 at
    /// 100 Hz is a continuous white jerk of 0.2 m/s^3 per sqrt(Hz). The
    /// coordinated turn's tangential acceleration is a continuous random
    /// walk of `sigma` per sqrt(s).
    pub platform_manoeuvre_sigma: f64,
    /// Platform manoeuvre noise, vertical, same units (white jerk for the
    /// coordinated turn). Default 0.05: a
    /// ground robot or a truck hardly moves vertically, and a loose
    /// vertical model lets the pad's estimated height wander by centimetres
    /// under 0.1 m measurement noise. Raise it for a heaving deck.
    pub platform_vertical_manoeuvre_sigma: f64,
    /// Initial uncertainty of the velocities (vehicle and platform), m/s. Default 1.
    pub initial_velocity_sigma_mps: f64,
    /// Initial uncertainty of the platform acceleration, m/s^2. Default 1.
    pub initial_acceleration_sigma_mps2: f64,
    /// Coordinated-turn model: white noise of the turn rate's change,
    /// rad/s^2. Default 0.3: a figure-eight's turn rate swings by about a
    /// radian per second within a few seconds; a circle's holds still.
    pub platform_turn_rate_sigma_radps2: f64,
    /// [`PlatformModel::SteadyOrManoeuvring`]: the steady model's white
    /// jerk, horizontal, m/s^3. Default 2.
    pub platform_steady_jerk_sigma_mps3: f64,
    /// [`PlatformModel::SteadyOrManoeuvring`]: how often the platform
    /// changes between holding its course and manoeuvring, 1/s. Default
    /// 0.1 (a regime lasts ten seconds on average).
    pub platform_regime_switch_rate_hz: f64,
    /// Coordinated-turn model: initial uncertainty of the turn rate, rad/s. Default 0.5.
    pub initial_turn_rate_sigma_radps: f64,
    /// Coordinated-turn model: white acceleration on the platform's velocity
    /// beside the turn, m/s^2 (what neither the turn nor the speed change
    /// explains: a platform starting from rest, a swerve). Default 0.2.
    pub platform_residual_acceleration_sigma_mps2: f64,
    /// Re-open the platform's horizontal velocity and acceleration
    /// uncertainty when a run of platform position innovations says it
    /// manoeuvred (braked, accelerated, swerved) beyond what its model's
    /// noise follows. Default on ([`ManoeuvreDetection::default`]); `None`
    /// leaves the take-up of a manoeuvre to the model's noise. The lander
    /// lets it act only while descending ([`Estimator::watch_platform_manoeuvres`]).
    pub platform_manoeuvre_detection: Option<ManoeuvreDetection>,
    /// Innovation gate: reject a measurement whose NIS exceeds this
    /// chi-square probability. Default 0.9999 (about 1 in 10^4 good
    /// samples lost; outliers of several sigma rejected).
    pub gate_probability: Option<f64>,
    /// Consecutive rejections of one sensor after which its gate opens
    /// until a measurement passes it again ([`aukf::Sensor::with_gate_reopening`]).
    /// Default 5 (50 ms at 100 Hz): a gate that rejected every attitude after
    /// a sudden torque would keep the estimate level while the vehicle rolls.
    /// 0 never reopens.
    pub gate_reopen_after: u32,
    /// Consecutive rejections of the platform's velocity that agree (their
    /// innovations point the same way) after which its gate opens
    /// ([`aukf::Sensor::with_gate_reopening_on_agreement`]). Default 1: a
    /// platform link delivers 5-10 samples a second, and five rejections
    /// in a row would leave its estimate lost for half a second or more,
    /// long enough to run metres away (a manoeuvre taken up together with
    /// an outlier, every true sample after it rejected); a platform that
    /// stops dead under a descending vehicle is rejoined at its second
    /// sample, a fifth of a second sooner than at its third, before the
    /// vehicle has run off the pad. A lone outlier is still rejected, and
    /// a noise burst's samples scatter and keep the gate shut. The
    /// positions keep the count alone: the velocity's samples bring the
    /// estimate back, and with the positions too the campaigns measured
    /// the same. 0 waits for [`Self::gate_reopen_after`].
    pub platform_gate_reopen_agreeing: u32,
    /// Delay from sampling to delivery of the measurements, s (all sensors;
    /// PX4's `EKF2_EV_DELAY` is the same figure). Default 0. The filter runs
    /// that far in the past, where the measurements belong, and the estimate
    /// it hands out is predicted to the present through the inputs applied
    /// since. At most [`MAX_MEASUREMENT_DELAY_S`].
    pub measurement_delay_s: f64,
    /// How far in the past the filter runs, s, if more than
    /// [`Self::measurement_delay_s`]: the oldest a time-stamped sample
    /// ([`Estimator::fuse`]) may be when it arrives. A sample within it is
    /// fused at the filter step where it was taken, in the order the
    /// samples were taken, whenever it arrives; an older one is refused
    /// ([`Fusion::TooOld`]). Set it to the largest latency of the sensors
    /// (a platform's position over a radio link: 0.1-0.3 s). Default 0: the
    /// measurement delay. At most [`MAX_MEASUREMENT_DELAY_S`].
    pub fusion_horizon_s: f64,
    /// A platform sample (position, velocity) taken before the filter's
    /// time by up to this much is fused at the filter's time
    /// ([`Fusion::Shifted`], [`Self::late_platform_samples`]), s: the
    /// platform's fix over a radio link, later than the vehicle's own
    /// sensors, without holding the whole filter that far back (the
    /// vehicle's estimate would be predicted from inputs alone over it).
    /// Default 0.3; 0 refuses such samples. At most
    /// [`MAX_MEASUREMENT_DELAY_S`].
    pub max_platform_shift_s: f64,
    /// How those samples are fused. Default
    /// [`LatePlatformSamples::Retrodicted`].
    pub late_platform_samples: LatePlatformSamples,
    /// Within this horizontal distance of the platform's centre the pad
    /// stops the vehicle's estimate sinking ([`PadSupport`]; the lander
    /// sets it with its gear height), m. Default 0.25, the half size of the
    /// paper's pad; 0 switches it off.
    pub pad_support_radius_m: f64,
    /// A deck that heaves: the pad's height, vertical velocity and
    /// acceleration, now and ahead, from a [`DeckPredictor`] fed the
    /// platform's height samples, in place of the platform model's
    /// extrapolation. Default none (a pad that does not oscillate).
    pub deck: Option<DeckPredictorConfig>,
}

/// The largest [`EstimatorConfig::measurement_delay_s`] and
/// [`EstimatorConfig::fusion_horizon_s`], s.
pub const MAX_MEASUREMENT_DELAY_S: f64 = 0.5;

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            method: Method::Unscented(SigmaParams::default()),
            adaptation: Adaptation::default(),
            platform_model: PlatformModel::ConstantVelocity,
            prediction: Prediction::RotorModel,
            imu: ImuConfig::default(),
            camera: CameraConfig::default(),
            rangefinder: RangefinderConfig::default(),
            estimate_disturbance: false,
            disturbance_drift_sigma: 0.15,
            initial_disturbance_sigma_mps2: 0.5,
            angular_disturbance_drift_sigma: 1.0,
            rotor_loss_thrust: true,
            torque_follows_thrust: true,
            initial_angular_disturbance_sigma_radps2: 5.0,
            angular_fault_detection: Some(AngularFaultDetection::default()),
            nominal_dt_s: 0.01,
            vehicle_position_sigma_m: 0.1,
            vehicle_attitude_sigma_rad: 0.01,
            platform_position_sigma_m: 0.1,
            platform_velocity_sigma_mps: 0.1,
            min_reported_position_sigma_m: 0.005,
            max_position_noise_inflation: 100.0,
            max_attitude_noise_inflation: 4.0,
            vehicle_acceleration_sigma_mps2: 0.3,
            vehicle_angular_acceleration_sigma_radps2: 2.0,
            platform_manoeuvre_sigma: 0.5,
            platform_vertical_manoeuvre_sigma: 0.05,
            initial_velocity_sigma_mps: 1.0,
            initial_acceleration_sigma_mps2: 1.0,
            platform_turn_rate_sigma_radps2: 0.3,
            platform_steady_jerk_sigma_mps3: 2.0,
            platform_regime_switch_rate_hz: 0.1,
            initial_turn_rate_sigma_radps: 0.5,
            platform_residual_acceleration_sigma_mps2: 0.2,
            platform_manoeuvre_detection: Some(ManoeuvreDetection::default()),
            gate_probability: Some(0.9999),
            gate_reopen_after: 5,
            platform_gate_reopen_agreeing: 1,
            measurement_delay_s: 0.0,
            fusion_horizon_s: 0.0,
            max_platform_shift_s: 0.3,
            late_platform_samples: LatePlatformSamples::Retrodicted,
            pad_support_radius_m: 0.25,
            deck: None,
        }
    }
}

/// How much less than the delay the held inputs may span, s: step sums are
/// sums of floats.
const DELAY_SLACK_S: f64 = 1e-9;

/// Smallest downward component of a rangefinder ray that is fused (the
/// cosine of 60 degrees of tilt): beyond, it meets the surface far from
/// below the vehicle, and a small tilt error is a large range error.
const MIN_RAY_DOWN: f64 = 0.5;

/// Initial uncertainty of the (unmeasured) body rate, rad/s: what a
/// vehicle holding its attitude shows.
const INITIAL_RATE_SIGMA_RADPS: f64 = 0.1;

/// Longest step of a turning platform's prediction, s: position errors of
/// the order of `(turn rate x step)^2` of the radius, a millimetre a lap.
pub const TURN_PREDICTION_STEP_S: f64 = 0.02;

/// The platform as the estimator sees it now.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub struct PlatformEstimate {
    /// Position of the pad centre, ENU, m.
    pub position_m: Vector3<f64>,
    /// Velocity, ENU, m/s.
    pub velocity_mps: Vector3<f64>,
    /// Acceleration, ENU, m/s^2 (zero for the constant-velocity model).
    pub acceleration_mps2: Vector3<f64>,
    /// Rate at which the velocity turns about the vertical, rad/s
    /// (counter-clockwise seen from above; zero but for the
    /// coordinated-turn model and [`PlatformModel::SteadyOrManoeuvring`],
    /// whose turn is the one its acceleration implies, weighted by the
    /// probability that the platform holds its course).
    #[cfg_attr(feature = "serde", serde(default))]
    pub turn_rate_radps: f64,
    /// The deck's heave, with [`EstimatorConfig::deck`]: the height,
    /// vertical velocity and acceleration above are its, and so is their
    /// prediction ([`Self::predict`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub heave: Option<Heave>,
}

impl PlatformEstimate {
    /// The estimate's kinematic prediction `dt_s` ahead: the velocity and
    /// the rest of the acceleration turning at the turn rate (constant
    /// velocity or constant acceleration, in one exact step, where it is
    /// zero; a turn in steps of at most [`TURN_PREDICTION_STEP_S`]); the
    /// vertical along the heave, where there is one.
    pub fn predict(&self, dt_s: f64) -> PlatformEstimate {
        let mut e = *self;
        if self.turn_rate_radps == 0.0 || !dt_s.is_finite() {
            e = platform_step(self, dt_s);
        } else {
            let steps = (dt_s.abs() / TURN_PREDICTION_STEP_S).ceil().clamp(1.0, 1e4);
            for _ in 0..steps as usize {
                e = platform_step(&e, dt_s / steps);
            }
        }
        if let Some(heave) = &self.heave {
            e.heave = Some(heave.turned(dt_s));
            e.set_vertical(heave.ahead(dt_s));
        }
        e
    }

    /// The estimate with the heave taken out: at the heave's highest
    /// ([`Heave::top_m`]) plus `margin_m`, moving with its level. What a
    /// vehicle waiting over a heaving deck holds its height over (it need
    /// not follow every swell, and the deck never rises into it); with no
    /// heave, the estimate itself.
    pub fn steady(&self, margin_m: f64) -> PlatformEstimate {
        let Some(heave) = &self.heave else {
            return *self;
        };
        let mut e = *self;
        e.set_vertical([heave.top_m() + margin_m, heave.level_rate_mps, 0.0]);
        e.heave = None;
        e
    }

    /// Height (m), vertical velocity (m/s) and acceleration (m/s^2) set.
    fn set_vertical(&mut self, [z, vz, az]: [f64; 3]) {
        self.position_m[2] = z;
        self.velocity_mps[2] = vz;
        self.acceleration_mps2[2] = az;
    }
}

/// Measurement-noise estimates (standard deviations per axis) for telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub struct NoiseEstimates {
    /// Vehicle position, m.
    pub vehicle_position_sigma_m: Vector3<f64>,
    /// Vehicle attitude, rad.
    pub vehicle_attitude_sigma_rad: Vector3<f64>,
    /// Platform position, m.
    pub platform_position_sigma_m: Vector3<f64>,
    /// Platform velocity, m/s (not adapted: the configured sigma).
    pub platform_velocity_sigma_mps: Vector3<f64>,
}

struct Joint<const X: usize, const D: usize> {
    layout: JointLayout,
    /// The pad's support of the vehicle's estimate.
    support: PadSupport,
    filter: Filter<JointModel, X, D, 10>,
    /// The filter's state predicted to the present through the delay
    /// (computed when first asked for after a change).
    now: Cell<Option<SVector<f64, X>>>,
    vehicle_position: Sensor<VehiclePosition, 3, 3>,
    attitude: Sensor<VehicleAttitude, 4, 3>,
    platform_position: Sensor<PlatformPosition, 3, 3>,
    platform_velocity: Sensor<PlatformVelocity, 3, 3>,
    camera: Sensor<PadInCamera, 3, 3>,
    range_to_deck: Sensor<RangeToSurface, 1, 1>,
    range_to_ground: Sensor<RangeToSurface, 1, 1>,
    /// With [`PlatformModel::SteadyOrManoeuvring`]: which regime the
    /// platform is in, and each regime's process noise.
    regime: Option<Regime<D>>,
}

struct Regime<const D: usize> {
    detector: RegimeDetector,
    /// The joint process noise with the manoeuvring and with the steady
    /// platform.
    noise: [SMatrix<f64, D, D>; 2],
}

impl<const D: usize> Regime<D> {
    /// The two noises blended by the steady model's probability.
    fn blended_noise(&self) -> SMatrix<f64, D, D> {
        let steady = self.detector.steady_probability();
        self.noise[0] * (1.0 - steady) + self.noise[1] * steady
    }
}

/// The four layouts: constant velocity or acceleration, with or without
/// the disturbance.
enum Inner {
    Cv(Box<Joint<19, 18>>),
    CvDisturbance(Box<Joint<25, 24>>),
    Ca(Box<Joint<22, 21>>),
    CaDisturbance(Box<Joint<28, 27>>),
}

/// Runs `$body` with `$j` bound to the joint filter, whatever its size.
macro_rules! with_joint {
    ($self:expr, $j:ident => $body:expr) => {
        match $self {
            Inner::Cv($j) => $body,
            Inner::CvDisturbance($j) => $body,
            Inner::Ca($j) => $body,
            Inner::CaDisturbance($j) => $body,
        }
    };
}

/// The joint estimator of vehicle and platform: one filter, four sensors
/// (vehicle position, vehicle attitude, platform position, and the
/// platform's own velocity where it sends it), each updated only when it
/// has a sample.
///
/// ```
/// use landing::estimator::{Estimator, EstimatorConfig};
/// use nalgebra::{Vector3, Vector4};
/// use quad_model::{QuadParams, Quadrotor};
///
/// let quad = Quadrotor::new(QuadParams::paper())?;
/// let level = Vector4::new(1.0, 0.0, 0.0, 0.0);
/// let (vehicle, pad) = (Vector3::new(0.0, 0.0, 1.0), Vector3::new(2.0, 0.0, 0.0));
/// let mut e = Estimator::new(&quad, &EstimatorConfig::default(), &vehicle, &level, &pad)?;
/// // The pad drives along +x at 0.5 m/s; the vehicle hovers.
/// for k in 1..=300 {
///     e.predict(&quad.hover_input(), 0.01)?;
///     e.update_vehicle_position(&vehicle)?;
///     e.update_vehicle_attitude(&level)?;
///     e.update_platform_position(&(pad + Vector3::new(0.005 * k as f64, 0.0, 0.0)))?;
/// }
/// assert!((e.platform().velocity_mps[0] - 0.5).abs() < 0.05);
/// # Ok::<(), landing::LanderError>(())
/// ```
pub struct Estimator {
    inner: Inner,
    config: EstimatorConfig,
    /// Time steps and inputs between the filter's time and the present
    /// ([`EstimatorConfig::horizon_s`]), oldest first.
    history: VecDeque<(f64, JointInput)>,
    /// What the IMU showed beyond the rotor model ([`Prediction::Imu`]).
    imu: ImuReading,
    /// Their total duration, s.
    held_s: f64,
    /// The rotors' input of the latest step: the present's, at which the
    /// angular disturbance acts ([`EstimatorConfig::torque_follows_thrust`]).
    latest_input: Input,
    /// The present on the estimator's clock (zero at the first
    /// measurements), s.
    clock_s: f64,
    /// Samples taken after the filter's time, waiting for it.
    pending: Pending,
    /// What the samples fused from the queue did since last taken.
    deferred: Deferred,
    /// The attitude innovations, watched for a sudden torque.
    nis_monitor: NisMonitor,
    /// Whether a detected torque re-opens the angular disturbance now.
    watch_angular_faults: bool,
    /// Angular faults declared since the first measurements.
    angular_faults: u32,
    /// The platform position's horizontal innovations, watched for a manoeuvre.
    manoeuvre_monitor: NisMonitor,
    /// Platform manoeuvres declared since the first measurements.
    platform_manoeuvres: u32,
    /// The filter's time at the last platform position sample, s.
    last_platform_sample_s: Option<f64>,
    /// The filter's time at the last declared manoeuvre, s.
    last_manoeuvre_s: Option<f64>,
    /// Whether a declared manoeuvre re-opens the platform's motion now.
    watch_platform_manoeuvres: bool,
    /// The deck's heave, at the present ([`EstimatorConfig::deck`]).
    deck: Option<DeckPredictor>,
    /// Its tilt, at the present, with the deck.
    tilt: Option<DeckTilt>,
}

impl std::fmt::Debug for Estimator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Estimator")
            .field("vehicle", &self.vehicle())
            .field("platform", &self.platform())
            .finish()
    }
}

impl Estimator {
    /// A filter started from first measurements: the vehicle's position and
    /// attitude and the platform's position, velocities unknown (zero, with
    /// [`EstimatorConfig::initial_velocity_sigma_mps`]).
    pub fn new(
        quad: &Quadrotor,
        config: &EstimatorConfig,
        vehicle_position_m: &Vector3<f64>,
        vehicle_attitude: &Vector4<f64>,
        platform_position_m: &Vector3<f64>,
    ) -> Result<Self, LanderError> {
        config.validate()?;
        let x0 = first_vehicle_state(vehicle_position_m, vehicle_attitude, platform_position_m)?;
        let p = platform_position_m;
        let six_block = config.estimate_disturbance || config.prediction == Prediction::Imu;
        let inner = match (config.platform_model, six_block) {
            (PlatformModel::ConstantVelocity, false) => {
                Inner::Cv(Box::new(Joint::new(quad, config, &x0, p)?))
            }
            (PlatformModel::ConstantVelocity, true) => {
                Inner::CvDisturbance(Box::new(Joint::new(quad, config, &x0, p)?))
            }
            (_, false) => Inner::Ca(Box::new(Joint::new(quad, config, &x0, p)?)),
            (_, true) => Inner::CaDisturbance(Box::new(Joint::new(quad, config, &x0, p)?)),
        };
        // Room for the horizon at a quarter of the nominal step; a faster
        // caller gets the oldest inputs applied early, never an allocation.
        let capacity = (4.0 * config.horizon_s() / config.nominal_dt_s).ceil() as usize + 2;
        Ok(Self {
            inner,
            config: *config,
            history: VecDeque::with_capacity(capacity),
            held_s: 0.0,
            latest_input: quad.hover_input(),
            clock_s: 0.0,
            // A sample of each sensor per step.
            pending: Pending::with_capacity(SENSORS * capacity),
            imu: ImuReading::default(),
            deferred: Deferred::default(),
            nis_monitor: NisMonitor::new(ATTITUDE_NIS_MEAN),
            watch_angular_faults: true,
            angular_faults: 0,
            manoeuvre_monitor: NisMonitor::new(PLATFORM_NIS_MEAN),
            platform_manoeuvres: 0,
            last_platform_sample_s: None,
            last_manoeuvre_s: None,
            watch_platform_manoeuvres: true,
            deck: deck_predictor(config, platform_position_m)?,
            tilt: config.deck.as_ref().map(DeckTilt::new).transpose()?,
        })
    }

    /// Starts again from new first measurements (as [`Estimator::new`],
    /// without allocating); noise estimates return to the configured ones.
    /// On error the estimator is unchanged.
    pub fn reinitialise(
        &mut self,
        vehicle_position_m: &Vector3<f64>,
        vehicle_attitude: &Vector4<f64>,
        platform_position_m: &Vector3<f64>,
    ) -> Result<(), FilterError> {
        let x0 = first_vehicle_state(vehicle_position_m, vehicle_attitude, platform_position_m)?;
        let c = self.config;
        let deck = deck_predictor(&c, platform_position_m)
            .map_err(|_| FilterError::NonFinite("platform position"))?;
        with_joint!(&mut self.inner, j => j.reset(&c, &x0, platform_position_m))?;
        self.deck = deck;
        if let Some(d) = &c.deck {
            // Validated at construction, as the heave's predictor was.
            self.tilt = DeckTilt::new(d).ok();
        }
        self.history.clear();
        self.held_s = 0.0;
        self.clock_s = 0.0;
        self.pending.clear();
        self.imu.reset();
        self.deferred = Deferred::default();
        self.nis_monitor = NisMonitor::new(ATTITUDE_NIS_MEAN);
        self.angular_faults = 0;
        self.manoeuvre_monitor = NisMonitor::new(PLATFORM_NIS_MEAN);
        self.platform_manoeuvres = 0;
        self.last_platform_sample_s = None;
        self.last_manoeuvre_s = None;
        Ok(())
    }

    /// The configuration.
    pub fn config(&self) -> &EstimatorConfig {
        &self.config
    }

    /// Lets the pad stop the vehicle's estimate sinking ([`PadSupport`]);
    /// no pad until set. Not under [`Prediction::Imu`]: the accelerometer
    /// feels the pad's push, and a support on top of it would stop the
    /// estimate twice.
    pub fn set_pad_support(&mut self, support: PadSupport) {
        if self.config.prediction == Prediction::Imu {
            return;
        }
        with_joint!(&mut self.inner, j => {
            j.support = support;
            j.now.set(None);
        });
    }

    /// Propagates over `dt_s` with the input last applied to the vehicle.
    /// With a measurement delay or fusion horizon, the filter takes the
    /// inputs that are now that old, and the newer ones wait; queued
    /// samples are fused as the filter reaches the steps they were taken
    /// in. A non-finite input or time step is refused and changes nothing;
    /// a filter step that fails (the model diverged) leaves its input held.
    /// Under [`Prediction::Imu`] the step is predicted from the rotor model
    /// (an IMU sample that did not arrive).
    pub fn predict(&mut self, input: &Input, dt_s: f64) -> Result<(), FilterError> {
        if self.config.prediction == Prediction::Imu {
            aukf::check_step(input, dt_s)?;
            let x = self.vehicle();
            let biases = self.imu_biases();
            let m = with_joint!(&self.inner, j => j.filter.model());
            let sample = self.imu.modelled_sample(m, &x, input, &biases, dt_s);
            self.step(
                &joint_input(
                    input,
                    Some((&sample.rate_radps(), &sample.specific_force_mps2())),
                ),
                dt_s,
            )?;
            self.imu.skip();
            return Ok(());
        }
        self.step(&joint_input(input, None), dt_s)
    }

    /// [`Self::predict`] with what the IMU measured over the step: under
    /// [`Prediction::Imu`] the step is the IMU's (strapdown, its biases
    /// taken off and its specific force moved to the centre of mass), and
    /// with [`EstimatorConfig::estimate_disturbance`] the unmodelled
    /// accelerations are read from it. The sample's mean rate and specific
    /// force are held over `dt_s`, its interval should be about that long.
    /// Under [`Prediction::RotorModel`] the sample is not used. A sample
    /// out of range ([`ImuSample::validate`]) is refused and changes nothing.
    pub fn predict_with_imu(
        &mut self,
        input: &Input,
        imu: &ImuSample,
        dt_s: f64,
    ) -> Result<(), FilterError> {
        if self.config.prediction != Prediction::Imu {
            return self.predict(input, dt_s);
        }
        aukf::check_step(input, dt_s)?;
        imu.validate()
            .map_err(|_| FilterError::NonFinite("IMU sample (out of range)"))?;
        let biases = self.imu_biases();
        let mut reading = self.imu;
        let corrected = reading.correct(imu, &biases, &self.config.imu.lever_arm_m);
        let measured = (
            corrected.rate_radps + biases.1,
            corrected.specific_force_mps2 + biases.0,
        );
        self.step(&joint_input(input, Some((&measured.0, &measured.1))), dt_s)?;
        if self.config.estimate_disturbance {
            let x = self.vehicle();
            let m = with_joint!(&self.inner, j => j.filter.model());
            reading.observe(m, &x, input, &corrected, dt_s, &self.config.imu);
        }
        self.imu = reading;
        Ok(())
    }

    /// One step of the joint input: into the filter at once, or held for
    /// the horizon.
    fn step(&mut self, input: &JointInput, dt_s: f64) -> Result<(), FilterError> {
        let horizon = self.config.horizon_s();
        if horizon == 0.0 {
            with_joint!(&mut self.inner, j => j.predict(input, dt_s))?;
            self.latest_input = input.fixed_rows::<4>(0).into_owned();
            self.advance_clock(dt_s)?;
            return Ok(());
        }
        // Held inputs are checked as they arrive, not when applied later.
        aukf::check_step(input, dt_s)?;
        if self.history.len() == self.history.capacity() {
            self.apply_oldest()?;
        }
        self.history.push_back((dt_s, *input));
        self.latest_input = input.fixed_rows::<4>(0).into_owned();
        self.held_s += dt_s;
        self.advance_clock(dt_s)?;
        with_joint!(&mut self.inner, j => j.now.set(None));
        // Keep at least the horizon in hand, as little more as the steps allow.
        while let Some(&(dt, _)) = self.history.front() {
            if self.held_s - dt < horizon - DELAY_SLACK_S {
                break;
            }
            self.apply_oldest()?;
        }
        Ok(())
    }

    /// The present moves on by `dt_s`, and the deck's heave with it.
    fn advance_clock(&mut self, dt_s: f64) -> Result<(), FilterError> {
        self.clock_s += dt_s;
        if let Some(tilt) = &mut self.tilt {
            tilt.step(dt_s)?;
        }
        match &mut self.deck {
            Some(deck) => deck.step(dt_s),
            None => Ok(()),
        }
    }

    /// Corrects the deck's tilt ([`EstimatorConfig::deck`]) with its
    /// attitude (Hamilton `[w, x, y, z]`, deck FLU to ENU) taken `age_s`
    /// ago: whether the gate took it, or None when older than a platform
    /// sample may be ([`EstimatorConfig::max_platform_shift_s`] past the
    /// fusion horizon; refused, as [`Fusion::TooOld`]). Without a deck
    /// nothing is done.
    pub fn fuse_platform_attitude(
        &mut self,
        attitude: &Vector4<f64>,
        age_s: f64,
    ) -> Result<Option<bool>, FilterError> {
        self.fuse_tilt(age_s, |t| t.correct_attitude_at(attitude, age_s))
    }

    /// Corrects the deck's tilt with its angular velocity (deck FLU, rad/s)
    /// taken `age_s` ago, as [`Self::fuse_platform_attitude`].
    pub fn fuse_platform_rates(
        &mut self,
        rates_radps: &Vector3<f64>,
        age_s: f64,
    ) -> Result<Option<bool>, FilterError> {
        self.fuse_tilt(age_s, |t| t.correct_rates_at(rates_radps, age_s))
    }

    fn fuse_tilt(
        &mut self,
        age_s: f64,
        correct: impl FnOnce(&mut DeckTilt) -> Result<bool, FilterError>,
    ) -> Result<Option<bool>, FilterError> {
        if !(age_s.is_finite() && age_s >= 0.0) {
            return Err(FilterError::NonFinite(
                "sample age (negative or not finite)",
            ));
        }
        // As old as a platform sample the joint filter still takes (shifted).
        if age_s > self.config.horizon_s() + self.config.max_platform_shift_s + DELAY_SLACK_S {
            return Ok(None);
        }
        self.tilt
            .as_mut()
            .map_or(Ok(Some(true)), |t| correct(t).map(Some))
    }

    /// The deck's tilt, with [`EstimatorConfig::deck`] once its attitude
    /// has arrived.
    pub fn deck_tilt(&self) -> Option<&DeckTilt> {
        self.tilt.as_ref().filter(|t| t.seen())
    }

    /// The IMU's estimated biases: accelerometer (m/s^2) and gyro (rad/s),
    /// body FLU (zero unless [`Prediction::Imu`]).
    pub fn imu_biases(&self) -> (Vector3<f64>, Vector3<f64>) {
        with_joint!(&self.inner, j => imu_biases(&j.present(&self.history), &j.layout))
    }

    /// Moves the filter over the oldest held input (put back on error),
    /// then fuses the samples taken in the step it reached.
    fn apply_oldest(&mut self) -> Result<(), FilterError> {
        let Some((dt, u)) = self.history.pop_front() else {
            return Ok(());
        };
        if let Err(e) = with_joint!(&mut self.inner, j => j.predict(&u, dt)) {
            self.history.push_front((dt, u));
            return Err(e);
        }
        self.held_s -= dt;
        let step_end = self.step_end_s();
        while let Some(m) = self.pending.pop_before(step_end) {
            match self.fuse_now(&m) {
                Ok(r) => self.deferred.gated[m.sensor()] |= r.rejected,
                Err(_) => self.deferred.faults += 1,
            }
        }
        Ok(())
    }

    /// The end of the filter's current step on the estimator's clock, s:
    /// samples taken before it belong to the step the filter is at.
    fn step_end_s(&self) -> f64 {
        match self.history.front() {
            Some(&(dt, _)) => self.clock_s - self.held_s + dt - DELAY_SLACK_S,
            None => f64::INFINITY,
        }
    }

    /// Fuses a sample taken `age_s` before the present at the filter step
    /// it was taken in: now, if the filter is there; later, when the filter
    /// gets there, if it was taken after the filter's time (each tick's
    /// [`Self::predict`] fuses what it reaches, [`Self::take_deferred`] says
    /// how that went). A sample older than the horizon
    /// ([`EstimatorConfig::horizon_s`]) is refused and changes nothing
    /// (unless a platform sample within
    /// [`EstimatorConfig::max_platform_shift_s`]), as is one when the queue
    /// is full. A negative or non-finite age is an
    /// error. Samples that arrive in any order within the horizon are
    /// fused in the order they were taken.
    ///
    /// ```
    /// use landing::estimator::{Estimator, EstimatorConfig, Fusion, Measurement};
    /// use nalgebra::{Vector3, Vector4};
    /// use quad_model::{QuadParams, Quadrotor};
    ///
    /// let quad = Quadrotor::new(QuadParams::paper())?;
    /// let level = Vector4::new(1.0, 0.0, 0.0, 0.0);
    /// let (vehicle, pad) = (Vector3::new(0.0, 0.0, 1.0), Vector3::new(2.0, 0.0, 0.0));
    /// let mut config = EstimatorConfig::default();
    /// config.fusion_horizon_s = 0.2;
    /// let mut e = Estimator::new(&quad, &config, &vehicle, &level, &pad)?;
    /// for _ in 0..30 {
    ///     e.predict(&quad.hover_input(), 0.01)?;
    /// }
    /// // The filter is 0.2 s behind: the platform's position 0.2 s late is
    /// // fused at once, at its time.
    /// let pad_sample = Measurement::PlatformPosition(pad.into());
    /// assert!(matches!(e.fuse(pad_sample, 0.2)?, Fusion::Fused(_)));
    /// // A vehicle sample older than the horizon: refused.
    /// let vehicle_sample = Measurement::VehiclePosition(vehicle.into());
    /// assert_eq!(e.fuse(vehicle_sample, 0.25)?, Fusion::TooOld);
    /// // A platform sample: fused against the platform's state predicted
    /// // back to its time, 0.05 s before the filter's.
    /// assert!(matches!(e.fuse(pad_sample, 0.25)?, Fusion::Shifted(_)));
    /// // Taken now: waits for the filter to get there (0.2 s of ticks on).
    /// assert_eq!(e.fuse(vehicle_sample, 0.0)?, Fusion::Queued);
    /// assert_eq!(e.queued(), 1);
    /// # Ok::<(), landing::LanderError>(())
    /// ```
    pub fn fuse(&mut self, m: Measurement, age_s: f64) -> Result<Fusion, FilterError> {
        if !(age_s.is_finite() && age_s >= 0.0) {
            return Err(FilterError::NonFinite(
                "sample age (negative or not finite)",
            ));
        }
        let fusion = self.fuse_joint(m, age_s)?;
        if let Some(deck) = &mut self.deck
            && fusion != Fusion::TooOld
        {
            match m {
                Measurement::PlatformPosition(f) => {
                    deck.correct_at(false, f.position_m[2], age_s)?
                }
                Measurement::PlatformVelocity(v) => deck.correct_at(true, v[2], age_s)?,
                _ => true,
            };
        }
        Ok(fusion)
    }

    /// [`Self::fuse`] into the joint filter.
    fn fuse_joint(&mut self, m: Measurement, age_s: f64) -> Result<Fusion, FilterError> {
        let taken_s = self.clock_s - age_s;
        let behind_s = self.clock_s - self.held_s - taken_s;
        if behind_s > DELAY_SLACK_S {
            let platform = matches!(
                m,
                Measurement::PlatformPosition(_) | Measurement::PlatformVelocity(_)
            );
            if !platform || behind_s > self.config.max_platform_shift_s {
                return Ok(Fusion::TooOld);
            }
            let report = match self.config.late_platform_samples {
                LatePlatformSamples::Retrodicted => self.fuse_retrodicted(&m, behind_s),
                LatePlatformSamples::Shifted => self.fuse_now(&self.shifted(m, behind_s)),
            };
            return report.map(Fusion::Shifted);
        }
        if taken_s < self.step_end_s() {
            return self.fuse_now(&m).map(Fusion::Fused);
        }
        Ok(if self.pending.push(taken_s, m) {
            Fusion::Queued
        } else {
            Fusion::QueueFull
        })
    }

    /// A platform sample taken `behind_s` before the filter's time, fused
    /// there against the platform's state predicted back to when it was
    /// taken ([`PlatformPosition::age_s`]).
    fn fuse_retrodicted(
        &mut self,
        m: &Measurement,
        behind_s: f64,
    ) -> Result<UpdateReport<3>, FilterError> {
        with_joint!(&mut self.inner, j => j.date_platform_samples(behind_s));
        let report = self.fuse_now(m);
        with_joint!(&mut self.inner, j => j.date_platform_samples(0.0));
        report
    }

    /// A platform sample taken `behind_s` before the filter's time, moved
    /// to it along the platform's estimated motion.
    fn shifted(&self, m: Measurement, behind_s: f64) -> Measurement {
        let now = with_joint!(&self.inner, j => platform(j.filter.state(), &j.layout));
        let then = now.predict(-behind_s);
        match m {
            Measurement::PlatformPosition(f) => Measurement::PlatformPosition(PositionFix {
                position_m: f.position_m + now.position_m - then.position_m,
                ..f
            }),
            Measurement::PlatformVelocity(z) => {
                Measurement::PlatformVelocity(z + now.velocity_mps - then.velocity_mps)
            }
            other => other,
        }
    }

    /// What the samples fused from the queue did since the last call.
    pub fn take_deferred(&mut self) -> Deferred {
        std::mem::take(&mut self.deferred)
    }

    /// Samples waiting for the filter to reach their time.
    pub fn queued(&self) -> usize {
        self.pending.len()
    }

    /// Fuses a sample at the filter's time.
    fn fuse_now(&mut self, m: &Measurement) -> Result<UpdateReport<3>, FilterError> {
        match m {
            Measurement::VehiclePosition(f) => self.update_vehicle_position(*f),
            Measurement::VehicleAttitude(z) => self.update_vehicle_attitude(z),
            Measurement::PlatformPosition(f) => self.correct_platform_position(f),
            Measurement::PlatformVelocity(z) => self.correct_platform_velocity(z),
            Measurement::PadInCamera(z) => self.update_pad_in_camera(z),
            Measurement::Range(r) => self.update_range(*r),
        }
    }

    /// Corrects with the pad centre seen by the camera, in its optical
    /// frame (m; [`EstimatorConfig::camera`]), its noise set from the range.
    pub fn update_pad_in_camera(
        &mut self,
        z: &Vector3<f64>,
    ) -> Result<UpdateReport<3>, FilterError> {
        if z.iter().any(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite("pad in camera"));
        }
        let sigma = self.config.camera.sigma_at_m(z.norm());
        with_joint!(&mut self.inner, j => {
            j.camera
                .set_configured_noise(SMatrix::<f64, 3, 3>::identity() * (sigma * sigma))?;
            j.now.set(None);
            j.filter.update(&mut j.camera, z)
        })
    }

    /// Corrects with the rangefinder's range (m; [`EstimatorConfig::rangefinder`]),
    /// to the pad or the ground as the estimate says the ray meets. A
    /// range at or past the sensor's maximum (no return), or a ray whose
    /// estimated hit is near the pad's edge, is reported rejected and
    /// changes nothing. The report's innovation is the range's, in its
    /// first component.
    pub fn update_range(&mut self, range_m: f64) -> Result<UpdateReport<3>, FilterError> {
        if !(range_m.is_finite() && range_m > 0.0) {
            return Err(FilterError::NonFinite("range (not finite or not positive)"));
        }
        let not_fused = UpdateReport {
            innovation: Vector3::zeros(),
            nis: f64::INFINITY,
            rejected: true,
            forced: false,
        };
        if range_m >= self.config.rangefinder.max_range_m {
            return Ok(not_fused);
        }
        let z = SVector::<f64, 1>::new(range_m);
        let surface = self.config.rangefinder;
        let r = with_joint!(&mut self.inner, j => {
            let Some(deck) = j.surface_below(&surface) else {
                return Ok(not_fused);
            };
            j.now.set(None);
            let sensor = if deck { &mut j.range_to_deck } else { &mut j.range_to_ground };
            j.filter.update(sensor, &z)
        })?;
        Ok(UpdateReport {
            innovation: Vector3::new(r.innovation[0], 0.0, 0.0),
            nis: r.nis,
            rejected: r.rejected,
            forced: r.forced,
        })
    }

    /// Corrects with a vehicle position (ENU, m), at its reported accuracy
    /// if it has one ([`PositionFix::accuracy_m`]).
    pub fn update_vehicle_position(
        &mut self,
        fix: impl Into<PositionFix>,
    ) -> Result<UpdateReport<3>, FilterError> {
        let fix = fix.into();
        let c = &self.config;
        let r = position_noise(c.vehicle_position_sigma_m, fix.accuracy_m, c);
        with_joint!(&mut self.inner, j => {
            j.vehicle_position.refer_noise(r)?;
            j.now.set(None);
            j.filter.update(&mut j.vehicle_position, &fix.position_m)
        })
    }

    /// Corrects with a vehicle attitude (quaternion, normalised here).
    pub fn update_vehicle_attitude(
        &mut self,
        z: &Vector4<f64>,
    ) -> Result<UpdateReport<3>, FilterError> {
        let q = quad_model::quat::normalized(z)
            .ok_or(FilterError::NonFinite("attitude (not a unit quaternion)"))?;
        let report = with_joint!(&mut self.inner, j => {
            j.now.set(None);
            j.filter.update(&mut j.attitude, &q)
        })?;
        if let Some(d) = self.config.angular_fault_detection
            && self.config.estimate_disturbance
            && self.config.prediction == Prediction::RotorModel
            && self
                .nis_monitor
                .observe(report.nis, d.nis_threshold, d.nis_weight)
            && self.watch_angular_faults
        {
            let alpha = JointLayout::DISTURBANCE_TANGENT + 3;
            with_joint!(&mut self.inner, j => j.reopen(alpha..alpha + 3, d.reopen_sigma_radps2))?;
            self.angular_faults += 1;
        }
        Ok(report)
    }

    /// Whether a sudden torque seen in the attitude innovations may re-open
    /// the angular disturbance's uncertainty
    /// ([`EstimatorConfig::angular_fault_detection`]); on from construction.
    /// A caller turns it off where torques of known cause come and go: on
    /// the pad, whose push on the skids is a torque too, and leaving it.
    /// The innovations are watched either way.
    pub fn watch_angular_faults(&mut self, on: bool) {
        self.watch_angular_faults = on;
    }

    /// How many times a sudden torque re-opened the angular disturbance
    /// since the first measurements.
    pub fn angular_faults(&self) -> u32 {
        self.angular_faults
    }

    /// Corrects with a platform position (ENU, m), taken at the filter's
    /// time (the deck's heave, at the present, takes it as that old), at
    /// its reported accuracy if it has one.
    pub fn update_platform_position(
        &mut self,
        fix: impl Into<PositionFix>,
    ) -> Result<UpdateReport<3>, FilterError> {
        let fix = fix.into();
        if let Some(deck) = &mut self.deck {
            deck.correct_at(false, fix.position_m[2], self.held_s)?;
        }
        self.correct_platform_position(&fix)
    }

    /// [`Self::update_platform_position`] in the joint filter, watched for
    /// a manoeuvre ([`EstimatorConfig::platform_manoeuvre_detection`]).
    fn correct_platform_position(
        &mut self,
        fix: &PositionFix,
    ) -> Result<UpdateReport<3>, FilterError> {
        let time_s = self.clock_s - self.held_s;
        let z = &fix.position_m;
        let c = &self.config;
        let r = position_noise(c.platform_position_sigma_m, fix.accuracy_m, c);
        let (report, horizontal_nis) = with_joint!(&mut self.inner, j => {
            j.platform_position.refer_noise(r)?;
            j.now.set(None);
            let s = j.horizontal_platform_innovation_covariance();
            let report = j.filter.update(&mut j.platform_position, z)?;
            if !report.rejected {
                j.observe_regime(time_s - j.platform_position.model.age_s, z)?;
            }
            let v = report.innovation.xy();
            let nis = s.try_inverse().map_or(f64::NAN, |s_inv| v.dot(&(s_inv * v)));
            Ok::<_, FilterError>((report, nis))
        })?;
        let since_s = self.last_platform_sample_s.map(|t| time_s - t);
        self.last_platform_sample_s = Some(time_s);
        if let (Some(d), Some(dt)) = (self.config.platform_manoeuvre_detection, since_s)
            && self.manoeuvre_monitor.observe_change(
                horizontal_nis,
                d.nis_threshold,
                weight_after(dt, d.memory_s),
                weight_after(dt, d.level_memory_s),
            )
            && self.watch_platform_manoeuvres
            && self
                .last_manoeuvre_s
                .is_none_or(|t| time_s - t >= d.hold_off_s)
        {
            self.last_manoeuvre_s = Some(time_s);
            with_joint!(&mut self.inner, j => j.reopen_platform_motion(&d))?;
            self.platform_manoeuvres += 1;
        }
        Ok(report)
    }

    /// Whether a platform manoeuvre may re-open the platform motion's
    /// uncertainty ([`EstimatorConfig::platform_manoeuvre_detection`]); on
    /// from construction. The innovations are watched either way. A caller
    /// turns it off where the platform's estimate serves no decision near
    /// the pad: re-opened again and again on a platform its model cannot
    /// follow (a fast turn), the estimate jumps to each late fix.
    pub fn watch_platform_manoeuvres(&mut self, on: bool) {
        self.watch_platform_manoeuvres = on;
    }

    /// How many times a platform manoeuvre re-opened the platform motion's
    /// uncertainty since the first measurements
    /// ([`EstimatorConfig::platform_manoeuvre_detection`]).
    pub fn platform_manoeuvres(&self) -> u32 {
        self.platform_manoeuvres
    }

    /// Corrects with the platform's own velocity (ENU, m/s), for a platform
    /// that sends it. It is taken to be as old as the position
    /// measurements ([`EstimatorConfig::measurement_delay_s`]). A platform
    /// that starts to brake or accelerate shows in its velocity at once,
    /// and in its position only as `a t^2 / 2`.
    pub fn update_platform_velocity(
        &mut self,
        z: &Vector3<f64>,
    ) -> Result<UpdateReport<3>, FilterError> {
        if let Some(deck) = &mut self.deck {
            deck.correct_at(true, z[2], self.held_s)?;
        }
        self.correct_platform_velocity(z)
    }

    /// [`Self::update_platform_velocity`] in the joint filter.
    fn correct_platform_velocity(
        &mut self,
        z: &Vector3<f64>,
    ) -> Result<UpdateReport<3>, FilterError> {
        with_joint!(&mut self.inner, j => {
            j.now.set(None);
            j.filter.update(&mut j.platform_velocity, z)
        })
    }

    /// The vehicle's estimated state now (predicted through the
    /// measurement delay).
    pub fn vehicle(&self) -> State {
        with_joint!(&self.inner, j => vehicle(&j.present(&self.history)))
    }

    /// The platform's estimated state now (predicted through the
    /// measurement delay).
    pub fn platform(&self) -> PlatformEstimate {
        let (mut e, steady) = with_joint!(&self.inner, j => (
            platform(&j.present(&self.history), &j.layout),
            j.filter.model().steady_probability,
        ));
        if steady > 0.0 {
            e.turn_rate_radps = steady * implied_turn_rate(&e.velocity_mps, &e.acceleration_mps2);
        }
        if let Some(deck) = &self.deck {
            let heave = deck.heave();
            e.set_vertical(heave.ahead(0.0));
            e.heave = Some(heave);
        }
        e
    }

    /// Standard deviations of the platform's position (m) and velocity (m/s) estimates.
    pub fn platform_sigma(&self) -> crate::PlatformSigma {
        with_joint!(&self.inner, j => {
            let p = j.filter.covariance();
            let o = j.layout.platform_tangent();
            let mut sigma = crate::PlatformSigma {
                position_m: Vector3::from_fn(|i, _| p[(o + i, o + i)].sqrt()),
                velocity_mps: Vector3::from_fn(|i, _| p[(o + 3 + i, o + 3 + i)].sqrt()),
            };
            if let Some(deck) = &self.deck {
                sigma.position_m[2] = deck.now().sigma_m;
            }
            sigma
        })
    }

    /// Standard deviations of the vehicle's position estimate, ENU, m.
    pub fn vehicle_position_sigma_m(&self) -> Vector3<f64> {
        with_joint!(&self.inner, j => {
            let p = j.filter.covariance();
            Vector3::from_fn(|i, _| p[(i, i)].max(0.0).sqrt())
        })
    }

    /// Standard deviations of the vehicle's position relative to the
    /// platform's, ENU, m: from the joint covariance, correlation
    /// included (what the touchdown's clearance is uncertain by).
    pub fn relative_position_sigma_m(&self) -> Vector3<f64> {
        with_joint!(&self.inner, j => {
            let p = j.filter.covariance();
            let o = j.layout.platform_tangent();
            Vector3::from_fn(|i, _| {
                (p[(i, i)] + p[(o + i, o + i)] - 2.0 * p[(i, o + i)]).max(0.0).sqrt()
            })
        })
    }

    /// The current measurement-noise estimates.
    pub fn noise(&self) -> NoiseEstimates {
        let sigma = |r: &SMatrix<f64, 3, 3>| Vector3::from_fn(|i, _| r[(i, i)].max(0.0).sqrt());
        with_joint!(&self.inner, j => NoiseEstimates {
            vehicle_position_sigma_m: sigma(j.vehicle_position.noise()),
            vehicle_attitude_sigma_rad: sigma(j.attitude.noise()),
            platform_position_sigma_m: sigma(j.platform_position.noise()),
            platform_velocity_sigma_mps: sigma(j.platform_velocity.noise()),
        })
    }

    /// How far each position sensor's adapted noise is above the noise it
    /// was last fused against (its sample's reported accuracy, or the
    /// configured sigma), as the largest ratio of sigmas over the axes:
    /// `[vehicle, platform]`. A noise burst the reports do not show.
    pub fn position_noise_ratios(&self) -> [f64; 2] {
        fn ratio<M>(s: &aukf::Sensor<M, 3, 3>) -> f64 {
            let (n, n0) = (s.noise(), s.configured_noise());
            (0..3)
                .map(|i| n[(i, i)] / n0[(i, i)])
                .fold(0.0, f64::max)
                .sqrt()
        }
        with_joint!(&self.inner, j => [ratio(&j.vehicle_position), ratio(&j.platform_position)])
    }

    /// The unmodelled acceleration of the vehicle, ENU, m/s^2 (zero unless
    /// [`EstimatorConfig::estimate_disturbance`]): filtered under the rotor
    /// model, read from the accelerometer under [`Prediction::Imu`].
    pub fn disturbance_mps2(&self) -> Vector3<f64> {
        if self.config.prediction == Prediction::Imu {
            return self.imu.linear_mps2;
        }
        with_joint!(&self.inner, j => disturbance(&j.present(&self.history), &j.layout))
    }

    /// The unmodelled acceleration along the thrust axis, m/s^2 (negative:
    /// the thrust falls short), read from the accelerometer under
    /// [`Prediction::Imu`] with [`ImuConfig::read_along_thrust`] (and
    /// [`EstimatorConfig::estimate_disturbance`]); zero otherwise.
    /// [`Self::disturbance_mps2`] is what acts beside it, fixed in the world.
    pub fn along_thrust_mps2(&self) -> f64 {
        if self.config.prediction == Prediction::Imu {
            return self.imu.along_thrust_mps2;
        }
        0.0
    }

    /// The unmodelled angular acceleration of the vehicle acting now, body
    /// FLU, rad/s^2 (zero unless [`EstimatorConfig::estimate_disturbance`]):
    /// filtered under the rotor model, read from the gyro under
    /// [`Prediction::Imu`]; at the thrust of the latest prediction.
    pub fn angular_disturbance_radps2(&self) -> Vector3<f64> {
        let scale =
            with_joint!(&self.inner, j => j.filter.model().torque_scale(&self.latest_input));
        self.angular_disturbance_at_hover_radps2() * scale
    }

    /// [`Self::angular_disturbance_radps2`] at the hover thrust, where it
    /// follows the thrust ([`EstimatorConfig::torque_follows_thrust`]): the
    /// same torque whatever the vehicle's thrust does.
    pub fn angular_disturbance_at_hover_radps2(&self) -> Vector3<f64> {
        if self.config.prediction == Prediction::Imu {
            return self.imu.angular_radps2;
        }
        with_joint!(&self.inner, j => angular_disturbance(&j.present(&self.history), &j.layout))
    }

    /// Sets the acceleration along the thrust axis
    /// ([`Self::along_thrust_mps2`]): what a caller that knows better (the
    /// lander, leaving the pad, whose push read as thrust) puts back. A
    /// no-op where it is not read; a value beyond
    /// [`ImuConfig::along_thrust_limit_mps2`] (or non-finite) is refused
    /// and changes nothing.
    pub fn set_along_thrust(&mut self, along_mps2: f64) -> Result<(), FilterError> {
        let within = along_mps2.abs() <= self.config.imu.along_thrust_limit_mps2;
        if !within || !along_mps2.is_finite() {
            return Err(FilterError::InvalidConfig(
                "acceleration along the thrust beyond estimator.imu.along_thrust_limit_mps2",
            ));
        }
        if self.config.prediction == Prediction::Imu && self.config.estimate_disturbance {
            self.imu.along_thrust_mps2 = along_mps2;
        }
        Ok(())
    }

    /// Sets the estimated unmodelled accelerations, linear (ENU, m/s^2) and
    /// angular (body FLU, rad/s^2, at the hover thrust:
    /// [`Self::angular_disturbance_at_hover_radps2`]), keeping the
    /// covariance: what a caller that knows better (the lander, leaving the
    /// pad, restores what it estimated before the contact) puts back. A
    /// no-op without [`EstimatorConfig::estimate_disturbance`]; non-finite
    /// values are refused and change nothing.
    pub fn set_disturbances(
        &mut self,
        linear_mps2: &Vector3<f64>,
        angular_radps2: &Vector3<f64>,
    ) -> Result<(), FilterError> {
        if self.config.prediction == Prediction::Imu {
            if !(linear_mps2.iter().chain(angular_radps2.iter())).all(|v| v.is_finite()) {
                return Err(FilterError::NonFinite("disturbance"));
            }
            if self.config.estimate_disturbance {
                self.imu.linear_mps2 = *linear_mps2;
                self.imu.angular_radps2 = *angular_radps2;
            }
            return Ok(());
        }
        with_joint!(&mut self.inner, j => {
            if !j.layout.disturbance {
                return Ok(());
            }
            let mut x = *j.filter.state();
            x.fixed_rows_mut::<3>(JointLayout::DISTURBANCE).copy_from(linear_mps2);
            x.fixed_rows_mut::<3>(JointLayout::DISTURBANCE + 3).copy_from(angular_radps2);
            let p = *j.filter.covariance();
            j.filter.reset(x, p)?;
            j.now.set(None);
            Ok(())
        })
    }

    /// The thrust a weak rotor is estimated to have lost, N: the angular
    /// disturbance read as one rotor's loss (zero unless
    /// [`EstimatorConfig::estimate_disturbance`] and
    /// [`EstimatorConfig::rotor_loss_thrust`]).
    pub fn lost_thrust_n(&self) -> f64 {
        with_joint!(&self.inner, j => {
            let m = j.filter.model();
            if m.rotor_loss {
                m.quad.rotor_loss(&self.angular_disturbance_radps2()).loss_n
            } else {
                0.0
            }
        })
    }

    /// Dimension of the joint covariance: 18 (the paper's), 21 (constant
    /// acceleration), 24 (with the disturbances) or 27 (both).
    pub fn tangent_dim(&self) -> usize {
        match self.inner {
            Inner::Cv(_) => 18,
            Inner::Ca(_) => 21,
            Inner::CvDisturbance(_) => 24,
            Inner::CaDisturbance(_) => 27,
        }
    }
}

impl<const X: usize, const D: usize> Joint<X, D>
where
    JointModel: ProcessModel<X, D, 10>,
    VehiclePosition: MeasurementModel<X, D, 3, 3>,
    VehicleAttitude: MeasurementModel<X, D, 4, 3>,
    PlatformPosition: MeasurementModel<X, D, 3, 3>,
    PlatformVelocity: MeasurementModel<X, D, 3, 3>,
    PadInCamera: MeasurementModel<X, D, 3, 3>,
    RangeToSurface: MeasurementModel<X, D, 1, 1>,
{
    fn new(
        quad: &Quadrotor,
        c: &EstimatorConfig,
        vehicle0: &State,
        platform_position_m: &Vector3<f64>,
    ) -> Result<Self, FilterError> {
        let imu = c.prediction == Prediction::Imu;
        let layout = JointLayout {
            // Under the IMU the disturbances are read from it, not filtered.
            disturbance: c.estimate_disturbance && !imu,
            turn: c.platform_model == PlatformModel::CoordinatedTurn,
            imu,
        };
        let (x0, p0) = Self::initial(c, &layout, vehicle0, platform_position_m);
        let regime = (c.platform_model == PlatformModel::SteadyOrManoeuvring).then(|| {
            let steady = EstimatorConfig {
                platform_manoeuvre_sigma: c.platform_steady_jerk_sigma_mps3,
                ..*c
            };
            Regime {
                detector: RegimeDetector::new(c.regime_settings()),
                noise: [
                    Self::process_noise(c, &layout),
                    Self::process_noise(&steady, &layout),
                ],
            }
        });
        let steady_probability = regime
            .as_ref()
            .map_or(0.0, |r| r.detector.steady_probability());
        let q = match &regime {
            Some(r) => r.blended_noise(),
            None => Self::process_noise(c, &layout),
        };
        let filter = Filter::new(
            JointModel {
                quad: quad.clone(),
                layout,
                rotor_loss: c.rotor_loss_thrust,
                torque_follows_thrust: c.torque_follows_thrust,
                steady_probability,
            },
            FilterConfig {
                method: c.method,
                adaptation: c.adaptation,
                process_noise: q,
            },
            x0,
            p0,
        )?;
        let gate = c.gate_probability.map_or(Gate::Off, Gate::ChiSquare);
        let r = |s: f64| SMatrix::<f64, 3, 3>::identity() * (s * s);
        Ok(Self {
            layout,
            support: PadSupport::NONE,
            filter,
            now: Cell::new(None),
            vehicle_position: Sensor::new(VehiclePosition, r(c.vehicle_position_sigma_m), gate)?
                .with_noise_ceiling(c.max_position_noise_inflation)?
                .with_gate_reopening(c.gate_reopen_after),
            attitude: Sensor::new(VehicleAttitude, r(c.vehicle_attitude_sigma_rad), gate)?
                .with_noise_ceiling(c.max_attitude_noise_inflation)?
                .with_gate_reopening(c.gate_reopen_after),
            platform_position: Sensor::new(
                PlatformPosition { layout, age_s: 0.0 },
                r(c.platform_position_sigma_m),
                gate,
            )?
            .with_noise_ceiling(c.max_position_noise_inflation)?
            .with_gate_reopening(c.gate_reopen_after),
            // Not adapted: a manoeuvre shows in the velocity innovations
            // first, and an adapted noise would take it for noise.
            platform_velocity: Sensor::new(
                PlatformVelocity { layout, age_s: 0.0 },
                r(c.platform_velocity_sigma_mps),
                gate,
            )?
            .with_adaptation(false)
            .with_gate_reopening(c.gate_reopen_after)
            .with_gate_reopening_on_agreement(c.platform_gate_reopen_agreeing),
            // Its noise is set per sample from the range.
            camera: Sensor::new(
                PadInCamera {
                    layout,
                    position_m: c.camera.position_m,
                    axes: c
                        .camera
                        .axes()
                        .ok_or(FilterError::NonFinite("camera attitude"))?,
                },
                r(c.camera.sigma_m),
                gate,
            )?
            .with_adaptation(false)
            .with_gate_reopening(c.gate_reopen_after),
            range_to_deck: Self::rangefinder(c, layout, true, gate)?,
            range_to_ground: Self::rangefinder(c, layout, false, gate)?,
            regime,
        })
    }

    /// The rangefinder's sensor for a ray that meets the pad or the ground.
    fn rangefinder(
        c: &EstimatorConfig,
        layout: JointLayout,
        deck: bool,
        gate: Gate,
    ) -> Result<Sensor<RangeToSurface, 1, 1>, FilterError> {
        let r = &c.rangefinder;
        Ok(Sensor::new(
            RangeToSurface {
                layout,
                position_m: r.position_m,
                deck,
            },
            SMatrix::<f64, 1, 1>::new(r.sigma_m * r.sigma_m),
            gate,
        )?
        .with_noise_ceiling(c.max_position_noise_inflation)?
        .with_gate_reopening(c.gate_reopen_after))
    }

    /// Takes a platform position fused at `time_s` into the regime's
    /// judgement, and steps and noises the platform by its new verdict.
    fn observe_regime(&mut self, time_s: f64, z: &Vector3<f64>) -> Result<(), FilterError> {
        let Some(regime) = &mut self.regime else {
            return Ok(());
        };
        let r = self
            .platform_position
            .noise()
            .fixed_view::<2, 2>(0, 0)
            .into_owned();
        regime.detector.observe(time_s, &z.xy(), &r);
        self.filter.model_mut().steady_probability = regime.detector.steady_probability();
        self.filter.set_process_noise(regime.blended_noise())
    }

    /// The process noise for the nominal step: piecewise-constant white
    /// acceleration on the vehicle, the platform's kinematic chain, and the
    /// disturbances' random walks.
    fn process_noise(c: &EstimatorConfig, layout: &JointLayout) -> SMatrix<f64, D, D> {
        let o = layout.platform_tangent();
        let platform_blocks = (D - o) / 3;
        let mut q = SMatrix::<f64, D, D>::zeros();
        let dt = c.nominal_dt_s;
        if layout.imu {
            Self::imu_noise(&mut q, &c.imu, dt);
        } else {
            // Vehicle: piecewise-constant acceleration on (p, v) and angular
            // acceleration on (theta, w).
            for (base_pos, base_rate, sigma) in [
                (0, 6, c.vehicle_acceleration_sigma_mps2),
                (3, 9, c.vehicle_angular_acceleration_sigma_radps2),
            ] {
                add_kinematic_noise(&mut q, &[base_pos, base_rate], [sigma; 3], dt);
            }
        }
        let (h, v) = (
            c.platform_manoeuvre_sigma,
            c.platform_vertical_manoeuvre_sigma,
        );
        if layout.turn {
            // White acceleration on p <- v beside the turn; random walks of
            // the turn rate and of the tangential and vertical accelerations.
            let r = c.platform_residual_acceleration_sigma_mps2;
            add_kinematic_noise(&mut q, &[o, o + 3], [r, r, 0.0], dt);
            for (i, sigma) in [c.platform_turn_rate_sigma_radps2, h, v]
                .into_iter()
                .enumerate()
            {
                q[(o + 6 + i, o + 6 + i)] += sigma * sigma * dt;
            }
        } else {
            // The same as the vehicle's on its chain p <- v (<- a).
            let chain: Vec<usize> = (0..platform_blocks).map(|b| o + 3 * b).collect();
            add_kinematic_noise(&mut q, &chain, [h, h, v], dt);
        }
        if layout.disturbance {
            let d = JointLayout::DISTURBANCE_TANGENT;
            for i in 0..3 {
                q[(d + i, d + i)] += c.disturbance_drift_sigma.powi(2) * dt;
                q[(d + 3 + i, d + 3 + i)] += c.angular_disturbance_drift_sigma.powi(2) * dt;
            }
        }
        // A floor keeps Q definite where the kinematic form is rank-deficient.
        for i in 0..D {
            q[(i, i)] += 1e-12;
        }
        q
    }

    /// The vehicle's process noise under the IMU: its white noise on
    /// velocity (and position) and attitude, the rate as noisy as one
    /// step's mean, and the biases' random walks.
    fn imu_noise(q: &mut SMatrix<f64, D, D>, c: &ImuConfig, dt: f64) {
        let (na, ng) = (
            c.accel_noise_mps2_per_sqrt_hz,
            c.gyro_noise_radps_per_sqrt_hz,
        );
        add_kinematic_noise(q, &[0, 6], [na / dt.sqrt(); 3], dt);
        let b = JointLayout::DISTURBANCE_TANGENT;
        for i in 0..3 {
            q[(3 + i, 3 + i)] += ng * ng * dt;
            q[(9 + i, 9 + i)] += ng * ng / dt;
            q[(b + i, b + i)] += c.accel_bias_walk_mps2_per_sqrt_s.powi(2) * dt;
            q[(b + 3 + i, b + 3 + i)] += c.gyro_bias_walk_radps_per_sqrt_s.powi(2) * dt;
        }
    }

    fn predict(&mut self, u: &JointInput, dt_s: f64) -> Result<(), FilterError> {
        self.now.set(None);
        self.filter.predict(u, dt_s)?;
        let (support, layout) = (self.support, self.layout);
        self.filter.project(|x| support.hold_joint(x, &layout))
    }

    /// The state predicted to the present through the held inputs.
    fn present(&self, history: &VecDeque<(f64, JointInput)>) -> SVector<f64, X> {
        if let Some(x) = self.now.get() {
            return x;
        }
        let mut x = *self.filter.state();
        for (dt, u) in history {
            x = self.filter.model().propagate(&x, u, *dt);
            self.support.hold_joint(&mut x, &self.layout);
        }
        self.now.set(Some(x));
        x
    }

    /// Mean and covariance from first measurements.
    fn initial(
        c: &EstimatorConfig,
        layout: &JointLayout,
        vehicle0: &State,
        platform_position_m: &Vector3<f64>,
    ) -> (nalgebra::SVector<f64, X>, SMatrix<f64, D, D>) {
        let mut x0 = nalgebra::SVector::<f64, X>::zeros();
        x0.fixed_rows_mut::<13>(0).copy_from(vehicle0);
        x0.fixed_rows_mut::<3>(layout.platform())
            .copy_from(platform_position_m);
        // Standard deviations per 3-block of the tangent, in its order.
        let mut blocks = [[0.0; 3]; 9];
        let mut n = 0;
        let mut push = |s: [f64; 3]| {
            blocks[n] = s;
            n += 1;
        };
        push([c.vehicle_position_sigma_m; 3]);
        push([c.vehicle_attitude_sigma_rad; 3]);
        push([c.initial_velocity_sigma_mps; 3]);
        push([INITIAL_RATE_SIGMA_RADPS; 3]);
        if layout.disturbance {
            push([c.initial_disturbance_sigma_mps2; 3]);
            push([c.initial_angular_disturbance_sigma_radps2; 3]);
        } else if layout.imu {
            push([c.imu.initial_accel_bias_sigma_mps2; 3]);
            push([c.imu.initial_gyro_bias_sigma_radps; 3]);
        }
        push([c.platform_position_sigma_m; 3]);
        push([c.initial_velocity_sigma_mps; 3]);
        let a = c.initial_acceleration_sigma_mps2;
        push(if layout.turn {
            [c.initial_turn_rate_sigma_radps, a, a]
        } else {
            [a; 3]
        });
        let p0 = SMatrix::from_diagonal(&nalgebra::SVector::<f64, D>::from_fn(|i, _| {
            blocks[i / 3][i % 3].powi(2)
        }));
        (x0, p0)
    }

    fn reset(
        &mut self,
        c: &EstimatorConfig,
        vehicle0: &State,
        platform_position_m: &Vector3<f64>,
    ) -> Result<(), FilterError> {
        let (x0, p0) = Self::initial(c, &self.layout, vehicle0, platform_position_m);
        self.filter.reset(x0, p0)?;
        if let Some(regime) = &mut self.regime {
            // A fresh judgement; a blend of the two noises checked at
            // construction is one, so this cannot fail.
            regime.detector = RegimeDetector::new(c.regime_settings());
            self.filter.set_process_noise(regime.blended_noise())?;
            self.filter.model_mut().steady_probability = regime.detector.steady_probability();
        }
        self.now.set(None);
        self.vehicle_position.reset_noise();
        self.attitude.reset_noise();
        self.platform_position.reset_noise();
        self.platform_velocity.reset_noise();
        self.camera.reset_noise();
        self.range_to_deck.reset_noise();
        self.range_to_ground.reset_noise();
        Ok(())
    }

    /// Whether the rangefinder's ray meets the pad (`Some(true)`) or the
    /// ground (`Some(false)`) by the filter's estimate, `None` if it is too
    /// near the pad's edge to say or points nowhere near down.
    fn surface_below(&self, c: &RangefinderConfig) -> Option<bool> {
        let x = self.filter.state();
        let ray = RangeToSurface {
            layout: self.layout,
            position_m: c.position_m,
            deck: true,
        };
        let (from, down) = ray.ray(x);
        if down[2] > -MIN_RAY_DOWN {
            return None;
        }
        let pad = x.fixed_rows::<3>(self.layout.platform()).into_owned();
        let hit = from + down * ((from[2] - pad[2]) / -down[2]);
        c.surface((hit - pad).xy().norm())
    }

    /// The horizontal block of the platform position's innovation
    /// covariance `H P H' + R`.
    fn horizontal_platform_innovation_covariance(&self) -> Matrix2<f64> {
        let x = self.filter.state();
        let o = self.layout.platform_tangent();
        let p = self.filter.covariance();
        let s = match self.platform_position.model.jacobian(x) {
            Some(h) => (h * p * h.transpose())
                .fixed_view::<2, 2>(0, 0)
                .into_owned(),
            None => p.fixed_view::<2, 2>(o, o).into_owned(),
        };
        s + self.platform_position.noise().fixed_view::<2, 2>(0, 0)
    }

    /// Dates the platform's position and velocity samples `age_s` before
    /// the filter's time (0: at it).
    fn date_platform_samples(&mut self, age_s: f64) {
        self.platform_position.model.age_s = age_s;
        self.platform_velocity.model.age_s = age_s;
    }

    /// Raises the platform's horizontal velocity and acceleration (for a
    /// coordinated turn, its tangential acceleration; a constant-velocity
    /// model has none) uncertainty after a manoeuvre to the configured
    /// figures. Not its position's: a position free to jump to each late,
    /// shifted fix swings with the velocity, and on a fast turn diverged.
    fn reopen_platform_motion(&mut self, d: &ManoeuvreDetection) -> Result<(), FilterError> {
        let o = self.layout.platform_tangent();
        self.reopen(o + 3..o + 5, d.reopen_velocity_sigma_mps)?;
        if (D - o) / 3 > 2 {
            let acceleration = if self.layout.turn {
                o + 7..o + 8
            } else {
                o + 6..o + 8
            };
            self.reopen(acceleration, d.reopen_acceleration_sigma_mps2)?;
        }
        Ok(())
    }

    /// Raises the standard deviation of the tangent coordinates `axes` to
    /// at least `sigma`, keeping the rest (a PSD diagonal added: the
    /// covariance stays positive definite).
    fn reopen(&mut self, axes: std::ops::Range<usize>, sigma: f64) -> Result<(), FilterError> {
        let x = *self.filter.state();
        let mut p = *self.filter.covariance();
        for i in axes {
            p[(i, i)] = p[(i, i)].max(sigma * sigma);
        }
        self.filter.reset(x, p)?;
        self.now.set(None);
        Ok(())
    }
}

/// The noise a position sample is fused with, before adaptation: its
/// reported accuracy, at least [`EstimatorConfig::min_reported_position_sigma_m`],
/// or the configured sigma.
fn position_noise(
    configured_m: f64,
    accuracy_m: Option<Vector2<f64>>,
    c: &EstimatorConfig,
) -> SMatrix<f64, 3, 3> {
    let floor = c.min_reported_position_sigma_m;
    let [h, v] = accuracy_m.map_or([configured_m; 2], |a| [a[0].max(floor), a[1].max(floor)]);
    SMatrix::from_diagonal(&Vector3::new(h * h, h * h, v * v))
}

/// Adds Bar-Shalom's piecewise-constant white noise of the highest
/// derivative in a kinematic chain of 3-blocks starting at `chain[k]`
/// (derivative order k): `Q_ij = sigma_a^2 g_i g_j` on each axis a, with
/// `g_i = dt^(n-i+1) / (n-i+1)!`.
fn add_kinematic_noise<const D: usize>(
    q: &mut SMatrix<f64, D, D>,
    chain: &[usize],
    sigma: [f64; 3],
    dt: f64,
) {
    let n = chain.len() - 1;
    let g = |i: usize| {
        let order = (n - i) as i32;
        dt.powi(order + 1) / (1..=order + 1).map(f64::from).product::<f64>()
    };
    for (i, &bi) in chain.iter().enumerate() {
        for (j, &bj) in chain.iter().enumerate() {
            for a in 0..3 {
                q[(bi + a, bj + a)] += sigma[a] * sigma[a] * g(i) * g(j);
            }
        }
    }
}

/// The deck predictor [`EstimatorConfig::deck`] asks for, at the platform's
/// first height.
fn deck_predictor(
    c: &EstimatorConfig,
    platform_position_m: &Vector3<f64>,
) -> Result<Option<DeckPredictor>, LanderError> {
    c.deck
        .map(|d| DeckPredictor::new(&d, platform_position_m[2]))
        .transpose()
}

/// A level-at-rest vehicle state at the first measured pose.
fn first_vehicle_state(
    position_m: &Vector3<f64>,
    attitude: &Vector4<f64>,
    platform_position_m: &Vector3<f64>,
) -> Result<State, FilterError> {
    let q = quad_model::quat::normalized(attitude).ok_or(FilterError::NonFinite(
        "initial attitude (not a unit quaternion)",
    ))?;
    if !(position_m.iter().chain(platform_position_m.iter())).all(|v| v.is_finite()) {
        return Err(FilterError::NonFinite("initial position"));
    }
    let mut x0 = Quadrotor::hover_state(position_m);
    x0.fixed_rows_mut::<4>(quad_model::QUAT).copy_from(&q);
    Ok(x0)
}

impl EstimatorConfig {
    /// How far in the past the filter runs, s: the larger of
    /// [`Self::measurement_delay_s`] and [`Self::fusion_horizon_s`].
    pub fn horizon_s(&self) -> f64 {
        self.measurement_delay_s.max(self.fusion_horizon_s)
    }

    /// Checks every field; the error names the first that is wrong (as a
    /// path from [`crate::LanderConfig`], `estimator.` first).
    pub fn validate(&self) -> Result<(), LanderError> {
        use crate::config::{POSITIVE, positive, require};
        let c = self;
        require!("estimator.", c.nominal_dt_s, positive, POSITIVE);
        require!("estimator.", c.vehicle_position_sigma_m, positive, POSITIVE);
        require!(
            "estimator.",
            c.vehicle_attitude_sigma_rad,
            positive,
            POSITIVE
        );
        require!(
            "estimator.",
            c.platform_position_sigma_m,
            positive,
            POSITIVE
        );
        require!(
            "estimator.",
            c.min_reported_position_sigma_m,
            positive,
            POSITIVE
        );
        require!(
            "estimator.",
            c.platform_velocity_sigma_mps,
            positive,
            POSITIVE
        );
        require!(
            "estimator.",
            c.initial_velocity_sigma_mps,
            positive,
            POSITIVE
        );
        require!(
            "estimator.",
            c.initial_acceleration_sigma_mps2,
            positive,
            POSITIVE
        );
        require!(
            "estimator.",
            c.initial_disturbance_sigma_mps2,
            positive,
            POSITIVE
        );
        require!(
            "estimator.",
            c.initial_angular_disturbance_sigma_radps2,
            positive,
            POSITIVE
        );
        c.imu.validate()?;
        c.camera.validate()?;
        c.rangefinder.validate()?;
        if let Some(deck) = &c.deck {
            deck.validate()?;
        }
        c.validate_process()
    }

    /// The regime detector's settings, from the platform's noise figures.
    fn regime_settings(&self) -> RegimeSettings {
        RegimeSettings {
            steady_jerk_sigma_mps3: self.platform_steady_jerk_sigma_mps3,
            manoeuvre_jerk_sigma_mps3: self.platform_manoeuvre_sigma,
            switch_rate_hz: self.platform_regime_switch_rate_hz,
            initial_velocity_sigma_mps: self.initial_velocity_sigma_mps,
            initial_acceleration_sigma_mps2: self.initial_acceleration_sigma_mps2,
        }
    }

    /// The process-noise figures and what follows them.
    fn validate_process(&self) -> Result<(), LanderError> {
        use crate::config::{NOT_NEGATIVE, not_negative, require};
        let c = self;
        require!(
            "estimator.",
            c.disturbance_drift_sigma,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.angular_disturbance_drift_sigma,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.vehicle_acceleration_sigma_mps2,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.vehicle_angular_acceleration_sigma_radps2,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.platform_manoeuvre_sigma,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.platform_vertical_manoeuvre_sigma,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.platform_turn_rate_sigma_radps2,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.platform_steady_jerk_sigma_mps3,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.platform_regime_switch_rate_hz,
            crate::config::positive,
            crate::config::POSITIVE
        );
        if c.platform_model == PlatformModel::SteadyOrManoeuvring
            && c.platform_manoeuvre_sigma < c.platform_steady_jerk_sigma_mps3
        {
            return Err(LanderError::InvalidConfig {
                name: "estimator.platform_manoeuvre_sigma",
                reason: "the manoeuvring model must be at least as loose as the steady one \
                         (platform_steady_jerk_sigma_mps3)",
            });
        }
        require!(
            "estimator.",
            c.initial_turn_rate_sigma_radps,
            crate::config::positive,
            crate::config::POSITIVE
        );
        require!(
            "estimator.",
            c.platform_residual_acceleration_sigma_mps2,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.pad_support_radius_m,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.",
            c.measurement_delay_s,
            |d| not_negative(d) && d <= MAX_MEASUREMENT_DELAY_S,
            "must be finite, not negative, and at most MAX_MEASUREMENT_DELAY_S (0.5 s)"
        );
        require!(
            "estimator.",
            c.max_platform_shift_s,
            |d| not_negative(d) && d <= MAX_MEASUREMENT_DELAY_S,
            "must be finite, not negative, and at most MAX_MEASUREMENT_DELAY_S (0.5 s)"
        );
        require!(
            "estimator.",
            c.fusion_horizon_s,
            |d| not_negative(d) && d <= MAX_MEASUREMENT_DELAY_S,
            "must be finite, not negative, and at most MAX_MEASUREMENT_DELAY_S (0.5 s)"
        );
        require!(
            "estimator.",
            c.angular_fault_detection,
            |d: Option<AngularFaultDetection>| d.is_none_or(|d| d.is_valid()),
            "needs a NIS threshold over 3, a weight in (0, 1] and a positive sigma"
        );
        require!(
            "estimator.",
            c.platform_manoeuvre_detection,
            |d: Option<ManoeuvreDetection>| d.is_none_or(|d| d.is_valid()),
            "needs a NIS threshold over 2, a positive memory and sigmas, a hold-off not negative"
        );
        Ok(())
    }
}

//! The lander's configuration: plain data, every threshold named, with
//! documented defaults. [`LanderConfig::validate`] checks all of it, and
//! [`crate::Lander::new`] calls it first.

use mjt::{BoundaryState, Limit, Trajectory, VehicleLimits, Verdict};
use nalgebra::{SMatrix, Vector3};
use nmpc::{Backend, Condensing, LoadShedding};
use quad_model::{QuadParams, Quadrotor};

pub use crate::thrust::ThrustMap;
use crate::{EstimatorConfig, LanderError, paper_state_weight};

/// The lander's NMPC weights: the paper's ([`paper_state_weight`]) with the
/// body-rate weight lowered from 4e3 to 4e2, with which the vehicle
/// redirects its thrust fast enough to follow a turning platform.
pub fn landing_state_weight() -> SMatrix<f64, 12, 12> {
    let mut w = paper_state_weight();
    for i in 9..12 {
        w[(i, i)] = 4e2;
    }
    w
}

/// The NMPC's weight on each input's deviation from its feed-forward
/// (collective thrust in N, torques in N m) when an IMU drives the
/// prediction ([`LanderConfig::with_imu`]): 3, against the paper's 100.
pub const IMU_INPUT_WEIGHT: f64 = 3.0;

/// Everything a [`crate::Lander`] needs.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct LanderConfig {
    /// The vehicle. Default [`QuadParams::paper`].
    pub vehicle: QuadParams,
    /// Controller period, s: the model step of the NMPC and the expected
    /// tick spacing. Default 0.01 (the paper's 100 Hz).
    pub control_period_s: f64,
    /// NMPC horizon in stages. Default 80 (the paper's).
    pub horizon: usize,
    /// NMPC QP backend. Default [`Backend::Riccati`].
    pub backend: Backend,
    /// Condensing for the Clarabel backend. Default [`Condensing::Partial`]`(4)`.
    pub condensing: Condensing,
    /// NMPC QP time limit, s: a QP still running then is abandoned and the
    /// tick falls back to the controller's LQR. Default 0.008 (inside the
    /// 10 ms period).
    pub solver_time_limit_s: f64,
    /// NMPC time limit of a whole tick (linearisation and every SQP
    /// iteration), s. Default 0.008.
    pub tick_time_limit_s: f64,
    /// Shorter NMPC horizons while ticks run late, longer again when they
    /// do not. With the defaults a tick may take half the smaller time
    /// limit (4 ms): N = 80 takes 0.6 ms on this project's 2-core machine
    /// when quiet and 1.3 ms when loaded, and halving down to 20 stages
    /// keeps a computer about ten times slower than that inside it. Default
    /// [`LoadShedding::default`].
    pub load_shedding: LoadShedding,
    /// NMPC stage weight on the error state `[dp, dtheta, dv, dw]`.
    /// Default [`landing_state_weight`].
    pub state_weight: SMatrix<f64, 12, 12>,
    /// NMPC terminal weight. Default [`landing_state_weight`].
    pub terminal_weight: SMatrix<f64, 12, 12>,
    /// NMPC weight on the input's deviation from its reference (hover, or
    /// the descent's feed-forward). Default `100 I` (the paper's Q_u).
    pub input_weight: SMatrix<f64, 4, 4>,
    /// The joint estimator.
    pub estimator: EstimatorConfig,
    /// Time from the first measurements before the controller acts, s: a
    /// filter started from one noisy sample moves by centimetres over its
    /// first ticks, and a controller chasing that would jerk the vehicle.
    /// Default 0.3.
    pub settle_s: f64,
    /// Bandwidth of the attitude hold while settling, rad/s: a PD on the
    /// estimated attitude and rates that levels the vehicle. Default 10
    /// (about 0.2 s to level; an offset centre of mass of 2 cm tilts the
    /// paper's vehicle by under 10 degrees meanwhile).
    pub settle_attitude_bandwidth_radps: f64,
    /// Approach and tracking.
    pub approach: ApproachConfig,
    /// The fixed-time descent.
    pub descent: DescentConfig,
    /// When the motors stop.
    pub touchdown: TouchdownConfig,
    /// Aborts and go-arounds.
    pub abort: AbortConfig,
    /// Collective thrust to the normalised [0, 1] throttle of PX4's offboard
    /// interface. Default: linear up to the vehicle's largest collective thrust.
    pub thrust_map: ThrustMap,
    /// The autopilot's body-rate loop that the command's rate setpoint
    /// feeds. Default [`RateLoopModel::default`].
    pub rate_loop: RateLoopModel,
    /// The ground or the sea under the flight, if the user knows its
    /// height: no reference takes the skids under it (a descent's no deeper
    /// than it presses into a pad), whatever the platform estimate says.
    /// Default none.
    pub floor: Option<FloorConfig>,
}

/// The surface under the whole flight (the ground beside a rover, the sea
/// beside a ship), as a hard floor under every reference: a platform
/// estimate that sinks (coarse fixes, a lost camera) must not lead the
/// vehicle into it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct FloorConfig {
    /// Its height, ENU z, m. Default 0 (a local frame with its origin on
    /// the ground).
    pub height_m: f64,
    /// The skids' least clearance over it away from the pad (approach,
    /// tracking, holds), m. A descent, and a climb from low, may press
    /// under it by [`DescentConfig::max_press_m`], as into a pad on the
    /// floor. Default 0.5.
    pub clearance_m: f64,
    /// On the way down to the pad (and the climbs from low) the floor lies
    /// lower by this many standard deviations of the vehicle's estimated
    /// height. The floor is known where the fixes place it: over a pad the
    /// rangefinder sees, a vehicle whose coarse fixes put it lower than it
    /// is would otherwise be held on it short of the pad, however well the
    /// range to the pad is known. Default 3; fixes of centimetres move it
    /// by centimetres.
    pub descent_sigmas: f64,
}

impl Default for FloorConfig {
    fn default() -> Self {
        Self {
            height_m: 0.0,
            clearance_m: 0.5,
            descent_sigmas: 3.0,
        }
    }
}

/// How the vehicle's body rates follow the rate setpoint the lander sends
/// (an autopilot's rate loop, PX4's `MC_*RATE_*`): the setpoint leads the
/// planned rates by the loop's lag. Rotor thrusts and torques in the
/// command do not use it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct RateLoopModel {
    /// Time constant with which the body rates follow their setpoint, s:
    /// `1 / Kp` for a rate loop with proportional gain `Kp` in rad/s^2 per
    /// rad/s. Default 0.04 (PX4's default gains on an X500-class vehicle).
    pub time_constant_s: f64,
}

impl Default for RateLoopModel {
    fn default() -> Self {
        Self {
            time_constant_s: 0.04,
        }
    }
}

impl Default for LanderConfig {
    fn default() -> Self {
        let vehicle = QuadParams::paper();
        Self {
            thrust_map: ThrustMap::linear(4.0 * vehicle.rotor_thrust_max_n),
            vehicle,
            control_period_s: 0.01,
            horizon: 80,
            backend: Backend::Riccati,
            condensing: Condensing::Partial(4),
            solver_time_limit_s: 0.008,
            tick_time_limit_s: 0.008,
            load_shedding: LoadShedding::default(),
            state_weight: landing_state_weight(),
            terminal_weight: landing_state_weight(),
            input_weight: SMatrix::identity() * 100.0,
            estimator: EstimatorConfig::default(),
            settle_s: 0.3,
            settle_attitude_bandwidth_radps: 10.0,
            approach: ApproachConfig::default(),
            descent: DescentConfig::default(),
            touchdown: TouchdownConfig::default(),
            abort: AbortConfig::default(),
            rate_loop: RateLoopModel::default(),
            floor: None,
        }
    }
}

impl LanderConfig {
    /// The configuration this crate recommends beyond the paper's: the
    /// constant-acceleration platform model (jerk sigma 2 m/s^3), which
    /// follows turning platforms, and estimation of an unmodelled vehicle
    /// acceleration, linear and angular, which the NMPC then cancels
    /// (steady wind, drag, a rotor that lost thrust).
    ///
    /// With the default (the paper's constant-velocity filter) the vehicle
    /// trails a 0.8 m/s, 2 m circle by about 0.25 m and never settles to
    /// descend, and a 2 m/s wind on an airframe with drag leaves an offset
    /// that keeps the dwell from completing; this configuration lands in
    /// both (`landing/sim/tests/landing_sim.rs`). With the disturbance
    /// estimated, the thrust while contact is presumed is capped under
    /// hover ([`TouchdownConfig::confirm_thrust_ratio`] 0.9), so that a
    /// vehicle the estimate puts a few centimetres too low sinks onto the
    /// pad before its motors stop.
    pub fn robust() -> Self {
        let mut c = Self::default();
        c.estimator.platform_model = crate::estimator::PlatformModel::ConstantAcceleration;
        c.estimator.platform_manoeuvre_sigma = 2.0;
        c.estimator.estimate_disturbance = true;
        c.touchdown.confirm_thrust_ratio = 0.9;
        c
    }

    /// [`Self::robust`] for a pad on a ship's deck that heaves: the deck's
    /// height, vertical speed and acceleration from a
    /// [`crate::estimator::DeckPredictor`] (now and over the horizon); the
    /// joint filter's vertical platform model loose enough (white jerk 4
    /// m/s^3) to follow the heave, where robust's would lag it and read the
    /// lag as sensor noise (1 m/s^3 landed 85 of 100 deck trials where 4
    /// landed 91); the touchdown time chosen over 3 s of
    /// candidates for the quietest feasible moment. Away from the pad the
    /// vehicle waits over the heave's highest point
    /// ([`ApproachConfig::deck_top_sigmas`]).
    pub fn ship() -> Self {
        let mut c = Self::robust();
        c.estimator.deck = Some(crate::estimator::DeckPredictorConfig::default());
        c.estimator.platform_vertical_manoeuvre_sigma = 4.0;
        c.descent.touchdown_search_s = 3.0;
        c
    }

    /// Checks every field; the error names the first that is wrong. What
    /// [`crate::Lander::new`] calls first, for a middleware that loads a
    /// configuration file to call before it builds a lander.
    ///
    /// Beyond the fields' ranges it refuses a vehicle and configuration that
    /// cannot land together ([`LanderError::CannotLand`]): rotors that cannot
    /// hold the vehicle's weight (or whose idle thrust lifts it), and a
    /// descent that, even straight down onto a pad at rest, asks for more
    /// than [`Self::descent_limits`] allow. A lander built from such a
    /// configuration would track the platform and never descend.
    pub fn validate(&self) -> Result<(), LanderError> {
        validate(self)?;
        self.thrust_map.validate()?;
        validate_vehicle(self)
    }

    /// What a descent may ask of the vehicle (`mjt`'s feasibility check):
    /// collective thrust from hover towards each end of the rotors' range
    /// by [`DescentConfig::thrust_margin`] of the way, the descent's tilt and
    /// body-rate limits, and the torque authority at hover.
    pub fn descent_limits(&self) -> Result<VehicleLimits, LanderError> {
        let quad = Quadrotor::new(self.vehicle.clone())?;
        Ok(descent_limits(&quad, &self.descent))
    }

    /// The default configuration for another vehicle (its thrust map too).
    pub fn for_vehicle(vehicle: QuadParams) -> Self {
        Self::default().with_vehicle(vehicle)
    }

    /// This configuration for another vehicle: the vehicle and the thrust
    /// map derived from it (linear to its largest collective thrust); the
    /// rest is relative to the vehicle already (the descent's thrust band,
    /// the rate setpoint). From 0.5 to 2.3 kg and thrust-to-weight 1.5 to
    /// 12, `LanderConfig::robust().with_vehicle(v)` lands through a rate
    /// loop (`landing-sim`'s `lands_vehicles_of_any_thrust_to_weight`).
    ///
    /// ```
    /// use landing::LanderConfig;
    /// use quad_model::QuadParams;
    /// let c = LanderConfig::robust().with_vehicle(QuadParams::hummingbird());
    /// assert_eq!(c.thrust_map.max_thrust_n, 4.0 * QuadParams::hummingbird().rotor_thrust_max_n);
    /// c.validate()?;
    /// # Ok::<(), landing::LanderError>(())
    /// ```
    pub fn with_vehicle(self, vehicle: QuadParams) -> Self {
        Self {
            thrust_map: ThrustMap::linear(4.0 * vehicle.rotor_thrust_max_n),
            vehicle,
            ..self
        }
    }

    /// This configuration with `imu` driving the estimator's prediction
    /// ([`crate::estimator::Prediction::Imu`]), and the NMPC's input weight
    /// lowered to [`IMU_INPUT_WEIGHT`] from the paper's 100.
    ///
    /// The input's feed-forward comes from a model the vehicle differs from
    /// (its mass, inertia, thrust curve, rate loop). At 100 a tenth of a
    /// newton of correction costs as much as a centimetre of position
    /// error: the vehicle flies centimetres off its reference, brakes late
    /// or early at the descent's end and meets the pad a tenth of a second
    /// off its time. An IMU's prediction gives a state estimate smooth
    /// enough to track stiffly; on position fixes alone the stiffer NMPC
    /// follows their noise, and a vehicle with faults lands less often
    /// (`CHANGELOG.md`), so the weight stays the paper's without an IMU.
    ///
    /// ```
    /// use landing::LanderConfig;
    /// use landing::config::IMU_INPUT_WEIGHT;
    /// use landing::estimator::{ImuConfig, Prediction};
    /// let c = LanderConfig::robust().with_imu(ImuConfig::default());
    /// assert_eq!(c.estimator.prediction, Prediction::Imu);
    /// assert_eq!(c.input_weight[(0, 0)], IMU_INPUT_WEIGHT);
    /// c.validate()?;
    /// # Ok::<(), landing::LanderError>(())
    /// ```
    pub fn with_imu(mut self, imu: crate::estimator::ImuConfig) -> Self {
        self.estimator.prediction = crate::estimator::Prediction::Imu;
        self.estimator.imu = imu;
        self.input_weight = SMatrix::identity() * IMU_INPUT_WEIGHT;
        self
    }
}

/// Approach (fly to the tracking point) and track (hold it while the platform moves).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct ApproachConfig {
    /// Height of the tracking point above the pad surface, m. Default 1.0
    /// (the paper gives none).
    pub tracking_height_m: f64,
    /// Speed relative to the platform at which the approach reference
    /// closes in on the tracking point, m/s. Default 1.0: a large position
    /// step handed straight to the NMPC would tilt the vehicle hard.
    pub approach_speed_mps: f64,
    /// Acceleration with which the approach reference speeds up and brakes
    /// onto the tracking point, m/s^2. Default 0.5.
    pub approach_acceleration_mps2: f64,
    /// Largest rate of change of the approach reference's velocity, m/s^2.
    /// Default 3 (about 17 degrees of tilt). The reference starts from the
    /// vehicle's own velocity and turns towards its closing velocity no
    /// faster from one tick to the next; along the horizon it carries the
    /// platform's predicted change of velocity besides. A platform estimate
    /// whose velocity jumps (a camera's first sighting after coarse fixes)
    /// or a vehicle that meets a moving platform from rest is not handed to
    /// the NMPC as a step; a platform that accelerates spends part of this
    /// on being followed.
    pub max_relative_acceleration_mps2: f64,
    /// Distance to the tracking point below which approach becomes track, m. Default 0.2.
    pub capture_radius_m: f64,
    /// Position error to the tracking point under which the dwell clock
    /// runs, m. Default 0.15.
    pub dwell_position_tolerance_m: f64,
    /// Velocity error to the platform under which the dwell clock runs, m/s.
    /// Default 0.2.
    pub dwell_velocity_tolerance_mps: f64,
    /// How long both errors must stay inside before the descent starts, s. Default 1.5.
    pub dwell_s: f64,
    /// Time constant of the low-pass the dwell test applies to both errors, s.
    /// Default 0.5 (0 filters nothing).
    pub dwell_smoothing_s: f64,
    /// Duration of the climb from the pad to the tracking point after
    /// [`crate::Lander::take_off`], s. Default 1.5 (a rest-to-rest quintic
    /// over about 0.9 m peaks at 2.3 m/s^2: a clear lift-off).
    pub take_off_duration_s: f64,
    /// Deceleration at which a climb that starts sinking towards the pad (a
    /// go-around or hold low in the descent) first brakes to rest, m/s^2.
    /// Default 5: from the descent's 1.2 m/s it stops in 0.15 m, where the
    /// feedback alone, held back by the input weight, stops too late.
    pub climb_brake_mps2: f64,
    /// Over a heaving deck ([`crate::estimator::EstimatorConfig::deck`])
    /// the tracking height, and every height of the phases away from the
    /// pad, is measured from the heave's highest point
    /// ([`crate::estimator::Heave::top_m`]) plus this many standard
    /// deviations of the deck's estimated height: the vehicle waits
    /// steady, and no swell comes up into it. Default 2.
    pub deck_top_sigmas: f64,
    /// A downward camera that must find the pad before the descent: the
    /// tracking point rises until the camera's view covers where the pad
    /// may be, and the descent waits for the camera to narrow that down.
    /// Default none (the tracking height alone). Not yet recommended: in
    /// the simulator's vision suite it lands the fast circles that never
    /// saw the pad, but puts as many down beside it, the camera lost in
    /// the last decimetres over a turning platform (`CHANGELOG.md`).
    pub camera_search: Option<CameraSearch>,
}

/// The search for the pad with a downward camera, as PX4's precision
/// landing climbs to a search height while its target is not in sight.
/// Where the pad is known to no better than the camera's footprint at the
/// tracking height (coarse fixes, before the camera's first sighting), the
/// tracking point rises until the footprint, `h tan(half_fov)` across at
/// height `h`, covers [`Self::sigmas`] standard deviations of the pad's
/// horizontal position relative to the vehicle, up to
/// [`Self::max_height_m`]; it comes back down as the sightings narrow the
/// estimate. No descent starts while the footprint at the tracking height
/// would not cover them.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct CameraSearch {
    /// Half the camera's narrower field of view, rad. Default 35 degrees.
    pub half_fov_rad: f64,
    /// Standard deviations of the relative horizontal position the
    /// footprint covers. Default 2.
    pub sigmas: f64,
    /// Highest the tracking point rises above the pad, m: within the
    /// fiducial's detection range. Default 3.
    pub max_height_m: f64,
    /// Fastest the raised height changes, m/s. Default 0.5: the track
    /// reference rises and sinks smoothly with the estimate's uncertainty,
    /// which a camera's first sighting drops at once.
    pub height_rate_mps: f64,
}

impl Default for CameraSearch {
    fn default() -> Self {
        Self {
            half_fov_rad: 35f64.to_radians(),
            sigmas: 2.0,
            max_height_m: 3.0,
            height_rate_mps: 0.5,
        }
    }
}

impl CameraSearch {
    /// The height above the pad at which the footprint covers a horizontal
    /// relative uncertainty of `sigma_m`, m.
    pub fn covering_height_m(&self, sigma_m: f64) -> f64 {
        self.sigmas * sigma_m / self.half_fov_rad.tan()
    }

    /// Checks every field; `tracking_height_m` is the approach's.
    pub fn validate(&self, tracking_height_m: f64) -> Result<(), LanderError> {
        let c = self;
        require!("approach.camera_search.", c.sigmas, positive, POSITIVE);
        require!(
            "approach.camera_search.",
            c.height_rate_mps,
            positive,
            POSITIVE
        );
        require!(
            "approach.camera_search.",
            c.half_fov_rad,
            |a: f64| a > 0.0 && a < std::f64::consts::FRAC_PI_2,
            "must lie strictly between 0 and pi/2"
        );
        require!(
            "approach.camera_search.",
            c.max_height_m,
            |h: f64| h.is_finite() && h >= tracking_height_m,
            "must be finite and at least the tracking height"
        );
        Ok(())
    }
}

impl Default for ApproachConfig {
    fn default() -> Self {
        Self {
            tracking_height_m: 1.0,
            approach_speed_mps: 1.0,
            approach_acceleration_mps2: 0.5,
            max_relative_acceleration_mps2: 3.0,
            capture_radius_m: 0.2,
            dwell_position_tolerance_m: 0.15,
            dwell_velocity_tolerance_mps: 0.2,
            dwell_s: 1.5,
            dwell_smoothing_s: 0.5,
            take_off_duration_s: 1.5,
            climb_brake_mps2: 5.0,
            deck_top_sigmas: 2.0,
            camera_search: None,
        }
    }
}

/// The fixed-time minimum-jerk descent.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct DescentConfig {
    /// Descent duration T_f from its start to the prescribed touchdown, s.
    /// Default 1.5 (the paper's).
    pub duration_s: f64,
    /// Height of the vehicle's reference point (its centre of mass) above
    /// its skids, m: the MJT ends this high above the pad. Default 0.1.
    pub gear_height_m: f64,
    /// Vertical speed towards the pad the MJT ends with, m/s (>= 0). A small
    /// sink rate makes contact happen at the prescribed time instead of the
    /// vehicle hovering a hair above a pad whose height is only estimated.
    /// Default 0.2.
    pub sink_rate_mps: f64,
    /// Past the prescribed touchdown the reference keeps sinking into the
    /// pad until contact is confirmed, but no deeper than this, m. Default
    /// 0.15: deeper than the pad's and the vehicle's estimated heights are
    /// uncertain by, so that contact happens.
    pub max_press_m: f64,
    /// The flare: the minimum-jerk descent ends this high above the pad, m,
    /// and a constant sink at [`Self::sink_rate_mps`] meets the pad at the
    /// prescribed time, so that a pad estimated a little high is met at the
    /// sink rate rather than the quintic's braking. At most half the
    /// descent's duration. Default 0.05 (the paper's descent has none: 0).
    pub flare_height_m: f64,
    /// The flare is at least this many standard deviations of the
    /// estimated relative height deep (chosen as the descent starts, at
    /// most half the descent's duration long): a vehicle whose height over
    /// the pad is known to 3 cm, from position fixes alone, then meets the
    /// pad in the flare's constant sink, not in the quintic's braking a
    /// few centimetres above it, at twice or three times the sink rate.
    /// Default 3; 0 keeps the flare at [`Self::flare_height_m`].
    pub flare_sigmas: f64,
    /// How much faster than [`Self::sink_rate_mps`] the flare may sink to
    /// make up a lag, m/s: a vehicle that comes out of the quintic above it
    /// (a braking overshoot, a gust) sinks from its own height at most this
    /// much faster, and meets the pad later than prescribed rather than at
    /// whatever speed closes the gap. Default 0: the contact speed comes
    /// before the contact time (0.1 put a vehicle whose vertical estimate
    /// lagged its braking on the pad at 0.52 m/s instead of 0.44).
    pub flare_catch_up_mps: f64,
    /// Largest tilt the descent may ask for, rad (feasibility check). Default 30 deg.
    pub tilt_max_rad: f64,
    /// Largest roll/pitch rate the descent may ask for, rad/s. Default 3.
    pub body_rate_max_radps: f64,
    /// How far from hover towards each end of the collective thrust range
    /// the descent may go, as a fraction of the way (the rest is left to
    /// the feedback), in (0, 1]. Default 0.8.
    pub thrust_margin: f64,
    /// Remaining time under which the MJT is no longer replanned, s. Default 0.05.
    pub freeze_time_s: f64,
    /// A replan that fails the feasibility check is not taken and the last
    /// feasible plan is held; the descent is abandoned once that plan ends
    /// farther than this from the platform's predicted touchdown point, m.
    /// Default 0.08.
    pub max_endpoint_drift_m: f64,
    /// The touchdown time is chosen among candidates from
    /// [`Self::duration_s`] on (over a heaving deck lengthened in proportion
    /// to the extra way down from over its top) to this much later, s,
    /// every [`Self::touchdown_search_step_s`]: the feasible one where the
    /// platform's predicted vertical motion is quietest (over a heaving
    /// deck, near a crest; given the deck's attitude, where it is also
    /// near level, [`Self::quiescence_tilt_weight_mps`]). Default 0: the
    /// paper's fixed duration.
    pub touchdown_search_s: f64,
    /// Spacing of the candidate touchdown times, s. Default 0.25.
    pub touchdown_search_step_s: f64,
    /// Over a heaving deck the plan's height rides the deck's estimate
    /// (carried with its corrections, as the horizontal always is) within
    /// this long of the plan's end, and is flown as planned from twice as
    /// long before, in proportion between, s: high above the deck the
    /// vehicle need not follow the swell's every correction, near it a
    /// late correction replanned in height alone would ask for more thrust
    /// than there is. Default 0.3: carried longer, the vehicle follows the
    /// estimate's swings, and its lag behind them sets the contact speed
    /// (on the deck campaign 1 s was worse with and without the ship's
    /// INS, 0.15 s on positions alone; `CHANGELOG.md`).
    pub heave_ride_s: f64,
    /// Weight of the platform's upward acceleration at touchdown against
    /// its vertical speed in that choice, s: a deck decelerating upward
    /// (in a trough) is about to come up into the skids, one at a crest
    /// falls away under them. Default 0.3.
    pub quiescence_acceleration_weight_s: f64,
    /// Weight of the deck's predicted tilt at touchdown in that choice, m/s
    /// per rad, where its attitude is reported
    /// ([`crate::LanderInput::platform_attitude`]): a tilted deck meets one
    /// skid first and takes the vehicle's drift into its normal speed.
    /// Default 2: five degrees weigh as 0.17 m/s of vertical speed.
    pub quiescence_tilt_weight_mps: f64,
}

impl DescentConfig {
    /// How long the flare takes, s: its height over the sink rate (zero
    /// without a flare; infinite with a flare but no sink, which validation
    /// refuses).
    pub fn flare_time_s(&self) -> f64 {
        self.flare_time_for_s(self.flare_height_m)
    }

    /// How long a flare of `height_m` takes, s (as [`Self::flare_time_s`]).
    pub fn flare_time_for_s(&self, height_m: f64) -> f64 {
        if height_m == 0.0 {
            0.0
        } else {
            height_m / self.sink_rate_mps
        }
    }

    /// The flare's height for a relative height known to `sigma_m`:
    /// [`Self::flare_height_m`], deepened to [`Self::flare_sigmas`] times
    /// the sigma, but no longer than half the descent's duration, m.
    pub fn flare_height_for_m(&self, sigma_m: f64) -> f64 {
        let wanted = self.flare_sigmas * sigma_m;
        // A sigma that is not a number keeps the configured flare.
        if wanted.is_nan() || wanted <= self.flare_height_m || self.sink_rate_mps <= 0.0 {
            return self.flare_height_m;
        }
        wanted
            .min(0.5 * self.duration_s * self.sink_rate_mps)
            .max(self.flare_height_m)
    }
}

impl Default for DescentConfig {
    fn default() -> Self {
        Self {
            duration_s: 1.5,
            gear_height_m: 0.1,
            sink_rate_mps: 0.2,
            max_press_m: 0.15,
            flare_height_m: 0.05,
            flare_sigmas: 3.0,
            flare_catch_up_mps: 0.0,
            tilt_max_rad: 30f64.to_radians(),
            body_rate_max_radps: 3.0,
            thrust_margin: 0.8,
            freeze_time_s: 0.05,
            max_endpoint_drift_m: 0.08,
            touchdown_search_s: 0.0,
            touchdown_search_step_s: 0.25,
            heave_ride_s: 0.3,
            quiescence_acceleration_weight_s: 0.3,
            quiescence_tilt_weight_mps: 2.0,
        }
    }
}

/// When the vehicle counts as down and its motors stop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct TouchdownConfig {
    /// Estimated skid clearance above the pad at or under which contact is
    /// presumed, m. Default 0. The motors stop only once it has been
    /// presumed for [`Self::confirm_s`].
    pub clearance_m: f64,
    /// ... plus this many standard deviations of the estimated height over
    /// the pad. Default 1: a vehicle standing on the pad is estimated on it
    /// only to within that uncertainty, and the pad's support
    /// ([`crate::estimator::PadSupport`]), which stops a sinking estimate
    /// but not a rising one, holds it about that much above the pad.
    pub clearance_sigmas: f64,
    /// How long contact must stay presumed before the motors stop, s.
    /// Default 0.4: a vehicle still sinking at the sink rate covers 8 cm in
    /// that time, more than the estimated clearance is uncertain by, and is on
    /// the pad before its motors stop.
    pub confirm_s: f64,
    /// How far the estimated clearance may rise back over
    /// [`Self::clearance_m`] without ending the presumed contact, m.
    /// Default 0.03 (the estimate's jitter on the pad).
    pub confirm_hysteresis_m: f64,
    /// Cap on the thrust while contact is presumed, as a fraction of the
    /// hover thrust against the estimated disturbance, in (0, 1]. Default 1.0:
    /// a vehicle that is down is not lifted off again. Under 1 a vehicle that
    /// the estimate puts a few centimetres low sinks onto the pad before its
    /// motors stop; that needs the pad's push explained by
    /// [`crate::estimator::EstimatorConfig::estimate_disturbance`].
    /// [`LanderConfig::robust`] uses 0.9.
    pub confirm_thrust_ratio: f64,
    /// Largest ratio of an adapted position-noise estimate (vehicle or
    /// platform sensor, any axis) to its configured sigma, or to the
    /// accuracy its samples report, under which a
    /// descent may start, goes on ([`crate::AbortReason::NoisyMeasurements`]
    /// above it) and contact may be presumed: a noise burst outruns the
    /// adaptation, and meanwhile the filter follows the noise. Default 1.5.
    /// Configure each sensor's sigma at least at its real noise; a receiver
    /// whose reports are more optimistic than this ratio holds descents
    /// off unless their noise is below [`Self::min_noisy_sigma_m`]: scale
    /// its reports up, or leave them out.
    pub max_noise_ratio: f64,
    /// Adapted position noise, m (largest axis), under which no sensor is
    /// judged noisy whatever its ratio ([`Self::max_noise_ratio`]). Default
    /// 0.05, a quarter of [`Self::horizontal_tolerance_m`]: noise that
    /// small cannot lead the estimate off the pad, and an RTK fix reported
    /// at 1 cm that delivers 2 must not hold descents off.
    pub min_noisy_sigma_m: f64,
    /// Largest horizontal distance from the pad centre for touchdown, m.
    /// Default 0.2 (inside the 0.5 m x 0.5 m pad with margin).
    pub horizontal_tolerance_m: f64,
    /// Largest speed relative to the platform for touchdown, m/s. Default 0.5.
    pub relative_speed_tolerance_mps: f64,
    /// Time with the motors off before the phase becomes landed, s. Default 0.5.
    pub settle_s: f64,
}

impl Default for TouchdownConfig {
    fn default() -> Self {
        Self {
            clearance_m: 0.0,
            clearance_sigmas: 1.0,
            confirm_s: 0.4,
            confirm_hysteresis_m: 0.03,
            confirm_thrust_ratio: 1.0,
            max_noise_ratio: 1.5,
            min_noisy_sigma_m: 0.05,
            horizontal_tolerance_m: 0.2,
            relative_speed_tolerance_mps: 0.5,
            settle_s: 0.5,
        }
    }
}

/// Abort and go-around conditions.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct AbortConfig {
    /// No platform measurement (its position or velocity, or the camera's
    /// sighting of the pad) for this long counts as platform lost, s.
    /// Default 0.5; a slower platform link needs about two of its sample
    /// intervals.
    pub platform_timeout_s: f64,
    /// No vehicle position for this long counts as vehicle lost, s. Default 0.5.
    pub vehicle_timeout_s: f64,
    /// Distance from the descent reference beyond which the descent is abandoned, m. Default 0.3.
    pub descent_tracking_error_m: f64,
    /// Consecutive NMPC ticks without a fresh solution (the controller's
    /// LQR flew them) that abandon a descent. Default 5.
    pub max_nmpc_failures: u32,
    /// Time over which the share of NMPC ticks that fell back is averaged,
    /// s (an exponential average). Default 1.0.
    pub controller_failure_window_s: f64,
    /// Largest share of fallen-back ticks over that window with which a
    /// descent may start: a controller that keeps missing its deadline does
    /// not begin a landing, one preempted now and then does. Default 0.05.
    pub max_controller_failure_share: f64,
    /// Shortest NMPC horizon a descent may start with, stages (see
    /// [`crate::LanderConfig::load_shedding`]), capped at the horizon.
    /// Default 20.
    pub min_descent_horizon: usize,
    /// Tilt beyond which a descent is abandoned, rad. Default 40 deg.
    pub tilt_max_rad: f64,
    /// Time past the prescribed touchdown without touchdown that abandons
    /// the descent, s (a presumed contact adds
    /// [`TouchdownConfig::confirm_s`], and a vehicle above its flare when
    /// the flare begins the time the flare's floor takes to bring it down
    /// from there at [`DescentConfig::sink_rate_mps`] plus
    /// [`DescentConfig::flare_catch_up_mps`]). Default 1.0: a vehicle that
    /// trails the final sink by a few centimetres is still sinking onto the
    /// pad.
    pub touchdown_grace_s: f64,
    /// Change of the estimated unmodelled angular acceleration since the
    /// descent began beyond which it is abandoned, rad/s^2: a rotor losing
    /// thrust, which the descent was not planned for; a go-around learns it
    /// and descends again. Default 2.0 (a fifth of one rotor's thrust is
    /// 7-10 rad/s^2 on the paper's vehicle, the estimate's jitter under 0.5).
    /// Only with [`crate::estimator::EstimatorConfig::estimate_disturbance`].
    /// The dwell before a descent restarts on the same change since it
    /// began.
    pub max_angular_disturbance_change_radps2: f64,
    /// ... plus this fraction of the angular disturbance the descent (or
    /// dwell) began with: the larger a torque, the more its estimate
    /// wanders (under an IMU's reading, on a vehicle whose rotors the
    /// lander drives, by a few rad/s^2 at 10). Default 0.5.
    pub angular_disturbance_change_ratio: f64,
    /// ... checked only while the estimated skid clearance is above this, m.
    /// Default 0.1: the pad's push on the skids is a torque too.
    pub disturbance_check_clearance_m: f64,
    /// Estimated skid clearance above which a noise burst
    /// ([`TouchdownConfig::max_noise_ratio`]) sends a descent around, m.
    /// Default 0.1: below, the vehicle may be on the pad, and the touchdown
    /// waits instead (no contact is presumed under the noise), bounded by
    /// [`Self::touchdown_grace_s`].
    pub noise_check_clearance_m: f64,
    /// Estimated skid clearance under which a descending vehicle further
    /// than [`Self::lateral_gate_m`] from the pad's centre goes around, m.
    /// Default 0.3 (high enough to go around before the pad's edge).
    pub lateral_gate_clearance_m: f64,
    /// ... the distance, m. Default 0.25: the edge of the 0.5 m pad, past
    /// the 0.2 m the touchdown accepts.
    pub lateral_gate_m: f64,
    /// Under the same clearance, a vehicle more than this below its descent
    /// plan has the plan restarted from its own height and vertical speed
    /// (and brakes harder), m. Default 0.06.
    pub max_sink_ahead_m: f64,
    /// Go-arounds allowed before the lander gives up and holds, default 3.
    pub max_go_arounds: u32,
    /// Horizontal deceleration with which a hold brakes from the vehicle's
    /// velocity to its hold point, m/s^2. Default 1 (about 6 degrees of
    /// tilt, where stopping at once would tilt hard).
    pub hold_deceleration_mps2: f64,
}

impl Default for AbortConfig {
    fn default() -> Self {
        Self {
            platform_timeout_s: 0.5,
            vehicle_timeout_s: 0.5,
            descent_tracking_error_m: 0.3,
            max_nmpc_failures: 5,
            controller_failure_window_s: 1.0,
            max_controller_failure_share: 0.05,
            min_descent_horizon: 20,
            tilt_max_rad: 40f64.to_radians(),
            touchdown_grace_s: 1.0,
            max_angular_disturbance_change_radps2: 2.0,
            disturbance_check_clearance_m: 0.1,
            angular_disturbance_change_ratio: 0.5,
            noise_check_clearance_m: 0.1,
            lateral_gate_clearance_m: 0.3,
            lateral_gate_m: 0.25,
            max_sink_ahead_m: 0.06,
            max_go_arounds: 3,
            hold_deceleration_mps2: 1.0,
        }
    }
}

/// Returns [`LanderError::InvalidConfig`] naming the field, its path from
/// the configuration's root as written in the code, unless `test(field)`.
macro_rules! require {
    ($prefix:literal, $c:ident . $($field:ident).+, $test:expr, $reason:expr) => {
        if !$test($c.$($field).+) {
            return Err(LanderError::InvalidConfig {
                name: concat!($prefix, stringify!($($field).+)),
                reason: $reason,
            });
        }
    };
}
pub(crate) use require;

/// Most candidate touchdown times a descent's start checks
/// ([`DescentConfig::touchdown_search_s`]).
pub const MAX_TOUCHDOWN_CANDIDATES: usize = 32;

pub(crate) const POSITIVE: &str = "must be positive and finite";
pub(crate) const NOT_NEGATIVE: &str = "must be finite and not negative";

pub(crate) fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

pub(crate) fn not_negative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

/// The band is centred on hover, not on mid-range: a vehicle with a
/// thrust-to-weight ratio of 10 hovers near its rotors' idle thrust, and a
/// band around mid-range would put its floor above hover.
pub(crate) fn descent_limits(quad: &Quadrotor, descent: &DescentConfig) -> VehicleLimits {
    let (f_lo, f_hi) = quad.allocation().collective_thrust_range_n();
    let margin = descent.thrust_margin;
    let hover = quad.hover_thrust_n();
    let p = quad.params();
    VehicleLimits {
        mass_kg: p.mass_kg,
        gravity_mps2: p.gravity_mps2,
        thrust_min_n: (hover - margin * (hover - f_lo)).max(0.0),
        thrust_max_n: hover + margin * (f_hi - hover),
        tilt_max_rad: descent.tilt_max_rad,
        body_rate_max_radps: descent.body_rate_max_radps,
        torque_max_nm: Vector3::from_fn(|j, _| quad.allocation().torque_authority_nm(hover, j)),
        torque_model: None,
    }
}

/// Hover inside the rotors' range, and the nominal descent inside the
/// descent's limits.
fn validate_vehicle(c: &LanderConfig) -> Result<(), LanderError> {
    let quad = Quadrotor::new(c.vehicle.clone())?;
    let (f_lo, f_hi) = quad.allocation().collective_thrust_range_n();
    let hover = quad.hover_thrust_n();
    let fix = "check vehicle.mass_kg, gravity_mps2 and the rotor thrust limits";
    if hover >= f_hi {
        let reason = "the rotors cannot hold the vehicle's weight (N)";
        return Err(cannot_land(reason, hover, f_hi, fix));
    }
    if hover <= f_lo {
        let reason = "the rotors' idle thrust lifts the vehicle (N)";
        return Err(cannot_land(reason, hover, f_lo, fix));
    }
    validate_nominal_descent(c, &descent_limits(&quad, &c.descent))
}

/// The least any descent asks: from rest at the tracking height straight
/// down onto a pad at rest, flare and sink included.
fn validate_nominal_descent(c: &LanderConfig, limits: &VehicleLimits) -> Result<(), LanderError> {
    let d = &c.descent;
    let up = Vector3::z();
    let start = BoundaryState::new(
        up * (d.gear_height_m + c.approach.tracking_height_m),
        Vector3::zeros(),
    );
    let end = BoundaryState::new(
        up * (d.gear_height_m + d.flare_height_m),
        -up * d.sink_rate_mps,
    );
    let feasibility = Trajectory::new(&start, &end, d.duration_s - d.flare_time_s())
        .and_then(|t| mjt::check(&t, limits, None))
        .map_err(|_| LanderError::InvalidConfig {
            name: "descent",
            reason: "the nominal descent could not be planned",
        })?;
    let Verdict::Infeasible(v) = feasibility.verdict else {
        return Ok(());
    };
    let fix = "lengthen descent.duration_s, lower approach.tracking_height_m or raise descent.thrust_margin";
    Err(match v.limit {
        Limit::ThrustMax => cannot_land(
            "the nominal descent needs more collective thrust than the descent may use (N)",
            limits.thrust_max_n + v.excess,
            limits.thrust_max_n,
            fix,
        ),
        // Straight down nothing tilts: any other verdict is thrust too low
        // (a tilt verdict is the thrust axis pointing down).
        _ => cannot_land(
            "the nominal descent needs less collective thrust than the descent may use (N)",
            limits.thrust_min_n - v.excess.max(0.0),
            limits.thrust_min_n,
            fix,
        ),
    })
}

fn cannot_land(reason: &'static str, value: f64, limit: f64, fix: &'static str) -> LanderError {
    LanderError::CannotLand {
        reason,
        value,
        limit,
        fix,
    }
}

fn validate(c: &LanderConfig) -> Result<(), LanderError> {
    require!("", c.control_period_s, positive, POSITIVE);
    require!("", c.horizon, |n| n >= 2, "needs at least 2 stages");
    require!("", c.solver_time_limit_s, positive, POSITIVE);
    require!("", c.tick_time_limit_s, positive, POSITIVE);
    require!("", c.settle_s, not_negative, NOT_NEGATIVE);
    require!("", c.settle_attitude_bandwidth_radps, positive, POSITIVE);
    require!("", c.rate_loop.time_constant_s, not_negative, NOT_NEGATIVE);
    if let Some(floor) = &c.floor {
        require!("floor.", floor.height_m, f64::is_finite, "must be finite");
        require!("floor.", floor.clearance_m, not_negative, NOT_NEGATIVE);
        require!("floor.", floor.descent_sigmas, not_negative, NOT_NEGATIVE);
    }
    c.estimator.validate()?;
    validate_approach(c)?;
    validate_descent(c)?;
    validate_touchdown(c)?;
    validate_abort(c)
}

fn validate_approach(c: &LanderConfig) -> Result<(), LanderError> {
    require!("", c.approach.approach_speed_mps, positive, POSITIVE);
    require!(
        "",
        c.approach.approach_acceleration_mps2,
        positive,
        POSITIVE
    );
    require!(
        "",
        c.approach.max_relative_acceleration_mps2,
        positive,
        POSITIVE
    );
    require!("", c.approach.capture_radius_m, positive, POSITIVE);
    require!("", c.approach.take_off_duration_s, positive, POSITIVE);
    require!("", c.approach.climb_brake_mps2, positive, POSITIVE);
    require!("", c.approach.deck_top_sigmas, not_negative, NOT_NEGATIVE);
    require!(
        "",
        c.approach.dwell_position_tolerance_m,
        positive,
        POSITIVE
    );
    require!(
        "",
        c.approach.dwell_velocity_tolerance_mps,
        positive,
        POSITIVE
    );
    require!("", c.approach.tracking_height_m, not_negative, NOT_NEGATIVE);
    require!("", c.approach.dwell_s, not_negative, NOT_NEGATIVE);
    require!("", c.approach.dwell_smoothing_s, not_negative, NOT_NEGATIVE);
    let gear_m = c.descent.gear_height_m;
    require!(
        "",
        c.approach.tracking_height_m,
        |h| h > gear_m,
        "must be above the gear height, or the descent would start on the pad"
    );
    if let Some(search) = &c.approach.camera_search {
        search.validate(c.approach.tracking_height_m)?;
    }
    Ok(())
}

fn validate_descent(c: &LanderConfig) -> Result<(), LanderError> {
    require!("", c.descent.duration_s, positive, POSITIVE);
    require!("", c.descent.body_rate_max_radps, positive, POSITIVE);
    require!("", c.descent.max_endpoint_drift_m, positive, POSITIVE);
    require!("", c.descent.gear_height_m, not_negative, NOT_NEGATIVE);
    require!("", c.descent.sink_rate_mps, not_negative, NOT_NEGATIVE);
    require!("", c.descent.max_press_m, not_negative, NOT_NEGATIVE);
    require!("", c.descent.flare_height_m, not_negative, NOT_NEGATIVE);
    require!("", c.descent.flare_sigmas, not_negative, NOT_NEGATIVE);
    require!("", c.descent.flare_catch_up_mps, not_negative, NOT_NEGATIVE);
    require!("", c.descent.freeze_time_s, not_negative, NOT_NEGATIVE);
    require!("", c.descent.touchdown_search_s, not_negative, NOT_NEGATIVE);
    require!("", c.descent.touchdown_search_step_s, positive, POSITIVE);
    require!("", c.descent.heave_ride_s, positive, POSITIVE);
    let step_s = c.descent.touchdown_search_step_s;
    require!(
        "",
        c.descent.touchdown_search_s,
        |s| s / step_s <= MAX_TOUCHDOWN_CANDIDATES as f64,
        "must span at most config::MAX_TOUCHDOWN_CANDIDATES steps of touchdown_search_step_s (the tick must stay short)"
    );
    require!(
        "",
        c.descent.quiescence_acceleration_weight_s,
        not_negative,
        NOT_NEGATIVE
    );
    require!(
        "",
        c.descent.quiescence_tilt_weight_mps,
        not_negative,
        NOT_NEGATIVE
    );
    let d = &c.descent;
    let flare_fits = !(d.flare_height_m > 0.0 && d.flare_time_s() > 0.5 * d.duration_s);
    require!(
        "",
        c.descent.flare_height_m,
        |_| flare_fits,
        "the flare (its height over the sink rate) may take at most half the descent"
    );
    let right_angle = core::f64::consts::FRAC_PI_2;
    require!(
        "",
        c.descent.tilt_max_rad,
        |t| t > 0.0 && t < right_angle,
        "must lie in (0, pi/2)"
    );
    require!(
        "",
        c.descent.thrust_margin,
        |m| m > 0.0 && m <= 1.0,
        "must lie in (0, 1]"
    );
    require!(
        "",
        c.descent.freeze_time_s,
        |t| t < d.duration_s,
        "must be shorter than the descent"
    );
    Ok(())
}

fn validate_touchdown(c: &LanderConfig) -> Result<(), LanderError> {
    require!("", c.touchdown.horizontal_tolerance_m, positive, POSITIVE);
    require!(
        "",
        c.touchdown.relative_speed_tolerance_mps,
        positive,
        POSITIVE
    );
    require!("", c.touchdown.confirm_thrust_ratio, positive, POSITIVE);
    require!("", c.touchdown.max_noise_ratio, positive, POSITIVE);
    require!(
        "",
        c.touchdown.min_noisy_sigma_m,
        not_negative,
        NOT_NEGATIVE
    );
    require!("", c.touchdown.settle_s, not_negative, NOT_NEGATIVE);
    require!("", c.touchdown.confirm_s, not_negative, NOT_NEGATIVE);
    require!("", c.touchdown.clearance_sigmas, not_negative, NOT_NEGATIVE);
    require!(
        "",
        c.touchdown.confirm_hysteresis_m,
        not_negative,
        NOT_NEGATIVE
    );
    let (press_m, top_m) = (c.descent.max_press_m, c.approach.tracking_height_m);
    require!(
        "",
        c.touchdown.clearance_m,
        |x: f64| x.is_finite() && x >= -press_m && x <= top_m,
        "must lie between minus the press depth (the reference goes no deeper) and the tracking height"
    );
    Ok(())
}

fn validate_abort(c: &LanderConfig) -> Result<(), LanderError> {
    require!("", c.abort.hold_deceleration_mps2, positive, POSITIVE);
    require!("", c.abort.lateral_gate_m, positive, POSITIVE);
    require!("", c.abort.max_sink_ahead_m, positive, POSITIVE);
    require!("", c.abort.platform_timeout_s, positive, POSITIVE);
    require!("", c.abort.vehicle_timeout_s, positive, POSITIVE);
    require!("", c.abort.descent_tracking_error_m, positive, POSITIVE);
    require!(
        "",
        c.abort.max_angular_disturbance_change_radps2,
        positive,
        POSITIVE
    );
    require!("", c.abort.touchdown_grace_s, not_negative, NOT_NEGATIVE);
    require!("", c.abort.controller_failure_window_s, positive, POSITIVE);
    require!(
        "",
        c.abort.max_controller_failure_share,
        |s: f64| (0.0..=1.0).contains(&s),
        "must lie in [0, 1]"
    );
    require!(
        "",
        c.abort.min_descent_horizon,
        |n| n >= 1,
        "must be at least 1"
    );
    require!(
        "",
        c.abort.lateral_gate_clearance_m,
        not_negative,
        NOT_NEGATIVE
    );
    require!(
        "",
        c.abort.disturbance_check_clearance_m,
        not_negative,
        NOT_NEGATIVE
    );
    require!(
        "",
        c.abort.noise_check_clearance_m,
        not_negative,
        NOT_NEGATIVE
    );
    require!(
        "",
        c.abort.angular_disturbance_change_ratio,
        not_negative,
        NOT_NEGATIVE
    );
    require!(
        "",
        c.abort.tilt_max_rad,
        |t| t > 0.0 && t <= core::f64::consts::PI,
        "must lie in (0, pi]"
    );
    Ok(())
}

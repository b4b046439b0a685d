//! The lander's configuration: plain data, every threshold named, with
//! documented defaults. [`LanderConfig::validate`] checks all of it, and
//! [`crate::Lander::new`] calls it first.

use nalgebra::SMatrix;
use nmpc::{Backend, Condensing};
use quad_model::QuadParams;

pub use crate::thrust::ThrustMap;
use crate::{EstimatorConfig, LanderError, paper_state_weight};

/// The lander's NMPC weights: the paper's ([`paper_state_weight`]) with the
/// body-rate weight lowered from 4e3 to 4e2.
///
/// With the paper's rate weight the vehicle is slow to redirect its thrust
/// and trails a turning platform during the descent: over 10 seeded
/// paper-like landings the mean touchdown distance was 0.095 m with it and
/// 0.067 m with 4e2 (4e1 made the approach oscillate).
pub fn landing_state_weight() -> SMatrix<f64, 12, 12> {
    let mut w = paper_state_weight();
    for i in 9..12 {
        w[(i, i)] = 4e2;
    }
    w
}

/// Everything a [`crate::Lander`] needs.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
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
    /// NMPC QP time limit per tick, s. Default 0.008 (inside the 10 ms period).
    pub solver_time_limit_s: f64,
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
            state_weight: landing_state_weight(),
            terminal_weight: landing_state_weight(),
            input_weight: SMatrix::identity() * 100.0,
            estimator: EstimatorConfig::default(),
            settle_s: 0.3,
            approach: ApproachConfig::default(),
            descent: DescentConfig::default(),
            touchdown: TouchdownConfig::default(),
            abort: AbortConfig::default(),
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
    /// both (`landing/tests/landing_sim.rs`). With the disturbance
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

    /// Checks every field; the error names the first that is wrong. What
    /// [`crate::Lander::new`] calls first, for a middleware that loads a
    /// configuration file to call before it builds a lander.
    pub fn validate(&self) -> Result<(), LanderError> {
        validate(self)?;
        self.thrust_map.validate()
    }

    /// The default configuration for another vehicle (its thrust map too).
    pub fn for_vehicle(vehicle: QuadParams) -> Self {
        Self {
            thrust_map: ThrustMap::linear(4.0 * vehicle.rotor_thrust_max_n),
            vehicle,
            ..Self::default()
        }
    }
}

/// Approach (fly to the tracking point) and track (hold it while the platform moves).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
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
    /// Distance to the tracking point below which approach becomes track, m. Default 0.2.
    pub capture_radius_m: f64,
    /// Position error to the tracking point under which the dwell clock
    /// runs, m. Default 0.15.
    pub dwell_position_tolerance_m: f64,
    /// Velocity error to the platform under which the dwell clock runs, m/s. Default 0.15.
    pub dwell_velocity_tolerance_mps: f64,
    /// How long both errors must stay inside before the descent starts, s. Default 1.5.
    pub dwell_s: f64,
    /// Time constant of the low-pass the dwell test applies to both errors, s. Default 0.3.
    pub dwell_smoothing_s: f64,
    /// Duration of the climb from the pad to the tracking point after
    /// [`crate::Lander::take_off`], s. Default 1.5: a rest-to-rest quintic
    /// over about 0.9 m peaks at 2.3 m/s^2, a clear lift-off (a vehicle on
    /// a pad does not leave it at hover thrust).
    pub take_off_duration_s: f64,
    /// A climb that starts on a sink towards the pad (a go-around or a
    /// hold low in the descent) first brakes to rest at this deceleration,
    /// m/s^2, then climbs. Default 5 (half a g; the paper's vehicle has 10
    /// m/s^2 above hover): from the descent's 1.2 m/s it stops in 0.15 m.
    /// Without the brake the climb started at rest at the vehicle's
    /// height, and only the feedback, held back by the input weight,
    /// stopped the sink: a go-around 0.2 m over the pad at 0.9 m/s met it
    /// at 0.54 m/s (fault Monte Carlo, seed 257).
    pub climb_brake_mps2: f64,
}

impl Default for ApproachConfig {
    fn default() -> Self {
        Self {
            tracking_height_m: 1.0,
            approach_speed_mps: 1.0,
            approach_acceleration_mps2: 0.5,
            capture_radius_m: 0.2,
            dwell_position_tolerance_m: 0.15,
            dwell_velocity_tolerance_mps: 0.2,
            dwell_s: 1.5,
            dwell_smoothing_s: 0.5,
            take_off_duration_s: 1.5,
            climb_brake_mps2: 5.0,
        }
    }
}

/// The fixed-time minimum-jerk descent.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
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
    /// pad until contact is detected, but no deeper than this, m. Default
    /// 0.15: deeper than the few centimetres by which the pad height and the
    /// vehicle height are uncertain under 0.1 m measurement noise, plus the
    /// few by which a vehicle with drag its model lacks trails the sinking
    /// reference, so that contact happens. (0.06 left 19 of 200 full-range
    /// Monte Carlo trials going around from the pad, measured.)
    pub max_press_m: f64,
    /// The flare: the minimum-jerk descent ends this high above the pad, m,
    /// and the last part is a constant sink at [`Self::sink_rate_mps`] that
    /// meets the pad at the prescribed time. A pad whose height is
    /// estimated a few centimetres high is then met at the sink rate, not
    /// at the quintic's speed. At most half the descent's duration.
    /// Default 0.05 (the paper's descent has none: 0): without it a vehicle
    /// meets a pad estimated 2-3 cm high while still braking, with the
    /// thrust over its weight, and bounces off (measured in
    /// `tests/landing_sim.rs`, the circle and the fast line).
    pub flare_height_m: f64,
    /// Largest tilt the descent may ask for, rad (feasibility check). Default 30 deg.
    pub tilt_max_rad: f64,
    /// Largest roll/pitch rate the descent may ask for, rad/s. Default 3.
    pub body_rate_max_radps: f64,
    /// Fraction of the collective thrust range the descent may use (the
    /// rest is left to the feedback), in (0, 1]. Default 0.8.
    pub thrust_margin: f64,
    /// Remaining time under which the MJT is no longer replanned, s. Default 0.05.
    pub freeze_time_s: f64,
    /// A replan that fails the feasibility check is not taken and the last
    /// feasible plan is held; the descent is abandoned once that plan ends
    /// farther than this from the platform's predicted touchdown point, m.
    /// Default 0.08.
    pub max_endpoint_drift_m: f64,
}

impl DescentConfig {
    /// How long the flare takes, s: its height over the sink rate (zero
    /// without a flare; infinite with a flare but no sink, which validation
    /// refuses).
    pub fn flare_time_s(&self) -> f64 {
        if self.flare_height_m == 0.0 {
            0.0
        } else {
            self.flare_height_m / self.sink_rate_mps
        }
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
            tilt_max_rad: 30f64.to_radians(),
            body_rate_max_radps: 3.0,
            thrust_margin: 0.8,
            freeze_time_s: 0.05,
            max_endpoint_drift_m: 0.08,
        }
    }
}

/// When the vehicle counts as down and its motors stop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
pub struct TouchdownConfig {
    /// Estimated skid clearance above the pad at or under which contact is
    /// presumed, m. Default 0. The motors stop only once it has been
    /// presumed for [`Self::confirm_s`].
    pub clearance_m: f64,
    /// How long contact must stay presumed before the motors stop, s.
    /// Default 0.4. The estimated clearance is uncertain by centimetres,
    /// and a vehicle whose motors stop 2 cm up meets the pad at over
    /// 0.6 m/s: a vehicle still sinking at the sink rate covers 8 cm in
    /// this time and is on the pad, which carries it, before its motors
    /// stop.
    pub confirm_s: f64,
    /// How far the estimated clearance may rise back over
    /// [`Self::clearance_m`] without ending the presumed contact, m.
    /// Default 0.03 (the estimate's jitter on the pad).
    pub confirm_hysteresis_m: f64,
    /// Cap on the thrust while contact is presumed, as a fraction of the
    /// hover thrust against the estimated disturbance. Default 1.0: a
    /// vehicle that is down is not lifted off the pad again by a braking
    /// command (the pad stops it, the estimate lags). Under 1, a vehicle
    /// that is not down, because the estimate put it a few centimetres
    /// low, sinks and is on the pad before its motors stop: at 1.0 one
    /// hovering 4-5 cm up looks down for as long as one on the pad, and its
    /// motors stopped there (0.6-0.8 m/s at contact, measured in the fault
    /// Monte Carlo). That needs an estimator that explains the pad's
    /// push ([`crate::estimator::EstimatorConfig::estimate_disturbance`]); without it
    /// the estimate takes the capped thrust for a fall and never confirms.
    /// [`LanderConfig::robust`] uses 0.9 (about 1 m/s^2 of sink).
    pub confirm_thrust_ratio: f64,
    /// Largest ratio of an adapted position-noise estimate (vehicle or
    /// platform sensor, any axis) to its configured sigma under which a
    /// descent may start, goes on
    /// ([`crate::AbortReason::NoisyMeasurements`] above it) and contact
    /// may be presumed. Default 1.5. A noise burst outruns the noise
    /// adaptation for a second or so, and meanwhile the filter, too sure
    /// of itself, follows the noise: an estimate put a vehicle hovering 14
    /// cm up on the pad, and its motors stopped (1.56 m/s at contact), and
    /// one 10 cm high met the pad 0.4 s early at 0.52 m/s (measured in the
    /// fault Monte Carlo). Configure each sensor's sigma at least at its
    /// real noise: on a sensor steadily noisier than this ratio times its
    /// sigma the lander tracks and never descends.
    pub max_noise_ratio: f64,
    /// Largest ratio of an adapted position-noise estimate (vehicle or
    /// platform sensor, largest axis) to that sensor's own recent noise
    /// (its baseline, see [`Self::noise_baseline_s`]) under which a
    /// descent may start and goes on ([`crate::AbortReason::NoisyMeasurements`]
    /// above it). Default 2. [`Self::max_noise_ratio`] judges against the
    /// configured sigma, and misses a burst on a sensor much quieter than
    /// that: a descent began inside a burst from 0.012 m to 0.06 m on a
    /// sensor configured at 0.1 m, its estimate 6 cm low and 0.25 m/s too
    /// fast downwards, and met the pad at 0.54 m/s (fault Monte Carlo,
    /// seed 2248). Not used to presume contact, which stays as measured:
    /// on the pad the pad's push shows in the innovations, and a vehicle
    /// there must still be able to confirm. Must be over 1;
    /// `f64::INFINITY` switches it off.
    pub max_noise_rise: f64,
    /// Time constant with which a sensor's noise baseline follows a rise
    /// of its adapted noise, s; it follows a fall at once. Default 20: a
    /// 2 s burst lifts it by a fifth, and a sensor that stays noisier is
    /// accepted after a few time constants.
    pub noise_baseline_s: f64,
    /// Smallest noise baseline, m. Default 0.01: a rise from under it
    /// (a burst on a millimetre-quiet sensor) leads no estimate astray.
    pub noise_baseline_floor_m: f64,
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
            confirm_s: 0.4,
            confirm_hysteresis_m: 0.03,
            confirm_thrust_ratio: 1.0,
            max_noise_ratio: 1.5,
            max_noise_rise: 2.0,
            noise_baseline_s: 20.0,
            noise_baseline_floor_m: 0.01,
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
pub struct AbortConfig {
    /// No platform measurement for this long counts as platform lost, s. Default 0.5.
    pub platform_timeout_s: f64,
    /// No vehicle position for this long counts as vehicle lost, s. Default 0.5.
    pub vehicle_timeout_s: f64,
    /// Distance from the descent reference beyond which the descent is abandoned, m. Default 0.3.
    pub descent_tracking_error_m: f64,
    /// Consecutive NMPC ticks without a fresh solution that abandon a descent. Default 5.
    pub max_nmpc_failures: u32,
    /// Tilt beyond which a descent is abandoned, rad. Default 40 deg.
    pub tilt_max_rad: f64,
    /// Time past the prescribed touchdown without touchdown that abandons
    /// the descent, s (a presumed contact adds
    /// [`TouchdownConfig::confirm_s`]). Default 1.0: a vehicle that trails
    /// the final sink by a few centimetres is still sinking onto the pad.
    pub touchdown_grace_s: f64,
    /// Change of the estimated unmodelled angular acceleration since the
    /// descent began beyond which it is abandoned, rad/s^2. Default 2.0:
    /// a rotor losing a fifth of its thrust is 7-10 rad/s^2 on the paper's
    /// vehicle, and the estimate's own jitter stays under 0.5. A descent
    /// that met such a fault fell 10-15 cm below its plan and met the pad
    /// at 0.6-0.9 m/s (measured in the fault Monte Carlo); a go-around
    /// learns the fault and descends again. Only with
    /// [`crate::estimator::EstimatorConfig::estimate_disturbance`].
    pub max_angular_disturbance_change_radps2: f64,
    /// ... plus this fraction of the angular disturbance the descent began
    /// with. Default 0.5: a rotor's lost thrust is a torque that grows
    /// and shrinks with the thrust the descent asks for (0.8 to 1.25 times
    /// the weight), so a fault already taken up moves by a quarter or more.
    pub angular_disturbance_change_ratio: f64,
    /// ... checked only while the estimated skid clearance is above this,
    /// m. Default 0.1: the pad's push on the skids is a torque too (the
    /// change reached 4-11 rad/s^2 at contact in fault-free descents, and
    /// never 1 above 5 cm: measured, 117 descents).
    pub disturbance_check_clearance_m: f64,
    /// Estimated skid clearance above which a descent goes around when a
    /// position sensor's adapted noise is over
    /// [`TouchdownConfig::max_noise_ratio`] times its sigma, or over
    /// [`TouchdownConfig::max_noise_rise`] times its own baseline
    /// ([`crate::AbortReason::NoisyMeasurements`]), m. Default 0.1: below,
    /// the vehicle may be on the pad, where the filter, which knows no
    /// contact, takes the pad's push for disturbances; a go-around from
    /// the pad on such an estimate leapt 0.4 m and fell back onto the pad
    /// at 0.55 m/s (fault Monte Carlo, seed 529). There the touchdown
    /// waits instead (no contact is presumed under the noise), bounded by
    /// [`Self::touchdown_grace_s`].
    pub noise_check_clearance_m: f64,
    /// Estimated skid clearance under which a descending vehicle further
    /// than [`Self::lateral_gate_m`] from the pad's centre goes around, m.
    /// Default 0.3: a platform braking hard under the descent left vehicles
    /// going around at the last moment and meeting the pad's edge on the
    /// way (measured in the fault Monte Carlo).
    pub lateral_gate_clearance_m: f64,
    /// ... the distance, m. Default 0.25: the edge of the 0.5 m pad, past
    /// the 0.2 m the touchdown accepts. At 0.3 (inside the pad's corners
    /// only) vehicles the estimate put 0.25 m off centre, 5 cm short of
    /// the truth, met the pad's edge, and one drifting off a braking
    /// platform went around too late (measured in the fault Monte Carlo);
    /// at 0.25 two of the 60 descents of the ten-minute landing cycle go
    /// around.
    pub lateral_gate_m: f64,
    /// Under the same clearance, a vehicle more than this below its descent
    /// plan has the plan restarted from its own height and vertical speed,
    /// m. Default 0.06: 8-10 cm ahead of the plan there, vehicles met the
    /// pad at 0.5-0.6 m/s (measured in the fault Monte Carlo).
    pub max_sink_ahead_m: f64,
    /// Go-arounds allowed before the lander gives up and holds, default 3.
    pub max_go_arounds: u32,
    /// Horizontal deceleration with which a hold brakes from the
    /// vehicle's velocity to its hold point, m/s^2. Default 1 (about 6
    /// degrees of tilt): held where it was, a vehicle that had been
    /// flying with a platform at 2.8 m/s tilted hard to stop and, with a
    /// weak rotor, lost its height into the ground (fault Monte Carlo,
    /// seed 1680).
    pub hold_deceleration_mps2: f64,
}

impl Default for AbortConfig {
    fn default() -> Self {
        Self {
            platform_timeout_s: 0.5,
            vehicle_timeout_s: 0.5,
            descent_tracking_error_m: 0.3,
            max_nmpc_failures: 5,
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

pub(crate) const POSITIVE: &str = "must be positive and finite";
pub(crate) const NOT_NEGATIVE: &str = "must be finite and not negative";

pub(crate) fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

pub(crate) fn not_negative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

fn validate(c: &LanderConfig) -> Result<(), LanderError> {
    require!("", c.control_period_s, positive, POSITIVE);
    require!("", c.horizon, |n| n >= 2, "needs at least 2 stages");
    require!("", c.solver_time_limit_s, positive, POSITIVE);
    require!("", c.settle_s, not_negative, NOT_NEGATIVE);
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
    require!("", c.approach.capture_radius_m, positive, POSITIVE);
    require!("", c.approach.take_off_duration_s, positive, POSITIVE);
    require!("", c.approach.climb_brake_mps2, positive, POSITIVE);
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
    require!("", c.descent.freeze_time_s, not_negative, NOT_NEGATIVE);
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
    require!("", c.touchdown.noise_baseline_s, positive, POSITIVE);
    require!("", c.touchdown.noise_baseline_floor_m, positive, POSITIVE);
    require!("", c.touchdown.settle_s, not_negative, NOT_NEGATIVE);
    require!("", c.touchdown.confirm_s, not_negative, NOT_NEGATIVE);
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
    // Over 1: the baseline never exceeds the adapted noise, so a ratio
    // of 1 or less would hold every descent off.
    require!(
        "",
        c.touchdown.max_noise_rise,
        |r: f64| r > 1.0,
        "must be over 1 (infinity switches the check off)"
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

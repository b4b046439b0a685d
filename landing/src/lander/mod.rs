//! The per-tick landing state machine: one file per phase, holding its
//! transitions (`run_*`, `switch_to_*`) beside its references.

mod approach;
mod climb;
mod commands;
mod control;
mod descend;
mod hold;
mod mode;
mod noise;
mod track;

use climb::Climb;
use mode::Mode;

use mjt::{FixedTimePlanner, PlannerConfig, VehicleLimits};
use nalgebra::{Vector3, Vector4};
use nmpc::Nmpc;
use quad_model::{Input, MotorLag, POS, Quadrotor, State, VEL, quat};

use crate::estimator::{Fusion, Measurement, PositionFix, Prediction};
use crate::io::{AbortReason, LanderInput, LanderOutput, Phase, Rejected, SolverReport, Telemetry};
use crate::{
    Estimator, LanderConfig, LanderError, PlatformEstimate, QuadNmpcModel, paper_nmpc_config,
};

/// The NMPC on the quadrotor, as the lander runs it.
type Controller = Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>;

/// The dynamic-landing algorithm: joint estimation, phase logic, fixed-time
/// descent planning and NMPC, called once per tick.
///
/// [`Lander::new`] validates the configuration and allocates every buffer;
/// [`Lander::tick`] allocates nothing.
///
/// ```
/// use landing::{Lander, LanderConfig, LanderInput, Phase};
/// use nalgebra::{Vector3, Vector4};
///
/// let mut lander = Lander::new(LanderConfig::robust())?;
/// let level = Vector4::new(1.0, 0.0, 0.0, 0.0);
/// for k in 0..3 {
///     let out = lander.tick(&LanderInput {
///         time_s: 0.01 * k as f64,
///         vehicle_position_m: Some(Vector3::new(2.0, 2.0, 2.0)),
///         vehicle_attitude: Some(level),
///         platform_position_m: Some(Vector3::new(4.0, 6.0, 0.1)),
///         ..LanderInput::default()
///     })?;
///     // Hover thrust, level, while the filter settles.
///     assert_eq!(out.phase, Phase::Settle);
///     assert!(out.command.is_finite() && !out.command.motors_off);
/// }
/// # Ok::<(), landing::LanderError>(())
/// ```
pub struct Lander {
    config: LanderConfig,
    quad: Quadrotor,
    estimator: Estimator,
    nmpc: Controller,
    planner: FixedTimePlanner,
    limits: VehicleLimits,
    hover: Input,
    ref_states: Vec<State>,
    ref_inputs: Vec<Input>,
    prediction: Vec<PlatformEstimate>,
    mode: Mode,
    flight: Flight,
}

/// What lives across phases: the clock, the rotors, when each sensor was
/// last heard, and the counters.
#[derive(Debug, Clone, Copy)]
struct Flight {
    initialised: bool,
    /// Before initialisation, the newest vehicle attitude and platform position.
    first_samples: (Option<Vector4<f64>>, Option<Vector3<f64>>),
    /// When the first measurements arrived, s.
    initialised_s: f64,
    last_time_s: f64,
    /// The command last sent.
    applied: Input,
    /// What the rotors produce now (the command through the motor lag).
    produced: Input,
    vehicle_seen_s: f64,
    platform_seen_s: f64,
    /// When the IMU last delivered, s (it counts only under
    /// [`crate::estimator::Prediction::Imu`]).
    imu_seen_s: f64,
    go_arounds: u32,
    last_abort: Option<AbortReason>,
    nmpc_failures: u32,
    /// The share of recent NMPC ticks that fell back (see
    /// [`crate::config::AbortConfig::controller_failure_window_s`]).
    nmpc_failure_share: f64,
    estimator_faults: u32,
    /// Samples refused as older than the fusion horizon.
    late_samples: u32,
    /// Descent plans refused in a row by the feasibility check.
    descent_refusals: u32,
    /// The verdict on the last refused plan (`None` if the check failed).
    descent_refusal: Option<mjt::Verdict>,
    /// How far the camera search has raised the tracking point, m, and
    /// when it last moved it, s ([`crate::config::CameraSearch`]).
    search_lift: (f64, Option<f64>),
}

impl std::fmt::Debug for Lander {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lander")
            .field("phase", &self.mode.phase())
            .field("estimator", &self.estimator)
            .finish()
    }
}

impl Lander {
    /// Validates `config` and builds estimator, planner and controller.
    pub fn new(config: LanderConfig) -> Result<Self, LanderError> {
        config.validate()?;
        let quad = Quadrotor::new(config.vehicle.clone())?;
        let hover = quad.hover_input();
        let level = Quadrotor::hover_state(&Vector3::zeros());
        // The filter is built now and re-initialised from the first
        // measurements, so that the first tick allocates nothing either.
        let mut estimator = Estimator::new(
            &quad,
            &config.estimator,
            &Vector3::zeros(),
            &Vector4::new(1.0, 0.0, 0.0, 0.0),
            &Vector3::zeros(),
        )?;
        estimator.set_pad_support(crate::estimator::PadSupport {
            radius_m: config.estimator.pad_support_radius_m,
            gear_height_m: config.descent.gear_height_m,
        });
        let nmpc = controller(&quad, &config)?;
        let planner = descent_planner(&config)?;
        let limits = crate::config::descent_limits(&quad, &config.descent);
        limits.validate().map_err(|_| LanderError::InvalidConfig {
            name: "descent",
            reason: "the descent's vehicle limits leave nothing feasible",
        })?;
        let n = config.horizon;
        let flight = Flight::new(hover);
        Ok(Self {
            quad,
            estimator,
            nmpc,
            planner,
            limits,
            hover,
            ref_states: vec![level; n + 1],
            ref_inputs: vec![hover; n],
            prediction: vec![PlatformEstimate::default(); n + 1],
            mode: Mode::Settle,
            flight,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LanderConfig {
        &self.config
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.mode.phase()
    }

    /// The estimator (vehicle and platform estimates, noise estimates).
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// The platform's predicted states over the horizon of the last tick
    /// (`N + 1`, one per controller period from the tick's time): what the
    /// references ride on, the pad itself while descending and on it, and
    /// away from it the station the vehicle waits over (a heaving deck's
    /// steady top, raised by a camera search).
    pub fn platform_prediction(&self) -> &[PlatformEstimate] {
        &self.prediction
    }

    /// The NMPC's state references of the last tick (`N + 1`).
    pub fn reference_states(&self) -> &[State] {
        &self.ref_states
    }

    /// The NMPC's predicted states along its plan (`N + 1`).
    pub fn predicted_states(&self) -> &[State] {
        self.nmpc.predicted_states()
    }

    /// The current descent plan, if descending.
    pub fn plan(&self) -> Option<&mjt::Plan> {
        self.mode.touchdown_time_s().and(self.planner.plan())
    }

    /// Whether the estimated skid clearance over the platform is within
    /// [`crate::config::TouchdownConfig::confirm_hysteresis_m`] of where contact
    /// is presumed: the vehicle may be on the pad.
    pub(super) fn within_reach_of_pad(&self) -> bool {
        self.over_contact_m() <= self.config.touchdown.confirm_hysteresis_m
    }

    /// Whether the vehicle is estimated clear of the pad: beyond its reach
    /// by [`crate::config::TouchdownConfig::confirm_hysteresis_m`] once
    /// more. Pushed by a thrust the pad holds down, the estimate rises a
    /// little before the vehicle does.
    pub(super) fn clear_of_pad(&self) -> bool {
        self.over_contact_m() > 2.0 * self.config.touchdown.confirm_hysteresis_m
    }

    /// The estimated clearance over the one at which contact is presumed, m.
    fn over_contact_m(&self) -> f64 {
        self.clearance_m(&self.estimator.vehicle()) - self.contact_clearance_m()
    }

    /// The estimated clearance at or under which contact is presumed, m:
    /// [`crate::config::TouchdownConfig::clearance_m`] plus
    /// `clearance_sigmas` standard deviations of the estimated height over
    /// the pad. A vehicle standing on the pad is estimated on it only to
    /// within that uncertainty, and the pad's support, which stops a
    /// sinking estimate but not a rising one, holds it about that high.
    pub(super) fn contact_clearance_m(&self) -> f64 {
        let td = self.config.touchdown;
        td.clearance_m + td.clearance_sigmas * self.estimator.relative_position_sigma_m()[2]
    }

    /// The clearance of the skids of a vehicle at `x` over the estimated
    /// platform, m.
    pub(super) fn clearance_m(&self, x: &State) -> f64 {
        let pad = self.estimator.platform().position_m[2];
        x[POS + 2] - pad - self.config.descent.gear_height_m
    }

    /// One control tick. Bad input is an error and changes nothing.
    ///
    /// ```
    /// use landing::{Lander, LanderConfig, LanderError, LanderInput};
    /// use nalgebra::{Vector3, Vector4};
    ///
    /// let mut lander = Lander::new(LanderConfig::default())?;
    /// // The estimate starts once the vehicle's pose and the platform have
    /// // arrived (in one tick here; each may come in its own).
    /// let partial = LanderInput { time_s: 0.0, ..LanderInput::default() };
    /// assert_eq!(lander.tick(&partial), Err(LanderError::NotInitialised));
    /// let out = lander.tick(&LanderInput {
    ///     time_s: 0.0,
    ///     vehicle_position_m: Some(Vector3::new(0.0, 0.0, 1.5)),
    ///     vehicle_attitude: Some(Vector4::new(1.0, 0.0, 0.0, 0.0)),
    ///     platform_position_m: Some(Vector3::zeros()),
    ///     vehicle_position_accuracy_m: None,
    ///     platform_position_accuracy_m: None,
    ///     platform_velocity_mps: None,
    ///     pad_in_camera_m: None,
    ///     range_m: None,
    ///     platform_attitude: None,
    ///     platform_rates_radps: None,
    ///     sample_times: Default::default(),
    ///     imu: None,
    /// })?;
    /// assert!(out.command.is_finite());
    /// // Later ticks take whatever arrived, nothing at all included.
    /// let out = lander.tick(&LanderInput { time_s: 0.01, ..LanderInput::default() })?;
    /// assert!(out.command.is_finite());
    /// # Ok::<(), LanderError>(())
    /// ```
    pub fn tick(&mut self, input: &LanderInput) -> Result<LanderOutput, LanderError> {
        let now = input.time_s;
        if !(now.is_finite() && now > self.flight.last_time_s) {
            return Err(LanderError::TimeNotIncreasing {
                now_s: now,
                previous_s: self.flight.last_time_s,
            });
        }
        check(input)?;
        self.predict_or_initialise(input)?;
        self.flight.last_time_s = now;
        // The pad's push on the skids, and its end at lift-off, are torques
        // the filter would take for a fault; so are the settling estimate's
        // first innovations.
        let airborne = !(self.mode.motors_stopped() || matches!(self.mode, Mode::Settle));
        let watch = airborne && !self.within_reach_of_pad();
        self.estimator.watch_angular_faults(watch);
        // A manoeuvre matters to the descent's aim; away from it, re-opened
        // again and again on a platform its model cannot follow, the
        // estimate would swing with each late fix.
        self.estimator
            .watch_platform_manoeuvres(matches!(self.mode, Mode::Descend(_)));
        let rejected = self.measure(input);
        self.update_search_lift(now);
        self.predict_platform();
        let near_pad = self.mode.near_pad();
        self.advance(now);
        self.hold_pad_free_disturbances();
        if self.mode.near_pad() != near_pad {
            self.predict_platform();
        }
        let (command, solver) = self.control();
        // Once down, the pad carries the weight: predict as if hovering.
        self.flight.applied = if command.motors_off {
            self.hover
        } else {
            Input::new(
                command.thrust_n,
                command.torque_nm[0],
                command.torque_nm[1],
                command.torque_nm[2],
            )
        };
        Ok(LanderOutput {
            command,
            phase: self.mode.phase(),
            telemetry: self.telemetry(rejected, solver),
        })
    }

    /// Predicts the filter over the time since the last tick, or on the
    /// first tick initialises it from the measurements.
    fn predict_or_initialise(&mut self, input: &LanderInput) -> Result<(), LanderError> {
        if self.flight.initialised {
            let dt = input.time_s - self.flight.last_time_s;
            let (mean, end) = self.motor_response(dt);
            let step = match &input.imu {
                Some(imu) => self.estimator.predict_with_imu(&mean, imu, dt),
                None => self.estimator.predict(&mean, dt),
            };
            if step.is_err() {
                self.flight.estimator_faults += 1;
            }
            if input.imu.is_some() {
                self.flight.imu_seen_s = input.time_s;
            }
            self.flight.produced = end;
            return Ok(());
        }
        // Sensors of different rates rarely deliver in the same tick: the
        // newest attitude and platform position wait for a vehicle position.
        let first = &mut self.flight.first_samples;
        first.0 = input.vehicle_attitude.or(first.0);
        first.1 = input.platform_position_m.or(first.1);
        let (Some(p), (Some(q), Some(pp))) = (input.vehicle_position_m, *first) else {
            return Err(LanderError::NotInitialised);
        };
        self.estimator.reinitialise(&p, &q, &pp)?;
        // The filter starts where the first samples were taken, and the
        // present is that much later: hovering, as the lander has commanded.
        // It never runs further behind than its horizon and a step.
        let e = self.estimator.config();
        let age = self
            .sample_age_s(input, 0)
            .min(e.horizon_s() + e.nominal_dt_s);
        if age > 0.0 {
            self.estimator.predict(&self.hover, age)?;
        }
        self.flight.initialised = true;
        self.flight.initialised_s = input.time_s;
        self.flight.imu_seen_s = input.time_s;
        Ok(())
    }

    /// What the lander knows and did this tick.
    fn telemetry(&self, rejected: Rejected, solver: SolverReport) -> Telemetry {
        let f = &self.flight;
        let e = &self.estimator;
        Telemetry {
            vehicle: e.vehicle(),
            platform: e.platform(),
            platform_sigma: e.platform_sigma(),
            platform_tilt_rad: e.deck_tilt().map(|t| t.ahead_rad(0.0)),
            relative_sigma_m: e.relative_position_sigma_m(),
            noise: e.noise(),
            disturbance_mps2: e.disturbance_mps2(),
            along_thrust_mps2: e.along_thrust_mps2(),
            angular_disturbance_radps2: e.angular_disturbance_at_hover_radps2(),
            reference_position_m: self.ref_states[0].fixed_rows::<3>(POS).into_owned(),
            reference_velocity_mps: self.ref_states[0].fixed_rows::<3>(VEL).into_owned(),
            solver,
            touchdown_time_s: self.mode.touchdown_time_s(),
            go_arounds: f.go_arounds,
            last_abort: f.last_abort,
            rejected,
            estimator_faults: f.estimator_faults,
            late_samples: f.late_samples,
            angular_faults: e.angular_faults(),
            platform_manoeuvres: e.platform_manoeuvres(),
            descent_refusals: f.descent_refusals,
            descent_refusal: (f.descent_refusals > 0)
                .then_some(f.descent_refusal)
                .flatten(),
        }
    }

    /// The wrench the rotors produce over the last `dt_s`, through the
    /// vehicle's first-order motor lag: its mean over the interval (what
    /// the prediction integrates) and its value at the end. Without it the
    /// estimate runs ahead of a vehicle whose thrust is still rising, and
    /// the descent lands early.
    fn motor_response(&self, dt_s: f64) -> (Input, Input) {
        MotorLag::new(self.quad.params().motor_time_constant_s).mean_and_end(
            &self.flight.produced,
            &self.flight.applied,
            dt_s,
        )
    }

    /// Fuses whatever arrived, each sample at the time it was taken; which
    /// samples the gate rejected, this tick's and the queue's.
    fn measure(&mut self, input: &LanderInput) -> Rejected {
        let now = input.time_s;
        let samples = [
            input.vehicle_position_m.map(|position_m| {
                Measurement::VehiclePosition(PositionFix {
                    position_m,
                    accuracy_m: input.vehicle_position_accuracy_m,
                })
            }),
            input.vehicle_attitude.map(Measurement::VehicleAttitude),
            input.platform_position_m.map(|position_m| {
                Measurement::PlatformPosition(PositionFix {
                    position_m,
                    accuracy_m: input.platform_position_accuracy_m,
                })
            }),
            input
                .platform_velocity_mps
                .map(Measurement::PlatformVelocity),
            input.pad_in_camera_m.map(Measurement::PadInCamera),
            input.range_m.map(Measurement::Range),
        ];
        // What the queue fused as the filter stepped on, then this tick's.
        let deferred = self.estimator.take_deferred();
        let mut gated = deferred.gated;
        self.flight.estimator_faults += deferred.faults;
        let mut taken = [false; crate::estimator::SENSORS];
        for (k, m) in samples.into_iter().enumerate() {
            let Some(m) = m else { continue };
            let age = self.sample_age_s(input, k);
            taken[k] = true;
            match self.estimator.fuse(m, age) {
                Ok(Fusion::Fused(r) | Fusion::Shifted(r)) => gated[k] |= r.rejected,
                Ok(Fusion::Queued) => {}
                Ok(Fusion::TooOld | Fusion::QueueFull) => {
                    self.flight.late_samples += 1;
                    taken[k] = false;
                }
                Err(_) => self.flight.estimator_faults += 1,
            }
        }
        let [
            vehicle_position,
            vehicle_attitude,
            platform_position,
            platform_velocity,
            pad_in_camera,
            range,
        ] = gated;
        let platform_attitude = self.measure_deck(input);
        // A sample refused as too old is not a sign of the sensor's life.
        if taken[0] {
            self.flight.vehicle_seen_s = now;
        }
        // Its velocity, and the camera's sighting of the pad, show the
        // platform too.
        if taken[2] || taken[3] || taken[4] {
            self.flight.platform_seen_s = now;
        }
        Rejected {
            vehicle_position,
            vehicle_attitude,
            platform_position,
            platform_velocity,
            platform_attitude,
            pad_in_camera,
            range,
        }
    }

    /// Fuses the deck's attitude and rates into its tilt; whether the gate
    /// rejected either.
    fn measure_deck(&mut self, input: &LanderInput) -> bool {
        let st = &input.sample_times;
        let attitude_age = self.age_s(input, st.platform_attitude_s);
        let rates_age = self.age_s(input, st.platform_rates_s);
        let fused = [
            input
                .platform_attitude
                .map(|q| self.estimator.fuse_platform_attitude(&q, attitude_age)),
            input
                .platform_rates_radps
                .map(|w| self.estimator.fuse_platform_rates(&w, rates_age)),
        ];
        let mut gated = false;
        for f in fused.into_iter().flatten() {
            match f {
                Ok(Some(taken)) => gated |= !taken,
                Ok(None) => self.flight.late_samples += 1,
                Err(_) => self.flight.estimator_faults += 1,
            }
        }
        gated
    }

    /// How long before the tick sample `k` (in the estimator's sensor order)
    /// was taken, s: from its time, or the configured delay.
    fn sample_age_s(&self, input: &LanderInput, k: usize) -> f64 {
        self.age_s(input, input.sample_times.as_array()[k])
    }

    /// How long before the tick a sample taken at `time_s` was taken, s;
    /// the configured delay for one without a time.
    fn age_s(&self, input: &LanderInput, time_s: Option<f64>) -> f64 {
        match time_s {
            Some(t) => (input.time_s - t).max(0.0),
            None => self.estimator.config().measurement_delay_s,
        }
    }

    /// Why the lander must hold when measurements stopped arriving, if they
    /// did (the vehicle's own first: without it nothing can be flown).
    fn lost(&self, now: f64) -> Option<AbortReason> {
        let ab = &self.config.abort;
        let imu_lost = self.estimator.config().prediction == Prediction::Imu
            && now - self.flight.imu_seen_s > ab.vehicle_timeout_s;
        if now - self.flight.vehicle_seen_s > ab.vehicle_timeout_s || imu_lost {
            Some(AbortReason::VehicleLost)
        } else if now - self.flight.platform_seen_s > ab.platform_timeout_s {
            Some(AbortReason::PlatformLost)
        } else {
            None
        }
    }

    /// Runs the phase's transitions.
    fn advance(&mut self, now: f64) {
        let x = self.estimator.vehicle();
        let lost = self.lost(now);
        match self.mode {
            Mode::Settle => {
                if now - self.flight.initialised_s >= self.config.settle_s {
                    self.switch_to_approach();
                }
            }
            Mode::Approach { .. } | Mode::GoAround { .. } => self.run_closing_in(&x, lost),
            Mode::Track(dwell) => self.run_track(now, dwell, &x, lost),
            Mode::Descend(descent) => self.run_descend(now, descent, &x, lost),
            Mode::Touchdown {
                since_s,
                touchdown_time_s,
            } => {
                if now - since_s >= self.config.touchdown.settle_s {
                    self.mode = Mode::Landed { touchdown_time_s };
                }
            }
            Mode::TakeOff { climb } => self.run_take_off(now, climb, &x, lost),
            Mode::Hold(hold) => {
                if !hold.until_resumed && lost.is_none() {
                    self.switch_to_approach();
                }
            }
            Mode::Landed { .. } | Mode::MotorsOff => {}
        }
    }

    /// The platform's prediction over the horizon: the deck itself while
    /// descending and down on it, its steady top ([`Self::station`])
    /// away from it.
    fn predict_platform(&mut self) {
        let pl = if self.mode.near_pad() {
            self.estimator.platform()
        } else {
            self.station()
        };
        let dt = self.config.control_period_s;
        for (k, slot) in self.prediction.iter_mut().enumerate() {
            *slot = pl.predict(k as f64 * dt);
        }
    }

    /// The platform the phases away from the pad fly over: over a heaving
    /// deck, its steady top ([`crate::PlatformEstimate::steady`], with
    /// [`crate::config::ApproachConfig::deck_top_sigmas`]); otherwise the
    /// estimate itself. Raised by the camera search's lift, if any.
    pub(super) fn station(&self) -> PlatformEstimate {
        let sigma_m = self.estimator.platform_sigma().position_m[2];
        let mut station = self
            .estimator
            .platform()
            .steady(self.config.approach.deck_top_sigmas * sigma_m);
        station.position_m[2] += self.flight.search_lift.0;
        station
    }

    /// The tracking point above the platform, `k` stages ahead.
    fn tracking_point(&self, k: usize) -> (Vector3<f64>, Vector3<f64>) {
        let p = &self.prediction[k];
        (
            p.position_m + Vector3::new(0.0, 0.0, self.config.approach.tracking_height_m),
            p.velocity_mps,
        )
    }
}

impl Flight {
    /// Before the first measurements, the rotors at `hover`.
    fn new(hover: Input) -> Self {
        Self {
            initialised: false,
            first_samples: (None, None),
            initialised_s: 0.0,
            last_time_s: f64::NEG_INFINITY,
            applied: hover,
            produced: hover,
            vehicle_seen_s: 0.0,
            platform_seen_s: 0.0,
            imu_seen_s: 0.0,
            go_arounds: 0,
            last_abort: None,
            nmpc_failures: 0,
            nmpc_failure_share: 0.0,
            estimator_faults: 0,
            late_samples: 0,
            descent_refusals: 0,
            descent_refusal: None,
            search_lift: (0.0, None),
        }
    }
}

/// The NMPC on `quad` as `config` asks for it, at hover.
fn controller(quad: &Quadrotor, config: &LanderConfig) -> Result<Controller, LanderError> {
    let mut nmpc_config = paper_nmpc_config(quad, config.horizon, config.condensing);
    nmpc_config.backend = config.backend;
    nmpc_config.state_weight = config.state_weight;
    nmpc_config.terminal_weight = config.terminal_weight;
    nmpc_config.input_weight = config.input_weight;
    nmpc_config.solver.time_limit_s = config.solver_time_limit_s;
    nmpc_config.sqp.tick_time_limit_s = config.tick_time_limit_s;
    nmpc_config.shedding = config.load_shedding;
    let mut model = QuadNmpcModel::new(quad.clone(), config.control_period_s);
    // Without the disturbance estimates there is no loss to read, and
    // the QP keeps the sparser pattern of a model without it.
    model.rotor_loss = config.estimator.rotor_loss_thrust && config.estimator.estimate_disturbance;
    model.torque_follows_thrust =
        config.estimator.torque_follows_thrust && config.estimator.estimate_disturbance;
    let level = Quadrotor::hover_state(&Vector3::zeros());
    Ok(Nmpc::new(model, nmpc_config, level, quad.hover_input())?)
}

/// The fixed-time planner of the descent.
fn descent_planner(config: &LanderConfig) -> Result<FixedTimePlanner, LanderError> {
    let d = &config.descent;
    let planner_config = PlannerConfig {
        touchdown_offset_m: Vector3::new(0.0, 0.0, d.gear_height_m),
        freeze_time_s: d.freeze_time_s,
        match_acceleration: true,
    };
    FixedTimePlanner::new(planner_config, 0.0).map_err(|_| LanderError::InvalidConfig {
        name: "descent",
        reason: "the planner refused the gear height or freeze time",
    })
}

fn check(input: &LanderInput) -> Result<(), LanderError> {
    let vector = |v: Option<Vector3<f64>>| v.is_some_and(|v| !v.iter().all(|x| x.is_finite()));
    let rotation = |q: Option<Vector4<f64>>| q.is_some_and(|q| quat::normalized(&q).is_none());
    let refused = [
        ("vehicle position", vector(input.vehicle_position_m)),
        ("vehicle attitude", rotation(input.vehicle_attitude)),
        ("platform position", vector(input.platform_position_m)),
        ("platform velocity", vector(input.platform_velocity_mps)),
        ("platform attitude", rotation(input.platform_attitude)),
        ("platform rates", vector(input.platform_rates_radps)),
        ("pad in camera", vector(input.pad_in_camera_m)),
        (
            "range",
            input.range_m.is_some_and(|r| !(r.is_finite() && r > 0.0)),
        ),
    ];
    if let Some((sensor, _)) = refused.into_iter().find(|(_, bad)| *bad) {
        return Err(LanderError::BadMeasurement(sensor));
    }
    check_accuracies(input)?;
    if let Some(w) = input.platform_rates_radps
        && w.norm() > crate::MAX_PLATFORM_RATE_RADPS
    {
        return Err(LanderError::ImplausibleMeasurement {
            sensor: "platform rates",
            value: w.norm(),
            limit: crate::MAX_PLATFORM_RATE_RADPS,
        });
    }
    if let Some(imu) = &input.imu {
        imu.validate().map_err(LanderError::BadImu)?;
    }
    check_sample_times(input)
}

/// Every reported accuracy finite, positive and within
/// [`crate::MAX_POSITION_ACCURACY_M`], and given with its sample.
fn check_accuracies(input: &LanderInput) -> Result<(), LanderError> {
    let reports = [
        (
            "vehicle position accuracy",
            input.vehicle_position_accuracy_m,
            input.vehicle_position_m.is_some(),
        ),
        (
            "platform position accuracy",
            input.platform_position_accuracy_m,
            input.platform_position_m.is_some(),
        ),
    ];
    for (sensor, accuracy, with_sample) in reports {
        let Some(a) = accuracy else { continue };
        if !a.iter().all(|x| x.is_finite() && *x > 0.0) {
            return Err(LanderError::BadMeasurement(sensor));
        }
        if a.max() > crate::MAX_POSITION_ACCURACY_M {
            return Err(LanderError::ImplausibleMeasurement {
                sensor,
                value: a.max(),
                limit: crate::MAX_POSITION_ACCURACY_M,
            });
        }
        if !with_sample {
            return Err(LanderError::AccuracyWithoutSample(sensor));
        }
    }
    Ok(())
}

/// Every sample's time finite and not after the tick's.
fn check_sample_times(input: &LanderInput) -> Result<(), LanderError> {
    const SENSORS: [&str; crate::estimator::SENSORS] = [
        "vehicle position",
        "vehicle attitude",
        "platform position",
        "platform velocity",
        "pad in camera",
        "range",
    ];
    let st = &input.sample_times;
    let deck = [
        ("platform attitude", st.platform_attitude_s),
        ("platform rates", st.platform_rates_s),
    ];
    let now = input.time_s;
    for (sensor, time) in SENSORS.into_iter().zip(st.as_array()).chain(deck) {
        if let Some(t) = time
            && !(t.is_finite() && t <= now)
        {
            return Err(LanderError::BadSampleTime {
                sensor,
                time_s: t,
                now_s: now,
            });
        }
    }
    Ok(())
}

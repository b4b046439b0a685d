//! The per-tick landing state machine.

mod climb;
mod control;
mod noise;
mod phases;

use climb::Climb;
use noise::NoiseBaseline;

use mjt::{FixedTimePlanner, PlannerConfig, VehicleLimits};
use nalgebra::{Vector3, Vector4};
use nmpc::Nmpc;
use quad_model::{Input, MotorLag, POS, Quadrotor, State, VEL};

use crate::config::validate;
use crate::io::{AbortReason, LanderInput, LanderOutput, Phase, Telemetry};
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
    state: MachineState,
}

/// Everything that changes from tick to tick besides the buffers.
#[derive(Debug, Clone, Copy)]
struct MachineState {
    phase: Phase,
    initialised: bool,
    /// When the first measurements arrived, s.
    initialised_s: f64,
    last_time_s: f64,
    /// The command last sent.
    applied: Input,
    /// What the rotors produce now (the command through the motor lag).
    produced: Input,
    vehicle_seen_s: f64,
    platform_seen_s: f64,
    dwell_since_s: Option<f64>,
    /// The estimated angular disturbance when the dwell clock started, rad/s^2.
    dwell_alpha: Vector3<f64>,
    /// Smoothed track errors `(time, position m, velocity m/s)`.
    dwell_errors: Option<(f64, f64, f64)>,
    touchdown_time_s: Option<f64>,
    /// The platform estimate the current descent plan was made with, and when.
    descent_platform: (PlatformEstimate, f64),
    /// The estimated angular disturbance when the descent began, rad/s^2.
    descent_alpha: Vector3<f64>,
    touched_down_s: f64,
    /// Since when the estimate has put the descending vehicle on the pad, s.
    contact_since_s: Option<f64>,
    hold_position_m: Vector3<f64>,
    /// A hold's horizontal brake: when it began, s, and the velocity it
    /// began at, ENU, m/s (the hold point is where it ends).
    hold_brake: (f64, Vector3<f64>),
    go_arounds: u32,
    last_abort: Option<AbortReason>,
    nmpc_failures: u32,
    estimator_faults: u32,
    /// The vertical profile of a take-off, go-around, hold or approach.
    climb: Climb,
    /// The estimated disturbances (linear, angular) when this descent's
    /// estimate first put the vehicle within reach of the pad: what the
    /// lander restores when it leaves the pad (see `leave_pad`).
    pre_contact_disturbances: Option<(Vector3<f64>, Vector3<f64>)>,
    /// Each position sensor's recent noise, against which a burst is judged.
    noise_baseline: NoiseBaseline,
}

impl std::fmt::Debug for Lander {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lander")
            .field("phase", &self.state.phase)
            .field("estimator", &self.estimator)
            .finish()
    }
}

impl Lander {
    /// Validates `config` and builds estimator, planner and controller.
    pub fn new(config: LanderConfig) -> Result<Self, LanderError> {
        validate(&config)?;
        config.thrust_map.validate()?;
        let quad = Quadrotor::new(config.vehicle.clone())?;
        let hover = quad.hover_input();
        let level = Quadrotor::hover_state(&Vector3::zeros());
        // The filter is built now and re-initialised from the first
        // measurements, so that the first tick allocates nothing either.
        let estimator = Estimator::new(
            &quad,
            &config.estimator,
            &Vector3::zeros(),
            &Vector4::new(1.0, 0.0, 0.0, 0.0),
            &Vector3::zeros(),
        )?;
        let mut nmpc_config = paper_nmpc_config(&quad, config.horizon, config.condensing);
        nmpc_config.backend = config.backend;
        nmpc_config.state_weight = config.state_weight;
        nmpc_config.terminal_weight = config.terminal_weight;
        nmpc_config.input_weight = config.input_weight;
        nmpc_config.solver.time_limit_s = config.solver_time_limit_s;
        let mut model = QuadNmpcModel::new(quad.clone(), config.control_period_s);
        // Without the disturbance estimates there is no loss to read, and
        // the QP keeps the sparser pattern of a model without it.
        model.rotor_loss =
            config.estimator.rotor_loss_thrust && config.estimator.estimate_disturbance;
        let nmpc = Nmpc::new(model, nmpc_config, level, hover)?;
        let planner = FixedTimePlanner::new(
            PlannerConfig {
                touchdown_offset_m: Vector3::new(0.0, 0.0, config.descent.gear_height_m),
                freeze_time_s: config.descent.freeze_time_s,
                match_acceleration: true,
            },
            0.0,
        )
        .map_err(|_| LanderError::InvalidConfig {
            name: "descent",
            reason: "the planner refused the gear height or freeze time",
        })?;
        let limits = descent_limits(&quad, &config);
        limits.validate().map_err(|_| LanderError::InvalidConfig {
            name: "descent",
            reason: "the descent's vehicle limits leave nothing feasible",
        })?;
        let n = config.horizon;
        let noise_baseline = NoiseBaseline::new(&estimator.noise());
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
            state: MachineState {
                phase: Phase::Settle,
                initialised_s: 0.0,
                initialised: false,
                last_time_s: f64::NEG_INFINITY,
                applied: hover,
                produced: hover,
                vehicle_seen_s: 0.0,
                platform_seen_s: 0.0,
                dwell_since_s: None,
                dwell_alpha: Vector3::zeros(),
                dwell_errors: None,
                touchdown_time_s: None,
                descent_platform: (PlatformEstimate::default(), 0.0),
                descent_alpha: Vector3::zeros(),
                touched_down_s: 0.0,
                contact_since_s: None,
                hold_position_m: Vector3::zeros(),
                hold_brake: (0.0, Vector3::zeros()),
                go_arounds: 0,
                last_abort: None,
                nmpc_failures: 0,
                estimator_faults: 0,
                climb: Climb::default(),
                pre_contact_disturbances: None,
                noise_baseline,
            },
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LanderConfig {
        &self.config
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.state.phase
    }

    /// The estimator (vehicle and platform estimates, noise estimates).
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// The platform's predicted states over the horizon of the last tick
    /// (`N + 1`, one per controller period from the tick's time).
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
        match self.state.phase {
            Phase::Descend | Phase::Touchdown | Phase::Landed => self.planner.plan(),
            _ => None,
        }
    }

    /// Lifts off again after a landing: from the next tick the vehicle
    /// climbs to the tracking point above the platform ([`Phase::TakeOff`]),
    /// tracks it and lands again, with a fresh go-around budget --
    /// the landing cycle of a vehicle that works from a moving base. Only
    /// from [`Phase::Landed`]; in any other phase it is an error and
    /// changes nothing.
    pub fn take_off(&mut self) -> Result<(), LanderError> {
        if self.state.phase != Phase::Landed {
            return Err(LanderError::NotLanded(self.state.phase));
        }
        // Not `leave_pad`: with the motors off the filter predicts as
        // hovering (the pad carries the weight) and learns little there,
        // and restoring the estimates of before the contact cost three of
        // 58 landings of the ten-minute landing cycle (measured, with an
        // earlier form of the rotor-loss reading).
        self.state.pre_contact_disturbances = None;
        self.start_climb(self.estimator.vehicle()[POS + 2], 0.0);
        let s = &mut self.state;
        s.touchdown_time_s = None;
        s.contact_since_s = None;
        s.go_arounds = 0;
        s.last_abort = None;
        s.nmpc_failures = 0;
        // The controller's last plan is from before the landing.
        self.nmpc.reset();
        self.enter(Phase::TakeOff);
        Ok(())
    }

    /// Puts back the disturbances estimated before this descent's contact,
    /// if it came within reach of the pad. The filter knows no contact: on
    /// the pad it takes the pad's push and drag (a platform accelerating
    /// under the skids) for disturbances, and a vehicle that left the pad
    /// with them flew against forces that had gone (one fell back onto
    /// the pad at 0.62 m/s: fault Monte Carlo, seed 529).
    fn leave_pad(&mut self) {
        if let Some((d, alpha)) = self.state.pre_contact_disturbances.take() {
            // Only non-finite values are refused, and these were estimates.
            let _ = self.estimator.set_disturbances(&d, &alpha);
        }
    }

    /// Starts the climb of a take-off, go-around or hold from height `z_m`
    /// (ENU) and vertical speed `vz_mps` (ENU; relative to the platform
    /// inside) to the tracking height over the platform, from now.
    fn start_climb(&mut self, z_m: f64, vz_mps: f64) {
        let pl = self.estimator.platform();
        let above_m = z_m - pl.position_m[2];
        let mut rate_mps = vz_mps - pl.velocity_mps[2];
        if above_m <= self.config.descent.gear_height_m {
            // Estimated on (or in) the pad: the filter knows no contact
            // and takes the pad's push for disturbances, so its sink is
            // not braked for (a brake from such a sink leapt 0.4 m).
            rate_mps = rate_mps.max(0.0);
        }
        let from = [above_m, rate_mps];
        self.set_climb(from, self.config.approach.take_off_duration_s);
    }

    /// The climb (see [`Climb`]) from now, over the platform.
    fn set_climb(&mut self, from: [f64; 2], duration_s: f64) {
        let a = self.config.approach;
        self.state.climb = Climb::new(
            self.state.last_time_s,
            from,
            a.tracking_height_m,
            duration_s,
            a.climb_brake_mps2,
        );
    }

    /// Starts the approach's vertical profile, the floor under its carrot:
    /// from the vehicle's height and climb rate over the platform (a hold
    /// may hand over mid-climb) to the tracking height, never faster than
    /// the approach speed. The carrot alone, re-anchored on the vehicle
    /// each tick, followed vehicles that sank while they chased the
    /// platform down to the ground (two in 1500 fault trials, after a hold
    /// or a go-around). As the reference itself the profile made one
    /// sensor-fault landing's QP hit its iteration limit; as a floor it
    /// leaves an approach from above as it was.
    fn start_approach_profile(&mut self) {
        let a = self.config.approach;
        let x = self.estimator.vehicle();
        let pl = self.estimator.platform();
        let from_m = x[POS + 2] - pl.position_m[2];
        let rising_mps = (x[VEL + 2] - pl.velocity_mps[2]).max(0.0);
        // A rest-to-rest quintic peaks at 1.875 times its mean speed.
        let duration_s = (1.875 * (a.tracking_height_m - from_m).abs() / a.approach_speed_mps)
            .max(a.take_off_duration_s);
        self.set_climb([from_m, rising_mps], duration_s);
    }

    /// Whether the estimated skid clearance over the platform is within
    /// [`crate::TouchdownConfig::confirm_hysteresis_m`] of where contact
    /// is presumed: the vehicle may be on the pad.
    pub(super) fn within_reach_of_pad(&self) -> bool {
        let z = self.estimator.vehicle()[POS + 2];
        let pad = self.estimator.platform().position_m[2];
        let td = self.config.touchdown;
        z - pad - self.config.descent.gear_height_m <= td.clearance_m + td.confirm_hysteresis_m
    }

    /// One control tick. Bad input is an error and changes nothing.
    pub fn tick(&mut self, input: &LanderInput) -> Result<LanderOutput, LanderError> {
        let now = input.time_s;
        if !(now.is_finite() && now > self.state.last_time_s) {
            return Err(LanderError::TimeNotIncreasing {
                now_s: now,
                previous_s: self.state.last_time_s,
            });
        }
        check(input)?;
        let mut rejected = [false; 4];
        let mut dt = 0.0;
        if self.state.initialised {
            dt = now - self.state.last_time_s;
            let (mean, end) = self.motor_response(dt);
            if self.estimator.predict(&mean, dt).is_err() {
                self.state.estimator_faults += 1;
            }
            self.state.produced = end;
        } else {
            let (Some(p), Some(q), Some(pp)) = (
                input.vehicle_position_m,
                input.vehicle_attitude,
                input.platform_position_m,
            ) else {
                return Err(LanderError::NotInitialised);
            };
            self.estimator.reinitialise(&p, &q, &pp)?;
            self.state.initialised = true;
            self.state.initialised_s = now;
            self.state.hold_position_m = p;
            self.state.noise_baseline = NoiseBaseline::new(&self.estimator.noise());
        }
        self.state.last_time_s = now;
        // The pad's push on the skids, and its end at lift-off, are torques
        // the filter would take for a fault; so are the settling estimate's
        // first innovations.
        let airborne = !matches!(
            self.state.phase,
            Phase::Settle | Phase::Touchdown | Phase::Landed
        );
        let watch = airborne && !self.within_reach_of_pad();
        self.estimator.watch_angular_faults(watch);
        self.measure(input, &mut rejected);
        let noise = self.estimator.noise();
        let td = &self.config.touchdown;
        self.state.noise_baseline.update(&noise, dt, td);
        self.predict_platform();
        self.advance_phase(now);
        let (command, solver, qp_iterations, solve_time_s) = self.control();
        // Once down, the pad carries the weight: predict as if hovering.
        self.state.applied = if command.motors_off {
            self.hover
        } else {
            Input::new(
                command.thrust_n,
                command.torque_nm[0],
                command.torque_nm[1],
                command.torque_nm[2],
            )
        };
        let s = &self.state;
        Ok(LanderOutput {
            command,
            phase: s.phase,
            telemetry: Telemetry {
                vehicle: self.estimator.vehicle(),
                platform: self.estimator.platform(),
                platform_sigma: self.estimator.platform_sigma(),
                relative_sigma_m: self.estimator.relative_position_sigma_m(),
                noise: self.estimator.noise(),
                disturbance_mps2: self.estimator.disturbance_mps2(),
                angular_disturbance_radps2: self.estimator.angular_disturbance_radps2(),
                reference_position_m: self.ref_states[0].fixed_rows::<3>(POS).into_owned(),
                reference_velocity_mps: self.ref_states[0].fixed_rows::<3>(VEL).into_owned(),
                solver,
                qp_iterations,
                solve_time_s,
                touchdown_time_s: s.touchdown_time_s,
                go_arounds: s.go_arounds,
                last_abort: s.last_abort,
                rejected,
                estimator_faults: s.estimator_faults,
                angular_faults: self.estimator.angular_faults(),
            },
        })
    }

    /// The wrench the rotors produce over the last `dt_s`, through the
    /// vehicle's first-order motor lag: its mean over the interval (what
    /// the prediction integrates) and its value at the end. Without it the
    /// estimate runs ahead of a vehicle whose thrust is still rising, and
    /// the descent lands early.
    fn motor_response(&self, dt_s: f64) -> (Input, Input) {
        MotorLag::new(self.quad.params().motor_time_constant_s).mean_and_end(
            &self.state.produced,
            &self.state.applied,
            dt_s,
        )
    }

    fn measure(&mut self, input: &LanderInput, rejected: &mut [bool; 4]) {
        let now = input.time_s;
        let e = &mut self.estimator;
        let results = [
            input
                .vehicle_position_m
                .map(|z| e.update_vehicle_position(&z)),
            input
                .vehicle_attitude
                .map(|z| e.update_vehicle_attitude(&z)),
            input
                .platform_position_m
                .map(|z| e.update_platform_position(&z)),
            input
                .platform_velocity_mps
                .map(|z| e.update_platform_velocity(&z)),
        ];
        for (slot, r) in results.into_iter().enumerate() {
            match r {
                Some(Ok(report)) => rejected[slot] = report.rejected,
                Some(Err(_)) => self.state.estimator_faults += 1,
                None => {}
            }
        }
        if input.vehicle_position_m.is_some() {
            self.state.vehicle_seen_s = now;
        }
        if input.platform_position_m.is_some() {
            self.state.platform_seen_s = now;
        }
    }

    fn predict_platform(&mut self) {
        let pl = self.estimator.platform();
        let dt = self.config.control_period_s;
        for (k, slot) in self.prediction.iter_mut().enumerate() {
            *slot = pl.predict(k as f64 * dt);
        }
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

/// What the descent may ask of the vehicle.
fn descent_limits(quad: &Quadrotor, config: &LanderConfig) -> VehicleLimits {
    let (f_lo, f_hi) = quad.allocation().collective_thrust_range_n();
    let margin = config.descent.thrust_margin;
    let mid = 0.5 * (f_lo + f_hi);
    let p = quad.params();
    VehicleLimits {
        mass_kg: p.mass_kg,
        gravity_mps2: p.gravity_mps2,
        thrust_min_n: mid - margin * (mid - f_lo),
        thrust_max_n: mid + margin * (f_hi - mid),
        tilt_max_rad: config.descent.tilt_max_rad,
        body_rate_max_radps: config.descent.body_rate_max_radps,
        torque_max_nm: Vector3::from_fn(|j, _| quad.allocation().torque_authority_nm(mid, j)),
        torque_model: None,
    }
}

fn check(input: &LanderInput) -> Result<(), LanderError> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if input
        .vehicle_position_m
        .is_some_and(|z| !finite(z.as_slice()))
    {
        return Err(LanderError::BadMeasurement("vehicle position"));
    }
    if input
        .vehicle_attitude
        .is_some_and(|q| quad_model::quat::normalized(&q).is_none())
    {
        return Err(LanderError::BadMeasurement("vehicle attitude"));
    }
    if input
        .platform_position_m
        .is_some_and(|z| !finite(z.as_slice()))
    {
        return Err(LanderError::BadMeasurement("platform position"));
    }
    if input
        .platform_velocity_mps
        .is_some_and(|z| !finite(z.as_slice()))
    {
        return Err(LanderError::BadMeasurement("platform velocity"));
    }
    Ok(())
}

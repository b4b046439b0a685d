//! The per-tick landing state machine.

use mjt::{BoundaryState, FixedTimePlanner, PlannerConfig, VehicleLimits};
use nalgebra::{Vector3, Vector4};
use nmpc::{Nmpc, Reference, TickStatus};
use quad_model::{Input, POS, QUAT, Quadrotor, RATE, State, VEL, quat};

use crate::config::validate;
use crate::io::{AbortReason, Command, LanderInput, LanderOutput, Phase, Telemetry};
use crate::{
    Estimator, LanderConfig, LanderError, PlatformEstimate, QuadNmpcModel, paper_nmpc_config,
    reference_state,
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
    last_time_s: f64,
    applied: Input,
    vehicle_seen_s: f64,
    platform_seen_s: f64,
    dwell_since_s: Option<f64>,
    touchdown_time_s: Option<f64>,
    /// The platform estimate the current descent plan was made with, and when.
    descent_platform: (PlatformEstimate, f64),
    touched_down_s: f64,
    hold_position_m: Vector3<f64>,
    go_arounds: u32,
    last_abort: Option<AbortReason>,
    nmpc_failures: u32,
    estimator_faults: u32,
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
        let nmpc = Nmpc::new(
            QuadNmpcModel {
                quad: quad.clone(),
                dt_s: config.control_period_s,
            },
            nmpc_config,
            level,
            hover,
        )?;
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
                phase: Phase::Approach,
                initialised: false,
                last_time_s: f64::NEG_INFINITY,
                applied: hover,
                vehicle_seen_s: 0.0,
                platform_seen_s: 0.0,
                dwell_since_s: None,
                touchdown_time_s: None,
                descent_platform: (PlatformEstimate::default(), 0.0),
                touched_down_s: 0.0,
                hold_position_m: Vector3::zeros(),
                go_arounds: 0,
                last_abort: None,
                nmpc_failures: 0,
                estimator_faults: 0,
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
        let mut rejected = [false; 3];
        if self.state.initialised {
            let dt = now - self.state.last_time_s;
            if self.estimator.predict(&self.state.applied, dt).is_err() {
                self.state.estimator_faults += 1;
            }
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
            self.state.hold_position_m = p;
        }
        self.state.last_time_s = now;
        self.measure(input, &mut rejected);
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
                noise: self.estimator.noise(),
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
            },
        })
    }

    fn measure(&mut self, input: &LanderInput, rejected: &mut [bool; 3]) {
        let now = input.time_s;
        let e = &mut self.estimator;
        let results = [
            input.vehicle_position_m.map(|z| e.update_vehicle_position(&z)),
            input.vehicle_attitude.map(|z| e.update_vehicle_attitude(&z)),
            input.platform_position_m.map(|z| e.update_platform_position(&z)),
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

    fn advance_phase(&mut self, now: f64) {
        let x = self.estimator.vehicle();
        let p = x.fixed_rows::<3>(POS).into_owned();
        let v = x.fixed_rows::<3>(VEL).into_owned();
        let ab = self.config.abort;
        let platform_lost = now - self.state.platform_seen_s > ab.platform_timeout_s;
        let vehicle_lost = now - self.state.vehicle_seen_s > ab.vehicle_timeout_s;
        let (target, target_v) = self.tracking_point(0);
        let to_target = (target - p).norm();
        let a = self.config.approach;
        match self.state.phase {
            Phase::Approach | Phase::Track | Phase::GoAround => {
                if platform_lost || vehicle_lost {
                    let reason = if vehicle_lost {
                        AbortReason::VehicleLost
                    } else {
                        AbortReason::PlatformLost
                    };
                    self.hold(p, reason);
                } else if self.state.phase != Phase::Track {
                    if to_target < a.capture_radius_m {
                        self.enter(Phase::Track);
                    }
                } else if to_target > 2.0 * a.capture_radius_m {
                    // Lost the platform's pace: close in again.
                    self.enter(Phase::Approach);
                } else if to_target < a.dwell_position_tolerance_m
                    && (v - target_v).norm() < a.dwell_velocity_tolerance_mps
                {
                    let since = *self.state.dwell_since_s.get_or_insert(now);
                    if now - since >= a.dwell_s {
                        self.try_descend(now, &x);
                    }
                } else {
                    self.state.dwell_since_s = None;
                }
            }
            Phase::Descend => self.descend(now, &x, platform_lost, vehicle_lost),
            Phase::Touchdown => {
                if now - self.state.touched_down_s >= self.config.touchdown.settle_s {
                    self.state.phase = Phase::Landed;
                }
            }
            Phase::Landed => {}
            Phase::Hold => {
                let used_up = self.state.last_abort == Some(AbortReason::TooManyGoArounds);
                if !used_up && !platform_lost && !vehicle_lost {
                    self.enter(Phase::Approach);
                }
            }
        }
    }

    fn enter(&mut self, phase: Phase) {
        self.state.phase = phase;
        self.state.dwell_since_s = None;
    }

    fn hold(&mut self, at: Vector3<f64>, reason: AbortReason) {
        self.state.hold_position_m = at;
        self.state.last_abort = Some(reason);
        self.state.touchdown_time_s = None;
        self.enter(Phase::Hold);
    }

    /// Abandons the descent: go around, or hold when go-arounds are used up.
    fn abort(&mut self, reason: AbortReason, at: Vector3<f64>) {
        self.state.touchdown_time_s = None;
        self.state.go_arounds += 1;
        if self.state.go_arounds > self.config.abort.max_go_arounds {
            self.hold(at, AbortReason::TooManyGoArounds);
        } else {
            self.state.last_abort = Some(reason);
            self.enter(Phase::GoAround);
        }
    }

    /// Where the descent must end: the platform at `t_s`, sinking; past
    /// the prescribed touchdown time the reference keeps sinking into the
    /// pad until contact is detected.
    fn touchdown_target(&self, now: f64) -> impl Fn(f64) -> BoundaryState + use<> {
        let pl = self.estimator.platform();
        let sink = self.config.descent.sink_rate_mps;
        let t_f = self.state.touchdown_time_s.unwrap_or(f64::INFINITY);
        move |t_s: f64| {
            let s = pl.predict(t_s - now);
            let late = (t_s - t_f).max(0.0);
            BoundaryState {
                position_m: s.position_m - Vector3::new(0.0, 0.0, sink * late),
                velocity_mps: s.velocity_mps - Vector3::new(0.0, 0.0, sink),
                acceleration_mps2: s.acceleration_mps2,
            }
        }
    }

    fn deck(&self) -> Option<mjt::DeckProfile> {
        let pl = self.estimator.platform();
        mjt::DeckProfile::new(
            pl.position_m[2],
            pl.velocity_mps[2],
            pl.acceleration_mps2[2],
            0.0,
            self.config.descent.gear_height_m,
        )
        .ok()
    }

    fn try_descend(&mut self, now: f64, x: &State) {
        let t_f = now + self.config.descent.duration_s;
        if self.planner.reset(t_f).is_err() {
            return;
        }
        let start = BoundaryState::new(
            x.fixed_rows::<3>(POS).into_owned(),
            x.fixed_rows::<3>(VEL).into_owned(),
        );
        let target = self.touchdown_target(now);
        let deck = self.deck();
        let limits = self.limits;
        let feasible = self
            .planner
            .replan_if(now, &start, &target, |traj| {
                mjt::check(traj, &limits, deck.as_ref()).is_ok_and(|f| f.verdict.is_feasible())
            })
            .is_ok_and(|(_, fresh)| fresh);
        if feasible {
            self.state.descent_platform = (self.estimator.platform(), now);
            self.state.touchdown_time_s = Some(t_f);
            self.state.nmpc_failures = 0;
            self.enter(Phase::Descend);
        } else {
            // Keep tracking; the dwell clock restarts.
            self.state.dwell_since_s = None;
        }
    }

    fn descend(&mut self, now: f64, x: &State, platform_lost: bool, vehicle_lost: bool) {
        let p = x.fixed_rows::<3>(POS).into_owned();
        let v = x.fixed_rows::<3>(VEL).into_owned();
        let ab = self.config.abort;
        let tilt = quat::tilt(&x.fixed_rows::<4>(QUAT).into_owned());
        let t_f = self.state.touchdown_time_s.unwrap_or(now);
        let reason = if platform_lost {
            Some(AbortReason::PlatformLost)
        } else if vehicle_lost {
            Some(AbortReason::VehicleLost)
        } else if tilt > ab.tilt_max_rad {
            Some(AbortReason::Tilt)
        } else if self.state.nmpc_failures >= ab.max_nmpc_failures {
            Some(AbortReason::ControllerFailures)
        } else {
            None
        };
        if let Some(r) = reason {
            return self.abort(r, p);
        }
        // Replan from where the previous plan puts the vehicle now relative
        // to the platform, carried over to the newest platform estimate, to
        // where the platform will be at the fixed touchdown time. The
        // platform's prediction is a polynomial of degree <= 2, which adds no
        // jerk: the relative part of the plan is unchanged (the tail of a
        // minimum-jerk solution is the minimum-jerk solution from its own
        // state), so a change of estimate moves the whole descent with the
        // platform instead of bending its last instants.
        let Some(previous) = self.planner.plan().copied() else {
            return self.abort(AbortReason::InfeasibleDescent, p);
        };
        let here = previous.trajectory.sample(now - previous.start_time_s);
        let (then, then_s) = self.state.descent_platform;
        let old = then.predict(now - then_s);
        let new = self.estimator.platform();
        let start = BoundaryState {
            position_m: here.position_m - old.position_m + new.position_m,
            velocity_mps: here.velocity_mps - old.velocity_mps + new.velocity_mps,
            acceleration_mps2: here.acceleration_mps2 - old.acceleration_mps2
                + new.acceleration_mps2,
        };
        if (p - start.position_m).norm() > ab.descent_tracking_error_m {
            return self.abort(AbortReason::TrackingError, p);
        }
        let target = self.touchdown_target(now);
        let deck = self.deck();
        let limits = self.limits;
        // A replan that fails the check is not taken: the last feasible plan
        // is held, and the descent is abandoned only once that plan no longer
        // ends where the platform is predicted to be.
        let held = self.planner.replan_if(now, &start, &target, |traj| {
            mjt::check(traj, &limits, deck.as_ref()).is_ok_and(|f| f.verdict.is_feasible())
        });
        let drift = match held {
            Ok((plan, fresh)) => {
                if fresh {
                    self.state.descent_platform = (new, now);
                }
                let end = plan.trajectory.sample(plan.trajectory.duration_s()).position_m;
                let want = target(t_f).position_m + Vector3::new(0.0, 0.0, self.config.descent.gear_height_m);
                (end - want).norm()
            }
            Err(_) => f64::INFINITY,
        };
        if drift > self.config.descent.max_endpoint_drift_m {
            return self.abort(AbortReason::InfeasibleDescent, p);
        }
        let pl = self.estimator.platform();
        let td = self.config.touchdown;
        let rel = p - pl.position_m;
        let clearance = rel[2] - self.config.descent.gear_height_m;
        let horizontal = rel.xy().norm();
        let rel_speed = (v - pl.velocity_mps).norm();
        if clearance <= td.clearance_m
            && horizontal <= td.horizontal_tolerance_m
            && rel_speed <= td.relative_speed_tolerance_mps
        {
            self.state.touched_down_s = now;
            self.enter(Phase::Touchdown);
        } else if now > t_f + ab.touchdown_grace_s {
            self.abort(AbortReason::MissedTouchdown, p);
        }
    }

    /// Fills the references for the phase and runs the NMPC.
    fn control(&mut self) -> (Command, Option<TickStatus>, u32, f64) {
        if matches!(self.state.phase, Phase::Touchdown | Phase::Landed) {
            let here = self.estimator.vehicle().fixed_rows::<3>(POS).into_owned();
            self.ref_states.fill(reference_state(&here, &Vector3::zeros()));
            return (motors_off(), None, 0, 0.0);
        }
        self.fill_references();
        let x = self.estimator.vehicle();
        let out = self.nmpc.tick(
            &x,
            &Reference {
                states: &self.ref_states,
                inputs: &self.ref_inputs,
            },
        );
        let out = match out {
            Ok(out) => out,
            Err(_) => {
                // Only non-finite estimates or references get here; the
                // estimator refuses those, so this is a last line: hover.
                self.state.nmpc_failures += 1;
                return (self.command(&self.hover, &x), None, 0, 0.0);
            }
        };
        if matches!(out.status, TickStatus::Fallback(_)) {
            self.state.nmpc_failures += 1;
        } else {
            self.state.nmpc_failures = 0;
        }
        (
            self.command(&out.input, &x),
            Some(out.status),
            out.qp_iterations,
            out.tick_time_s,
        )
    }

    /// The attitude (zero yaw) and input that produce acceleration `a`
    /// exactly: thrust `m ||a + g e3||` along the body z axis.
    fn feedforward(&self, a: &Vector3<f64>) -> (Vector4<f64>, Input) {
        let params = self.quad.params();
        let f = a + Vector3::new(0.0, 0.0, params.gravity_mps2);
        let norm = f.norm();
        let z = if f[2] > 1e-6 { f / norm } else { Vector3::z() };
        // The shortest rotation taking e3 to z: about e3 x z by acos(z3).
        let axis = Vector3::new(-z[1], z[0], 0.0);
        let s = axis.norm();
        let attitude = if s > 1e-12 {
            quat::exp(&(axis * (z[2].clamp(-1.0, 1.0).acos() / s)))
        } else {
            quat::identity()
        };
        (attitude, Input::new(params.mass_kg * norm, 0.0, 0.0, 0.0))
    }

    fn fill_references(&mut self) {
        self.ref_inputs.fill(self.hover);
        let dt = self.config.control_period_s;
        let now = self.state.last_time_s;
        let x = self.estimator.vehicle();
        let p = x.fixed_rows::<3>(POS).into_owned();
        match self.state.phase {
            Phase::Approach | Phase::GoAround => {
                // A carrot that leaves the vehicle's position towards the
                // tracking point, riding on the platform's motion, at the
                // approach speed and braking at the approach deceleration
                // so that it arrives without overshoot.
                let a = self.config.approach;
                let closing_speed =
                    |r: f64| a.approach_speed_mps.min((2.0 * a.approach_deceleration_mps2 * r).sqrt());
                let (target0, _) = self.tracking_point(0);
                let d = target0 - p;
                let mut remaining = d.norm();
                let dir = if remaining > 1e-9 { d / remaining } else { Vector3::zeros() };
                for k in 0..self.ref_states.len() {
                    let (target, target_v) = self.tracking_point(k);
                    let speed = closing_speed(remaining);
                    self.ref_states[k] =
                        reference_state(&(target - dir * remaining), &(target_v + dir * speed));
                    remaining = (remaining - speed * dt).max(0.0);
                }
            }
            Phase::Track => {
                for k in 0..self.ref_states.len() {
                    let (target, target_v) = self.tracking_point(k);
                    self.ref_states[k] = reference_state(&target, &target_v);
                }
            }
            Phase::Descend => {
                let target = self.touchdown_target(now);
                for k in 0..self.ref_states.len() {
                    let t = now + k as f64 * dt;
                    let s = self.planner.reference(t, &target).unwrap_or_default();
                    let (attitude, input) = self.feedforward(&s.acceleration_mps2);
                    let mut r = reference_state(&s.position_m, &s.velocity_mps);
                    r.fixed_rows_mut::<4>(QUAT).copy_from(&attitude);
                    self.ref_states[k] = r;
                    if k < self.ref_inputs.len() {
                        self.ref_inputs[k] = input;
                    }
                }
                return;
            }
            Phase::Hold | Phase::Touchdown | Phase::Landed => {
                let hold = reference_state(&self.state.hold_position_m, &Vector3::zeros());
                self.ref_states.fill(hold);
            }
        }
    }

    /// The command for input `u` at estimated state `x`.
    fn command(&self, u: &Input, x: &State) -> Command {
        let alloc = self.quad.allocation();
        let sat = alloc.saturate(u);
        let w = sat.wrench;
        let torque = Vector3::new(w[1], w[2], w[3]);
        let params = self.quad.params();
        let rate = nmpc::desired_body_rate(
            &params.inertia_kgm2,
            self.quad.inertia_inv(),
            &x.fixed_rows::<3>(RATE).into_owned(),
            &torque,
            self.config.control_period_s,
        );
        Command {
            thrust_n: w[0],
            torque_nm: torque,
            rotor_thrusts_n: sat.thrusts_n,
            body_rate_flu_radps: rate,
            body_rate_frd_radps: crate::frames::flu_to_frd(&rate),
            throttle: self.config.thrust_map.throttle(w[0]),
            motors_off: false,
        }
    }
}

fn motors_off() -> Command {
    Command {
        thrust_n: 0.0,
        torque_nm: Vector3::zeros(),
        rotor_thrusts_n: Vector4::zeros(),
        body_rate_flu_radps: Vector3::zeros(),
        body_rate_frd_radps: Vector3::zeros(),
        throttle: 0.0,
        motors_off: true,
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
    if input.vehicle_position_m.is_some_and(|z| !finite(z.as_slice())) {
        return Err(LanderError::BadMeasurement("vehicle position"));
    }
    if input
        .vehicle_attitude
        .is_some_and(|q| crate::estimator::unit_quaternion(&q).is_none())
    {
        return Err(LanderError::BadMeasurement("vehicle attitude"));
    }
    if input.platform_position_m.is_some_and(|z| !finite(z.as_slice())) {
        return Err(LanderError::BadMeasurement("platform position"));
    }
    Ok(())
}

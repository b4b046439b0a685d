//! References over the horizon, the NMPC call, and the command it becomes.

use nalgebra::{Vector3, Vector4};
use nmpc::{Reference, TickStatus};
use quad_model::{Input, POS, QUAT, Quadrotor, RATE, State, WeakRotor, quat};

use super::{Lander, Mode};
use crate::io::{Command, SolverReport};
use crate::reference_state;

impl Lander {
    /// Fills the references for the phase and runs the NMPC.
    pub(super) fn control(&mut self) -> (Command, SolverReport) {
        let idle = SolverReport::default();
        let x = self.estimator.vehicle();
        let here = x.fixed_rows::<3>(POS).into_owned();
        if self.mode.motors_stopped() {
            self.ref_states
                .fill(reference_state(&here, &Vector3::zeros()));
            return (motors_off(), idle);
        }
        if matches!(self.mode, Mode::Settle) {
            self.ref_states
                .fill(reference_state(&here, &Vector3::zeros()));
            return (self.command(&self.levelling_input(&x), &x), idle);
        }
        let trim = self.fill_references();
        // Offset-free control: the controller predicts with the
        // acceleration the estimator attributes to wind and drag, and with
        // the thrust's shortfall along its axis.
        let model = self.nmpc.model_mut();
        model.disturbance_mps2 = trim.acceleration_mps2;
        model.along_thrust_mps2 = trim.along_thrust_mps2;
        model.angular_disturbance_radps2 = trim.alpha_radps2;
        model.weak_rotor = trim.weak_rotor;
        let reference = Reference {
            states: &self.ref_states,
            inputs: &self.ref_inputs,
        };
        // Without a plan (the controller's first tick, or after a take-off)
        // the converged cold solve, without a deadline: every later tick is warm.
        let warm_up = !self.nmpc.is_warm();
        let out = if warm_up {
            self.nmpc.warm_up(&x, &reference)
        } else {
            self.nmpc.tick(&x, &reference)
        };
        let failed = out
            .as_ref()
            .map_or(true, |o| matches!(o.status, TickStatus::Fallback(_)));
        self.count_nmpc_failure(failed);
        // Only non-finite estimates or references make an error; the
        // estimator refuses those, so this is a last line: hover.
        let Ok(out) = out else {
            return (self.command(&self.hover, &x), idle);
        };
        let mut u = out.input;
        if matches!(self.mode, Mode::Descend(d) if d.contact.holding()) {
            // Presumed down: no more than hover, so that a vehicle the pad
            // carries is not lifted off it again.
            let hover = self.feedforward(&Vector3::zeros(), &trim).1[0];
            u[0] = u[0].min(self.config.touchdown.confirm_thrust_ratio * hover);
        }
        let report = SolverReport {
            status: Some(out.status),
            qp_iterations: out.qp_iterations,
            solve_time_s: out.tick_time_s,
            horizon: self.nmpc.active_horizon(),
            warm_up,
        };
        (self.command(&u, &x), report)
    }

    /// While settling: hover thrust and a PD torque that levels the vehicle
    /// (its yaw kept) and stops its rates, against the estimated angular
    /// disturbance ([`crate::LanderConfig::settle_attitude_bandwidth_radps`]).
    /// The NMPC waits for the filter to converge, but a vehicle nothing
    /// else stabilises (rotor thrusts commanded directly) whose centre of
    /// mass is off its rotors' centre tips over within the settling time.
    fn levelling_input(&self, x: &State) -> Input {
        let q = x.fixed_rows::<4>(QUAT).into_owned();
        let w = x.fixed_rows::<3>(RATE).into_owned();
        let forward = quat::rotation_matrix(&q).column(0).into_owned();
        let level = quat::from_euler(0.0, 0.0, forward[1].atan2(forward[0]));
        let error = quat::boxminus(&q, &level);
        let wn = self.config.settle_attitude_bandwidth_radps;
        let alpha = -error * (wn * wn)
            - w * (2.0 * SETTLE_DAMPING * wn)
            - self.estimator.angular_disturbance_radps2();
        let j = self.quad.params().inertia_kgm2;
        let torque = j * alpha + w.cross(&(j * w));
        Input::new(self.hover[0], torque[0], torque[1], torque[2])
    }

    /// Counts a tick that fell back (or not): in a row, and as a share of
    /// the recent ticks.
    fn count_nmpc_failure(&mut self, failed: bool) {
        let f = &mut self.flight;
        f.nmpc_failures = if failed { f.nmpc_failures + 1 } else { 0 };
        let blend =
            (self.config.control_period_s / self.config.abort.controller_failure_window_s).min(1.0);
        let hit = if failed { 1.0 } else { 0.0 };
        f.nmpc_failure_share += (hit - f.nmpc_failure_share) * blend;
    }

    /// Fills the references of the phase; returns the trim they cancel,
    /// which the controller's model takes too (one reading of the
    /// estimates a tick).
    fn fill_references(&mut self) -> Trim {
        let trim = self.trim();
        match self.mode {
            Mode::Approach {
                profile,
                carrot_mps,
            } => self.closing_in_references(profile, carrot_mps, false, &trim),
            Mode::GoAround { climb, carrot_mps } => {
                self.closing_in_references(climb, carrot_mps, true, &trim)
            }
            Mode::TakeOff { climb } => self.take_off_references(climb, &trim),
            Mode::Track(_) => self.track_references(&trim),
            Mode::Descend(d) => self.descend_references(&d, &trim),
            Mode::Hold(h) => self.hold_references(&h, &trim),
            // The motors are off, or the controller does not run yet.
            Mode::Settle | Mode::Touchdown { .. } | Mode::Landed { .. } | Mode::MotorsOff => {}
        }
        trim
    }

    /// The attitude (zero yaw) and input that produce acceleration `a`
    /// exactly against the estimated disturbances: thrust
    /// `m (||a + g e3 - d|| - d_z)` along the body z axis (`d_z` the
    /// estimated acceleration along that axis), and the torque that
    /// cancels the angular disturbance. Without the disturbances in the
    /// reference input, the input weight holds the vehicle off its
    /// reference by whatever the disturbance asks (centimetres at
    /// touchdown, where they decide between a soft and a hard contact).
    fn feedforward(&self, a: &Vector3<f64>, trim: &Trim) -> (Vector4<f64>, Input) {
        let params = self.quad.params();
        let f = a + Vector3::new(0.0, 0.0, params.gravity_mps2) - trim.acceleration_mps2;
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
        let thrust_n = params.mass_kg * (norm - trim.along_thrust_mps2);
        let alpha = trim.alpha_at(&self.quad, thrust_n);
        let lost_n = if trim.rotor_loss {
            self.quad.rotor_loss(&alpha).loss_n
        } else {
            0.0
        };
        let t = -(params.inertia_kgm2 * alpha);
        let constant = Input::new(thrust_n + lost_n, t[0], t[1], t[2]);
        let input = match trim.weak_rotor {
            Some(w) => w.reference_input(&self.quad, &constant),
            None => constant,
        };
        (attitude, input)
    }

    /// The weak rotor the estimated angular disturbance says there is, at
    /// the input the rotors produce now (with
    /// [`crate::estimator::EstimatorConfig::rotor_loss_thrust`]), where
    /// the whole torque does not follow the thrust already
    /// ([`crate::estimator::EstimatorConfig::torque_follows_thrust`]). Not
    /// within reach of the pad: there the angular disturbance holds the
    /// pad's push on the skids too, which read as a loss that grows with
    /// the thrust would tilt the vehicle at contact.
    fn weak_rotor(&self) -> Option<WeakRotor> {
        let e = self.estimator.config();
        if !(e.rotor_loss_thrust && e.estimate_disturbance)
            || e.torque_follows_thrust
            || self.within_reach_of_pad()
        {
            return None;
        }
        let alpha = self.estimator.angular_disturbance_radps2();
        WeakRotor::read(&self.quad, &alpha, &self.flight.produced)
    }

    /// What the references compensate: the estimator's disturbances, as
    /// the controller's model adds them.
    fn trim(&self) -> Trim {
        let e = self.estimator.config();
        Trim {
            acceleration_mps2: self.estimator.disturbance_mps2(),
            along_thrust_mps2: self.estimator.along_thrust_mps2(),
            alpha_radps2: self.estimator.angular_disturbance_at_hover_radps2(),
            torque_follows_thrust: e.torque_follows_thrust && e.estimate_disturbance,
            rotor_loss: e.rotor_loss_thrust && e.estimate_disturbance,
            weak_rotor: self.weak_rotor(),
        }
    }

    /// Stage `k`'s references: position and velocity, and the attitude and
    /// input that produce `acceleration` (zero rate).
    pub(super) fn set_stage(
        &mut self,
        k: usize,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
        acceleration: &Vector3<f64>,
        trim: &Trim,
    ) {
        let (position, velocity, acceleration) = self.above_floor(position, velocity, acceleration);
        let (attitude, input) = self.feedforward(&acceleration, trim);
        let mut r = reference_state(&position, &velocity);
        r.fixed_rows_mut::<4>(QUAT).copy_from(&attitude);
        self.ref_states[k] = r;
        if k < self.ref_inputs.len() {
            self.ref_inputs[k] = input;
        }
    }

    /// A stage's position, velocity and acceleration references, held on
    /// the floor ([`crate::config::LanderConfig::floor`]) where they
    /// would take the skids under it: with its clearance while the vehicle
    /// closes in, tracks and holds; on the way down to the pad and the
    /// climbs up from it, which start under the clearance, less the
    /// descent's press depth, as deep as the descent presses into a pad on
    /// the floor (a pad estimate that sinks far under it is still not
    /// followed, and one above it is flown as it is), and lower by the
    /// vehicle's height's uncertainty ([`crate::config::FloorConfig::descent_sigmas`]).
    fn above_floor(
        &self,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
        acceleration: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (mut p, mut v, mut a) = (*position, *velocity, *acceleration);
        if let Some(floor) = &self.config.floor {
            let clearance_m = match self.mode {
                Mode::Approach { .. } | Mode::Track(_) | Mode::Hold(_) => floor.clearance_m,
                _ => {
                    let sigma_m = self.estimator.vehicle_position_sigma_m()[2];
                    -self.config.descent.max_press_m - floor.descent_sigmas * sigma_m
                }
            };
            let lowest_m = floor.height_m + self.config.descent.gear_height_m + clearance_m;
            if p[2] < lowest_m {
                (p[2], v[2], a[2]) = (lowest_m, 0.0, 0.0);
            }
        }
        (p, v, a)
    }

    /// The command for input `u` at estimated state `x`.
    fn command(&self, u: &Input, x: &State) -> Command {
        let alloc = self.quad.allocation();
        let sat = alloc.saturate(u);
        let w = sat.wrench;
        let torque = Vector3::new(w[1], w[2], w[3]);
        let rate = self.rate_setpoint(&torque, x);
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

    /// The body-rate setpoint for the autopilot's rate loop
    /// ([`crate::config::RateLoopModel`]): `w + J^-1 (tau - w x J w) tau_r`,
    /// the paper's `w_d` with the loop's time constant `tau_r` for its
    /// control period. A loop `J dw/dt = J (w_sp - w) / tau_r` (plus the
    /// gyroscopic term) then applies the planned torque `tau` at once: the
    /// exact inverse of a first-order loop, so the NMPC keeps its torque
    /// model. Leading the planned rates by `tau_r` instead (the rate the
    /// plan reaches that much later) asks for the plan's later torques too
    /// early, and landed fewer flights (see the changelog).
    fn rate_setpoint(&self, torque: &Vector3<f64>, x: &State) -> Vector3<f64> {
        let w = x.fixed_rows::<3>(RATE).into_owned();
        self.quad
            .body_rate_setpoint(&w, torque, self.config.rate_loop.time_constant_s)
    }
}

/// Damping ratio of the settling attitude hold: no overshoot to speak of.
const SETTLE_DAMPING: f64 = 0.7;

/// The disturbances the references cancel: linear acceleration (ENU,
/// m/s^2), the angular one (body FLU, rad/s^2) and the thrust it says a
/// weak rotor lost.
pub(super) struct Trim {
    pub(super) acceleration_mps2: Vector3<f64>,
    /// The acceleration along the thrust axis, m/s^2.
    pub(super) along_thrust_mps2: f64,
    /// At the hover thrust where it follows the thrust.
    pub(super) alpha_radps2: Vector3<f64>,
    /// [`crate::estimator::EstimatorConfig::torque_follows_thrust`].
    pub(super) torque_follows_thrust: bool,
    /// Whether the angular disturbance is read as a rotor's lost thrust
    /// ([`crate::estimator::EstimatorConfig::rotor_loss_thrust`]).
    pub(super) rotor_loss: bool,
    /// That rotor, its loss in proportion to its thrust.
    pub(super) weak_rotor: Option<WeakRotor>,
}

impl Trim {
    /// The angular disturbance at the collective `thrust_n`.
    fn alpha_at(&self, quad: &Quadrotor, thrust_n: f64) -> Vector3<f64> {
        self.alpha_radps2 * crate::control::torque_share(quad, self.torque_follows_thrust, thrust_n)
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

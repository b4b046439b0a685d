//! References over the horizon, the NMPC call, and the command it becomes.

use nalgebra::{Vector3, Vector4};
use nmpc::{Reference, TickStatus};
use quad_model::{Input, POS, QUAT, RATE, State, quat};

use super::Lander;
use crate::io::{Command, Phase};
use crate::reference_state;
use quad_model::WeakRotor;

impl Lander {
    /// Fills the references for the phase and runs the NMPC.
    pub(super) fn control(&mut self) -> (Command, Option<TickStatus>, u32, f64) {
        if matches!(self.state.phase, Phase::Touchdown | Phase::Landed) {
            let here = self.estimator.vehicle().fixed_rows::<3>(POS).into_owned();
            self.ref_states
                .fill(reference_state(&here, &Vector3::zeros()));
            return (motors_off(), None, 0, 0.0);
        }
        let x = self.estimator.vehicle();
        if self.state.phase == Phase::Settle {
            let here = x.fixed_rows::<3>(POS).into_owned();
            self.ref_states
                .fill(reference_state(&here, &Vector3::zeros()));
            let mut hold = self.command(&self.hover, &x);
            hold.body_rate_flu_radps = Vector3::zeros();
            hold.body_rate_frd_radps = Vector3::zeros();
            return (hold, None, 0, 0.0);
        }
        let trim = self.fill_references();
        // Offset-free control: the controller predicts with the
        // acceleration the estimator attributes to wind and drag.
        let model = self.nmpc.model_mut();
        model.disturbance_mps2 = self.estimator.disturbance_mps2();
        model.angular_disturbance_radps2 = self.estimator.angular_disturbance_radps2();
        model.weak_rotor = trim.weak_rotor;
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
        let mut u = out.input;
        if self.state.phase == Phase::Descend && self.state.contact_since_s.is_some() {
            // Presumed down: no more than hover, so that a vehicle the pad
            // carries is not lifted off it again.
            let hover = self.feedforward(&Vector3::zeros(), &trim).1[0];
            u[0] = u[0].min(self.config.touchdown.confirm_thrust_ratio * hover);
        }
        (
            self.command(&u, &x),
            Some(out.status),
            out.qp_iterations,
            out.tick_time_s,
        )
    }

    /// The attitude (zero yaw) and input that produce acceleration `a`
    /// exactly against the estimated disturbances: thrust
    /// `m ||a + g e3 - d||` along the body z axis, and the torque that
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
        let t = trim.torque_nm;
        let constant = Input::new(params.mass_kg * norm + trim.lost_thrust_n, t[0], t[1], t[2]);
        let input = match trim.weak_rotor {
            Some(w) => w.reference_input(&self.quad, &constant),
            None => constant,
        };
        (attitude, input)
    }

    /// The weak rotor the estimated angular disturbance says there is, at
    /// the input the rotors produce now (with
    /// [`crate::EstimatorConfig::rotor_loss_thrust`]). Not within reach of
    /// the pad: there the angular disturbance holds the pad's push on the
    /// skids too, and read as a loss that grows with the thrust it tilted
    /// vehicles over 10 degrees at contact (2 of 200 trials in the paper's
    /// conditions).
    fn weak_rotor(&self) -> Option<WeakRotor> {
        let e = self.estimator.config();
        if !(e.rotor_loss_thrust && e.estimate_disturbance) || self.within_reach_of_pad() {
            return None;
        }
        let alpha = self.estimator.angular_disturbance_radps2();
        WeakRotor::read(&self.quad, &alpha, &self.state.produced)
    }

    /// What the references compensate: the estimator's disturbances, as
    /// the controller's model adds them.
    fn trim(&self) -> Trim {
        let alpha = self.estimator.angular_disturbance_radps2();
        Trim {
            acceleration_mps2: self.estimator.disturbance_mps2(),
            torque_nm: -(self.quad.params().inertia_kgm2 * alpha),
            lost_thrust_n: self.estimator.lost_thrust_n(),
            weak_rotor: self.weak_rotor(),
        }
    }

    /// Stage `k`'s references: position and velocity, and the attitude and
    /// input that produce `acceleration` (zero rate).
    fn set_stage(
        &mut self,
        k: usize,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
        acceleration: &Vector3<f64>,
        trim: &Trim,
    ) {
        let (attitude, input) = self.feedforward(acceleration, trim);
        let mut r = reference_state(position, velocity);
        r.fixed_rows_mut::<4>(QUAT).copy_from(&attitude);
        self.ref_states[k] = r;
        if k < self.ref_inputs.len() {
            self.ref_inputs[k] = input;
        }
    }

    /// Fills the references; returns the trim they cancel, which the
    /// controller's model takes too (one reading of the estimates a tick).
    fn fill_references(&mut self) -> Trim {
        let trim = self.trim();
        let dt = self.config.control_period_s;
        let now = self.state.last_time_s;
        let x = self.estimator.vehicle();
        let p = x.fixed_rows::<3>(POS).into_owned();
        match self.state.phase {
            Phase::Approach | Phase::GoAround => {
                // A carrot that leaves the vehicle's position towards the
                // tracking point, riding on the platform's motion: it speeds
                // up from the vehicle's own closing speed and brakes onto the
                // point, both at the approach acceleration, never faster
                // than the approach speed. (Vertically it is not let below
                // the approach's profile, which does not follow a sinking
                // vehicle.)
                let a = self.config.approach;
                let (target0, target_v0) = self.tracking_point(0);
                let d = target0 - p;
                let mut remaining = d.norm();
                let dir = if remaining > 1e-9 {
                    d / remaining
                } else {
                    Vector3::zeros()
                };
                let v = x.fixed_rows::<3>(quad_model::VEL).into_owned();
                let closing_now = (v - target_v0).dot(&dir).max(0.0);
                for k in 0..self.ref_states.len() {
                    let (target, target_v) = self.tracking_point(k);
                    let speed = a
                        .approach_speed_mps
                        .min((2.0 * a.approach_acceleration_mps2 * remaining).sqrt())
                        .min(closing_now + a.approach_acceleration_mps2 * k as f64 * dt);
                    let mut accel = self.prediction[k].acceleration_mps2;
                    let mut position = target - dir * remaining;
                    let mut velocity = target_v + dir * speed;
                    // Vertically, the go-around's own climb; the approach's
                    // profile is a floor under its carrot.
                    let climb = self.climb_reference(k, now);
                    if self.state.phase == Phase::GoAround || climb.0 > position[2] {
                        (position[2], velocity[2], accel[2]) = climb;
                    }
                    self.set_stage(k, &position, &velocity, &accel, &trim);
                    remaining = (remaining - speed * dt).max(0.0);
                }
            }
            Phase::TakeOff => {
                // Straight up off the pad, carried along by it.
                for k in 0..self.ref_states.len() {
                    let (mut target, mut target_v) = self.tracking_point(k);
                    let mut accel = self.prediction[k].acceleration_mps2;
                    (target[2], target_v[2], accel[2]) = self.climb_reference(k, now);
                    self.set_stage(k, &target, &target_v, &accel, &trim);
                }
            }
            Phase::Track => {
                for k in 0..self.ref_states.len() {
                    let (target, target_v) = self.tracking_point(k);
                    let accel = self.prediction[k].acceleration_mps2;
                    self.set_stage(k, &target, &target_v, &accel, &trim);
                }
            }
            Phase::Descend => {
                let target = self.touchdown_target(now);
                for k in 0..self.ref_states.len() {
                    let t = now + k as f64 * dt;
                    let s = self.planner.reference(t, &target).unwrap_or_default();
                    self.set_stage(
                        k,
                        &s.position_m,
                        &s.velocity_mps,
                        &s.acceleration_mps2,
                        &trim,
                    );
                }
            }
            Phase::Hold | Phase::Settle | Phase::Touchdown | Phase::Landed => {
                let hold = self.state.hold_position_m;
                let climb = self.state.climb;
                let top = self.config.approach.tracking_height_m;
                let (brake_s, v0) = self.state.hold_brake;
                let decel = self.config.abort.hold_deceleration_mps2;
                let speed0 = v0.norm();
                for k in 0..self.ref_states.len() {
                    let (mut p, mut v, mut a) = (hold, Vector3::zeros(), Vector3::zeros());
                    let t = now + k as f64 * dt;
                    // Braking to the hold point: at the start speed less
                    // the deceleration, until at rest on it.
                    let left_s = speed0 / decel - (t - brake_s).max(0.0);
                    if self.state.phase == Phase::Hold && left_s > 0.0 && speed0 > 0.0 {
                        let dir = v0 / speed0;
                        p -= dir * (0.5 * decel * left_s * left_s);
                        v = dir * (decel * left_s);
                        a = -dir * decel;
                    }
                    if let Some([h, hd, hdd]) =
                        climb.at(t).filter(|_| self.state.phase == Phase::Hold)
                    {
                        // Up to the hold point from below (see `hold`).
                        (p[2], v[2], a[2]) = (hold[2] - top + h, hd, hdd);
                    }
                    self.set_stage(k, &p, &v, &a, &trim);
                }
            }
        }
        trim
    }

    /// Stage `k`'s height (m), vertical speed (m/s) and vertical
    /// acceleration (m/s^2) on the climb of a take-off or go-around, riding
    /// on the platform; at the tracking height once the climb is over.
    fn climb_reference(&self, k: usize, now: f64) -> (f64, f64, f64) {
        let (target, target_v) = self.tracking_point(k);
        let accel = self.prediction[k].acceleration_mps2[2];
        let t = now + k as f64 * self.config.control_period_s;
        match self.state.climb.at(t) {
            Some([h, hd, hdd]) => {
                let above = h - self.config.approach.tracking_height_m;
                (target[2] + above, target_v[2] + hd, accel + hdd)
            }
            None => (target[2], target_v[2], accel),
        }
    }

    /// The command for input `u` at estimated state `x`.
    fn command(&self, u: &Input, x: &State) -> Command {
        let alloc = self.quad.allocation();
        let sat = alloc.saturate(u);
        let w = sat.wrench;
        let torque = Vector3::new(w[1], w[2], w[3]);
        let rate = self.quad.body_rate_setpoint(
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

/// The disturbances the references cancel: linear acceleration (ENU,
/// m/s^2), the torque against the angular one (body FLU, N m) and the
/// thrust a weak rotor lost.
struct Trim {
    acceleration_mps2: Vector3<f64>,
    torque_nm: Vector3<f64>,
    /// The thrust the angular disturbance says a rotor lost, N (see
    /// [`crate::EstimatorConfig::rotor_loss_thrust`]).
    lost_thrust_n: f64,
    /// That rotor, its loss in proportion to its thrust.
    weak_rotor: Option<WeakRotor>,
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

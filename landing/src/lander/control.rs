//! References over the horizon, the NMPC call, and the command it becomes.

use nalgebra::{Vector3, Vector4};
use nmpc::{Reference, TickStatus};
use quad_model::{Input, POS, QUAT, RATE, State, quat};

use super::Lander;
use crate::io::{Command, Phase};
use crate::reference_state;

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
        self.fill_references();
        // Offset-free control: the controller predicts with the
        // acceleration the estimator attributes to wind and drag.
        self.nmpc.model_mut().disturbance_mps2 = self.estimator.disturbance_mps2();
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

    /// Stage `k`'s references: position and velocity, and the attitude and
    /// thrust that produce `acceleration` (zero rate, zero torque).
    fn set_stage(
        &mut self,
        k: usize,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
        acceleration: &Vector3<f64>,
    ) {
        let (attitude, input) = self.feedforward(acceleration);
        let mut r = reference_state(position, velocity);
        r.fixed_rows_mut::<4>(QUAT).copy_from(&attitude);
        self.ref_states[k] = r;
        if k < self.ref_inputs.len() {
            self.ref_inputs[k] = input;
        }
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
                // tracking point, riding on the platform's motion: it speeds
                // up from the vehicle's own closing speed and brakes onto the
                // point, both at the approach acceleration, never faster
                // than the approach speed.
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
                    let accel = self.prediction[k].acceleration_mps2;
                    self.set_stage(
                        k,
                        &(target - dir * remaining),
                        &(target_v + dir * speed),
                        &accel,
                    );
                    remaining = (remaining - speed * dt).max(0.0);
                }
            }
            Phase::TakeOff => {
                // Straight up off the pad, carried along by it.
                let (t0, profile) = self.state.take_off;
                for k in 0..self.ref_states.len() {
                    let (mut target, mut target_v) = self.tracking_point(k);
                    let mut accel = self.prediction[k].acceleration_mps2;
                    if let Some(q) = profile {
                        let [h, hd, hdd, _, _] = q.eval(now + k as f64 * dt - t0);
                        target[2] += h - self.config.approach.tracking_height_m;
                        target_v[2] += hd;
                        accel[2] += hdd;
                    }
                    self.set_stage(k, &target, &target_v, &accel);
                }
            }
            Phase::Track => {
                for k in 0..self.ref_states.len() {
                    let (target, target_v) = self.tracking_point(k);
                    let accel = self.prediction[k].acceleration_mps2;
                    self.set_stage(k, &target, &target_v, &accel);
                }
            }
            Phase::Descend => {
                let target = self.touchdown_target(now);
                for k in 0..self.ref_states.len() {
                    let t = now + k as f64 * dt;
                    let s = self.planner.reference(t, &target).unwrap_or_default();
                    self.set_stage(k, &s.position_m, &s.velocity_mps, &s.acceleration_mps2);
                }
            }
            Phase::Hold | Phase::Settle | Phase::Touchdown | Phase::Landed => {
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

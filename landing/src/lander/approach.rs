//! Approach and go-around: close in on the tracking point above the
//! platform, then track it.

use nalgebra::Vector3;
use quad_model::{POS, State, VEL};

use super::control::Trim;
use super::{Climb, Lander, Mode};
use crate::io::AbortReason;

impl Lander {
    /// Approach or go-around: hold when measurements are lost, track once
    /// within the capture radius.
    pub(super) fn run_closing_in(&mut self, x: &State, lost: Option<AbortReason>) {
        let p = x.fixed_rows::<3>(POS).into_owned();
        if let Some(reason) = lost {
            return self.hold_at(p, reason);
        }
        let (target, _) = self.tracking_point(0);
        if (target - p).norm() < self.config.approach.capture_radius_m {
            self.switch_to_track();
        }
    }

    pub(super) fn switch_to_approach(&mut self) {
        let profile = self.approach_profile();
        self.mode = Mode::Approach { profile };
    }

    /// The approach's vertical profile, the floor under its carrot: from
    /// the vehicle's height and climb rate over the platform (a hold may
    /// hand over mid-climb) to the tracking height, never faster than the
    /// approach speed. The carrot alone, re-anchored on the vehicle each
    /// tick, follows a vehicle that sinks while it chases the platform
    /// down to the ground; as a floor the profile leaves an approach from
    /// above as it is.
    fn approach_profile(&self) -> Climb {
        let a = self.config.approach;
        let x = self.estimator.vehicle();
        let pl = self.station();
        let from_m = x[POS + 2] - pl.position_m[2];
        let rising_mps = (x[VEL + 2] - pl.velocity_mps[2]).max(0.0);
        // A rest-to-rest quintic peaks at 1.875 times its mean speed.
        let duration_s = (1.875 * (a.tracking_height_m - from_m).abs() / a.approach_speed_mps)
            .max(a.take_off_duration_s);
        self.climb_from([from_m, rising_mps], duration_s)
    }

    /// A carrot that leaves the vehicle's position towards the tracking
    /// point, riding on the platform's motion: it speeds up from the
    /// vehicle's own closing speed and brakes onto the point, both at the
    /// approach acceleration, never faster than the approach speed.
    /// Vertically a go-around flies its own climb, and an approach is not
    /// let below its profile.
    pub(super) fn closing_in_references(&mut self, climb: Climb, go_around: bool, trim: &Trim) {
        let a = self.config.approach;
        let dt = self.config.control_period_s;
        let now = self.flight.last_time_s;
        let x = self.estimator.vehicle();
        let p = x.fixed_rows::<3>(POS).into_owned();
        let (target0, target_v0) = self.tracking_point(0);
        let d = target0 - p;
        let mut remaining = d.norm();
        let dir = if remaining > 1e-9 {
            d / remaining
        } else {
            Vector3::zeros()
        };
        let v = x.fixed_rows::<3>(VEL).into_owned();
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
            let vertical = self.climb_reference(&climb, k, now);
            if go_around || vertical.0 > position[2] {
                (position[2], velocity[2], accel[2]) = vertical;
            }
            self.set_stage(k, &position, &velocity, &accel, trim);
            remaining = (remaining - speed * dt).max(0.0);
        }
    }

    /// Take-off: to the tracking point when the climb is over.
    pub(super) fn run_take_off(
        &mut self,
        now: f64,
        climb: Climb,
        x: &State,
        lost: Option<AbortReason>,
    ) {
        if let Some(reason) = lost {
            self.hold_at(x.fixed_rows::<3>(POS).into_owned(), reason);
        } else if now - climb.start_s() >= climb.duration_s() {
            // At the tracking point: from here it is a landing again.
            self.switch_to_track();
        }
    }

    /// Take-off: straight up off the pad, carried along by it.
    pub(super) fn take_off_references(&mut self, climb: Climb, trim: &Trim) {
        let now = self.flight.last_time_s;
        for k in 0..self.ref_states.len() {
            let (mut target, mut target_v) = self.tracking_point(k);
            let mut accel = self.prediction[k].acceleration_mps2;
            (target[2], target_v[2], accel[2]) = self.climb_reference(&climb, k, now);
            self.set_stage(k, &target, &target_v, &accel, trim);
        }
    }

    /// Stage `k`'s height (m), vertical speed (m/s) and vertical
    /// acceleration (m/s^2) on `climb`, riding on the platform; at the
    /// tracking height once the climb is over.
    fn climb_reference(&self, climb: &Climb, k: usize, now: f64) -> (f64, f64, f64) {
        let (target, target_v) = self.tracking_point(k);
        let accel = self.prediction[k].acceleration_mps2[2];
        let t = now + k as f64 * self.config.control_period_s;
        match climb.at(t) {
            Some([h, hd, hdd]) => {
                let above = h - self.config.approach.tracking_height_m;
                (target[2] + above, target_v[2] + hd, accel + hdd)
            }
            None => (target[2], target_v[2], accel),
        }
    }
}

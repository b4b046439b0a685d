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
        self.mode = Mode::Approach {
            profile,
            carrot_mps: None,
        };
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

    /// A carrot that leaves the vehicle towards the tracking point, riding
    /// on the platform's motion: its closing speed speeds up from the
    /// vehicle's own and brakes onto the point, both at the approach
    /// acceleration, never faster than the approach speed. Its velocity
    /// turns towards that, from the vehicle's at first and from its own
    /// last tick's after, at no more than
    /// [`crate::config::ApproachConfig::max_relative_acceleration_mps2`]
    /// (along the horizon, beyond the platform's predicted acceleration),
    /// and its positions follow it from the vehicle's: a jump of the platform's estimate is
    /// not a step of the reference, and the vehicle's velocity estimate's
    /// noise is not in it. Vertically a go-around flies its own climb, and
    /// an approach is not let below its profile.
    pub(super) fn closing_in_references(
        &mut self,
        climb: Climb,
        carrot_mps: Option<Vector3<f64>>,
        go_around: bool,
        trim: &Trim,
    ) {
        let a = self.config.approach;
        let dt = self.config.control_period_s;
        let now = self.flight.last_time_s;
        let x = self.estimator.vehicle();
        let p = x.fixed_rows::<3>(POS).into_owned();
        let v = x.fixed_rows::<3>(VEL).into_owned();
        let (target0, target_v0) = self.tracking_point(0);
        let closing_now = (v - target_v0).dot(&unit_or_zero(&(target0 - p))).max(0.0);
        let max_change = a.max_relative_acceleration_mps2 * dt;
        let (mut position, mut velocity) = (p, carrot_mps.unwrap_or(v));
        let mut platform_v = target_v0;
        for k in 0..self.ref_states.len() {
            let (target, target_v) = self.tracking_point(k);
            let to_target = target - position;
            let speed = a
                .approach_speed_mps
                .min((2.0 * a.approach_acceleration_mps2 * to_target.norm()).sqrt())
                .min(closing_now + a.approach_acceleration_mps2 * k as f64 * dt);
            velocity += target_v - platform_v;
            platform_v = target_v;
            let change = target_v + unit_or_zero(&to_target) * speed - velocity;
            velocity += change * (max_change / change.norm().max(max_change));
            if k == 0 {
                self.set_carrot(velocity);
            }
            let mut accel = self.prediction[k].acceleration_mps2;
            let (mut stage_p, mut stage_v) = (position, velocity);
            let vertical = self.climb_reference(&climb, k, now);
            if go_around || vertical.0 > stage_p[2] {
                (stage_p[2], stage_v[2], accel[2]) = vertical;
            }
            self.set_stage(k, &stage_p, &stage_v, &accel, trim);
            position += velocity * dt;
        }
    }

    /// Moves the camera search's lift of the tracking point
    /// ([`crate::config::CameraSearch`]) towards the height whose footprint
    /// covers the pad's relative uncertainty now, at the search's rate.
    pub(super) fn update_search_lift(&mut self, now: f64) {
        let Some(search) = self.config.approach.camera_search else {
            return;
        };
        let (lift_m, then_s) = self.flight.search_lift;
        let covering_m = search
            .covering_height_m(self.relative_horizontal_sigma_m())
            .min(search.max_height_m);
        let wanted_m = (covering_m - self.config.approach.tracking_height_m).max(0.0);
        // From the first estimate on: before it nothing was searched.
        let step_m = then_s.map_or(0.0, |t| search.height_rate_mps * (now - t).max(0.0));
        let lift_m = lift_m + (wanted_m - lift_m).clamp(-step_m, step_m);
        self.flight.search_lift = (lift_m, Some(now));
    }

    /// Whether the camera search, if any, lets the descent start: the
    /// footprint at the tracking height covers the pad's uncertainty.
    pub(super) fn pad_in_view(&self) -> bool {
        self.config.approach.camera_search.is_none_or(|search| {
            search.covering_height_m(self.relative_horizontal_sigma_m())
                <= self.config.approach.tracking_height_m
        })
    }

    /// The larger horizontal standard deviation of the vehicle's position
    /// relative to the pad, m.
    fn relative_horizontal_sigma_m(&self) -> f64 {
        let sigma_m = self.estimator.relative_position_sigma_m();
        sigma_m[0].max(sigma_m[1])
    }

    /// Keeps the closing-in carrot's velocity for the next tick.
    fn set_carrot(&mut self, velocity_mps: Vector3<f64>) {
        if let Mode::Approach { carrot_mps, .. } | Mode::GoAround { carrot_mps, .. } =
            &mut self.mode
        {
            *carrot_mps = Some(velocity_mps);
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

/// `v` scaled to unit length; zero for a vector too short to have a direction.
fn unit_or_zero(v: &Vector3<f64>) -> Vector3<f64> {
    let n = v.norm();
    if n > 1e-9 { v / n } else { Vector3::zeros() }
}

//! Track: hold the tracking point over the moving platform, dwell, and
//! start the descent once the errors and the estimates are steady.

use mjt::BoundaryState;
use quad_model::{POS, State, VEL};

use super::control::Trim;
use super::mode::{Debounce, Descent, Dwell, RelativeShift};
use super::{Lander, Mode};
use crate::io::AbortReason;

impl Lander {
    pub(super) fn switch_to_track(&mut self) {
        self.mode = Mode::Track(Dwell::default());
    }

    /// Holds when measurements are lost, closes in again when the platform
    /// got away, and otherwise runs the dwell.
    pub(super) fn run_track(
        &mut self,
        now: f64,
        mut dwell: Dwell,
        x: &State,
        lost: Option<AbortReason>,
    ) {
        let p = x.fixed_rows::<3>(POS).into_owned();
        if let Some(reason) = lost {
            return self.hold_at(p, reason);
        }
        let (target, target_v) = self.tracking_point(0);
        let to_target = (target - p).norm();
        if to_target > 2.0 * self.config.approach.capture_radius_m {
            // Lost the platform's pace: close in again.
            return self.switch_to_approach();
        }
        let v = x.fixed_rows::<3>(VEL).into_owned();
        let ready = self.dwell(now, &mut dwell, to_target, (v - target_v).norm());
        self.mode = Mode::Track(dwell);
        if ready && !self.try_descend(now, x) {
            // Keep tracking; the dwell starts again.
            dwell.steady.reset();
            self.mode = Mode::Track(dwell);
        }
    }

    /// Runs the dwell clock; whether it has run for
    /// [`crate::config::ApproachConfig::dwell_s`].
    fn dwell(&self, now: f64, dwell: &mut Dwell, error_m: f64, error_mps: f64) -> bool {
        let a = self.config.approach;
        let (ep, ev) = smoothed(dwell, a.dwell_smoothing_s, now, error_m, error_mps);
        // A descent planned while a fault is still being taken up (the
        // estimated angular disturbance on its way to a weak rotor's) would
        // not see the change that should abandon it: the dwell also waits
        // for that estimate to hold still. Nor does a descent start on
        // estimates a noise burst may be leading astray, nor before the
        // camera search has the pad.
        let steady = !self.noise_too_high()
            && self.controller_fit()
            && self.pad_in_view()
            && (!dwell.steady.holding() || !self.angular_disturbance_moved(&dwell.alpha_radps2));
        let inside =
            ep < a.dwell_position_tolerance_m && ev < a.dwell_velocity_tolerance_mps && steady;
        if inside && !dwell.steady.holding() {
            dwell.alpha_radps2 = self.estimator.angular_disturbance_at_hover_radps2();
        }
        dwell.steady.held_for(inside, now, a.dwell_s)
    }

    /// Whether the controller may fly a descent: not falling back now, at
    /// most [`crate::config::AbortConfig::max_controller_failure_share`] of
    /// the recent ticks fallen back, and a horizon of at least
    /// [`crate::config::AbortConfig::min_descent_horizon`].
    fn controller_fit(&self) -> bool {
        let ab = &self.config.abort;
        let f = &self.flight;
        f.nmpc_failures == 0
            && f.nmpc_failure_share <= ab.max_controller_failure_share
            && self.nmpc.active_horizon() >= ab.min_descent_horizon.min(self.config.horizon)
    }

    /// Plans the descent from the estimate to the touchdown time
    /// [`Self::touchdown_time`] chooses; starts it if there is one.
    /// Whether it started.
    fn try_descend(&mut self, now: f64, x: &State) -> bool {
        let start = BoundaryState::new(
            x.fixed_rows::<3>(POS).into_owned(),
            x.fixed_rows::<3>(VEL).into_owned(),
        );
        // The deeper flare shortens the quintic; where that is more than
        // the vehicle can fly, the configured one.
        let d = self.config.descent;
        let deep_m = d.flare_height_for_m(self.estimator.relative_position_sigma_m()[2]);
        let flares = if deep_m > d.flare_height_m { 2 } else { 1 };
        let Some((t_c, flare_height_m)) = [deep_m, d.flare_height_m]
            .into_iter()
            .take(flares)
            .find_map(|f| self.touchdown_time(now, &start, f).map(|t| (t, f)))
        else {
            return false;
        };
        self.flight.nmpc_failures = 0;
        self.mode = Mode::Descend(Descent {
            touchdown_time_s: t_c,
            flare_height_m,
            platform: (self.estimator.platform(), now),
            alpha_radps2: self.estimator.angular_disturbance_at_hover_radps2(),
            contact: Debounce::default(),
            pre_contact_disturbances: None,
            flare_delay_s: None,
            relative_shift: RelativeShift::default(),
        });
        true
    }

    /// The touchdown time among the candidates
    /// ([`crate::config::DescentConfig::touchdown_search_s`]) whose plan
    /// passes the feasibility check and where the platform's predicted
    /// vertical motion is quietest: its vertical speed (relative to its
    /// level's), plus its upward acceleration weighed in seconds. The
    /// earliest of equals; none if no candidate is feasible. The planner
    /// holds the chosen one's plan.
    fn touchdown_time(&mut self, now: f64, start: &BoundaryState, flare_m: f64) -> Option<f64> {
        let d = self.config.descent;
        let candidates = (d.touchdown_search_s / d.touchdown_search_step_s + 1e-9).floor() as usize;
        let pl = self.estimator.platform();
        let (level_m, level_mps) = pl
            .heave
            .map_or((pl.position_m[2], pl.velocity_mps[2]), |h| {
                (h.level_m, h.level_rate_mps)
            });
        // Over a heaving deck the vehicle waits over the heave's top, not
        // its level: the way down is longer by that much, and takes
        // proportionally longer than the nominal descent's.
        let lift_m = (self.station().position_m[2] - level_m).max(0.0);
        let nominal_m = self.config.approach.tracking_height_m - d.gear_height_m;
        let shortest_s = d.duration_s * (1.0 + lift_m / nominal_m);
        let mut best: Option<(f64, f64)> = None;
        let mut held = None;
        for i in 0..=candidates {
            let t_c = now + shortest_s + i as f64 * d.touchdown_search_step_s;
            // A refused candidate leaves the planner without a plan.
            held = self.plan_descent(now, t_c, start, flare_m).then_some(t_c);
            if held.is_none() {
                continue;
            }
            let at = pl.predict(t_c - now);
            let tilt_rad = self
                .estimator
                .deck_tilt()
                .map_or(0.0, |t| t.ahead_rad(t_c - now));
            let score = (at.velocity_mps[2] - level_mps).abs()
                + d.quiescence_acceleration_weight_s * at.acceleration_mps2[2].max(0.0)
                + d.quiescence_tilt_weight_mps * tilt_rad;
            if best.is_none_or(|(s, _)| score < s) {
                best = Some((score, t_c));
            }
        }
        let (_, t_c) = best?;
        (held == Some(t_c) || self.plan_descent(now, t_c, start, flare_m)).then_some(t_c)
    }

    /// Whether a descent from `start` now to touchdown at `t_c` passes the
    /// feasibility check; the planner holds it if it does. The
    /// minimum-jerk part ends the time of a flare `flare_m` high before contact.
    fn plan_descent(&mut self, now: f64, t_c: f64, start: &BoundaryState, flare_m: f64) -> bool {
        let t_f = t_c - self.config.descent.flare_time_for_s(flare_m);
        if self.planner.reset(t_f).is_err() {
            return false;
        }
        let target = self.touchdown_target(now, None, flare_m);
        self.replan(now, start, &target)
            .is_ok_and(|(_, fresh)| fresh)
    }

    /// Track: the tracking point over the platform's prediction.
    pub(super) fn track_references(&mut self, trim: &Trim) {
        for k in 0..self.ref_states.len() {
            let (target, target_v) = self.tracking_point(k);
            let accel = self.prediction[k].acceleration_mps2;
            self.set_stage(k, &target, &target_v, &accel, trim);
        }
    }
}

/// The track errors (position m, velocity m/s) through a first-order
/// low-pass of `tau_s` ([`crate::config::ApproachConfig::dwell_smoothing_s`]): the
/// estimates jitter by centimetres, and an unsmoothed test would restart
/// the dwell on every spike.
fn smoothed(dwell: &mut Dwell, tau_s: f64, now: f64, ep: f64, ev: f64) -> (f64, f64) {
    let smoothed = match dwell.errors {
        Some((t, sp, sv)) if tau_s > 0.0 => {
            let blend = 1.0 - (-(now - t) / tau_s).exp();
            (sp + (ep - sp) * blend, sv + (ev - sv) * blend)
        }
        _ => (ep, ev),
    };
    dwell.errors = Some((now, smoothed.0, smoothed.1));
    smoothed
}

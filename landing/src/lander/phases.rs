//! Phase logic: when to change phase, and the descent's planning.

use mjt::BoundaryState;
use nalgebra::Vector3;
use quad_model::{POS, QUAT, State, VEL, quat};

use super::{Climb, Lander};
use crate::io::{AbortReason, Phase};

/// Why the lander must hold when measurements stopped arriving, if they did
/// (the vehicle's own first: without it nothing can be flown).
fn lost(vehicle_lost: bool, platform_lost: bool) -> Option<AbortReason> {
    if vehicle_lost {
        Some(AbortReason::VehicleLost)
    } else if platform_lost {
        Some(AbortReason::PlatformLost)
    } else {
        None
    }
}

impl Lander {
    pub(super) fn advance_phase(&mut self, now: f64) {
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
            Phase::Settle => {
                if now - self.state.initialised_s >= self.config.settle_s {
                    self.enter(Phase::Approach);
                }
            }
            Phase::Approach | Phase::Track | Phase::GoAround => {
                if let Some(reason) = lost(vehicle_lost, platform_lost) {
                    self.hold(p, reason);
                } else if self.state.phase != Phase::Track {
                    if to_target < a.capture_radius_m {
                        self.enter(Phase::Track);
                    }
                } else if to_target > 2.0 * a.capture_radius_m {
                    // Lost the platform's pace: close in again.
                    self.enter(Phase::Approach);
                } else {
                    self.dwell(now, to_target, (v - target_v).norm(), &x);
                }
            }
            Phase::Descend => self.descend(now, &x, platform_lost, vehicle_lost),
            Phase::Touchdown => {
                if now - self.state.touched_down_s >= self.config.touchdown.settle_s {
                    self.state.phase = Phase::Landed;
                }
            }
            Phase::TakeOff => {
                if let Some(reason) = lost(vehicle_lost, platform_lost) {
                    self.hold(p, reason);
                } else if now - self.state.climb.start_s() >= self.state.climb.duration_s() {
                    // At the tracking point: from here it is a landing again.
                    self.enter(Phase::Track);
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

    /// Runs the dwell clock while tracking; starts the descent when it has
    /// run for [`crate::ApproachConfig::dwell_s`].
    fn dwell(&mut self, now: f64, position_error_m: f64, velocity_error_mps: f64, x: &State) {
        let a = self.config.approach;
        let (ep, ev) = self.smoothed_dwell_errors(now, position_error_m, velocity_error_mps);
        // A descent planned while a fault is still being taken up (the
        // estimated angular disturbance on its way to a weak rotor's) would
        // not see the change that should abandon it: the dwell also waits
        // for that estimate to hold still.
        let alpha = self.estimator.angular_disturbance_radps2();
        // Nor does a descent start on estimates a noise burst may be
        // leading astray (see `descend`).
        let steady = !self.noise_burst()
            && (self.state.dwell_since_s.is_none()
                || (alpha - self.state.dwell_alpha).norm()
                    <= self.config.abort.max_angular_disturbance_change_radps2);
        if ep < a.dwell_position_tolerance_m && ev < a.dwell_velocity_tolerance_mps && steady {
            if self.state.dwell_since_s.is_none() {
                self.state.dwell_alpha = alpha;
            }
            let since = *self.state.dwell_since_s.get_or_insert(now);
            if now - since >= a.dwell_s {
                self.try_descend(now, x);
            }
        } else {
            self.state.dwell_since_s = None;
        }
    }

    pub(super) fn enter(&mut self, phase: Phase) {
        if phase == Phase::Approach {
            self.start_approach_profile();
        }
        self.state.phase = phase;
        self.state.dwell_since_s = None;
        self.state.dwell_errors = None;
    }

    /// The track errors (position m, velocity m/s) through a first-order
    /// low-pass of [`crate::ApproachConfig::dwell_smoothing_s`]: the
    /// estimates jitter by centimetres, and an unsmoothed test would restart
    /// the dwell on every spike.
    fn smoothed_dwell_errors(&mut self, now: f64, ep: f64, ev: f64) -> (f64, f64) {
        let tau = self.config.approach.dwell_smoothing_s;
        let smoothed = match self.state.dwell_errors {
            Some((t, sp, sv)) if tau > 0.0 => {
                let blend = 1.0 - (-(now - t) / tau).exp();
                (sp + (ep - sp) * blend, sv + (ev - sv) * blend)
            }
            _ => (ep, ev),
        };
        self.state.dwell_errors = Some((now, smoothed.0, smoothed.1));
        smoothed
    }

    /// Holds where a brake from the vehicle's horizontal velocity ends,
    /// seen from `at` (at `AbortConfig::hold_deceleration_mps2`), but at
    /// least at the tracking height over the last platform estimate,
    /// climbing there (braked first if sinking): a vehicle that loses the
    /// platform low in the descent would otherwise hover where the
    /// platform moves on, a hand's width above the ground.
    fn hold(&mut self, at: Vector3<f64>, reason: AbortReason) {
        self.leave_pad();
        let safe_z =
            self.estimator.platform().position_m[2] + self.config.approach.tracking_height_m;
        let mut hold = at;
        self.state.climb = Climb::default();
        if at[2] < safe_z {
            hold[2] = safe_z;
            self.start_climb(at[2], self.estimator.vehicle()[VEL + 2]);
        }
        // A vehicle that was flying with the platform brakes to its hold
        // point instead of being held where it was: from 2.8 m/s the step
        // to a standstill tilted a vehicle with a weak rotor into the
        // ground (fault Monte Carlo, seed 1680).
        let v = self.estimator.vehicle().fixed_rows::<3>(VEL).into_owned();
        let v = Vector3::new(v[0], v[1], 0.0);
        let a = self.config.abort.hold_deceleration_mps2;
        hold += v * (0.5 * v.norm() / a);
        self.state.hold_brake = (self.state.last_time_s, v);
        self.state.hold_position_m = hold;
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
            self.leave_pad();
            // The climb back to the tracking height is fixed now, not
            // re-anchored on the estimate each tick: an estimate that
            // misses a sink (a weak rotor, a noise burst) would take the
            // reference down with it, into the ground.
            self.start_climb(at[2], self.estimator.vehicle()[VEL + 2]);
            self.enter(Phase::GoAround);
        }
    }

    /// Where the descent must end: the platform at `t_s`, sinking; past
    /// the prescribed touchdown time the reference keeps sinking into the
    /// pad until contact is detected.
    pub(super) fn touchdown_target(&self, now: f64) -> impl Fn(f64) -> BoundaryState + use<> {
        let pl = self.estimator.platform();
        let d = self.config.descent;
        let (sink, press, flare) = (d.sink_rate_mps, d.max_press_m, d.flare_height_m);
        let t_c = self.state.touchdown_time_s;
        move |t_s: f64| {
            let s = pl.predict(t_s - now);
            // Height above the touchdown point: the flare's until it
            // starts, then sinking to meet the pad at the prescribed time,
            // and past it pressing on, but never aiming deeper than the
            // press depth: the horizon sees past touchdown, and a reference
            // deep in the pad would pull the vehicle down early.
            let above = match t_c {
                Some(t_c) if sink > 0.0 => (sink * (t_c - t_s)).clamp(-press, flare),
                _ => flare,
            };
            let sinking = if above > -press { sink } else { 0.0 };
            BoundaryState {
                position_m: s.position_m + Vector3::new(0.0, 0.0, above),
                velocity_mps: s.velocity_mps - Vector3::new(0.0, 0.0, sinking),
                acceleration_mps2: s.acceleration_mps2,
            }
        }
    }

    /// Whether a position sensor's adapted noise is above
    /// [`crate::TouchdownConfig::max_noise_ratio`] times its configured sigma.
    fn noise_too_high(&self) -> bool {
        let n = self.estimator.noise();
        let e = self.estimator.config();
        let ratio = self.config.touchdown.max_noise_ratio;
        n.vehicle_position_sigma_m.max() > ratio * e.vehicle_position_sigma_m
            || n.platform_position_sigma_m.max() > ratio * e.platform_position_sigma_m
    }

    /// Whether a noise burst may be leading the estimates astray: the
    /// noise too high for the configured sigmas, or risen over a sensor's
    /// own baseline ([`crate::TouchdownConfig::max_noise_rise`]).
    fn noise_burst(&self) -> bool {
        let n = self.estimator.noise();
        self.noise_too_high() || self.state.noise_baseline.risen(&n, &self.config.touchdown)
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
        // Contact at the prescribed time; the minimum-jerk part ends the
        // flare's time before it.
        let t_c = now + self.config.descent.duration_s;
        let t_f = t_c - self.config.descent.flare_time_s();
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
            self.state.contact_since_s = None;
            self.state.pre_contact_disturbances = None;
            self.state.descent_platform = (self.estimator.platform(), now);
            self.state.descent_alpha = self.estimator.angular_disturbance_radps2();
            self.state.touchdown_time_s = Some(t_c);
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
        // The prescribed contact, and the end of the minimum-jerk part.
        let t_c = self.state.touchdown_time_s.unwrap_or(now);
        let t_f = t_c - self.config.descent.flare_time_s();
        let pl = self.estimator.platform();
        let clearance = p[2] - pl.position_m[2] - self.config.descent.gear_height_m;
        let alpha0 = self.state.descent_alpha;
        let reason = if let Some(lost) = lost(vehicle_lost, platform_lost) {
            Some(lost)
        } else if tilt > ab.tilt_max_rad {
            Some(AbortReason::Tilt)
        } else if self.state.nmpc_failures >= ab.max_nmpc_failures {
            Some(AbortReason::ControllerFailures)
        } else if clearance > ab.noise_check_clearance_m && self.noise_burst() {
            // A noise burst outruns the adaptation, and meanwhile the
            // filter follows the noise: an estimate 10 cm high under a
            // burst that began mid-descent met the pad 0.4 s early at
            // 0.52 m/s (fault Monte Carlo, seed 1161).
            Some(AbortReason::NoisyMeasurements)
        } else if clearance > ab.disturbance_check_clearance_m
            && (self.estimator.angular_disturbance_radps2() - alpha0).norm()
                > ab.max_angular_disturbance_change_radps2
                    + ab.angular_disturbance_change_ratio * alpha0.norm()
        {
            Some(AbortReason::DisturbanceChange)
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
        let mut start = BoundaryState {
            position_m: here.position_m - old.position_m + new.position_m,
            velocity_mps: here.velocity_mps - old.velocity_mps + new.velocity_mps,
            acceleration_mps2: here.acceleration_mps2 - old.acceleration_mps2
                + new.acceleration_mps2,
        };
        let target = self.touchdown_target(now);
        // Where the vehicle should be: on the plan, or past the plan's end
        // (in the flare, and pressing on after the prescribed contact) on
        // the sinking target, which rides on the platform. (The plan's end
        // stays where the platform was to be at the end: a vehicle that
        // meets a moving pad late would fall behind it and be aborted.)
        let expected = if now >= t_f {
            target(now).position_m + Vector3::new(0.0, 0.0, self.config.descent.gear_height_m)
        } else {
            start.position_m
        };
        // (Not once presumed down: the reference presses on into the pad.)
        let presumed_down = self.state.contact_since_s.is_some();
        if !presumed_down && (p - expected).norm() > ab.descent_tracking_error_m {
            return self.abort(AbortReason::TrackingError, p);
        }
        // Low over the platform, the vehicle must be over the pad: one that
        // is not (the platform braked, a gust) goes around before it meets
        // the pad's edge.
        let off_centre = (p - pl.position_m).xy().norm();
        if clearance < ab.lateral_gate_clearance_m && off_centre > ab.lateral_gate_m {
            return self.abort(AbortReason::NotOverPad, p);
        }
        // Low and far below its plan, a vehicle would meet the pad early at
        // the plan's speed for a greater height: the plan starts again
        // from where the vehicle is, vertically, and brakes harder.
        if !presumed_down
            && now < t_f
            && clearance < ab.lateral_gate_clearance_m
            && expected[2] - p[2] > ab.max_sink_ahead_m
        {
            start.position_m[2] = p[2];
            start.velocity_mps[2] = v[2];
        }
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
                let end = plan
                    .trajectory
                    .sample(plan.trajectory.duration_s())
                    .position_m;
                let want = target(t_f).position_m
                    + Vector3::new(0.0, 0.0, self.config.descent.gear_height_m);
                (end - want).norm()
            }
            Err(_) => f64::INFINITY,
        };
        // In the flare the reference is the sinking target itself, not the
        // plan: its end no longer matters.
        if !(t_f..t_c).contains(&now) && drift > self.config.descent.max_endpoint_drift_m {
            return self.abort(AbortReason::InfeasibleDescent, p);
        }
        let td = self.config.touchdown;
        if self.state.pre_contact_disturbances.is_none() && self.within_reach_of_pad() {
            self.state.pre_contact_disturbances = Some((
                self.estimator.disturbance_mps2(),
                self.estimator.angular_disturbance_radps2(),
            ));
        }
        let rel_speed = (v - pl.velocity_mps).norm();
        // Motors on until contact is sure: from 2 cm up, stopped motors
        // drop a vehicle onto the pad at over 0.6 m/s, and the estimated
        // clearance is uncertain by centimetres. A vehicle that sinks
        // while the estimate says down meets the pad during the
        // confirmation, and the pad carries it from there.
        let slack = if self.state.contact_since_s.is_some() {
            td.confirm_hysteresis_m
        } else {
            0.0
        };
        let confirmed = if clearance <= td.clearance_m + slack && !self.noise_too_high() {
            now - *self.state.contact_since_s.get_or_insert(now) >= td.confirm_s
        } else {
            self.state.contact_since_s = None;
            false
        };
        if confirmed
            && off_centre <= td.horizontal_tolerance_m
            && rel_speed <= td.relative_speed_tolerance_mps
        {
            self.state.touched_down_s = now;
            self.enter(Phase::Touchdown);
        } else if now
            > t_c + ab.touchdown_grace_s + self.state.contact_since_s.map_or(0.0, |_| td.confirm_s)
        {
            self.abort(AbortReason::MissedTouchdown, p);
        }
    }
}

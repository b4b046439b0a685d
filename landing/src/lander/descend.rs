//! Descend: fly the fixed-time minimum-jerk descent, replanned every tick,
//! abandon it when it goes wrong, and confirm the contact.

use mjt::{BoundaryState, MjtError, Plan, Verdict};
use nalgebra::Vector3;
use quad_model::{POS, QUAT, State, VEL, quat};

use super::control::Trim;
use super::mode::Descent;
use super::{Lander, Mode};
use crate::io::AbortReason;

impl Lander {
    /// One tick of the descent: abort, replan, and touch down.
    pub(super) fn run_descend(
        &mut self,
        now: f64,
        mut d: Descent,
        x: &State,
        lost: Option<AbortReason>,
    ) {
        let p = x.fixed_rows::<3>(POS).into_owned();
        let step = self
            .descent_abort_reason(x, &d, lost)
            .map_or_else(|| self.follow_descent(now, &mut d, x), Err);
        // The descent's data first: leaving it reads what this tick found.
        self.mode = Mode::Descend(d);
        match step {
            Err(reason) => self.abort_descent(reason, p),
            Ok(true) => {
                self.mode = Mode::Touchdown {
                    since_s: now,
                    touchdown_time_s: d.touchdown_time_s,
                }
            }
            Ok(false) => {}
        }
    }

    /// What abandons a descent whatever its plan: lost measurements, tilt,
    /// a failing controller, a noise burst, a new fault.
    fn descent_abort_reason(
        &self,
        x: &State,
        d: &Descent,
        lost: Option<AbortReason>,
    ) -> Option<AbortReason> {
        let ab = &self.config.abort;
        let tilt = quat::tilt(&x.fixed_rows::<4>(QUAT).into_owned());
        let clearance = self.clearance_m(x);
        if lost.is_some() {
            lost
        } else if tilt > ab.tilt_max_rad {
            Some(AbortReason::Tilt)
        } else if self.flight.nmpc_failures >= ab.max_nmpc_failures {
            Some(AbortReason::ControllerFailures)
        } else if clearance > ab.noise_check_clearance_m && self.noise_too_high() {
            // A noise burst outruns the adaptation, and meanwhile the
            // filter follows the noise into the pad early.
            Some(AbortReason::NoisyMeasurements)
        } else if clearance > ab.disturbance_check_clearance_m
            && self.angular_disturbance_moved(&d.alpha_radps2)
        {
            Some(AbortReason::DisturbanceChange)
        } else {
            None
        }
    }

    /// Whether the estimated angular disturbance (at hover thrust) has
    /// moved from `since` by more than a new fault's: the abort's fixed
    /// tolerance plus its share of `since`
    /// ([`crate::config::AbortConfig::angular_disturbance_change_ratio`]).
    /// The dwell before a descent waits for the same steadiness the
    /// descent then asks for.
    pub(super) fn angular_disturbance_moved(&self, since: &Vector3<f64>) -> bool {
        let ab = &self.config.abort;
        let change = (self.estimator.angular_disturbance_at_hover_radps2() - since).norm();
        change
            > ab.max_angular_disturbance_change_radps2
                + ab.angular_disturbance_change_ratio * since.norm()
    }

    /// Replans and checks the contact; whether the vehicle is down.
    fn follow_descent(
        &mut self,
        now: f64,
        d: &mut Descent,
        x: &State,
    ) -> Result<bool, AbortReason> {
        self.replan_descent(now, d, x)?;
        if d.flare_delay_s.is_none() && now >= self.flare_start_s(d) {
            d.flare_delay_s = Some(self.flare_delay_s(now, d, x));
        }
        if d.pre_contact_disturbances.is_none() && self.within_reach_of_pad() {
            d.pre_contact_disturbances = Some((
                self.estimator.disturbance_mps2(),
                self.estimator.angular_disturbance_at_hover_radps2(),
                self.estimator.along_thrust_mps2(),
            ));
        }
        self.confirm_contact(now, d, x)
    }

    /// Replans from where the previous plan puts the vehicle now relative
    /// to the platform, carried over to the newest platform estimate, to
    /// where the platform will be at the fixed touchdown time. The
    /// platform's prediction is a polynomial of degree <= 2, which adds no
    /// jerk: the relative part of the plan is unchanged (the tail of a
    /// minimum-jerk solution is the minimum-jerk solution from its own
    /// state), so a change of estimate moves the whole descent with the
    /// platform instead of bending its last instants.
    fn replan_descent(&mut self, now: f64, d: &mut Descent, x: &State) -> Result<(), AbortReason> {
        let p = x.fixed_rows::<3>(POS).into_owned();
        let v = x.fixed_rows::<3>(VEL).into_owned();
        let ab = self.config.abort;
        let gear = Vector3::new(0.0, 0.0, self.config.descent.gear_height_m);
        let t_c = d.touchdown_time_s;
        let t_f = self.flare_start_s(d);
        let mut start = self.carried_start(now, d)?;
        let target = self.touchdown_target(now, Some(t_c), d.flare_height_m);
        // Where the vehicle should be: on the plan, or past the plan's end
        // (in the flare, and pressing on after the prescribed contact) on
        // the sinking target, which rides on the platform. Above it is not
        // off its reference: the flare's floor sinks from its own height.
        let expected = if now >= t_f {
            let mut e = target(now).position_m + gear;
            e[2] = e[2].max(p[2]);
            e
        } else {
            start.position_m
        };
        // Not once presumed down: the reference presses on into the pad.
        let presumed_down = d.contact.holding();
        if !presumed_down && (p - expected).norm() > ab.descent_tracking_error_m {
            return Err(AbortReason::TrackingError);
        }
        // Low over the platform, the vehicle must be over the pad: one that
        // is not (the platform braked, a gust) goes around before it meets
        // the pad's edge.
        let clearance = self.clearance_m(x);
        let pl = self.estimator.platform();
        let off_centre = (p - pl.position_m).xy().norm();
        if clearance < ab.lateral_gate_clearance_m && off_centre > ab.lateral_gate_m {
            return Err(AbortReason::NotOverPad);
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
        d.relative_shift
            .update(now, pl.position_m - p, pl.velocity_mps - v);
        self.take_replan(now, d, &start, &target)
    }

    /// Where the previous plan puts the vehicle now, relative to the
    /// platform it was made with, carried over to the newest estimate.
    fn carried_start(&self, now: f64, d: &Descent) -> Result<BoundaryState, AbortReason> {
        let Some(previous) = self.planner.plan() else {
            return Err(AbortReason::InfeasibleDescent);
        };
        let here = previous.trajectory.sample(now - previous.start_time_s);
        let (then, then_s) = d.platform;
        let old = then.predict(now - then_s);
        let new = self.estimator.platform();
        let mut start = BoundaryState {
            position_m: here.position_m - old.position_m + new.position_m,
            velocity_mps: here.velocity_mps - old.velocity_mps + new.velocity_mps,
            acceleration_mps2: here.acceleration_mps2 - old.acceleration_mps2
                + new.acceleration_mps2,
        };
        if new.heave.is_some() {
            // Over a heaving deck, carried with each correction of the
            // heave's estimate from high above it, the vehicle would follow
            // the swell; flown as planned near its end, a late correction
            // would bend the plan's last instants beyond the thrust.
            let ride = self.config.descent.heave_ride_s;
            let remaining_s = previous.trajectory.duration_s() - (now - previous.start_time_s);
            let carried = (2.0 - remaining_s / ride).clamp(0.0, 1.0);
            let blend =
                |planned: f64, carried_value: f64| planned + carried * (carried_value - planned);
            start.position_m[2] = blend(here.position_m[2], start.position_m[2]);
            start.velocity_mps[2] = blend(here.velocity_mps[2], start.velocity_mps[2]);
            // Not its acceleration: the heave's swings with every
            // correction of its quickest oscillators (their frequency
            // squared), and a plan started on it would refuse itself.
            start.acceleration_mps2[2] = here.acceleration_mps2[2];
        }
        Ok(start)
    }

    /// A replan that fails the check is not taken: the last feasible plan
    /// is held, and the descent is abandoned only once that plan no longer
    /// ends where the platform is predicted to be. Not judged inside the
    /// planner's freeze time, where nothing was refused and the held
    /// plan's end, fixed in the world, moves with every correction the
    /// estimate takes in common with the vehicle's (absolute fixes metres
    /// coarse beside a camera's centimetres), nor in the flare, whose
    /// reference is the sinking target itself. Past the prescribed time it
    /// is judged horizontally, on the smaller of the plan end's drift and
    /// the pad's estimated shift relative to the vehicle since the plan
    /// ([`super::mode::RelativeShift`]): a pad estimate that has moved that
    /// far on its own (a noise burst) goes around rather than presses on.
    fn take_replan(
        &mut self,
        now: f64,
        d: &mut Descent,
        start: &BoundaryState,
        target: &impl Fn(f64) -> BoundaryState,
    ) -> Result<(), AbortReason> {
        let gear = Vector3::new(0.0, 0.0, self.config.descent.gear_height_m);
        let t_c = d.touchdown_time_s;
        let t_f = self.flare_start_s(d);
        let new = self.estimator.platform();
        let drift = match self.replan(now, start, target) {
            Ok((plan, fresh)) => {
                let end = plan.trajectory.sample(plan.trajectory.duration_s());
                if fresh {
                    d.platform = (new, now);
                    d.relative_shift.restart();
                }
                let mut off = end.position_m - (target(t_f).position_m + gear);
                if now >= t_c {
                    // Past the prescribed time the height is the sinking
                    // target's, and the plan's end lies in the past. A
                    // shift the vehicle's estimate shares is a correction of
                    // the frame both are fixed in, and one of the vehicle's
                    // alone the vehicle's to follow: neither moved the pad.
                    off[2] = 0.0;
                    off.norm().min(d.relative_shift.horizontal_m())
                } else {
                    off.norm()
                }
            }
            Err(_) => f64::INFINITY,
        };
        let replanning = t_f - now > self.config.descent.freeze_time_s;
        if (replanning || now >= t_c) && drift > self.config.descent.max_endpoint_drift_m {
            return Err(AbortReason::InfeasibleDescent);
        }
        Ok(())
    }

    /// Motors on until contact is sure: stopped motors drop a vehicle onto
    /// the pad hard from a few centimetres, and the estimated clearance is
    /// uncertain by centimetres. A vehicle that sinks while the estimate
    /// says down meets the pad during the confirmation, and the pad
    /// carries it from there. Whether the contact is confirmed.
    fn confirm_contact(&self, now: f64, d: &mut Descent, x: &State) -> Result<bool, AbortReason> {
        let td = self.config.touchdown;
        let p = x.fixed_rows::<3>(POS).into_owned();
        let v = x.fixed_rows::<3>(VEL).into_owned();
        let pl = self.estimator.platform();
        let off_centre = (p - pl.position_m).xy().norm();
        let rel_speed = (v - pl.velocity_mps).norm();
        let slack = if d.contact.holding() {
            td.confirm_hysteresis_m
        } else {
            0.0
        };
        let threshold = self.contact_clearance_m() + slack;
        let on_pad = self.clearance_m(x) <= threshold && !self.noise_too_high();
        let confirmed = d.contact.held_for(on_pad, now, td.confirm_s);
        let confirming_s = if d.contact.holding() {
            td.confirm_s
        } else {
            0.0
        };
        if confirmed
            && off_centre <= td.horizontal_tolerance_m
            && rel_speed <= td.relative_speed_tolerance_mps
        {
            Ok(true)
        } else if now
            > d.touchdown_time_s
                + d.flare_delay_s.unwrap_or(0.0)
                + self.config.abort.touchdown_grace_s
                + confirming_s
        {
            Err(AbortReason::MissedTouchdown)
        } else {
            Ok(false)
        }
    }

    /// The descent planner's replan to `target`, taken only if it passes
    /// `mjt`'s feasibility check against the vehicle's limits and the deck.
    /// A refused plan is counted, with its verdict, for the telemetry.
    pub(super) fn replan(
        &mut self,
        now: f64,
        start: &BoundaryState,
        target: &impl Fn(f64) -> BoundaryState,
    ) -> Result<(&Plan, bool), MjtError> {
        let pl = self.estimator.platform();
        let deck = self.deck(&pl);
        let gear_m = self.config.descent.gear_height_m;
        let limits = self.limits;
        let mut verdict = None;
        let result = self.planner.replan_if(now, start, target, |traj| {
            let v = mjt::check(traj, &limits, deck.as_ref())
                .ok()
                .map(|f| f.verdict)
                .map(|v| match pl.heave {
                    Some(heave) if v.is_feasible() => heave_clearance(traj, &heave, gear_m),
                    _ => v,
                });
            verdict = Some(v);
            v.is_some_and(|v| v.is_feasible())
        });
        let f = &mut self.flight;
        match verdict {
            Some(Some(Verdict::Feasible)) => f.descent_refusals = 0,
            Some(refused) => {
                f.descent_refusals += 1;
                f.descent_refusal = refused;
            }
            // Inside the freeze time nothing was checked.
            None => {}
        }
        result
    }

    /// Where the descent must end: the platform at `t_s`, sinking from a
    /// flare `flare` m high; past the prescribed touchdown time `t_c` the
    /// reference keeps sinking into the pad until contact is detected.
    pub(super) fn touchdown_target(
        &self,
        now: f64,
        t_c: Option<f64>,
        flare: f64,
    ) -> impl Fn(f64) -> BoundaryState + use<> {
        let pl = self.estimator.platform();
        let d = self.config.descent;
        let (sink, press) = (d.sink_rate_mps, d.max_press_m);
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

    /// In the flare, before contact is presumed: the fastest sink from the
    /// vehicle's own height ([`crate::config::DescentConfig::flare_catch_up_mps`]).
    /// A vehicle that came out of the plan above it (a braking overshoot, a
    /// gust, a lagging estimate) would otherwise be pulled down onto the
    /// time-anchored target at whatever speed closes the gap, and meet the
    /// pad at that speed instead of the sink rate.
    fn flare_floor(&self, now: f64, d: &Descent) -> Option<FlareFloor> {
        if now < self.flare_start_s(d) || d.contact.holding() {
            return None;
        }
        let pl = self.estimator.platform();
        let above_m = self.estimator.vehicle()[POS + 2] - pl.position_m[2];
        Some(FlareFloor {
            platform: pl,
            above_m,
            sink_rate_mps: self.config.descent.sink_rate_mps
                + self.config.descent.flare_catch_up_mps,
        })
    }

    /// When the descent's flare begins, s: where its quintic ends.
    fn flare_start_s(&self, d: &Descent) -> f64 {
        d.touchdown_time_s - self.config.descent.flare_time_for_s(d.flare_height_m)
    }

    /// How much later than the prescribed time the flare's floor, sinking
    /// from the vehicle's height now, meets the pad: a vehicle that came
    /// out of the plan high is not pulled down faster, and the touchdown
    /// waits for it as long as that takes.
    fn flare_delay_s(&self, now: f64, d: &Descent, x: &State) -> f64 {
        let dc = self.config.descent;
        let floor_rate_mps = dc.sink_rate_mps + dc.flare_catch_up_mps;
        if floor_rate_mps <= 0.0 {
            return 0.0;
        }
        let remaining_s = d.touchdown_time_s - now;
        (self.clearance_m(x).max(0.0) / floor_rate_mps - remaining_s).max(0.0)
    }

    /// The platform's height as `mjt` checks clearance against exactly: its
    /// prediction, of degree two at most. Not a heaving deck's, which no
    /// low-degree polynomial holds over a descent of several seconds
    /// ([`heave_clearance`] checks that one).
    fn deck(&self, pl: &crate::PlatformEstimate) -> Option<mjt::DeckProfile> {
        if pl.heave.is_some() {
            return None;
        }
        let (z, v, a) = (
            pl.position_m[2],
            pl.velocity_mps[2],
            pl.acceleration_mps2[2],
        );
        mjt::DeckProfile::new(z, v, a, 0.0, self.config.descent.gear_height_m).ok()
    }

    /// Descend: the plan, then the sinking target.
    pub(super) fn descend_references(&mut self, d: &Descent, trim: &Trim) {
        let dt = self.config.control_period_s;
        let now = self.flight.last_time_s;
        let target = self.touchdown_target(now, Some(d.touchdown_time_s), d.flare_height_m);
        let floor = self.flare_floor(now, d);
        for k in 0..self.ref_states.len() {
            let t = now + k as f64 * dt;
            let mut s = self.planner.reference(t, &target).unwrap_or_default();
            if let Some(floor) = &floor {
                floor.raise(&mut s, t - now);
            }
            self.set_stage(
                k,
                &s.position_m,
                &s.velocity_mps,
                &s.acceleration_mps2,
                trim,
            );
        }
    }
}

/// Samples per second of a descent at which [`heave_clearance`] compares
/// the skids with the heave: a tenth of the shortest swell's period.
const HEAVE_CHECK_RATE_HZ: f64 = 30.0;

/// How far under the predicted heave the skids may pass before the check
/// refuses a plan, m: the prediction is uncertain by more, and a plan that
/// meets the deck at its end grazes it to within the sampling's error.
const HEAVE_CLEARANCE_TOLERANCE_M: f64 = 0.01;

/// Whether the skids of `traj` stay above the heave until its end,
/// sampled at [`HEAVE_CHECK_RATE_HZ`] (the deck is a sum of sinusoids, not
/// a polynomial `mjt` finds the roots of): feasible, or the deck
/// clearance violated where the skids are deepest.
fn heave_clearance(
    traj: &mjt::Trajectory,
    heave: &crate::estimator::Heave,
    gear_m: f64,
) -> Verdict {
    let duration_s = traj.duration_s();
    let samples = (duration_s * HEAVE_CHECK_RATE_HZ).ceil().max(1.0) as usize;
    let mut worst = (0.0, duration_s);
    for i in 0..samples {
        let t = duration_s * i as f64 / samples as f64;
        let below_m = heave.ahead(t)[0] + gear_m - traj.sample(t).position_m[2];
        if below_m > worst.0 {
            worst = (below_m, t);
        }
    }
    if worst.0 > HEAVE_CLEARANCE_TOLERANCE_M {
        Verdict::Infeasible(mjt::Violation {
            limit: mjt::Limit::DeckClearance,
            excess: worst.0,
            time_s: worst.1,
        })
    } else {
        Verdict::Feasible
    }
}

/// The lowest reference of a flare: the vehicle's height above the platform
/// now, sinking at the flare's fastest rate, on the platform's prediction.
struct FlareFloor {
    platform: crate::PlatformEstimate,
    above_m: f64,
    sink_rate_mps: f64,
}

impl FlareFloor {
    /// Lifts reference `s`, `ahead_s` from now, onto the floor if it is under it.
    fn raise(&self, s: &mut mjt::Sample, ahead_s: f64) {
        let pl = self.platform.predict(ahead_s);
        let floor = pl.position_m[2] + self.above_m - self.sink_rate_mps * ahead_s;
        if s.position_m[2] < floor {
            s.position_m[2] = floor;
            s.velocity_mps[2] = pl.velocity_mps[2] - self.sink_rate_mps;
            s.acceleration_mps2[2] = pl.acceleration_mps2[2];
        }
    }
}

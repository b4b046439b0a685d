//! Hold and go-around: where an abandoned descent or a lost sensor sends
//! the vehicle, and the climbs that take it there.

use nalgebra::Vector3;
use quad_model::{POS, VEL};

use super::control::Trim;
use super::mode::{HoldPoint, PadFree};
use super::{Climb, Lander, Mode};
use crate::io::AbortReason;

impl Lander {
    /// Holds where a brake from the vehicle's horizontal velocity ends,
    /// seen from `at` (at `AbortConfig::hold_deceleration_mps2`), but at
    /// least at the tracking height over the last platform estimate,
    /// climbing there (braked first if sinking): a vehicle that loses the
    /// platform low in the descent would otherwise hover where the
    /// platform moves on, a hand's width above the ground. A vehicle that
    /// was flying with the platform brakes to its hold point instead of
    /// stopping where it was.
    pub(super) fn hold_at(&mut self, at: Vector3<f64>, reason: AbortReason) {
        let pad_free = self.leave_pad();
        let safe_z = self.station().position_m[2] + self.config.approach.tracking_height_m;
        let mut position_m = at;
        let mut climb = Climb::default();
        if at[2] < safe_z {
            position_m[2] = safe_z;
            climb = self.climb_from_height(at[2], self.estimator.vehicle()[VEL + 2]);
        }
        climb.pad_free = pad_free;
        let v = self.estimator.vehicle().fixed_rows::<3>(VEL).into_owned();
        let v = Vector3::new(v[0], v[1], 0.0);
        let a = self.config.abort.hold_deceleration_mps2;
        position_m += v * (0.5 * v.norm() / a);
        self.flight.last_abort = Some(reason);
        self.mode = Mode::Hold(HoldPoint {
            position_m,
            brake: (self.flight.last_time_s, v),
            climb,
            until_resumed: matches!(
                reason,
                AbortReason::TooManyGoArounds | AbortReason::Operator
            ),
        });
    }

    /// Abandons the descent: go around, or hold when go-arounds are used up.
    pub(super) fn abort_descent(&mut self, reason: AbortReason, at: Vector3<f64>) {
        self.flight.go_arounds += 1;
        if self.flight.go_arounds > self.config.abort.max_go_arounds {
            return self.hold_at(at, AbortReason::TooManyGoArounds);
        }
        self.flight.last_abort = Some(reason);
        let pad_free = self.leave_pad();
        // The climb back to the tracking height is fixed now, not
        // re-anchored on the estimate each tick: an estimate that misses
        // a sink (a weak rotor, a noise burst) would take the reference
        // down with it, into the ground.
        let mut climb = self.climb_from_height(at[2], self.estimator.vehicle()[VEL + 2]);
        climb.pad_free = pad_free;
        self.mode = Mode::GoAround {
            climb,
            carrot_mps: None,
        };
    }

    /// Puts back the disturbances estimated before this descent's contact,
    /// if it came within reach of the pad, and returns them. The filter
    /// knows no contact: on the pad it takes the pad's push and drag (a
    /// platform accelerating under the skids) for disturbances, and a
    /// vehicle that left the pad with them would fly against forces that
    /// have gone.
    fn leave_pad(&mut self) -> Option<PadFree> {
        let Mode::Descend(d) = &mut self.mode else {
            return None;
        };
        let pad_free = d.pre_contact_disturbances.take();
        if let Some(saved) = &pad_free {
            self.put_back(saved);
        }
        pad_free
    }

    /// While a climb from the pad may still be on it, holds the
    /// disturbances at what they were before the contact: the pad that
    /// carries the vehicle resists its tilt and its thrust, and read as
    /// disturbances these would be flown against once it lifts off (torques
    /// that saturate the rotors and keep it down, then flip it). Clear of
    /// the pad the estimator reads them again.
    pub(super) fn hold_pad_free_disturbances(&mut self) {
        let within = !self.clear_of_pad();
        let climb = match &mut self.mode {
            Mode::GoAround { climb, .. } => climb,
            Mode::Hold(h) => &mut h.climb,
            _ => return,
        };
        let Some(saved) = climb.pad_free else {
            return;
        };
        if within {
            self.put_back(&saved);
        } else {
            climb.pad_free = None;
        }
    }

    fn put_back(&mut self, (d, alpha, along): &PadFree) {
        // Only non-finite values (and those beyond their limit) are
        // refused, and these were estimates.
        let _ = self.estimator.set_disturbances(d, alpha);
        let _ = self.estimator.set_along_thrust(*along);
    }

    /// The climb of a take-off, go-around or hold from height `z_m` (ENU)
    /// and vertical speed `vz_mps` (ENU; relative to the platform inside)
    /// to the tracking height over the platform, from now.
    pub(super) fn climb_from_height(&self, z_m: f64, vz_mps: f64) -> Climb {
        let pl = self.station();
        let above_m = z_m - pl.position_m[2];
        let mut rate_mps = vz_mps - pl.velocity_mps[2];
        let pad_z = self.estimator.platform().position_m[2];
        if z_m - pad_z <= self.config.descent.gear_height_m {
            // Estimated on (or in) the pad: the filter knows no contact
            // and takes the pad's push for disturbances, so its sink is
            // not braked for.
            rate_mps = rate_mps.max(0.0);
        }
        self.climb_from(
            [above_m, rate_mps],
            self.config.approach.take_off_duration_s,
        )
    }

    /// The climb (see [`Climb`]) from `[height m, rate m/s]` over the
    /// platform to the tracking height in `duration_s`, from now.
    pub(super) fn climb_from(&self, from: [f64; 2], duration_s: f64) -> Climb {
        let a = self.config.approach;
        Climb::new(
            self.flight.last_time_s,
            from,
            a.tracking_height_m,
            duration_s,
            a.climb_brake_mps2,
        )
    }

    /// Hold: braking to the hold point at the start speed less the
    /// deceleration until at rest on it, and up to it from below.
    pub(super) fn hold_references(&mut self, h: &HoldPoint, trim: &Trim) {
        let dt = self.config.control_period_s;
        let now = self.flight.last_time_s;
        let hold = h.position_m;
        let top = self.config.approach.tracking_height_m;
        let (brake_s, v0) = h.brake;
        let decel = self.config.abort.hold_deceleration_mps2;
        let speed0 = v0.norm();
        for k in 0..self.ref_states.len() {
            let (mut p, mut v, mut a) = (hold, Vector3::zeros(), Vector3::zeros());
            let t = now + k as f64 * dt;
            let left_s = speed0 / decel - (t - brake_s).max(0.0);
            if left_s > 0.0 && speed0 > 0.0 {
                let dir = v0 / speed0;
                p -= dir * (0.5 * decel * left_s * left_s);
                v = dir * (decel * left_s);
                a = -dir * decel;
            }
            if let Some([z, vz, az]) = h.climb.at(t) {
                (p[2], v[2], a[2]) = (hold[2] - top + z, vz, az);
            }
            self.set_stage(k, &p, &v, &a, trim);
        }
    }

    /// The vehicle's position, ENU, m.
    pub(super) fn position_m(&self) -> Vector3<f64> {
        self.estimator.vehicle().fixed_rows::<3>(POS).into_owned()
    }
}

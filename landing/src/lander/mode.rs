//! The phases with what each one needs, and the debounce every "held for
//! t seconds" condition runs on.

use nalgebra::Vector3;

use super::Climb;
use crate::estimator::PlatformEstimate;
use crate::io::Phase;

/// The phase and the data that lives only as long as it does.
#[derive(Debug, Clone, Copy)]
#[allow(
    clippy::large_enum_variant,
    reason = "one lives in the lander; boxing the descent would allocate on every descent"
)]
pub(super) enum Mode {
    /// Waiting for the filter to converge after the first measurements.
    Settle,
    /// Closing in on the tracking point; the profile is a floor under the
    /// approach's carrot, whose velocity on the last tick, ENU m/s, the
    /// next one turns from (none before the first).
    Approach {
        profile: Climb,
        carrot_mps: Option<Vector3<f64>>,
    },
    /// Holding the tracking point; the dwell runs.
    Track(Dwell),
    /// Flying the fixed-time descent.
    Descend(Descent),
    /// Motors off on the pad, since `since_s`.
    Touchdown { since_s: f64, touchdown_time_s: f64 },
    /// Down.
    Landed { touchdown_time_s: f64 },
    /// Climbing back to the tracking height after an abandoned descent,
    /// on a carrot as the approach's.
    GoAround {
        climb: Climb,
        carrot_mps: Option<Vector3<f64>>,
    },
    /// Holding a point.
    Hold(HoldPoint),
    /// Climbing off the pad to the tracking point.
    TakeOff { climb: Climb },
    /// Stopped by the operator.
    MotorsOff,
}

impl Mode {
    /// The public phase.
    pub(super) fn phase(&self) -> Phase {
        match self {
            Self::Settle => Phase::Settle,
            Self::Approach { .. } => Phase::Approach,
            Self::Track(_) => Phase::Track,
            Self::Descend(_) => Phase::Descend,
            Self::Touchdown { .. } => Phase::Touchdown,
            Self::Landed { .. } => Phase::Landed,
            Self::GoAround { .. } => Phase::GoAround,
            Self::Hold(_) => Phase::Hold,
            Self::TakeOff { .. } => Phase::TakeOff,
            Self::MotorsOff => Phase::MotorsOff,
        }
    }

    /// The prescribed touchdown time of the descent this phase belongs to.
    pub(super) fn touchdown_time_s(&self) -> Option<f64> {
        match self {
            Self::Descend(d) => Some(d.touchdown_time_s),
            Self::Touchdown {
                touchdown_time_s, ..
            }
            | Self::Landed { touchdown_time_s } => Some(*touchdown_time_s),
            _ => None,
        }
    }

    /// Whether the rotors are stopped (the pad or the ground carries the
    /// vehicle, or the operator stopped them).
    pub(super) fn motors_stopped(&self) -> bool {
        matches!(
            self,
            Self::Touchdown { .. } | Self::Landed { .. } | Self::MotorsOff
        )
    }

    /// Whether the vehicle flies down to the pad or is on it: the phases
    /// that follow the deck itself rather than its steady top.
    pub(super) fn near_pad(&self) -> bool {
        matches!(self, Self::Descend(_) | Self::Settle) || self.motors_stopped()
    }
}

/// A condition that must hold for a time: it starts counting when the
/// condition first holds and starts again whenever it fails (as PX4's
/// `systemlib::Hysteresis` for the land detector).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Debounce {
    since_s: Option<f64>,
}

impl Debounce {
    /// Feeds the condition at `now_s`; how long it has held (`None` when it
    /// does not hold now).
    pub(super) fn update(&mut self, holds: bool, now_s: f64) -> Option<f64> {
        if holds {
            Some(now_s - *self.since_s.get_or_insert(now_s))
        } else {
            self.since_s = None;
            None
        }
    }

    /// Feeds the condition; whether it has held for at least `duration_s`.
    pub(super) fn held_for(&mut self, holds: bool, now_s: f64, duration_s: f64) -> bool {
        self.update(holds, now_s).is_some_and(|t| t >= duration_s)
    }

    /// Whether the condition held at the last update.
    pub(super) fn holding(&self) -> bool {
        self.since_s.is_some()
    }

    /// Starts counting again.
    pub(super) fn reset(&mut self) {
        self.since_s = None;
    }
}

/// The dwell over the tracking point before a descent.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Dwell {
    /// Errors inside the tolerances and the estimates steady.
    pub(super) steady: Debounce,
    /// The estimated angular disturbance (at hover thrust) when the dwell
    /// began, rad/s^2.
    pub(super) alpha_radps2: Vector3<f64>,
    /// Smoothed track errors `(time s, position m, velocity m/s)`.
    pub(super) errors: Option<(f64, f64, f64)>,
}

/// A descent in flight.
#[derive(Debug, Clone, Copy)]
pub(super) struct Descent {
    /// The prescribed contact, s.
    pub(super) touchdown_time_s: f64,
    /// The flare's height, m, chosen as the descent starts
    /// ([`crate::config::DescentConfig::flare_height_for_m`]).
    pub(super) flare_height_m: f64,
    /// The platform estimate the current plan was made with, and when, s.
    pub(super) platform: (PlatformEstimate, f64),
    /// The estimated angular disturbance (at hover thrust) when the descent
    /// began, rad/s^2.
    pub(super) alpha_radps2: Vector3<f64>,
    /// The estimate puts the vehicle on the pad (contact presumed).
    pub(super) contact: Debounce,
    /// The estimated disturbances ([`PadFree`]) when the estimate first put
    /// the vehicle within reach of the pad: what leaving the pad restores
    /// (see `Lander::leave_pad`).
    pub(super) pre_contact_disturbances: Option<PadFree>,
    /// How much later than prescribed the flare's floor brings the vehicle
    /// down, s, judged once as the flare begins (see `Lander::flare_delay_s`).
    pub(super) flare_delay_s: Option<f64>,
    /// The platform's estimated shift relative to the vehicle since the
    /// current plan was made.
    pub(super) relative_shift: RelativeShift,
}

/// The estimated disturbances (linear m/s^2, angular rad/s^2 at hover
/// thrust) and
/// acceleration along the thrust (m/s^2) from before a contact: what the
/// vehicle feels off the pad.
pub(super) type PadFree = (Vector3<f64>, Vector3<f64>, f64);

/// How far corrections of the estimate moved the platform relative to the
/// vehicle: each tick's change of the estimated relative position beyond
/// what the relative velocity carried it (trapezoidal), summed since the
/// last [`Self::restart`]. Coarse fixes that correct the vehicle's and the
/// platform's world positions together leave it unchanged; a jump of the
/// pad's estimate under the vehicle does not.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct RelativeShift {
    /// The last relative position, m, and velocity, m/s, and when, s.
    last: Option<(Vector3<f64>, Vector3<f64>, f64)>,
    /// The shift summed since the last restart, m.
    sum_m: Vector3<f64>,
}

impl RelativeShift {
    /// Takes this tick's relative position (platform minus vehicle), m,
    /// and velocity, m/s.
    pub(super) fn update(
        &mut self,
        now_s: f64,
        position_m: Vector3<f64>,
        velocity_mps: Vector3<f64>,
    ) {
        if let Some((p, v, t)) = self.last {
            let carried = p + (v + velocity_mps) * (0.5 * (now_s - t));
            self.sum_m += position_m - carried;
        }
        self.last = Some((position_m, velocity_mps, now_s));
    }

    /// Counts from zero again (a plan made with the estimate as it is).
    pub(super) fn restart(&mut self) {
        self.sum_m = Vector3::zeros();
    }

    /// The horizontal shift since the last restart, m.
    pub(super) fn horizontal_m(&self) -> f64 {
        self.sum_m.xy().norm()
    }
}

/// Where a hold holds, and how it gets there.
#[derive(Debug, Clone, Copy)]
pub(super) struct HoldPoint {
    /// The hold point, ENU, m.
    pub(super) position_m: Vector3<f64>,
    /// The horizontal brake onto it: when it began, s, and the velocity it
    /// began at, ENU, m/s.
    pub(super) brake: (f64, Vector3<f64>),
    /// The climb to it, if it is above where the hold began.
    pub(super) climb: Climb,
    /// Held until [`crate::Lander::resume`]: go-arounds used up, or the
    /// operator's hold.
    pub(super) until_resumed: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_debounce_counts_from_when_the_condition_first_held_and_restarts_when_it_fails() {
        let mut d = Debounce::default();
        assert_eq!(d.update(false, 0.0), None);
        assert!(!d.held_for(true, 1.0, 0.5));
        assert!(d.holding());
        assert!(!d.held_for(true, 1.4, 0.5));
        assert!(d.held_for(true, 1.5, 0.5));
        // A failure restarts the count.
        assert!(!d.held_for(false, 1.6, 0.5));
        assert!(!d.holding());
        assert_eq!(d.update(true, 2.0), Some(0.0));
        assert_eq!(d.update(true, 2.25), Some(0.25));
        d.reset();
        assert_eq!(d.update(true, 3.0), Some(0.0));
    }

    /// Relative motion at the estimated relative velocity is no shift, even
    /// accelerating (the trapezoid is exact for constant acceleration); a
    /// jump of the estimate is, and a restart forgets it.
    #[test]
    fn a_relative_shift_counts_the_estimates_jumps_not_the_motion() {
        let mut s = RelativeShift::default();
        let a = Vector3::new(0.4, -0.3, 0.2);
        let (p0, v0) = (Vector3::new(1.0, 2.0, -3.0), Vector3::new(0.5, 0.0, -1.0));
        let at = |t: f64| (p0 + v0 * t + a * (0.5 * t * t), v0 + a * t);
        for i in 0..=100 {
            let t = 0.01 * f64::from(i);
            let (p, v) = at(t);
            s.update(t, p, v);
        }
        assert!(s.horizontal_m() < 1e-12, "{}", s.horizontal_m());
        let (p, v) = at(1.01);
        s.update(1.01, p + Vector3::new(0.03, 0.04, 1.0), v);
        approx::assert_relative_eq!(s.horizontal_m(), 0.05, epsilon = 1e-12);
        // The jump stays counted: the estimate goes on from where it jumped.
        let (p, v) = at(1.02);
        s.update(1.02, p + Vector3::new(0.03, 0.04, 1.0), v);
        approx::assert_relative_eq!(s.horizontal_m(), 0.05, epsilon = 1e-12);
        s.restart();
        assert_eq!(s.horizontal_m(), 0.0);
    }
}

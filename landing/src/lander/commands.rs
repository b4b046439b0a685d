//! Operator commands: calls a middleware makes between ticks, each valid
//! from named phases and a typed error (changing nothing) elsewhere.

use quad_model::POS;

use super::{Lander, Mode};
use crate::LanderError;
use crate::io::AbortReason;

impl Lander {
    /// Lifts off again after a landing: from the next tick the vehicle
    /// climbs to the tracking point above the platform ([`crate::Phase::TakeOff`]),
    /// tracks it and lands again, with a fresh go-around budget -- the
    /// landing cycle of a vehicle that works from a moving base. From
    /// [`crate::Phase::Landed`] and [`crate::Phase::MotorsOff`]; elsewhere
    /// [`LanderError::NotLanded`].
    ///
    /// ```
    /// use landing::{Lander, LanderConfig, LanderError, Phase};
    ///
    /// let mut lander = Lander::new(LanderConfig::default())?;
    /// assert_eq!(lander.take_off(), Err(LanderError::NotLanded(Phase::Settle)));
    /// # Ok::<(), LanderError>(())
    /// ```
    pub fn take_off(&mut self) -> Result<(), LanderError> {
        if !matches!(self.mode, Mode::Landed { .. } | Mode::MotorsOff) {
            return Err(LanderError::NotLanded(self.phase()));
        }
        // The estimates of before the contact are not restored: with the
        // motors off the filter predicts as hovering (the pad carries the
        // weight) and learns little there.
        let climb = self.climb_from_height(self.estimator.vehicle()[POS + 2], 0.0);
        let f = &mut self.flight;
        f.go_arounds = 0;
        f.last_abort = None;
        f.nmpc_failures = 0;
        // The controller's last plan is from before the landing.
        self.nmpc.reset();
        self.mode = Mode::TakeOff { climb };
        Ok(())
    }

    /// Abandons the descent now: the vehicle goes around
    /// ([`crate::Phase::GoAround`], [`AbortReason::Operator`]), as for any abort
    /// (it counts against [`crate::config::AbortConfig::max_go_arounds`]). Only
    /// during [`crate::Phase::Descend`]; elsewhere
    /// [`LanderError::CommandRefused`].
    pub fn abort(&mut self) -> Result<(), LanderError> {
        if !matches!(self.mode, Mode::Descend(_)) {
            return Err(self.refused("abort"));
        }
        let here = self.position_m();
        self.abort_descent(AbortReason::Operator, here);
        Ok(())
    }

    /// Holds from the next tick ([`crate::Phase::Hold`], [`AbortReason::Operator`]):
    /// brakes to a point ahead and, if below the tracking height over the
    /// platform, climbs to it; stays there until [`Lander::resume`]. From
    /// any phase in the air (in [`crate::Phase::Hold`] it turns the hold into the
    /// operator's); on the pad [`LanderError::CommandRefused`].
    pub fn hold(&mut self) -> Result<(), LanderError> {
        if self.mode.motors_stopped() || !self.flight.initialised {
            return Err(self.refused("hold"));
        }
        let here = self.position_m();
        self.hold_at(here, AbortReason::Operator);
        Ok(())
    }

    /// Leaves a hold for the approach, with a fresh go-around budget: after
    /// [`Lander::hold`], or a hold that used the go-arounds up. Only in
    /// [`crate::Phase::Hold`]; elsewhere [`LanderError::CommandRefused`].
    pub fn resume(&mut self) -> Result<(), LanderError> {
        if !matches!(self.mode, Mode::Hold(_)) {
            return Err(self.refused("resume"));
        }
        self.flight.go_arounds = 0;
        self.switch_to_approach();
        Ok(())
    }

    /// Emergency stop: from the next tick every command has its motors off
    /// ([`crate::Phase::MotorsOff`]), whatever the phase, until
    /// [`Lander::take_off`]. A vehicle in the air falls.
    ///
    /// ```
    /// use landing::{Lander, LanderConfig, Phase};
    ///
    /// let mut lander = Lander::new(LanderConfig::default())?;
    /// lander.motors_off();
    /// assert_eq!(lander.phase(), Phase::MotorsOff);
    /// # Ok::<(), landing::LanderError>(())
    /// ```
    pub fn motors_off(&mut self) {
        self.mode = Mode::MotorsOff;
    }

    fn refused(&self, command: &'static str) -> LanderError {
        LanderError::CommandRefused {
            command,
            phase: self.phase(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{LanderConfig, Phase};

    #[test]
    fn commands_are_refused_before_the_first_measurements() {
        let mut lander = Lander::new(LanderConfig::default()).unwrap();
        // Not initialised: nothing to hold on.
        assert!(matches!(
            lander.hold(),
            Err(LanderError::CommandRefused {
                command: "hold",
                phase: Phase::Settle
            })
        ));
        assert!(lander.abort().is_err());
        assert!(lander.resume().is_err());
        assert_eq!(lander.phase(), Phase::Settle);
    }
}

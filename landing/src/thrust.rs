//! Collective thrust to the normalised throttle PX4's offboard mode takes.

use quad_model::autopilot::{thrust_curve, thrust_curve_inverse};

use crate::LanderError;

/// Thrust (N) to normalised throttle in [0, 1], in PX4's model
/// (`THR_MDL_FAC`): `f / f_max = (1 - k) x + k x^2`.
///
/// The hover throttle is vehicle specific (PX4 estimates it in flight);
/// [`ThrustMap::from_hover_throttle`] builds the linear map through a
/// measured hover point.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ThrustMap {
    /// Collective thrust at full throttle, N.
    pub max_thrust_n: f64,
    /// PX4's `THR_MDL_FAC` k in [0, 1]: 0 linear, 1 quadratic.
    pub model_factor: f64,
}

impl ThrustMap {
    /// Linear: throttle = thrust / `max_thrust_n`.
    pub fn linear(max_thrust_n: f64) -> Self {
        Self {
            max_thrust_n,
            model_factor: 0.0,
        }
    }

    /// Linear through a measured hover point: `hover_throttle` holds `hover_thrust_n`.
    pub fn from_hover_throttle(
        hover_throttle: f64,
        hover_thrust_n: f64,
    ) -> Result<Self, LanderError> {
        if !(hover_throttle > 0.0 && hover_throttle <= 1.0) {
            return Err(LanderError::InvalidConfig {
                name: "hover_throttle",
                reason: "must lie in (0, 1]",
            });
        }
        Ok(Self::linear(hover_thrust_n / hover_throttle))
    }

    /// Checks the map.
    pub fn validate(&self) -> Result<(), LanderError> {
        if !(self.max_thrust_n.is_finite() && self.max_thrust_n > 0.0) {
            return Err(LanderError::InvalidConfig {
                name: "thrust_map.max_thrust_n",
                reason: "must be positive and finite",
            });
        }
        if !(0.0..=1.0).contains(&self.model_factor) {
            return Err(LanderError::InvalidConfig {
                name: "thrust_map.model_factor",
                reason: "must lie in [0, 1]",
            });
        }
        Ok(())
    }

    /// Throttle for `thrust_n`, clamped to [0, 1] (NaN maps to 0).
    pub fn throttle(&self, thrust_n: f64) -> f64 {
        thrust_curve_inverse(thrust_n / self.max_thrust_n, self.model_factor)
    }

    /// Thrust at `throttle` (inverse of [`ThrustMap::throttle`] on [0, 1]), N.
    pub fn thrust_n(&self, throttle: f64) -> f64 {
        self.max_thrust_n * thrust_curve(throttle, self.model_factor)
    }
}

//! A simulation plant: the vehicle as closed-loop tests and examples fly it.

use nalgebra::Vector4;
#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};

use crate::{Disturbance, ModelError, MotorLag, Quadrotor, State, Wrench};

/// Plant settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlantConfig {
    /// Longest integration substep, s. Default 1 ms: ten per 100 Hz control
    /// tick and well below the 20-30 ms motor time constants of the presets.
    pub max_substep_s: f64,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            max_substep_s: 1e-3,
        }
    }
}

/// The simulated vehicle: rotor commands are saturated to the rotor limits,
/// pass a first-order motor lag, are scaled by per-rotor efficiency (1 for a
/// healthy rotor, for fault injection), and drive the rigid body with drag,
/// wind and an external force.
#[derive(Debug, Clone)]
pub struct Plant {
    model: Quadrotor,
    config: PlantConfig,
    state: State,
    thrusts_n: Vector4<f64>,
    efficiency: Vector4<f64>,
    disturbance: Disturbance,
    time_s: f64,
}

impl Plant {
    /// A plant starting at `initial` with its rotors at the thrust that holds
    /// the vehicle's weight.
    pub fn new(model: Quadrotor, initial: State, config: PlantConfig) -> Result<Self, ModelError> {
        if !(config.max_substep_s.is_finite() && config.max_substep_s > 0.0) {
            return Err(ModelError::InvalidTimeStep(config.max_substep_s));
        }
        check_state(&initial)?;
        let thrusts_n = model.allocation().thrusts(&model.hover_input());
        Ok(Self {
            model,
            config,
            state: initial,
            thrusts_n,
            efficiency: Vector4::repeat(1.0),
            disturbance: Disturbance::default(),
            time_s: 0.0,
        })
    }

    /// The vehicle model.
    pub fn model(&self) -> &Quadrotor {
        &self.model
    }

    /// The true state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Simulated time since construction, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The rotor thrusts the motors currently produce (before efficiency), N.
    pub fn rotor_thrusts_n(&self) -> &Vector4<f64> {
        &self.thrusts_n
    }

    /// Replaces the true state (a reset, or a contact model's correction).
    pub fn set_state(&mut self, state: State) -> Result<(), ModelError> {
        check_state(&state)?;
        self.state = state;
        Ok(())
    }

    /// Sets the disturbance held from now on.
    pub fn set_disturbance(&mut self, disturbance: Disturbance) -> Result<(), ModelError> {
        let d = &disturbance;
        if d.force_n
            .iter()
            .chain(d.wind_mps.iter())
            .any(|x| !x.is_finite())
        {
            return Err(ModelError::NonFiniteInput("disturbance"));
        }
        self.disturbance = disturbance;
        Ok(())
    }

    /// Each rotor's thrust efficiency.
    pub fn rotor_efficiency(&self) -> &Vector4<f64> {
        &self.efficiency
    }

    /// Sets each rotor's thrust efficiency in [0, 1] (0.8 = lost 20 %).
    pub fn set_rotor_efficiency(&mut self, efficiency: Vector4<f64>) -> Result<(), ModelError> {
        for &e in efficiency.iter() {
            crate::params::in_unit_interval("rotor efficiency", e)?;
        }
        self.efficiency = efficiency;
        Ok(())
    }

    /// Advances `dt_s` with the rotor thrust commands held (N). On error the
    /// plant is unchanged.
    pub fn step(
        &mut self,
        commanded_thrusts_n: &Vector4<f64>,
        dt_s: f64,
    ) -> Result<&State, ModelError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(ModelError::InvalidTimeStep(dt_s));
        }
        if commanded_thrusts_n.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::NonFiniteInput("rotor thrust command"));
        }
        let (lo, hi) = self.model.allocation().rotor_thrust_limits_n();
        let command = commanded_thrusts_n.map(|t| t.clamp(lo, hi));
        let substeps = (dt_s / self.config.max_substep_s).ceil().max(1.0) as usize;
        let h = dt_s / substeps as f64;
        let lag = MotorLag::new(self.model.params().motor_time_constant_s);
        let mut state = self.state;
        let mut thrusts = self.thrusts_n;
        for _ in 0..substeps {
            thrusts = lag.advance(&thrusts, &command, h);
            let wrench = self
                .model
                .allocation()
                .wrench(&thrusts.component_mul(&self.efficiency));
            state = self
                .model
                .step_disturbed(&state, &wrench, &self.disturbance, h)?;
        }
        self.state = state;
        self.thrusts_n = thrusts;
        self.time_s += dt_s;
        Ok(&self.state)
    }

    /// Advances `dt_s` commanding a wrench, saturated by
    /// [`crate::Allocation::saturate`] first.
    pub fn step_wrench(&mut self, wrench: &Wrench, dt_s: f64) -> Result<&State, ModelError> {
        let thrusts = self.model.allocation().saturate(wrench).thrusts_n;
        self.step(&thrusts, dt_s)
    }
}

fn check_state(s: &State) -> Result<(), ModelError> {
    if s.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::NonFiniteInput("state"));
    }
    let n = s.fixed_rows::<4>(crate::QUAT).norm();
    if (n - 1.0).abs() > 1e-6 {
        return Err(ModelError::DegenerateQuaternion(n));
    }
    Ok(())
}

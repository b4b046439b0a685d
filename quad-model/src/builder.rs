//! [`QuadParams`] from what a user knows of a vehicle.

use nalgebra::{Matrix3, Vector3};

use crate::{ModelError, QuadParams, Quadrotor, Rotor, quad_x_rotors};

/// Share of the mass taken to sit at the rotors when the inertia is not
/// given: motors, propellers, arms and speed controllers. Fits the inertia
/// of the paper's vehicle, the X500 class and the Hummingbird within 25 %.
pub const ROTOR_MASS_FRACTION: f64 = 0.39;

/// Builds [`QuadParams`] from mass, arm length and the largest thrust of one
/// rotor, with documented defaults for the rest; every setter overrides one.
/// Start it with [`QuadParams::builder`].
#[derive(Debug, Clone, PartialEq)]
pub struct QuadParamsBuilder {
    mass_kg: f64,
    rotors: [Rotor; 4],
    arm_length_m: f64,
    rotor_thrust_max_n: f64,
    inertia_kgm2: Option<Matrix3<f64>>,
    idle_thrust_fraction: f64,
    thrust_model_factor: f64,
    motor_time_constant_s: f64,
    torque_to_thrust_m: f64,
    rotor_speed_max_radps: f64,
    drag_coefficient_nspm: Vector3<f64>,
    gravity_mps2: f64,
}

impl QuadParamsBuilder {
    /// A quad X with its rotors `arm_length_m` from the centre on the
    /// diagonals, in PX4's order and spins ([`quad_x_rotors`]).
    pub fn new(mass_kg: f64, arm_length_m: f64, rotor_thrust_max_n: f64) -> Self {
        Self {
            mass_kg,
            rotors: quad_x_rotors(arm_length_m, 45f64.to_radians()),
            arm_length_m,
            rotor_thrust_max_n,
            inertia_kgm2: None,
            idle_thrust_fraction: 0.03,
            thrust_model_factor: 0.0,
            motor_time_constant_s: 0.03,
            torque_to_thrust_m: 0.016,
            rotor_speed_max_radps: 1000.0,
            drag_coefficient_nspm: Vector3::zeros(),
            gravity_mps2: 9.81,
        }
    }

    /// Rotor hub positions relative to the centre of mass, FLU, m, in
    /// PX4's quad-X order (front-right, rear-left, front-left, rear-right;
    /// spins as [`quad_x_rotors`]). Replaces the arm length's layout; the
    /// inertia estimate then uses their mean distance.
    pub fn rotor_positions_m(mut self, positions_m: [Vector3<f64>; 4]) -> Self {
        for (r, p) in self.rotors.iter_mut().zip(positions_m) {
            r.position_m = p;
        }
        self.arm_length_m = positions_m.iter().map(|p| p.xy().norm()).sum::<f64>() / 4.0;
        self
    }

    /// The inertia about the centre of mass, body FLU, kg m^2. Default: the
    /// point-mass estimate, [`ROTOR_MASS_FRACTION`] of the mass at the rotors
    /// (`J_zz = f m L^2`, `J_xx = J_yy = J_zz / 2`).
    pub fn inertia_kgm2(mut self, inertia_kgm2: Matrix3<f64>) -> Self {
        self.inertia_kgm2 = Some(inertia_kgm2);
        self
    }

    /// Idle thrust of a rotor as a fraction of its largest. Default 0.03.
    pub fn idle_thrust_fraction(mut self, fraction: f64) -> Self {
        self.idle_thrust_fraction = fraction;
        self
    }

    /// The motors' thrust curve, PX4's `THR_MDL_FAC` in [0, 1]. Default 0.
    pub fn thrust_model_factor(mut self, factor: f64) -> Self {
        self.thrust_model_factor = factor;
        self
    }

    /// Motor time constant, s. Default 0.03 (10-inch propellers; a 5-inch
    /// racer's is nearer 0.015).
    pub fn motor_time_constant_s(mut self, tau_s: f64) -> Self {
        self.motor_time_constant_s = tau_s;
        self
    }

    /// Rotor drag torque per newton of thrust, k_q / k_t, m. Default 0.016.
    pub fn torque_to_thrust_m(mut self, ratio_m: f64) -> Self {
        self.torque_to_thrust_m = ratio_m;
        self
    }

    /// Rotor speed at the largest thrust, rad/s (sets k_t). Default 1000.
    pub fn rotor_speed_max_radps(mut self, speed_radps: f64) -> Self {
        self.rotor_speed_max_radps = speed_radps;
        self
    }

    /// Linear drag per inertial axis, N s/m. Default none.
    pub fn drag_coefficient_nspm(mut self, drag_nspm: Vector3<f64>) -> Self {
        self.drag_coefficient_nspm = drag_nspm;
        self
    }

    /// Magnitude of gravity, m/s^2. Default 9.81.
    pub fn gravity_mps2(mut self, g_mps2: f64) -> Self {
        self.gravity_mps2 = g_mps2;
        self
    }

    /// The parameters, validated as [`Quadrotor::new`] validates them.
    pub fn build(&self) -> Result<QuadParams, ModelError> {
        if !(self.arm_length_m.is_finite() && self.arm_length_m > 0.0) {
            return Err(ModelError::NonPositive {
                name: "arm_length_m",
                value: self.arm_length_m,
            });
        }
        if !(0.0..1.0).contains(&self.idle_thrust_fraction) {
            return Err(ModelError::OutOfRange {
                name: "idle_thrust_fraction",
                value: self.idle_thrust_fraction,
                min: 0.0,
                max: 1.0,
            });
        }
        let k_t =
            self.rotor_thrust_max_n / (self.rotor_speed_max_radps * self.rotor_speed_max_radps);
        let j_zz = ROTOR_MASS_FRACTION * self.mass_kg * self.arm_length_m * self.arm_length_m;
        let params = QuadParams {
            mass_kg: self.mass_kg,
            inertia_kgm2: self.inertia_kgm2.unwrap_or_else(|| {
                Matrix3::from_diagonal(&Vector3::new(0.5 * j_zz, 0.5 * j_zz, j_zz))
            }),
            gravity_mps2: self.gravity_mps2,
            rotors: self.rotors,
            thrust_coefficient: k_t,
            torque_coefficient: self.torque_to_thrust_m * k_t,
            rotor_thrust_min_n: self.idle_thrust_fraction * self.rotor_thrust_max_n,
            rotor_thrust_max_n: self.rotor_thrust_max_n,
            motor_time_constant_s: self.motor_time_constant_s,
            drag_coefficient_nspm: self.drag_coefficient_nspm,
            thrust_model_factor: self.thrust_model_factor,
        };
        params.validate()?;
        Quadrotor::new(params.clone())?;
        Ok(params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The point-mass inertia estimate is within 25 % of the measured
    /// inertia of the three presets (the constant's claim).
    #[test]
    fn the_inertia_estimate_fits_the_presets() {
        for p in [
            QuadParams::paper(),
            QuadParams::x500(),
            QuadParams::hummingbird(),
        ] {
            let arm = p.rotors[0].position_m.norm();
            let built = QuadParams::builder(p.mass_kg, arm, p.rotor_thrust_max_n)
                .build()
                .unwrap();
            for i in 0..3 {
                let ratio = built.inertia_kgm2[(i, i)] / p.inertia_kgm2[(i, i)];
                assert!((0.75..1.25).contains(&ratio), "{i}: {ratio}");
            }
            assert_relative_eq!(
                built.thrust_to_weight(),
                p.thrust_to_weight(),
                max_relative = 0.01
            );
        }
    }

    #[test]
    fn what_cannot_fly_is_refused() {
        let ok = QuadParams::builder(1.0, 0.2, 6.0);
        assert!(ok.build().is_ok());
        let cases = [
            ok.clone().thrust_model_factor(1.5).build(),
            ok.clone().idle_thrust_fraction(1.0).build(),
            QuadParams::builder(1.0, 0.0, 6.0).build(),
            QuadParams::builder(f64::NAN, 0.2, 6.0).build(),
            QuadParams::builder(1.0, 0.2, -6.0).build(),
            ok.clone().rotor_positions_m([Vector3::zeros(); 4]).build(),
        ];
        for (i, c) in cases.iter().enumerate() {
            assert!(c.is_err(), "case {i} accepted");
        }
    }
}

//! Vehicle parameters as plain data, with presets and validation.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{Matrix3, Vector3};

use crate::{ModelError, QuadParamsBuilder};

/// Spin direction of a rotor, seen from above (from body +z, FLU).
///
/// The reaction (drag) torque on the airframe is opposite to the spin: a
/// counter-clockwise rotor pushes the body clockwise, i.e. about body -z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Spin {
    /// Clockwise seen from above; reaction torque about body +z.
    Clockwise,
    /// Counter-clockwise seen from above; reaction torque about body -z.
    CounterClockwise,
}

impl Spin {
    /// Sign of the reaction torque about body +z per unit of rotor drag torque.
    pub fn yaw_sign(self) -> f64 {
        match self {
            Spin::Clockwise => 1.0,
            Spin::CounterClockwise => -1.0,
        }
    }
}

/// One rotor: where it sits and which way it turns. Thrust acts along body +z.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rotor {
    /// Rotor hub position in the body frame (FLU), m.
    pub position_m: Vector3<f64>,
    /// Spin direction seen from above.
    pub spin: Spin,
}

/// Physical parameters of a four-rotor vehicle.
///
/// Plain data: build it by hand or start from a preset and change fields.
/// [`crate::Quadrotor::new`] validates it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct QuadParams {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Inertia about the centre of mass in the body frame, kg m^2.
    pub inertia_kgm2: Matrix3<f64>,
    /// Magnitude of gravity, m/s^2 (gravity is (0, 0, -g) in ENU).
    pub gravity_mps2: f64,
    /// The four rotors. Their order is the order of the rotor thrust vector.
    pub rotors: [Rotor; 4],
    /// Thrust coefficient k_t in T = k_t Omega^2, N / (rad/s)^2.
    pub thrust_coefficient: f64,
    /// Drag-torque coefficient k_q in tau = k_q Omega^2, N m / (rad/s)^2.
    pub torque_coefficient: f64,
    /// Smallest thrust one rotor can produce, N (idle spin keeps it above zero).
    pub rotor_thrust_min_n: f64,
    /// Largest thrust one rotor can produce, N.
    pub rotor_thrust_max_n: f64,
    /// First-order motor time constant, s (used by the simulation plant only).
    pub motor_time_constant_s: f64,
    /// Linear drag per inertial axis, N per m/s of air-relative velocity.
    pub drag_coefficient_nspm: Vector3<f64>,
    /// The motors' thrust curve, PX4's `THR_MDL_FAC` k in [0, 1]: a motor
    /// commanded a fraction `u` of its range produces `(1 - k) u + k u^2` of
    /// it (0 linear, 1 quadratic in the command). Used where something
    /// commands motors in throttle, as an autopilot's mixer does
    /// ([`crate::autopilot`]); rotor thrusts commanded in newtons do not
    /// see it. Default 0 where a file leaves it out.
    #[cfg_attr(feature = "serde", serde(default))]
    pub thrust_model_factor: f64,
}

/// Rotors of a "quad X" in PX4's numbering, expressed in FLU.
///
/// Motor 1 front-right and 2 rear-left spin counter-clockwise, 3 front-left
/// and 4 rear-right clockwise. `alpha` is the angle between the arm and the
/// body x axis.
pub fn quad_x_rotors(arm_length_m: f64, alpha_rad: f64) -> [Rotor; 4] {
    let (s, c) = alpha_rad.sin_cos();
    let (x, y) = (arm_length_m * c, arm_length_m * s);
    let rotor = |px: f64, py: f64, spin| Rotor {
        position_m: Vector3::new(px, py, 0.0),
        spin,
    };
    [
        rotor(x, -y, Spin::CounterClockwise),
        rotor(-x, y, Spin::CounterClockwise),
        rotor(x, y, Spin::Clockwise),
        rotor(-x, -y, Spin::Clockwise),
    ]
}

impl QuadParams {
    /// The paper's simulation vehicle, with documented choices where it is silent.
    ///
    /// From the paper: m = 2.3 kg, L = 0.25 m, alpha = 45 deg,
    /// J = diag(0.03, 0.03, 0.06) kg m^2, g = 9.8 m/s^2.
    ///
    /// Chosen here (the paper gives none of them): rotor thrust in
    /// [0.5, 11.5] N, a thrust-to-weight ratio of 2.04 as on X500-class
    /// vehicles; k_q / k_t = 0.016 m; k_t = 1.2e-5 N/(rad/s)^2 (11.5 N at about
    /// 980 rad/s, a 10-inch propeller); motor time constant 0.02 s; no drag,
    /// because the paper's model has none.
    pub fn paper() -> Self {
        let k_t = 1.2e-5;
        Self {
            mass_kg: 2.3,
            inertia_kgm2: Matrix3::from_diagonal(&Vector3::new(0.03, 0.03, 0.06)),
            gravity_mps2: 9.8,
            rotors: quad_x_rotors(0.25, 45f64.to_radians()),
            thrust_coefficient: k_t,
            torque_coefficient: 0.016 * k_t,
            rotor_thrust_min_n: 0.5,
            rotor_thrust_max_n: 11.5,
            motor_time_constant_s: 0.02,
            drag_coefficient_nspm: Vector3::zeros(),
            thrust_model_factor: 0.0,
        }
    }

    /// A Holybro X500-class vehicle (approximate class values, not a datasheet).
    ///
    /// 0.5 m motor-to-motor diagonal, 2.0 kg with battery and companion
    /// computer, 10-inch propellers on 920 KV motors and 4S: about 10 N per
    /// rotor, thrust-to-weight near 2; J = diag(0.022, 0.022, 0.040) kg m^2;
    /// linear drag 0.25 N s/m horizontally and 0.35 N s/m vertically;
    /// motor time constant 0.03 s; thrust curve `THR_MDL_FAC` 0.3, typical of
    /// such motors and propellers; g = 9.81 m/s^2.
    pub fn x500() -> Self {
        let k_t = 1.1e-5;
        Self {
            mass_kg: 2.0,
            inertia_kgm2: Matrix3::from_diagonal(&Vector3::new(0.022, 0.022, 0.040)),
            gravity_mps2: 9.81,
            rotors: quad_x_rotors(0.25, 45f64.to_radians()),
            thrust_coefficient: k_t,
            torque_coefficient: 0.016 * k_t,
            rotor_thrust_min_n: 0.3,
            rotor_thrust_max_n: 10.0,
            motor_time_constant_s: 0.03,
            drag_coefficient_nspm: Vector3::new(0.25, 0.25, 0.35),
            thrust_model_factor: 0.3,
        }
    }

    /// A 0.5 kg vehicle: rotorpy's AscTec Hummingbird preset, the small
    /// high-thrust end of what this library flies.
    ///
    /// m = 0.5 kg, J = diag(3.65e-3, 3.68e-3, 7.03e-3) kg m^2, rotors 0.17 m
    /// from the centre on the diagonals, k_t = 5.57e-6 N/(rad/s)^2 and
    /// k_q = 1.36e-7 N m/(rad/s)^2 up to 1500 rad/s: 12.5 N per rotor, a
    /// thrust-to-weight ratio of 10.2; motor time constant 0.005 s (rotorpy's
    /// 0.005 s), no idle thrust; linear drag 0.23 N s/m horizontally and
    /// 0.45 vertically (rotorpy's rotor drag and induced inflow, linear in
    /// airspeed and rotor speed, at the hover speed of 469 rad/s, plus its
    /// parasitic drag, quadratic in airspeed, at 1 m/s); g = 9.81 m/s^2.
    pub fn hummingbird() -> Self {
        let k_t = 5.57e-6;
        Self {
            mass_kg: 0.5,
            inertia_kgm2: Matrix3::from_diagonal(&Vector3::new(3.65e-3, 3.68e-3, 7.03e-3)),
            gravity_mps2: 9.81,
            rotors: quad_x_rotors(0.17, 45f64.to_radians()),
            thrust_coefficient: k_t,
            torque_coefficient: 1.36e-7,
            rotor_thrust_min_n: 0.0,
            rotor_thrust_max_n: k_t * 1500.0 * 1500.0,
            motor_time_constant_s: 0.005,
            drag_coefficient_nspm: Vector3::new(0.23, 0.23, 0.45),
            thrust_model_factor: 0.0,
        }
    }

    /// Builds a vehicle from what a user knows of it: mass, arm length (a
    /// quad X) and the largest thrust of one rotor; the rest has documented
    /// defaults ([`QuadParamsBuilder`]).
    ///
    /// ```
    /// use quad_model::QuadParams;
    /// let v = QuadParams::builder(1.2, 0.2, 8.0).thrust_model_factor(0.35).build()?;
    /// assert!((v.thrust_to_weight() - 2.72).abs() < 0.01);
    /// # Ok::<(), quad_model::ModelError>(())
    /// ```
    pub fn builder(mass_kg: f64, arm_length_m: f64, rotor_thrust_max_n: f64) -> QuadParamsBuilder {
        QuadParamsBuilder::new(mass_kg, arm_length_m, rotor_thrust_max_n)
    }

    /// Hover thrust-to-weight ratio: all rotors at maximum thrust over weight.
    pub fn thrust_to_weight(&self) -> f64 {
        4.0 * self.rotor_thrust_max_n / (self.mass_kg * self.gravity_mps2)
    }

    /// Checks every field; the allocation's invertibility is checked by
    /// [`crate::Allocation::new`].
    pub fn validate(&self) -> Result<(), ModelError> {
        positive("mass_kg", self.mass_kg)?;
        positive("gravity_mps2", self.gravity_mps2)?;
        positive("thrust_coefficient", self.thrust_coefficient)?;
        positive("torque_coefficient", self.torque_coefficient)?;
        positive("motor_time_constant_s", self.motor_time_constant_s)?;
        in_unit_interval("thrust_model_factor", self.thrust_model_factor)?;
        finite("rotor_thrust_min_n", self.rotor_thrust_min_n)?;
        finite("rotor_thrust_max_n", self.rotor_thrust_max_n)?;
        if !(self.rotor_thrust_min_n >= 0.0 && self.rotor_thrust_min_n < self.rotor_thrust_max_n) {
            return Err(ModelError::InvalidThrustLimits {
                min_n: self.rotor_thrust_min_n,
                max_n: self.rotor_thrust_max_n,
            });
        }
        for &d in self.drag_coefficient_nspm.iter() {
            finite("drag_coefficient_nspm", d)?;
            if d < 0.0 {
                return Err(ModelError::NonPositive {
                    name: "drag_coefficient_nspm (must be >= 0)",
                    value: d,
                });
            }
        }
        for r in &self.rotors {
            for &x in r.position_m.iter() {
                finite("rotor position_m", x)?;
            }
        }
        validate_inertia(&self.inertia_kgm2)
    }
}

/// `value` in [0, 1], or [`ModelError::OutOfRange`] naming it.
pub(crate) fn in_unit_interval(name: &'static str, value: f64) -> Result<(), ModelError> {
    in_range(name, value, 0.0, 1.0)
}

/// `value` in [min, max], or [`ModelError::OutOfRange`] naming it.
pub(crate) fn in_range(
    name: &'static str,
    value: f64,
    min: f64,
    max: f64,
) -> Result<(), ModelError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ModelError::OutOfRange {
            name,
            value,
            min,
            max,
        })
    }
}

fn finite(name: &'static str, value: f64) -> Result<(), ModelError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::NonFinite { name, value })
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), ModelError> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ModelError::NonPositive { name, value })
    }
}

/// Relative tolerance on the inertia's asymmetry: well above rounding of
/// hand-typed or CAD-exported values, well below any physical asymmetry.
const INERTIA_SYMMETRY_TOL: f64 = 1e-9;

fn validate_inertia(j: &Matrix3<f64>) -> Result<(), ModelError> {
    if j.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::InvalidInertia {
            reason: "an entry is not finite",
        });
    }
    let scale = j.abs().max();
    if (j - j.transpose()).abs().max() > INERTIA_SYMMETRY_TOL * scale {
        return Err(ModelError::InvalidInertia {
            reason: "it is not symmetric",
        });
    }
    if j.cholesky().is_none() {
        return Err(ModelError::InvalidInertia {
            reason: "it is not positive definite",
        });
    }
    Ok(())
}

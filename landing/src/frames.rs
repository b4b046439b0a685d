//! The one place where the ENU / FLU convention used everywhere inside
//! meets PX4's NED / FRD.
//!
//! ENU world (x east, y north, z up) to NED (x north, y east, z down):
//! swap x and y, negate z. FLU body (x forward, y left, z up) to FRD
//! (x forward, y right, z down): negate y and z. Both maps are their own
//! inverses.

use nalgebra::{Vector3, Vector4};

use crate::Command;

/// A body-frame vector (rate, torque) from FLU to FRD; also FRD to FLU.
pub fn flu_to_frd(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v[0], -v[1], -v[2])
}

/// A world-frame vector from ENU to NED; also NED to ENU.
pub fn enu_to_ned(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v[1], v[0], -v[2])
}

/// An attitude from body-FLU-to-ENU to body-FRD-to-NED (Hamilton `[w, x, y, z]`).
///
/// `q_ned_frd = q_ned_enu ⊗ q_enu_flu ⊗ q_flu_frd`, with `q_ned_enu` the
/// rotation by pi about (1, 1, 0) / sqrt 2 and `q_flu_frd` by pi about x.
pub fn attitude_enu_flu_to_ned_frd(q: &Vector4<f64>) -> Vector4<f64> {
    let h = core::f64::consts::FRAC_1_SQRT_2;
    let ned_enu = Vector4::new(0.0, h, h, 0.0);
    let flu_frd = Vector4::new(0.0, 1.0, 0.0, 0.0);
    quad_model::quat::multiply(&quad_model::quat::multiply(&ned_enu, q), &flu_frd)
}

/// The inverse of [`attitude_enu_flu_to_ned_frd`].
pub fn attitude_ned_frd_to_enu_flu(q: &Vector4<f64>) -> Vector4<f64> {
    // Both fixed rotations are by pi, hence their own inverses (up to sign).
    attitude_enu_flu_to_ned_frd(q)
}

/// What PX4's offboard attitude/rate setpoint (MAVLink `SET_ATTITUDE_TARGET`)
/// carries, in its frames and units: the bridge from a [`Command`] to it is
/// [`attitude_target`], and nothing else converts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeTarget {
    /// Attitude body-FRD to NED, Hamilton `[w, x, y, z]` (PX4 flies the rates
    /// when told to ignore it; sent for logging and attitude mode).
    pub attitude_ned_frd: Vector4<f64>,
    /// Body rates roll, pitch, yaw about FRD axes, rad/s.
    pub body_rate_frd_radps: Vector3<f64>,
    /// Collective thrust normalised to `[0, 1]` through the lander's
    /// [`ThrustMap`](crate::config::ThrustMap) (PX4's `THR_MDL_FAC` curve).
    pub thrust: f64,
}

/// The PX4 setpoint of one tick: `command` (body rates already in FRD,
/// throttle from the thrust map) with `attitude_enu_flu`, the current or
/// desired attitude, converted to NED / FRD. A command with motors off
/// becomes zero thrust and zero rates.
pub fn attitude_target(command: &Command, attitude_enu_flu: &Vector4<f64>) -> AttitudeTarget {
    let (rate, thrust) = if command.motors_off {
        (Vector3::zeros(), 0.0)
    } else {
        (
            command.body_rate_frd_radps,
            command.throttle.clamp(0.0, 1.0),
        )
    };
    AttitudeTarget {
        attitude_ned_frd: attitude_enu_flu_to_ned_frd(attitude_enu_flu),
        body_rate_frd_radps: rate,
        thrust,
    }
}

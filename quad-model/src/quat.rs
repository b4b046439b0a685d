//! Hamilton quaternions stored as `[w, x, y, z]` vectors, rotating body to inertial.
//!
//! The state vector keeps the quaternion as four plain numbers, so these
//! helpers work on [`Vector4`] rather than on nalgebra's `UnitQuaternion`
//! (whose storage order is `[x, y, z, w]`). Attitude errors are rotation
//! vectors in the body frame: `q = q_ref ⊗ exp(delta)`.

use nalgebra::{Matrix3, Matrix3x4, Matrix4, Matrix4x3, Vector3, Vector4};

/// Rotation angle below which `exp` and `log` use their Taylor series, rad.
/// At 1e-8 the series' first neglected term is below 1e-24, far under rounding.
const SMALL_ANGLE_RAD: f64 = 1e-8;

/// The identity attitude `[1, 0, 0, 0]`.
pub fn identity() -> Vector4<f64> {
    Vector4::new(1.0, 0.0, 0.0, 0.0)
}

/// Hamilton product `a ⊗ b`.
pub fn multiply(a: &Vector4<f64>, b: &Vector4<f64>) -> Vector4<f64> {
    Vector4::new(
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    )
}

/// Conjugate, the inverse of a unit quaternion.
pub fn conjugate(q: &Vector4<f64>) -> Vector4<f64> {
    Vector4::new(q[0], -q[1], -q[2], -q[3])
}

/// Rotation matrix body to inertial of a unit quaternion.
///
/// Written as the homogeneous polynomial of the quaternion, so that the
/// Jacobians of [`crate::Quadrotor`] are exact derivatives of what it evaluates.
pub fn rotation_matrix(q: &Vector4<f64>) -> Matrix3<f64> {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Body z axis in the inertial frame: the third column of [`rotation_matrix`].
pub fn body_z(q: &Vector4<f64>) -> Vector3<f64> {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    Vector3::new(
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Derivative of [`body_z`] with respect to `[w, x, y, z]`.
pub fn body_z_jacobian(q: &Vector4<f64>) -> Matrix3x4<f64> {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    2.0 * Matrix3x4::new(
        y,
        z,
        w,
        x, //
        -x,
        -w,
        z,
        y, //
        0.0,
        -2.0 * x,
        -2.0 * y,
        0.0,
    )
}

/// `Xi(q)` with `q ⊗ [0, v] = Xi(q) v`; for a unit `q`, `Xi^T Xi = I`.
pub fn xi(q: &Vector4<f64>) -> Matrix4x3<f64> {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    Matrix4x3::new(
        -x, -y, -z, //
        w, -z, y, //
        z, w, -x, //
        -y, x, w,
    )
}

/// Right-multiplication matrix of a pure quaternion: `q ⊗ [0, v] = M(v) q`.
pub fn right_pure(v: &Vector3<f64>) -> Matrix4<f64> {
    let (a, b, c) = (v[0], v[1], v[2]);
    Matrix4::new(
        0.0, -a, -b, -c, //
        a, 0.0, c, -b, //
        b, -c, 0.0, a, //
        c, b, -a, 0.0,
    )
}

/// Unit quaternion of a rotation vector (axis times angle, rad).
pub fn exp(delta: &Vector3<f64>) -> Vector4<f64> {
    let angle = delta.norm();
    let half = 0.5 * angle;
    let (s, c) = if angle < SMALL_ANGLE_RAD {
        (0.5 - angle * angle / 48.0, 1.0 - angle * angle / 8.0)
    } else {
        let (sin, cos) = half.sin_cos();
        (sin / angle, cos)
    };
    Vector4::new(c, s * delta[0], s * delta[1], s * delta[2])
}

/// Rotation vector of a unit quaternion, angle in [0, pi] (the shorter way round).
pub fn log(q: &Vector4<f64>) -> Vector3<f64> {
    // q and -q are the same rotation: take the one with w >= 0.
    let q = if q[0] < 0.0 { -q } else { *q };
    let v = Vector3::new(q[1], q[2], q[3]);
    let vn = v.norm();
    if vn < SMALL_ANGLE_RAD {
        // 2 atan2(|v|, w) / |v| -> 2 / w as |v| -> 0.
        return v * (2.0 / q[0]);
    }
    v * (2.0 * vn.atan2(q[0]) / vn)
}

/// `q ⊞ delta = q ⊗ exp(delta)`, renormalised against rounding.
pub fn boxplus(q: &Vector4<f64>, delta: &Vector3<f64>) -> Vector4<f64> {
    multiply(q, &exp(delta)).normalize()
}

/// `q ⊟ q0 = log(q0^-1 ⊗ q)`: the body-frame rotation vector taking `q0` to `q`.
pub fn boxminus(q: &Vector4<f64>, q0: &Vector4<f64>) -> Vector3<f64> {
    log(&multiply(&conjugate(q0), q))
}

/// Unit quaternion of roll, pitch, yaw (Z-Y-X intrinsic, rad).
pub fn from_euler(roll: f64, pitch: f64, yaw: f64) -> Vector4<f64> {
    let (sr, cr) = (0.5 * roll).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    let (sy, cy) = (0.5 * yaw).sin_cos();
    Vector4::new(
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )
}

/// Tilt: the angle between body z and inertial z, rad.
pub fn tilt(q: &Vector4<f64>) -> f64 {
    (body_z(q)[2] / q.norm_squared()).clamp(-1.0, 1.0).acos()
}

//! Hamilton quaternions stored as `[w, x, y, z]` vectors, rotating body to inertial.
//!
//! The state vector keeps the quaternion as four plain numbers, so these
//! helpers work on [`Vector4`] rather than on nalgebra's `UnitQuaternion`
//! (whose storage order is `[x, y, z, w]`). Attitude errors are rotation
//! vectors in the body frame: `q = q_ref ⊗ exp(delta)`.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{Matrix3, Matrix3x4, Matrix4, Matrix4x3, Vector3, Vector4};

/// Squared rotation angle below which [`exp`] uses its series, rad^2
/// (angle 0.1 rad). There the first neglected terms of `sin(h)/h`
/// (`h^10 / 11!`) and `cos(h)` (`h^10 / 10!`), `h` the half angle, are below
/// 3e-20, under rounding: the series is as exact as `sin_cos` and needs
/// neither it nor a square root -- sigma-point filters call this hundreds of
/// times a step, nearly always at such angles.
const EXP_SERIES_MAX_ANGLE_SQ: f64 = 0.01;

/// `tan^2` of the half angle below which [`log`] uses the series of
/// `atan(t) / t` (angle about 0.1 rad): the first neglected term,
/// `t^14 / 15`, is below 1e-19.
const LOG_SERIES_MAX_TAN_SQ: f64 = 0.0025;

/// Taylor coefficients of `sin(h) / h` in powers of `h^2`.
const SINC_SERIES: [f64; 5] = [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0];

/// Taylor coefficients of `cos(h)` in powers of `h^2`.
const COS_SERIES: [f64; 5] = [1.0, -1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0];

/// Taylor coefficients of `atan(t) / t` in powers of `t^2`.
const ATANC_SERIES: [f64; 7] = [
    1.0,
    -1.0 / 3.0,
    1.0 / 5.0,
    -1.0 / 7.0,
    1.0 / 9.0,
    -1.0 / 11.0,
    1.0 / 13.0,
];

/// `sum c_k x^k` by Horner's rule.
fn horner(x: f64, c: &[f64]) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ck| acc * x + ck)
}

/// Largest `| |q|^2 - 1 |` that [`boxplus`] renormalises by one Newton step
/// of `1 / sqrt` (error `1.5 e^2`, below 2e-16) instead of a square root.
const NEWTON_RENORM_MAX_DEVIATION: f64 = 1e-8;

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
    let angle_sq = delta.norm_squared();
    let (s, c) = if angle_sq < EXP_SERIES_MAX_ANGLE_SQ {
        // sin(h) / (2h) and cos(h) in powers of h^2 = angle^2 / 4.
        let h2 = 0.25 * angle_sq;
        let sinc = horner(h2, &SINC_SERIES);
        let cos = horner(h2, &COS_SERIES);
        (0.5 * sinc, cos)
    } else {
        let angle = angle_sq.sqrt();
        let (sin, cos) = (0.5 * angle).sin_cos();
        (sin / angle, cos)
    };
    Vector4::new(c, s * delta[0], s * delta[1], s * delta[2])
}

/// Rotation vector of a unit quaternion, angle in [0, pi] (the shorter way round).
pub fn log(q: &Vector4<f64>) -> Vector3<f64> {
    // q and -q are the same rotation: take the one with w >= 0.
    let q = if q[0] < 0.0 { -q } else { *q };
    let v = Vector3::new(q[1], q[2], q[3]);
    let vn_sq = v.norm_squared();
    // angle = 2 atan(t), t = |v| / w, and log = v (2 / w) atan(t) / t.
    let tan_sq = vn_sq / (q[0] * q[0]);
    if tan_sq < LOG_SERIES_MAX_TAN_SQ {
        let atanc = horner(tan_sq, &ATANC_SERIES);
        return v * (2.0 * atanc / q[0]);
    }
    let vn = vn_sq.sqrt();
    v * (2.0 * vn.atan2(q[0]) / vn)
}

/// Squared angle below which [`right_jacobian_inverse`] uses its series
/// (angle 0.1 rad): the first neglected term, `angle^8 / 47_900_160`, is
/// below 1e-15 of the leading `1 / 12`.
const JR_INV_SERIES_MAX_ANGLE_SQ: f64 = 0.01;

/// Taylor coefficients of `1/a^2 - (1 + cos a) / (2 a sin a)` in powers of `a^2`.
const JR_INV_SERIES: [f64; 4] = [1.0 / 12.0, 1.0 / 720.0, 1.0 / 30_240.0, 1.0 / 1_209_600.0];

/// The inverse right Jacobian of SO(3) at the rotation vector `phi`:
/// `log(exp(phi) ⊗ exp(d)) = phi + Jr^-1(phi) d + O(d^2)`.
///
/// It is how an attitude error `q ⊟ r` moves when `q` is perturbed in its
/// own body frame (`q ⊞ d`): the exact derivative an optimiser needs where
/// the error enters a cost. `I + [phi]x / 2 + c [phi]x^2` with
/// `c = 1/a^2 - (1 + cos a) / (2 a sin a)`, `a = |phi|`; singular at a = pi,
/// where the shorter way round flips.
pub fn right_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let angle_sq = phi.norm_squared();
    let c = if angle_sq < JR_INV_SERIES_MAX_ANGLE_SQ {
        horner(angle_sq, &JR_INV_SERIES)
    } else {
        let angle = angle_sq.sqrt();
        let (sin, cos) = angle.sin_cos();
        1.0 / angle_sq - (1.0 + cos) / (2.0 * angle * sin)
    };
    let hat = phi.cross_matrix();
    Matrix3::identity() + hat * 0.5 + hat * hat * c
}

/// `q ⊞ delta = q ⊗ exp(delta)`, renormalised against rounding.
pub fn boxplus(q: &Vector4<f64>, delta: &Vector3<f64>) -> Vector4<f64> {
    renormalised(multiply(q, &exp(delta)))
}

/// `(q ⊞ delta, q ⊞ -delta)` with one `exp`: `exp(-delta)` is the
/// conjugate of `exp(delta)`.
pub fn boxplus_pair(q: &Vector4<f64>, delta: &Vector3<f64>) -> (Vector4<f64>, Vector4<f64>) {
    let e = exp(delta);
    (
        renormalised(multiply(q, &e)),
        renormalised(multiply(q, &conjugate(&e))),
    )
}

/// Scales a product of unit quaternions back to unit length.
fn renormalised(r: Vector4<f64>) -> Vector4<f64> {
    let n_sq = r.norm_squared();
    if (n_sq - 1.0).abs() < NEWTON_RENORM_MAX_DEVIATION {
        r * (1.5 - 0.5 * n_sq)
    } else {
        r / n_sq.sqrt()
    }
}

/// Norm under which a quaternion holds no attitude: one this short (a
/// measurement of zero, a step that diverged) is refused, not scaled up.
pub const MIN_NORM: f64 = 1e-6;

/// `q / |q|`: the one normalisation rule of this crate and its users;
/// `None` when `q` is not finite or shorter than [`MIN_NORM`].
pub fn normalized(q: &Vector4<f64>) -> Option<Vector4<f64>> {
    let n = q.norm();
    (n.is_finite() && n >= MIN_NORM).then(|| q.unscale(n))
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

//! The joint vehicle-platform model as `aukf` sees it.
//!
//! Storage: the vehicle's 13 numbers `[p, q, v, w]` (quad-model's
//! [`State`]), then the platform's position and velocity (constant-velocity
//! model: 19 numbers, an 18-dimensional tangent) or position, velocity and
//! acceleration (constant-acceleration model: 22 numbers, 21-dimensional
//! tangent). The tangent is the vehicle's 12-dimensional error state
//! followed by the platform block, which is a plain vector.

use aukf::{MeasurementModel, ProcessModel};
use nalgebra::{SMatrix, SVector, Vector3, Vector4};
use quad_model::{Input, Quadrotor, State, Tangent, quat};

/// Where the platform block starts in the stored state.
pub(crate) const PLATFORM: usize = 13;
/// Where the platform block starts in the tangent.
pub(crate) const PLATFORM_TANGENT: usize = 12;

/// The vehicle (quad-model dynamics driven by the command last applied)
/// and the platform (a kinematic model) in one filter.
#[derive(Debug, Clone)]
pub struct JointModel {
    /// The vehicle.
    pub quad: Quadrotor,
}

/// The vehicle part of a joint state.
pub(crate) fn vehicle<const X: usize>(x: &SVector<f64, X>) -> State {
    x.fixed_rows::<13>(0).into_owned()
}

/// Platform `(position, velocity, acceleration)`; zero acceleration for the
/// constant-velocity layout.
pub(crate) fn platform<const X: usize>(
    x: &SVector<f64, X>,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let p = x.fixed_rows::<3>(PLATFORM).into_owned();
    let v = x.fixed_rows::<3>(PLATFORM + 3).into_owned();
    let a = if X >= PLATFORM + 9 {
        x.fixed_rows::<3>(PLATFORM + 6).into_owned()
    } else {
        Vector3::zeros()
    };
    (p, v, a)
}

/// The platform's kinematics over `dt_s` from `(p, v, a)`.
pub(crate) fn platform_step(
    (p, v, a): (Vector3<f64>, Vector3<f64>, Vector3<f64>),
    dt_s: f64,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    (p + v * dt_s + a * (0.5 * dt_s * dt_s), v + a * dt_s, a)
}

fn propagate<const X: usize>(
    quad: &Quadrotor,
    x: &SVector<f64, X>,
    u: &Input,
    dt: f64,
) -> SVector<f64, X> {
    let mut y = *x;
    // A step that cannot be taken (non-finite data) propagates NaN, which
    // the filter reports as divergence and refuses.
    let v = quad
        .step(&vehicle(x), u, dt)
        .unwrap_or(State::repeat(f64::NAN));
    y.fixed_rows_mut::<13>(0).copy_from(&v);
    let (p, v, a) = platform_step(platform(x), dt);
    y.fixed_rows_mut::<3>(PLATFORM).copy_from(&p);
    y.fixed_rows_mut::<3>(PLATFORM + 3).copy_from(&v);
    if X >= PLATFORM + 9 {
        y.fixed_rows_mut::<3>(PLATFORM + 6).copy_from(&a);
    }
    y
}

fn boxplus<const X: usize, const D: usize>(
    x: &SVector<f64, X>,
    dx: &SVector<f64, D>,
) -> SVector<f64, X> {
    let mut y = *x;
    let dv: Tangent = dx.fixed_rows::<12>(0).into_owned();
    y.fixed_rows_mut::<13>(0)
        .copy_from(&quad_model::boxplus(&vehicle(x), &dv));
    for i in 0..X - PLATFORM {
        y[PLATFORM + i] += dx[PLATFORM_TANGENT + i];
    }
    y
}

fn boxminus<const X: usize, const D: usize>(
    a: &SVector<f64, X>,
    b: &SVector<f64, X>,
) -> SVector<f64, D> {
    let mut d = SVector::<f64, D>::zeros();
    d.fixed_rows_mut::<12>(0)
        .copy_from(&quad_model::boxminus(&vehicle(a), &vehicle(b)));
    for i in 0..X - PLATFORM {
        d[PLATFORM_TANGENT + i] = a[PLATFORM + i] - b[PLATFORM + i];
    }
    d
}

fn jacobian<const X: usize, const D: usize>(
    quad: &Quadrotor,
    x: &SVector<f64, X>,
    u: &Input,
    dt: f64,
) -> Option<SMatrix<f64, D, D>> {
    let j = quad.step_tangent_jacobians(&vehicle(x), u, dt).ok()?;
    let mut f = SMatrix::<f64, D, D>::identity();
    f.fixed_view_mut::<12, 12>(0, 0).copy_from(&j.a);
    // Kinematic chain p <- v <- a.
    let blocks = (D - PLATFORM_TANGENT) / 3;
    for i in 0..3 {
        let o = PLATFORM_TANGENT + i;
        if blocks >= 2 {
            f[(o, o + 3)] = dt;
        }
        if blocks >= 3 {
            f[(o, o + 6)] = 0.5 * dt * dt;
            f[(o + 3, o + 6)] = dt;
        }
    }
    Some(f)
}

macro_rules! joint_process {
    ($x:literal, $d:literal) => {
        impl ProcessModel<$x, $d, 4> for JointModel {
            fn propagate(&self, x: &SVector<f64, $x>, u: &Input, dt_s: f64) -> SVector<f64, $x> {
                propagate(&self.quad, x, u, dt_s)
            }
            fn boxplus(&self, x: &SVector<f64, $x>, dx: &SVector<f64, $d>) -> SVector<f64, $x> {
                boxplus(x, dx)
            }
            fn boxminus(&self, a: &SVector<f64, $x>, b: &SVector<f64, $x>) -> SVector<f64, $d> {
                boxminus(a, b)
            }
            fn jacobian(
                &self,
                x: &SVector<f64, $x>,
                u: &Input,
                dt_s: f64,
            ) -> Option<SMatrix<f64, $d, $d>> {
                jacobian(&self.quad, x, u, dt_s)
            }
        }
    };
}
joint_process!(19, 18);
joint_process!(22, 21);

/// The vehicle's position (ENU, m), e.g. from motion capture or RTK GNSS.
#[derive(Debug, Clone, Copy, Default)]
pub struct VehiclePosition;

/// The vehicle's attitude (Hamilton quaternion, FLU body to ENU), with a
/// 3-dimensional rotation-vector residual.
#[derive(Debug, Clone, Copy, Default)]
pub struct VehicleAttitude;

/// The platform's position (ENU, m): the pad centre's surface point.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlatformPosition;

/// `d z / d dx`: identity on three tangent components starting at `col`.
fn selector<const D: usize>(col: usize) -> SMatrix<f64, 3, D> {
    let mut h = SMatrix::<f64, 3, D>::zeros();
    h.fixed_view_mut::<3, 3>(0, col).fill_with_identity();
    h
}

macro_rules! joint_sensors {
    ($x:literal, $d:literal) => {
        impl MeasurementModel<$x, $d, 3, 3> for VehiclePosition {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 3> {
                x.fixed_rows::<3>(quad_model::POS).into_owned()
            }
            fn jacobian(&self, _x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                Some(selector(0))
            }
        }
        impl MeasurementModel<$x, $d, 4, 3> for VehicleAttitude {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 4> {
                x.fixed_rows::<4>(quad_model::QUAT).into_owned()
            }
            fn residual(&self, z: &SVector<f64, 4>, z_ref: &SVector<f64, 4>) -> SVector<f64, 3> {
                quat::boxminus(z, z_ref)
            }
            fn boxplus(&self, z: &SVector<f64, 4>, dz: &SVector<f64, 3>) -> SVector<f64, 4> {
                quat::boxplus(z, dz)
            }
            // Body-frame errors on both sides: (q ⊞ d) ⊟ q = d.
            fn jacobian(&self, _x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                Some(selector(3))
            }
        }
        impl MeasurementModel<$x, $d, 3, 3> for PlatformPosition {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 3> {
                x.fixed_rows::<3>(PLATFORM).into_owned()
            }
            fn jacobian(&self, _x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                Some(selector(PLATFORM_TANGENT))
            }
        }
    };
}
joint_sensors!(19, 18);
joint_sensors!(22, 21);

/// Normalises a measured quaternion, refusing one with no attitude in it.
pub(crate) fn unit_quaternion(q: &Vector4<f64>) -> Option<Vector4<f64>> {
    let n = q.norm();
    (n.is_finite() && n > 0.5).then(|| q / n)
}

//! The joint vehicle-platform model as `aukf` sees it.
//!
//! Storage: the vehicle's 13 numbers `[p, q, v, w]` (quad-model's
//! [`State`]); optionally the unmodelled accelerations acting on the
//! vehicle, each a random walk: linear `d` (ENU, m/s^2: wind, drag, a
//! tether) and angular `alpha` (body FLU, rad/s^2: a rotor losing thrust,
//! an off-centre payload), 6 numbers; then the platform's position and
//! velocity (constant-velocity model) or position, velocity and
//! acceleration (constant-acceleration model). The tangent is the
//! vehicle's 12-dimensional error state followed by the rest, which is a
//! plain vector. Sizes: 19 / 18 (the paper's), 22 / 21 (constant
//! acceleration), 25 / 24 (with the disturbances), 28 / 27 (both).

use aukf::{MeasurementModel, ProcessModel};
use nalgebra::{SMatrix, SVector, Vector3};
use quad_model::{Disturbance, Input, POS, Quadrotor, State, Tangent, VEL, quat};

/// Where the blocks after the vehicle sit, in storage and in the tangent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointLayout {
    /// Whether the state carries the unmodelled accelerations `d` and `alpha`.
    pub disturbance: bool,
}

impl JointLayout {
    /// Storage offset of `d` (valid when present); `alpha` follows it.
    pub(crate) const DISTURBANCE: usize = 13;
    /// Tangent offset of `d`; `alpha` follows it.
    pub(crate) const DISTURBANCE_TANGENT: usize = 12;

    /// Storage offset of the platform block.
    pub(crate) fn platform(&self) -> usize {
        13 + 6 * self.disturbance as usize
    }

    /// Tangent offset of the platform block.
    pub(crate) fn platform_tangent(&self) -> usize {
        12 + 6 * self.disturbance as usize
    }
}

/// The vehicle (quad-model dynamics driven by the wrench its rotors
/// produce, plus the estimated unmodelled acceleration) and the platform
/// (a kinematic model) in one filter.
#[derive(Debug, Clone)]
pub struct JointModel {
    /// The vehicle.
    pub quad: Quadrotor,
    /// Which blocks the state holds.
    pub layout: JointLayout,
    /// Read the angular disturbance as one rotor's lost thrust, and take
    /// that thrust off the collective
    /// ([`crate::estimator::EstimatorConfig::rotor_loss_thrust`]).
    pub rotor_loss: bool,
}

/// The pad as a surface that stops the vehicle: a predicted estimate whose
/// skids are at or below the pad, within a radius of its centre, sinks no
/// faster than the pad (an inelastic contact). Without it the prediction
/// sinks on through the pad under the thrust the vehicle lands with, and
/// after contact the estimated sink rate runs away from a vehicle that is
/// standing still. It acts on the estimate's mean
/// ([`aukf::Filter::project`]), after each prediction: on the sigma points
/// it would bias the mean upwards whenever the vehicle is within its
/// uncertainty of the pad, and the vehicle would trail its descent.
/// Positions are left to the measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadSupport {
    /// Horizontal distance from the platform's centre within which the
    /// pad holds the vehicle, m (0: never).
    pub radius_m: f64,
    /// Height of the vehicle's centre of mass above its skids, m.
    pub gear_height_m: f64,
}

impl PadSupport {
    /// No pad.
    pub const NONE: Self = Self {
        radius_m: 0.0,
        gear_height_m: 0.0,
    };

    /// Gives a vehicle at `(p, v)` that is at or below the pad at `(pad_p,
    /// pad_v)` the pad's vertical velocity if it was sinking faster.
    /// (`v` is the velocity of the state `p` belongs to.)
    /// [`Self::hold`] on the vehicle of a joint state.
    pub(crate) fn hold_joint<const X: usize>(&self, x: &mut SVector<f64, X>, layout: &JointLayout) {
        let (pad_p, pad_v, _) = platform(x, layout);
        let p = x.fixed_rows::<3>(POS).into_owned();
        let mut v = x.fixed_rows::<3>(VEL).into_owned();
        self.hold(&p, &mut v, &pad_p, &pad_v);
        x.fixed_rows_mut::<3>(VEL).copy_from(&v);
    }

    pub(crate) fn hold(
        &self,
        p: &Vector3<f64>,
        v: &mut Vector3<f64>,
        pad_p: &Vector3<f64>,
        pad_v: &Vector3<f64>,
    ) {
        let surface = pad_p[2] + self.gear_height_m;
        if p[2] <= surface && (p - pad_p).xy().norm() < self.radius_m {
            v[2] = v[2].max(pad_v[2]);
        }
    }
}

impl JointModel {
    /// The paper's layout: vehicle and platform, no disturbance.
    pub fn paper(quad: Quadrotor) -> Self {
        Self {
            quad,
            layout: JointLayout { disturbance: false },
            rotor_loss: false,
        }
    }
}

/// The vehicle part of a joint state.
pub(crate) fn vehicle<const X: usize>(x: &SVector<f64, X>) -> State {
    x.fixed_rows::<13>(0).into_owned()
}

/// The unmodelled acceleration, m/s^2 (zero when the layout has none).
pub(crate) fn disturbance<const X: usize>(
    x: &SVector<f64, X>,
    layout: &JointLayout,
) -> Vector3<f64> {
    if layout.disturbance {
        x.fixed_rows::<3>(JointLayout::DISTURBANCE).into_owned()
    } else {
        Vector3::zeros()
    }
}

/// The unmodelled angular acceleration, body FLU, rad/s^2 (zero when the
/// layout has none).
pub(crate) fn angular_disturbance<const X: usize>(
    x: &SVector<f64, X>,
    layout: &JointLayout,
) -> Vector3<f64> {
    if layout.disturbance {
        x.fixed_rows::<3>(JointLayout::DISTURBANCE + 3).into_owned()
    } else {
        Vector3::zeros()
    }
}

/// Platform `(position, velocity, acceleration)`; zero acceleration for the
/// constant-velocity layout.
pub(crate) fn platform<const X: usize>(
    x: &SVector<f64, X>,
    layout: &JointLayout,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let o = layout.platform();
    let p = x.fixed_rows::<3>(o).into_owned();
    let v = x.fixed_rows::<3>(o + 3).into_owned();
    let a = if X >= o + 9 {
        x.fixed_rows::<3>(o + 6).into_owned()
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
    m: &JointModel,
    x: &SVector<f64, X>,
    u: &Input,
    dt: f64,
) -> SVector<f64, X> {
    let mut y = *x;
    let push = Disturbance {
        force_n: disturbance(x, &m.layout) * m.quad.params().mass_kg,
        wind_mps: Vector3::zeros(),
    };
    let u = m
        .quad
        .with_angular_disturbance(u, &angular_disturbance(x, &m.layout), m.rotor_loss);
    // A step that cannot be taken (non-finite data) propagates NaN, which
    // the filter reports as divergence and refuses.
    let v = m
        .quad
        .step_disturbed(&vehicle(x), &u, &push, dt)
        .unwrap_or(State::repeat(f64::NAN));
    y.fixed_rows_mut::<13>(0).copy_from(&v);
    let o = m.layout.platform();
    let (p, v, a) = platform_step(platform(x, &m.layout), dt);
    y.fixed_rows_mut::<3>(o).copy_from(&p);
    y.fixed_rows_mut::<3>(o + 3).copy_from(&v);
    if X >= o + 9 {
        y.fixed_rows_mut::<3>(o + 6).copy_from(&a);
    }
    y
}

fn boxplus<const X: usize, const D: usize>(
    x: &SVector<f64, X>,
    dx: &SVector<f64, D>,
) -> SVector<f64, X> {
    let dv: Tangent = dx.fixed_rows::<12>(0).into_owned();
    with_vehicle(x, dx, 1.0, &quad_model::boxplus(&vehicle(x), &dv))
}

fn boxplus_pair<const X: usize, const D: usize>(
    x: &SVector<f64, X>,
    dx: &SVector<f64, D>,
) -> (SVector<f64, X>, SVector<f64, X>) {
    let dv: Tangent = dx.fixed_rows::<12>(0).into_owned();
    let (plus, minus) = quad_model::boxplus_pair(&vehicle(x), &dv);
    (
        with_vehicle(x, dx, 1.0, &plus),
        with_vehicle(x, dx, -1.0, &minus),
    )
}

/// `x` with vehicle `v` and `sign dx` added to everything after the
/// vehicle: plain vectors, one storage slot per tangent slot.
fn with_vehicle<const X: usize, const D: usize>(
    x: &SVector<f64, X>,
    dx: &SVector<f64, D>,
    sign: f64,
    v: &State,
) -> SVector<f64, X> {
    let mut y = *x;
    y.fixed_rows_mut::<13>(0).copy_from(v);
    for i in 0..X - 13 {
        y[13 + i] += sign * dx[12 + i];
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
    for i in 0..X - 13 {
        d[12 + i] = a[13 + i] - b[13 + i];
    }
    d
}

fn jacobian<const X: usize, const D: usize>(
    m: &JointModel,
    x: &SVector<f64, X>,
    u: &Input,
    dt: f64,
) -> Option<SMatrix<f64, D, D>> {
    // A constant force enters the rigid body additively, so the vehicle's
    // Jacobian does not depend on it; a constant torque is part of the input.
    let alpha = angular_disturbance(x, &m.layout);
    let u = m.quad.with_angular_disturbance(u, &alpha, m.rotor_loss);
    let j = m.quad.step_tangent_jacobians(&vehicle(x), &u, dt).ok()?;
    let mut f = SMatrix::<f64, D, D>::identity();
    f.fixed_view_mut::<12, 12>(0, 0).copy_from(&j.a);
    if m.layout.disturbance {
        // Position and velocity feel d as they feel a constant acceleration;
        // alpha is the torque J alpha added to the input (and, read as a
        // rotor's loss, the thrust it takes off).
        let c = JointLayout::DISTURBANCE_TANGENT;
        for i in 0..3 {
            f[(i, c + i)] = 0.5 * dt * dt;
            f[(6 + i, c + i)] = dt;
        }
        let mut by_alpha = j.b.fixed_columns::<3>(1) * m.quad.params().inertia_kgm2;
        if m.rotor_loss {
            let grad = m.quad.rotor_loss(&alpha).gradient;
            by_alpha -= j.b.column(0) * grad.transpose();
        }
        f.fixed_view_mut::<12, 3>(0, c + 3).copy_from(&by_alpha);
    }
    // Kinematic chain p <- v <- a.
    let o = m.layout.platform_tangent();
    let blocks = (D - o) / 3;
    for i in 0..3 {
        let r = o + i;
        f[(r, r + 3)] = dt;
        if blocks >= 3 {
            f[(r, r + 6)] = 0.5 * dt * dt;
            f[(r + 3, r + 6)] = dt;
        }
    }
    Some(f)
}

macro_rules! joint_process {
    ($x:literal, $d:literal) => {
        impl ProcessModel<$x, $d, 4> for JointModel {
            fn propagate(&self, x: &SVector<f64, $x>, u: &Input, dt_s: f64) -> SVector<f64, $x> {
                propagate(self, x, u, dt_s)
            }
            fn boxplus(&self, x: &SVector<f64, $x>, dx: &SVector<f64, $d>) -> SVector<f64, $x> {
                boxplus(x, dx)
            }
            fn boxplus_pair(
                &self,
                x: &SVector<f64, $x>,
                dx: &SVector<f64, $d>,
            ) -> (SVector<f64, $x>, SVector<f64, $x>) {
                boxplus_pair(x, dx)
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
                jacobian(self, x, u, dt_s)
            }
        }
    };
}
joint_process!(19, 18);
joint_process!(22, 21);
joint_process!(25, 24);
joint_process!(28, 27);

/// The vehicle's position (ENU, m), e.g. from motion capture or RTK GNSS.
#[derive(Debug, Clone, Copy, Default)]
pub struct VehiclePosition;

/// The vehicle's attitude (Hamilton quaternion, FLU body to ENU), with a
/// 3-dimensional rotation-vector residual.
#[derive(Debug, Clone, Copy, Default)]
pub struct VehicleAttitude;

/// The platform's position (ENU, m): the pad centre's surface point.
#[derive(Debug, Clone, Copy)]
pub struct PlatformPosition {
    /// Where the platform block sits in the state.
    pub layout: JointLayout,
}

/// The platform's velocity (ENU, m/s): its own odometry, GNSS velocity or
/// inertial navigation, sent over the link.
#[derive(Debug, Clone, Copy)]
pub struct PlatformVelocity {
    /// Where the platform block sits in the state.
    pub layout: JointLayout,
}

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
                x.fixed_rows::<3>(self.layout.platform()).into_owned()
            }
            fn jacobian(&self, _x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                Some(selector(self.layout.platform_tangent()))
            }
        }
        // The velocity follows the position in storage and tangent alike.
        impl MeasurementModel<$x, $d, 3, 3> for PlatformVelocity {
            fn measure(&self, x: &SVector<f64, $x>) -> SVector<f64, 3> {
                x.fixed_rows::<3>(self.layout.platform() + 3).into_owned()
            }
            fn jacobian(&self, _x: &SVector<f64, $x>) -> Option<SMatrix<f64, 3, $d>> {
                Some(selector(self.layout.platform_tangent() + 3))
            }
        }
    };
}
joint_sensors!(19, 18);
joint_sensors!(22, 21);
joint_sensors!(25, 24);
joint_sensors!(28, 27);

#[cfg(test)]
mod tests {
    use super::*;

    /// Below the pad and over it, the vehicle sinks no faster than the
    /// pad, where it is; beside it, or above it, nothing changes.
    #[test]
    fn the_pad_stops_a_vehicle_only_over_it() {
        let s = PadSupport {
            radius_m: 0.25,
            gear_height_m: 0.1,
        };
        let pad_p = Vector3::new(1.0, 2.0, 0.5);
        let pad_v = Vector3::new(0.3, 0.0, 0.05);
        let run = |s: &PadSupport, p: Vector3<f64>, v: Vector3<f64>| {
            let mut v = v;
            s.hold(&p, &mut v, &pad_p, &pad_v);
            v
        };
        let sinking = Vector3::new(0.3, 0.0, -0.4);
        let below = Vector3::new(1.1, 2.0, 0.55);
        assert_eq!(run(&s, below, sinking), Vector3::new(0.3, 0.0, 0.05));
        // Rising off the pad faster than it rises: kept.
        let rising = Vector3::new(0.0, 0.0, 0.4);
        assert_eq!(run(&s, below, rising), rising);
        // Beside the pad, above it, or without a pad: free.
        for p in [Vector3::new(1.3, 2.0, 0.55), Vector3::new(1.1, 2.0, 0.65)] {
            assert_eq!(run(&s, p, sinking), sinking);
        }
        assert_eq!(run(&PadSupport::NONE, below, sinking), sinking);
    }
}

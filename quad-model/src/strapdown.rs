//! Strapdown inertial navigation: the vehicle's motion from what an IMU
//! measures, with no model of what moves it.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{Matrix3, Vector3};

use crate::params::in_range;
use crate::{ModelError, POS, QUAT, RATE, State, VEL, quat};

/// Largest body rate an IMU sample may show on an axis, rad/s: 2000 deg/s,
/// the widest range of the gyros flight controllers carry.
pub const MAX_IMU_RATE_RADPS: f64 = 35.0;

/// Largest specific force an IMU sample may show on an axis, m/s^2: 32 g,
/// the widest accelerometer range flight controllers carry.
pub const MAX_IMU_SPECIFIC_FORCE_MPS2: f64 = 32.0 * 9.81;

/// What an IMU measured over an interval: the integrals of body rate and
/// specific force (the acceleration less gravity's), body FLU. This is
/// PX4's `vehicle_imu` (`delta_angle`, `delta_velocity`, `delta_angle_dt`),
/// whatever the sensor's own rate: samples add up ([`Self::accumulate`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ImuSample {
    /// Length of the interval, s.
    pub interval_s: f64,
    /// Integral of the body rate over it, body FLU, rad.
    pub delta_angle_rad: Vector3<f64>,
    /// Integral of the specific force over it, body FLU, m/s.
    pub delta_velocity_mps: Vector3<f64>,
}

impl ImuSample {
    /// A constant body rate (rad/s) and specific force (m/s^2) held over
    /// `interval_s`.
    pub fn constant(
        rate_radps: &Vector3<f64>,
        specific_force_mps2: &Vector3<f64>,
        interval_s: f64,
    ) -> Self {
        Self {
            interval_s,
            delta_angle_rad: rate_radps * interval_s,
            delta_velocity_mps: specific_force_mps2 * interval_s,
        }
    }

    /// The mean body rate over the interval, rad/s.
    pub fn rate_radps(&self) -> Vector3<f64> {
        self.delta_angle_rad / self.interval_s
    }

    /// The mean specific force over the interval, m/s^2.
    pub fn specific_force_mps2(&self) -> Vector3<f64> {
        self.delta_velocity_mps / self.interval_s
    }

    /// Adds the next interval's integrals (no coning or sculling
    /// correction: intervals short against the motion's time scale).
    pub fn accumulate(&mut self, next: &ImuSample) {
        self.interval_s += next.interval_s;
        self.delta_angle_rad += next.delta_angle_rad;
        self.delta_velocity_mps += next.delta_velocity_mps;
    }

    /// Checks that the sample is finite, its interval positive, and its mean
    /// rate and specific force on every axis within what an IMU measures
    /// ([`MAX_IMU_RATE_RADPS`], [`MAX_IMU_SPECIFIC_FORCE_MPS2`]).
    pub fn validate(&self) -> Result<(), ModelError> {
        let finite = |name, v: &Vector3<f64>| match v.iter().find(|x| !x.is_finite()) {
            Some(&value) => Err(ModelError::NonFinite { name, value }),
            None => Ok(()),
        };
        finite("IMU delta angle (rad)", &self.delta_angle_rad)?;
        finite("IMU delta velocity (m/s)", &self.delta_velocity_mps)?;
        if !(self.interval_s.is_finite() && self.interval_s > 0.0) {
            return Err(ModelError::InvalidTimeStep(self.interval_s));
        }
        in_range(
            "IMU mean body rate (rad/s)",
            self.rate_radps().amax(),
            0.0,
            MAX_IMU_RATE_RADPS,
        )?;
        in_range(
            "IMU mean specific force (m/s^2)",
            self.specific_force_mps2().amax(),
            0.0,
            MAX_IMU_SPECIFIC_FORCE_MPS2,
        )
    }
}

/// The integrals of the body's rotation over a step at constant rate `w`:
/// `int_0^dt exp(t [w]x) dt` and its integral, for the velocity and the
/// position of a constant body-frame specific force.
fn rotation_integrals(rate_radps: &Vector3<f64>, dt_s: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let theta_sq = rate_radps.norm_squared() * dt_s * dt_s;
    // (1 - cos t) / t^2, (t - sin t) / t^3, (t^2 / 2 - 1 + cos t) / t^4.
    let (c1, c2, c3) = if theta_sq < ROTATION_SERIES_MAX_ANGLE_SQ {
        let t2 = theta_sq;
        (
            1.0 / 2.0 - t2 / 24.0 + t2 * t2 / 720.0 - t2 * t2 * t2 / 40320.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362880.0,
            1.0 / 24.0 - t2 / 720.0 + t2 * t2 / 40320.0 - t2 * t2 * t2 / 3628800.0,
        )
    } else {
        let t = theta_sq.sqrt();
        let (s, c) = t.sin_cos();
        (
            (1.0 - c) / theta_sq,
            (t - s) / (theta_sq * t),
            (0.5 * theta_sq - 1.0 + c) / (theta_sq * theta_sq),
        )
    };
    let w = skew(&(rate_radps * dt_s));
    let w2 = w * w;
    let velocity = (Matrix3::identity() + w * c1 + w2 * c2) * dt_s;
    let position = (Matrix3::identity() * 0.5 + w * c2 + w2 * c3) * (dt_s * dt_s);
    (velocity, position)
}

/// `theta^2` below which [`rotation_integrals`] uses the series (angle 0.1
/// rad): the first neglected terms are below `1e-8 / 10!`.
const ROTATION_SERIES_MAX_ANGLE_SQ: f64 = 0.01;

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

/// One strapdown step of `dt_s`: position, attitude and velocity (ENU /
/// FLU) moved by a body rate (rad/s) and a body-frame specific force
/// (m/s^2) held constant over the step, under gravity `gravity_mps2` along
/// -z. Exact for constant rate and specific force: the attitude turns by
/// `exp(w dt)`, and the specific force is integrated along that rotation in
/// closed form. The body rate of the result is `rate_radps`.
pub fn strapdown_step(
    s: &State,
    rate_radps: &Vector3<f64>,
    specific_force_mps2: &Vector3<f64>,
    gravity_mps2: f64,
    dt_s: f64,
) -> State {
    let q = s.fixed_rows::<4>(QUAT).into_owned();
    let r = quat::rotation_matrix(&q);
    let (gamma_v, gamma_p) = rotation_integrals(rate_radps, dt_s);
    let g = Vector3::z() * gravity_mps2;
    let v = s.fixed_rows::<3>(VEL).into_owned();
    let mut out = *s;
    out.fixed_rows_mut::<3>(POS).copy_from(
        &(s.fixed_rows::<3>(POS) + v * dt_s + r * gamma_p * specific_force_mps2
            - g * (0.5 * dt_s * dt_s)),
    );
    out.fixed_rows_mut::<4>(QUAT)
        .copy_from(&quat::boxplus(&q, &(rate_radps * dt_s)));
    out.fixed_rows_mut::<3>(VEL)
        .copy_from(&(v + r * gamma_v * specific_force_mps2 - g * dt_s));
    out.fixed_rows_mut::<3>(RATE).copy_from(rate_radps);
    out
}

/// The specific force at the centre of mass from one measured at
/// `lever_arm_m` (body FLU, from the centre of mass to the IMU), at body
/// rate `rate_radps` and angular acceleration `angular_acceleration_radps2`:
/// an IMU off the centre feels the centripetal and tangential
/// accelerations of its own circle.
pub fn specific_force_at_centre(
    measured_mps2: &Vector3<f64>,
    lever_arm_m: &Vector3<f64>,
    rate_radps: &Vector3<f64>,
    angular_acceleration_radps2: &Vector3<f64>,
) -> Vector3<f64> {
    measured_mps2
        - angular_acceleration_radps2.cross(lever_arm_m)
        - rate_radps.cross(&rate_radps.cross(lever_arm_m))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector4;

    /// The kinematics a strapdown step integrates, for RK4.
    fn derivative(s: &State, w: &Vector3<f64>, f: &Vector3<f64>, g: f64) -> State {
        let q: Vector4<f64> = s.fixed_rows::<4>(QUAT).into_owned();
        let mut d = State::zeros();
        d.fixed_rows_mut::<3>(POS)
            .copy_from(&s.fixed_rows::<3>(VEL));
        d.fixed_rows_mut::<4>(QUAT)
            .copy_from(&(quat::xi(&q) * w * 0.5));
        d.fixed_rows_mut::<3>(VEL)
            .copy_from(&(quat::rotation_matrix(&q) * f - Vector3::z() * g));
        d
    }

    fn rk4(s: &State, w: &Vector3<f64>, f: &Vector3<f64>, g: f64, dt: f64, n: usize) -> State {
        let h = dt / n as f64;
        let mut x = *s;
        for _ in 0..n {
            let k1 = derivative(&x, w, f, g);
            let k2 = derivative(&(x + k1 * (0.5 * h)), w, f, g);
            let k3 = derivative(&(x + k2 * (0.5 * h)), w, f, g);
            let k4 = derivative(&(x + k3 * h), w, f, g);
            x += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        }
        x
    }

    /// Against fine RK4 of the kinematics, for rates on both sides of the
    /// series' switch and a long step: the same state to 1e-9.
    #[test]
    fn a_step_is_exact_for_constant_rate_and_specific_force() {
        let mut s = State::zeros();
        s.fixed_rows_mut::<3>(POS)
            .copy_from(&Vector3::new(1.0, -2.0, 3.0));
        s.fixed_rows_mut::<4>(QUAT)
            .copy_from(&quat::from_euler(0.3, -0.2, 1.1));
        s.fixed_rows_mut::<3>(VEL)
            .copy_from(&Vector3::new(0.5, 0.1, -0.4));
        let f = Vector3::new(0.7, -1.2, 10.3);
        for (w, dt) in [
            (Vector3::new(0.0, 0.0, 0.0), 0.5),
            (Vector3::new(0.01, -0.02, 0.005), 0.5),
            (Vector3::new(0.3, -0.1, 0.05), 0.3),
            (Vector3::new(2.0, 1.0, -3.0), 0.2),
        ] {
            let exact = strapdown_step(&s, &w, &f, 9.81, dt);
            let reference = rk4(&s, &w, &f, 9.81, dt, 20_000);
            let e = exact.fixed_rows::<10>(0) - reference.fixed_rows::<10>(0);
            assert!(e.amax() < 1e-9, "w {w:?}: {e:?}");
            assert_eq!(exact.fixed_rows::<3>(RATE).into_owned(), w);
        }
    }

    /// Seen from a point on a spinning body, the centre of mass's specific
    /// force plus the point's own circle.
    #[test]
    fn a_lever_arm_adds_its_circle() {
        let (w, r) = (Vector3::new(0.0, 0.0, 2.0), Vector3::new(0.1, 0.0, 0.0));
        let at_imu = Vector3::new(-0.4, 0.0, 9.81);
        let centre = specific_force_at_centre(&at_imu, &r, &w, &Vector3::zeros());
        assert!((centre - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-12);
        let tangential = Vector3::new(0.0, 0.0, 3.0);
        let spun = specific_force_at_centre(
            &Vector3::new(0.0, 0.3, 0.0),
            &r,
            &Vector3::zeros(),
            &tangential,
        );
        assert!(spun.norm() < 1e-12);
    }

    #[test]
    fn a_sample_out_of_range_is_refused() {
        let ok = ImuSample::constant(
            &Vector3::new(1.0, 0.0, 0.0),
            &Vector3::new(0.0, 0.0, 9.8),
            0.01,
        );
        assert_eq!(ok.validate(), Ok(()));
        let mut nan = ok;
        nan.delta_angle_rad[1] = f64::NAN;
        assert!(matches!(nan.validate(), Err(ModelError::NonFinite { .. })));
        let mut spin = ok;
        spin.delta_angle_rad[2] = 1.0;
        assert!(matches!(
            spin.validate(),
            Err(ModelError::OutOfRange { .. })
        ));
        let mut none = ok;
        none.interval_s = 0.0;
        assert_eq!(none.validate(), Err(ModelError::InvalidTimeStep(0.0)));
        let mut sum = ok;
        sum.accumulate(&ok);
        assert!((sum.rate_radps() - ok.rate_radps()).norm() < 1e-15);
        assert_eq!(sum.interval_s, 0.02);
    }
}

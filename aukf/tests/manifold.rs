//! A state on a manifold: attitude quaternion (4 numbers, 3-dimensional
//! error) plus gyro bias, corrected by quaternion measurements (4 numbers,
//! 3-dimensional residual) that arrive at a tenth of the gyro rate.

use aukf::{
    Adaptation, Filter, FilterConfig, Gate, MeasurementModel, Method, ProcessModel, Sensor,
    SigmaParams,
};
use nalgebra::{SMatrix, SVector, Vector3, Vector4};

type X = SVector<f64, 7>;

fn mul(a: &Vector4<f64>, b: &Vector4<f64>) -> Vector4<f64> {
    Vector4::new(
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    )
}

fn exp(v: &Vector3<f64>) -> Vector4<f64> {
    let a = v.norm();
    if a < 1e-12 {
        return Vector4::new(1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2]).normalize();
    }
    let s = (0.5 * a).sin() / a;
    Vector4::new((0.5 * a).cos(), s * v[0], s * v[1], s * v[2])
}

fn log(q: &Vector4<f64>) -> Vector3<f64> {
    let q = if q[0] < 0.0 { -q } else { *q };
    let v = Vector3::new(q[1], q[2], q[3]);
    let n = v.norm();
    if n < 1e-12 {
        v * 2.0
    } else {
        v * (2.0 * n.atan2(q[0]) / n)
    }
}

fn conj(q: &Vector4<f64>) -> Vector4<f64> {
    Vector4::new(q[0], -q[1], -q[2], -q[3])
}

fn quat(x: &X) -> Vector4<f64> {
    x.fixed_rows::<4>(0).into_owned()
}

/// Gyro integration: the input is the measured rate, the state holds its bias.
struct Attitude;

impl ProcessModel<7, 6, 3> for Attitude {
    fn propagate(&self, x: &X, gyro: &Vector3<f64>, dt: f64) -> X {
        let bias = x.fixed_rows::<3>(4).into_owned();
        let mut y = *x;
        y.fixed_rows_mut::<4>(0)
            .copy_from(&mul(&quat(x), &exp(&((gyro - bias) * dt))).normalize());
        y
    }
    fn boxplus(&self, x: &X, dx: &SVector<f64, 6>) -> X {
        let mut y = *x;
        let dth = dx.fixed_rows::<3>(0).into_owned();
        y.fixed_rows_mut::<4>(0)
            .copy_from(&mul(&quat(x), &exp(&dth)).normalize());
        y.fixed_rows_mut::<3>(4)
            .copy_from(&(x.fixed_rows::<3>(4) + dx.fixed_rows::<3>(3)));
        y
    }
    fn boxminus(&self, a: &X, b: &X) -> SVector<f64, 6> {
        let mut d = SVector::<f64, 6>::zeros();
        d.fixed_rows_mut::<3>(0)
            .copy_from(&log(&mul(&conj(&quat(b)), &quat(a))));
        d.fixed_rows_mut::<3>(3)
            .copy_from(&(a.fixed_rows::<3>(4) - b.fixed_rows::<3>(4)));
        d
    }
}

struct QuaternionSensor;

impl MeasurementModel<7, 6, 4, 3> for QuaternionSensor {
    fn measure(&self, x: &X) -> Vector4<f64> {
        quat(x)
    }
    fn residual(&self, z: &Vector4<f64>, z_ref: &Vector4<f64>) -> Vector3<f64> {
        log(&mul(&conj(z_ref), z))
    }
    fn boxplus(&self, z: &Vector4<f64>, dz: &Vector3<f64>) -> Vector4<f64> {
        mul(z, &exp(dz)).normalize()
    }
}

#[test]
fn quaternion_state_estimates_attitude_and_gyro_bias() {
    let bias_true = Vector3::new(0.02, -0.015, 0.01);
    let mut q_true = exp(&Vector3::new(0.3, -0.2, 1.0));
    let mut x0 = X::zeros();
    x0.fixed_rows_mut::<4>(0).copy_from(&q_true);
    let mut p0 = SMatrix::<f64, 6, 6>::identity() * 1e-2;
    p0.fixed_view_mut::<3, 3>(3, 3).fill_with_identity();
    let q = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([
        1e-6, 1e-6, 1e-6, 1e-10, 1e-10, 1e-10,
    ]));
    let config = FilterConfig {
        method: Method::Unscented(SigmaParams::default()),
        adaptation: Adaptation::None,
        process_noise: q,
    };
    let mut filter = Filter::new(Attitude, config, x0, p0 * 1e-2).unwrap();
    let mut sensor = Sensor::new(
        QuaternionSensor,
        SMatrix::identity() * 0.01f64.powi(2),
        Gate::ChiSquare(0.9999),
    )
    .unwrap();
    let dt = 0.01;
    let mut worst_norm_error: f64 = 0.0;
    // Uniform noise in [-1, 1) from a 64-bit LCG: white and reproducible.
    let mut seed: u64 = 12345;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    for k in 0..4000 {
        let t = k as f64 * dt;
        let w = Vector3::new(0.5 * (0.3 * t).sin(), 0.4 * (0.2 * t).cos(), 0.8);
        q_true = mul(&q_true, &exp(&(w * dt))).normalize();
        filter.predict(&(w + bias_true), dt).unwrap();
        if k % 10 == 0 {
            // Attitude noise of 0.01 rad rms per axis (uniform, sqrt 3 x 0.01
            // wide), and the quaternion's sign flipped on every other sample:
            // the same attitude.
            let noise = Vector3::new(uniform(), uniform(), uniform()) * (0.01 * 3f64.sqrt());
            let z = mul(&q_true, &exp(&noise)) * if k % 20 == 0 { -1.0 } else { 1.0 };
            assert!(!filter.update(&mut sensor, &z).unwrap().rejected);
        }
        worst_norm_error = worst_norm_error.max((quat(filter.state()).norm() - 1.0).abs());
    }
    let att_err = log(&mul(&conj(&q_true), &quat(filter.state()))).norm();
    let bias_err = (filter.state().fixed_rows::<3>(4) - bias_true).norm();
    // Consistent: the errors sit inside three standard deviations of the
    // filter's own covariance (the trace bounds the error's expected square).
    let p = filter.covariance();
    let att_sigma = (p[(0, 0)] + p[(1, 1)] + p[(2, 2)]).sqrt();
    let bias_sigma = (p[(3, 3)] + p[(4, 4)] + p[(5, 5)]).sqrt();
    assert!(
        att_err < 3.0 * att_sigma && att_err < 0.02,
        "attitude error {att_err} rad, sigma {att_sigma}"
    );
    assert!(
        bias_err < 3.0 * bias_sigma && bias_err < 2e-3,
        "bias error {bias_err} rad/s, sigma {bias_sigma}"
    );
    assert!(worst_norm_error < 1e-12);
}

//! The UKF with adaptation off against filterpy's UnscentedKalmanFilter on
//! a coordinated-turn model with range/bearing measurements, angle wrap and
//! a variable time step (`golden/make_golden.py` documents the conventions).

use std::f64::consts::PI;

use aukf::{
    Adaptation, Filter, FilterConfig, Gate, MeasurementModel, Method, ProcessModel, Sensor,
    SigmaParams,
};
use nalgebra::{SMatrix, SVector, Vector2, vector};

type V5 = SVector<f64, 5>;

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

struct CoordinatedTurn;

impl ProcessModel<5, 5, 0> for CoordinatedTurn {
    fn propagate(&self, x: &V5, _u: &SVector<f64, 0>, dt: f64) -> V5 {
        let (px, py, v, th, w) = (x[0], x[1], x[2], x[3], x[4]);
        let (px2, py2) = if w.abs() > 1e-9 {
            (
                px + v / w * ((th + w * dt).sin() - th.sin()),
                py - v / w * ((th + w * dt).cos() - th.cos()),
            )
        } else {
            (px + v * dt * th.cos(), py + v * dt * th.sin())
        };
        vector![px2, py2, v, wrap(th + w * dt), w]
    }
    fn boxplus(&self, x: &V5, dx: &V5) -> V5 {
        let mut y = x + dx;
        y[3] = wrap(y[3]);
        y
    }
    fn boxminus(&self, a: &V5, b: &V5) -> V5 {
        let mut d = a - b;
        d[3] = wrap(d[3]);
        d
    }
}

struct RangeBearing;

impl MeasurementModel<5, 5, 2, 2> for RangeBearing {
    fn measure(&self, x: &V5) -> Vector2<f64> {
        let (dx, dy) = (x[0] + 5.0, x[1] - 3.0);
        Vector2::new(dx.hypot(dy), dy.atan2(dx))
    }
    fn residual(&self, z: &Vector2<f64>, z_ref: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(z[0] - z_ref[0], wrap(z[1] - z_ref[1]))
    }
}

fn slice<const N: usize>(row: &[f64], at: usize) -> SVector<f64, N> {
    SVector::from_column_slice(&row[at..at + N])
}

fn matrix(row: &[f64], at: usize) -> SMatrix<f64, 5, 5> {
    // Row-major in the file.
    SMatrix::from_row_slice(&row[at..at + 25])
}

#[test]
fn ukf_matches_filterpy_at_every_step() {
    let text = include_str!("../golden/ct_range_bearing.txt");
    let config = FilterConfig {
        method: Method::Unscented(SigmaParams {
            alpha: 0.5,
            beta: 2.0,
            kappa: 0.0,
        }),
        adaptation: Adaptation::None,
        process_noise: SMatrix::from_diagonal(&vector![1e-3, 1e-3, 1e-2, 1e-3, 1e-3]),
    };
    let x0 = vector![0.0, 0.0, 2.0, 3.0, 0.3];
    let p0 = SMatrix::from_diagonal(&vector![0.5, 0.5, 0.2, 0.1, 0.05]);
    let mut ukf = Filter::new(CoordinatedTurn, config, x0, p0).unwrap();
    let r = SMatrix::from_diagonal(&Vector2::new(0.05f64.powi(2), 0.01f64.powi(2)));
    let mut sensor = Sensor::new(RangeBearing, r, Gate::Off).unwrap();
    let mut steps = 0;
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let row: Vec<f64> = line
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let dt = row[1];
        let z: Vector2<f64> = slice(&row, 2);
        ukf.predict(&SVector::zeros(), dt).unwrap();
        approx::assert_relative_eq!(*ukf.state(), slice::<5>(&row, 4), epsilon = 1e-9);
        approx::assert_relative_eq!(*ukf.covariance(), matrix(&row, 9), epsilon = 1e-9);
        let report = ukf.update(&mut sensor, &z).unwrap();
        assert!(!report.rejected);
        approx::assert_relative_eq!(*ukf.state(), slice::<5>(&row, 34), epsilon = 1e-9);
        approx::assert_relative_eq!(*ukf.covariance(), matrix(&row, 39), epsilon = 1e-9);
        steps += 1;
    }
    assert_eq!(steps, 60);
}

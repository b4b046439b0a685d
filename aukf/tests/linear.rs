//! On a linear-Gaussian model the unscented transform is exact: the UKF (and
//! the EKF) must equal the Kalman filter, written out here independently.

use aukf::{
    Adaptation, Filter, FilterConfig, Gate, MeasurementModel, Method, ProcessModel, Sensor,
    SigmaParams,
};
use nalgebra::{SMatrix, SVector, Vector2, Vector4, vector};

type M4 = SMatrix<f64, 4, 4>;

/// Constant velocity in 2-D with an acceleration input: x = [px, py, vx, vy].
#[derive(Clone)]
struct Cv;

fn transition(dt: f64) -> (M4, SMatrix<f64, 4, 2>) {
    let mut f = M4::identity();
    f[(0, 2)] = dt;
    f[(1, 3)] = dt;
    let b = SMatrix::<f64, 4, 2>::new(0.5 * dt * dt, 0.0, 0.0, 0.5 * dt * dt, dt, 0.0, 0.0, dt);
    (f, b)
}

impl ProcessModel<4, 4, 2> for Cv {
    fn propagate(&self, x: &Vector4<f64>, u: &Vector2<f64>, dt: f64) -> Vector4<f64> {
        let (f, b) = transition(dt);
        f * x + b * u
    }
    fn jacobian(&self, _x: &Vector4<f64>, _u: &Vector2<f64>, dt: f64) -> Option<M4> {
        Some(transition(dt).0)
    }
}

/// Position plus a mixed linear combination, so H is not a selector.
struct Linear;

fn h_matrix() -> SMatrix<f64, 3, 4> {
    SMatrix::<f64, 3, 4>::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.3, -0.2, 0.5, 0.1)
}

impl MeasurementModel<4, 4, 3, 3> for Linear {
    fn measure(&self, x: &Vector4<f64>) -> SVector<f64, 3> {
        h_matrix() * x
    }
    fn jacobian(&self, _x: &Vector4<f64>) -> Option<SMatrix<f64, 3, 4>> {
        Some(h_matrix())
    }
}

fn run(method: Method) {
    let q = M4::from_diagonal(&vector![1e-4, 1e-4, 1e-3, 2e-3]);
    let r = SMatrix::<f64, 3, 3>::from_diagonal(&vector![0.01, 0.02, 0.005]);
    let config = FilterConfig {
        method,
        adaptation: Adaptation::None,
        process_noise: q,
    };
    let mut x = vector![1.0, -2.0, 0.5, 0.1];
    let mut p = M4::from_diagonal(&vector![1.0, 1.0, 0.5, 0.5]);
    p[(0, 2)] = 0.2;
    p[(2, 0)] = 0.2;
    let mut filter = Filter::new(Cv, config, x, p).unwrap();
    let mut sensor = Sensor::new(Linear, r, Gate::Off).unwrap();
    for k in 0..100 {
        let dt = 0.01 + 0.005 * (k % 3) as f64;
        let u = Vector2::new((0.1 * k as f64).sin(), 0.3);
        // The Kalman filter.
        let (f, b) = transition(dt);
        x = f * x + b * u;
        p = f * p * f.transpose() + q;
        filter.predict(&u, dt).unwrap();
        approx::assert_relative_eq!(*filter.state(), x, epsilon = 1e-9);
        approx::assert_relative_eq!(*filter.covariance(), p, epsilon = 1e-9);
        if k % 4 == 3 {
            continue; // a missed sample: predict only
        }
        let z = vector![(0.05 * k as f64).cos(), 0.01 * k as f64, 0.2];
        let h = h_matrix();
        let s = h * p * h.transpose() + r;
        let kg = p * h.transpose() * s.try_inverse().unwrap();
        x += kg * (z - h * x);
        p -= kg * s * kg.transpose();
        filter.update(&mut sensor, &z).unwrap();
        approx::assert_relative_eq!(*filter.state(), x, epsilon = 1e-9);
        approx::assert_relative_eq!(*filter.covariance(), p, epsilon = 1e-9);
    }
}

#[test]
fn ukf_equals_the_kalman_filter_on_a_linear_model() {
    run(Method::Unscented(SigmaParams::default()));
    // The paper's sigma points (w0_c strongly negative) are exact here too.
    run(Method::Unscented(SigmaParams {
        alpha: 0.15,
        beta: 2.0,
        kappa: 1.0,
    }));
}

#[test]
fn ekf_equals_the_kalman_filter_on_a_linear_model() {
    run(Method::Extended);
}

#[test]
fn lookahead_matches_prediction_and_leaves_the_filter_alone() {
    let q = M4::identity() * 1e-3;
    let config = FilterConfig {
        method: Method::Unscented(SigmaParams::default()),
        adaptation: Adaptation::None,
        process_noise: q,
    };
    let filter = Filter::new(
        Cv,
        config,
        vector![0.0, 0.0, 1.0, -1.0],
        M4::identity() * 0.1,
    )
    .unwrap();
    let u = Vector2::new(0.2, -0.1);
    let mut means = [Vector4::zeros(); 80];
    filter.lookahead_mean(&u, 0.01, &mut means).unwrap();
    let mut covs = [M4::zeros(); 80];
    let mut means2 = [Vector4::zeros(); 80];
    filter.lookahead(&u, 0.01, &mut means2, &mut covs).unwrap();
    let mut copy = filter.clone();
    for k in 0..80 {
        copy.predict(&u, 0.01).unwrap();
        approx::assert_relative_eq!(means[k], *copy.state(), epsilon = 1e-12);
        approx::assert_relative_eq!(means2[k], *copy.state(), epsilon = 1e-12);
        approx::assert_relative_eq!(covs[k], *copy.covariance(), epsilon = 1e-12);
    }
    assert_eq!(*filter.state(), vector![0.0, 0.0, 1.0, -1.0]);
}

#[test]
fn chi_square_gate_rejects_an_outlier_and_reports_it() {
    let config = FilterConfig {
        method: Method::Unscented(SigmaParams::default()),
        adaptation: Adaptation::None,
        process_noise: M4::identity() * 1e-4,
    };
    let mut filter = Filter::new(Cv, config, Vector4::zeros(), M4::identity() * 0.01).unwrap();
    let r = SMatrix::<f64, 3, 3>::identity() * 0.01;
    let mut sensor = Sensor::new(Linear, r, Gate::ChiSquare(0.999)).unwrap();
    // Threshold: the chi-square 0.999 quantile for 3 dof is 16.266236 (tables).
    approx::assert_relative_eq!(sensor.gate().1, 16.266236, max_relative = 1e-6);
    filter.predict(&Vector2::zeros(), 0.01).unwrap();
    let before = (*filter.state(), *filter.covariance());
    // Ten sigma off in the first component.
    let report = filter.update(&mut sensor, &vector![1.5, 0.0, 0.0]).unwrap();
    assert!(report.rejected && report.nis > 16.27);
    assert_eq!((*filter.state(), *filter.covariance()), before);
    let ok = filter
        .update(&mut sensor, &vector![0.05, 0.0, 0.0])
        .unwrap();
    assert!(!ok.rejected && ok.nis < 16.27);
    assert_ne!(*filter.state(), before.0);
}

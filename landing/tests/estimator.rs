//! The joint estimator: its Jacobians (what the EKF runs on) against
//! finite differences in every layout, the platform velocity it recovers,
//! and the unmodelled acceleration it finds.

use aukf::{Adaptation, Method, ProcessModel};
use landing::sim::Rng;
use landing::{Estimator, EstimatorConfig, JointModel, Layout, PlatformModel};
use nalgebra::{SMatrix, SVector, Vector3};
use quad_model::{Disturbance, QuadParams, Quadrotor, quat};

fn quad() -> Quadrotor {
    Quadrotor::new(QuadParams::paper()).unwrap()
}

/// `d (f(x ⊞ dx) ⊟ f(x)) / d dx` by central differences against the analytic one.
fn check_jacobian<const X: usize, const D: usize>(layout: Layout)
where
    JointModel: ProcessModel<X, D, 4>,
{
    let q = quad();
    let model = JointModel {
        quad: q.clone(),
        layout,
    };
    let mut x = SVector::<f64, X>::from_fn(|i, _| 0.1 * ((i * 7 % 5) as f64 - 2.0));
    x.fixed_rows_mut::<4>(3)
        .copy_from(&quat::from_euler(0.2, -0.1, 0.7));
    let u = q.hover_input() + nalgebra::Vector4::new(1.0, 0.02, -0.01, 0.005);
    let dt = 0.01;
    let analytic = model.jacobian(&x, &u, dt).expect("the model has Jacobians");
    let fx = model.propagate(&x, &u, dt);
    let h = 1e-6;
    let mut numeric = SMatrix::<f64, D, D>::zeros();
    for j in 0..D {
        let mut e = SVector::<f64, D>::zeros();
        e[j] = h;
        let plus = model.boxminus(&model.propagate(&model.boxplus(&x, &e), &u, dt), &fx);
        let minus = model.boxminus(&model.propagate(&model.boxplus(&x, &(-e)), &u, dt), &fx);
        numeric.set_column(j, &((plus - minus) / (2.0 * h)));
    }
    // Central differences of a smooth map at h = 1e-6: error ~ h^2 plus
    // rounding ~ 1e-16 / h = 1e-10; 1e-7 is comfortably above both.
    let err = (analytic - numeric).abs().max();
    assert!(err < 1e-7, "layout {layout:?}, X = {X}: max error {err:e}");
    // The sigma-point pair shortcut is the two single steps (to rounding).
    let dx = SVector::<f64, D>::from_fn(|i, _| 0.03 * ((i * 5 % 7) as f64 - 3.0));
    let (a, b) = model.boxplus_pair(&x, &dx);
    assert!((a - model.boxplus(&x, &dx)).amax() < 1e-15);
    assert!((b - model.boxplus(&x, &(-dx))).amax() < 1e-15);
}

#[test]
fn jacobians_match_finite_differences_in_every_layout() {
    check_jacobian::<19, 18>(Layout { disturbance: false });
    check_jacobian::<22, 21>(Layout { disturbance: true });
    check_jacobian::<22, 21>(Layout { disturbance: false });
    check_jacobian::<25, 24>(Layout { disturbance: true });
}

/// A vehicle at hover thrust pushed by a constant, unmodelled 0.22 m/s^2,
/// and a platform driving straight at (0.4, -0.2) m/s; positions measured
/// at 100 Hz with sigma = 0.1 m, attitude with 0.01 rad. The filter is told
/// the hover input only.
fn run(config: &EstimatorConfig, seconds: f64) -> (Estimator, Vector3<f64>) {
    let q = quad();
    let mut rng = Rng::new(5);
    let push = Vector3::new(0.2, -0.1, 0.0);
    let pad_v = Vector3::new(0.4, -0.2, 0.0);
    let start = Vector3::new(1.0, 2.0, 3.0);
    let pad0 = Vector3::new(4.0, 6.0, 0.1);
    let noisy =
        |v: Vector3<f64>, s: f64, rng: &mut Rng| v + Vector3::from_fn(|_, _| s * rng.normal());
    let mut e = Estimator::new(
        &q,
        config,
        &noisy(start, 0.1, &mut rng),
        &quat::identity(),
        &noisy(pad0, 0.1, &mut rng),
    )
    .unwrap();
    // The truth: the vehicle drifts under the push (hover input, no
    // compensation); the filter is told the hover input only.
    let mut truth = Quadrotor::hover_state(&start);
    let dt = 0.01;
    let u = q.hover_input();
    let d = Disturbance {
        force_n: push * q.params().mass_kg,
        wind_mps: Vector3::zeros(),
    };
    let steps = (seconds / dt) as usize;
    for k in 1..=steps {
        truth = q.step_disturbed(&truth, &u, &d, dt).unwrap();
        e.predict(&u, dt).unwrap();
        let t = k as f64 * dt;
        e.update_vehicle_position(&noisy(truth.fixed_rows::<3>(0).into_owned(), 0.1, &mut rng))
            .unwrap();
        e.update_vehicle_attitude(&quat::boxplus(
            &truth.fixed_rows::<4>(3).into_owned(),
            &Vector3::from_fn(|_, _| 0.01 * rng.normal()),
        ))
        .unwrap();
        e.update_platform_position(&noisy(pad0 + pad_v * t, 0.1, &mut rng))
            .unwrap();
    }
    (e, push)
}

#[test]
fn recovers_the_platform_velocity() {
    for method in [
        Method::Unscented(aukf::SigmaParams::default()),
        Method::Extended,
    ] {
        for model in [
            PlatformModel::ConstantVelocity,
            PlatformModel::ConstantAcceleration,
        ] {
            let config = EstimatorConfig {
                method,
                platform_model: model,
                ..EstimatorConfig::default()
            };
            let (e, _) = run(&config, 8.0);
            let v = e.platform().velocity_mps;
            // sigma = 0.1 m at 100 Hz: the filter's own velocity sigma is a
            // few cm/s; 0.1 m/s is over three of them.
            let (_, sigma_v) = e.platform_sigma();
            assert!(
                (v - Vector3::new(0.4, -0.2, 0.0)).norm() < 0.1,
                "{method:?} {model:?}: {v:?}"
            );
            assert!(sigma_v.max() < 0.05, "{sigma_v:?}");
        }
    }
}

#[test]
fn finds_the_unmodelled_acceleration() {
    let config = EstimatorConfig {
        estimate_disturbance: true,
        adaptation: Adaptation::None,
        ..EstimatorConfig::default()
    };
    let (e, push) = run(&config, 20.0);
    assert_eq!(e.tangent_dim(), 21);
    let d = e.disturbance_mps2();
    // A random walk of 0.05 m/s^2/sqrt(s) against 0.1 m position noise
    // settles to about 0.02 m/s^2 of error; 0.05 leaves room.
    assert!((d - push).norm() < 0.05, "estimated {d:?}, true {push:?}");
    // Without the state the filter has nothing to put it in.
    let plain = run(&EstimatorConfig::default(), 1.0).0;
    assert_eq!(plain.disturbance_mps2(), Vector3::zeros());
    assert_eq!(plain.tangent_dim(), 18);
}

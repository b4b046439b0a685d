//! Sensors that see the pad from the vehicle: a camera on a fiducial and a
//! rangefinder, as measurement models of the joint filter.

use aukf::Method;
use landing::estimator::{CameraConfig, Estimator, EstimatorConfig};
use landing_sim::Rng;
use nalgebra::Vector3;
use quad_model::{QuadParams, Quadrotor, quat};

const DT: f64 = 0.01;

fn quad() -> Quadrotor {
    Quadrotor::new(QuadParams::paper()).unwrap()
}

/// Coarse positions: the vehicle's and the platform's at 1 m.
fn coarse() -> EstimatorConfig {
    let mut c = EstimatorConfig::default();
    c.vehicle_position_sigma_m = 1.0;
    c.platform_position_sigma_m = 1.0;
    c
}

/// A vehicle hovering at `vehicle`, level, over a pad at `pad`; positions
/// at 5 Hz under 1 m of noise, attitude at 100 Hz; a camera on the pad at
/// 25 Hz (noise `camera`'s) if `camera`. The relative position's error at
/// the end, m.
fn hover(config: &EstimatorConfig, camera: bool, seconds: f64) -> f64 {
    let q = quad();
    let (vehicle, pad) = (Vector3::new(0.3, -0.2, 2.0), Vector3::new(0.0, 0.0, 0.1));
    let mut rng = Rng::new(7);
    let noise = |s: f64, rng: &mut Rng| Vector3::from_fn(|_, _| s * rng.normal());
    let mut e = Estimator::new(
        &q,
        config,
        &(vehicle + noise(1.0, &mut rng)),
        &quat::identity(),
        &(pad + noise(1.0, &mut rng)),
    )
    .unwrap();
    let axes = config.camera.axes().unwrap();
    for k in 1..=(seconds / DT) as usize {
        e.predict(&q.hover_input(), DT).unwrap();
        e.update_vehicle_attitude(&quat::identity()).unwrap();
        if k % 20 == 0 {
            e.update_vehicle_position(vehicle + noise(1.0, &mut rng))
                .unwrap();
            e.update_platform_position(pad + noise(1.0, &mut rng))
                .unwrap();
        }
        if camera && k % 4 == 0 {
            let seen = axes.transpose() * (pad - vehicle);
            let sigma = config.camera.sigma_at_m(seen.norm());
            e.update_pad_in_camera(&(seen + noise(sigma, &mut rng)))
                .unwrap();
        }
    }
    let estimated = e.vehicle().fixed_rows::<3>(0) - e.platform().position_m;
    (estimated - (vehicle - pad)).norm()
}

/// On coarse positions alone the relative position is off by tens of
/// centimetres after 10 s; with the camera, by under 3 cm, with the UKF
/// and with the EKF (on the model's numeric Jacobian).
#[test]
fn a_camera_on_the_pad_gives_the_relative_position() {
    let blind = hover(&coarse(), false, 10.0);
    assert!(blind > 0.1, "{blind} m without the camera");
    for method in [EstimatorConfig::default().method, Method::Extended] {
        let mut c = coarse();
        c.method = method;
        let seeing = hover(&c, true, 10.0);
        assert!(seeing < 0.03, "{method:?}: {seeing} m with the camera");
    }
}

/// The default camera looks straight down, the image's top to the nose:
/// a pad ahead of the vehicle is up in the image, one to its left is left.
#[test]
fn the_default_camera_looks_down() {
    let axes = CameraConfig::default().axes().unwrap();
    let see = |body: Vector3<f64>| axes.transpose() * body;
    // 1 m below: on the optical axis.
    assert!((see(Vector3::new(0.0, 0.0, -1.0)) - Vector3::z()).norm() < 1e-12);
    // Ahead (body x): image up (-y); left (body y): image left (-x).
    assert!((see(Vector3::new(1.0, 0.0, -1.0)) - Vector3::new(0.0, -1.0, 1.0)).norm() < 1e-12);
    assert!((see(Vector3::new(0.0, 1.0, -1.0)) - Vector3::new(-1.0, 0.0, 1.0)).norm() < 1e-12);
}

/// A rangefinder over the pad measures the height over the pad, beside
/// it over the ground, near its edge nothing, past its range nothing: the
/// estimated height over the surface it meets follows the range (over the
/// pad both heights move, each as uncertain as the other), and an unfused
/// range changes nothing.
#[test]
fn a_rangefinder_meets_the_pad_or_the_ground() {
    let q = quad();
    let c = EstimatorConfig::default();
    let pad = Vector3::new(0.0, 0.0, 0.5);
    let run = |vehicle_xy: (f64, f64), range: Option<f64>| {
        let vehicle = Vector3::new(vehicle_xy.0, vehicle_xy.1, 2.0);
        let mut e = Estimator::new(&q, &c, &vehicle, &quat::identity(), &pad).unwrap();
        let mut fused = 0;
        for _ in 0..100 {
            e.predict(&q.hover_input(), DT).unwrap();
            e.update_vehicle_attitude(&quat::identity()).unwrap();
            if let Some(r) = range {
                fused += usize::from(!e.update_range(r).unwrap().rejected);
            }
        }
        (e.vehicle()[2], e.platform().position_m[2], fused)
    };
    // Over the pad: 1.4 m over the pad (estimated at 1.5 m).
    let (z, pad_z, fused) = run((0.05, 0.0), Some(1.4));
    assert!(
        fused == 100 && (z - pad_z - 1.4).abs() < 0.01,
        "{z} {pad_z} ({fused})"
    );
    // Beside it: 1.9 m over the ground, the pad's height untouched.
    let (z, pad_z, fused) = run((1.0, 0.0), Some(1.9));
    assert!(fused == 100 && (z - 1.9).abs() < 0.01, "{z} ({fused})");
    assert!((pad_z - 0.5).abs() < 1e-9);
    // Over its edge (0.25 m to 0.35 m from the centre): not fused.
    assert_eq!(run((0.28, 0.0), Some(1.4)), run((0.28, 0.0), None));
    // At its maximum range: no return.
    let max = c.rangefinder.max_range_m;
    assert_eq!(run((1.0, 0.0), Some(max)), run((1.0, 0.0), None));
    let mut e = Estimator::new(
        &q,
        &c,
        &Vector3::new(0.0, 0.0, 2.0),
        &quat::identity(),
        &pad,
    )
    .unwrap();
    for bad in [-1.0, 0.0, f64::NAN] {
        assert!(e.update_range(bad).is_err());
    }
    assert!(
        e.update_pad_in_camera(&Vector3::new(0.0, f64::NAN, 1.0))
            .is_err()
    );
}

//! The estimator's prediction from an IMU ([`Prediction::Imu`]): what it
//! sees that the rotor model cannot, its bias estimate, and a tick without
//! an IMU sample.

use aukf::Method;
use landing::estimator::{Estimator, EstimatorConfig, Prediction};
use landing_sim::{Imu, ImuSpec, Rng};
use nalgebra::{Vector3, Vector4};
use quad_model::{Disturbance, ImuSample, Input, QuadParams, Quadrotor, State, quat};

const DT: f64 = 0.01;
/// Physics steps per control step.
const SUBSTEPS: usize = 10;

fn quad() -> Quadrotor {
    Quadrotor::new(QuadParams::paper()).unwrap()
}

/// The estimator's errors over a flight, m and m/s: RMS position, RMS
/// velocity.
struct Errors {
    position_m: f64,
    velocity_mps: f64,
    /// The vehicle's true thrust axis at the end, ENU.
    final_body_z: Vector3<f64>,
}

/// Flies `truth_quad` from hover at (0, 0, 2) under `input(t)` and the
/// external acceleration `push(t)` (ENU, m/s^2) for `seconds`, with an
/// IMU of `spec` on it, its position measured at 10 Hz (sigma 2 cm) and its attitude at 100 Hz (0.01 rad); the estimator of
/// `config` (built on the paper's vehicle) is told the input and, under
/// [`Prediction::Imu`], the IMU. Errors after the first second.
fn fly(
    config: &EstimatorConfig,
    truth_quad: &Quadrotor,
    spec: ImuSpec,
    seconds: f64,
    input: impl Fn(f64) -> Input,
    push: impl Fn(f64) -> Vector3<f64>,
) -> (Estimator, Errors) {
    let mut rng = Rng::new(11);
    let start = Vector3::new(0.0, 0.0, 2.0);
    let pad = Vector3::new(1.0, 0.0, 0.0);
    let mut e = Estimator::new(&quad(), config, &start, &quat::identity(), &pad).unwrap();
    let mut imu = Imu::new(spec, 3);
    let mut truth = Quadrotor::hover_state(&start);
    let g = truth_quad.params().gravity_mps2;
    let steps = (seconds / DT).round() as usize;
    let (mut sum_p, mut sum_v, mut n) = (0.0, 0.0, 0);
    for k in 1..=steps {
        let t = k as f64 * DT;
        let u = input(t);
        let d = Disturbance {
            force_n: push(t) * truth_quad.params().mass_kg,
            wind_mps: Vector3::zeros(),
        };
        for _ in 0..SUBSTEPS {
            let before = truth;
            truth = truth_quad
                .step_disturbed(&truth, &u, &d, DT / SUBSTEPS as f64)
                .unwrap();
            imu.step(&before, &truth, DT / SUBSTEPS as f64, g);
        }
        let sample = imu.deliver().unwrap();
        e.predict_with_imu(&u, &sample, DT).unwrap();
        let noise = |s: f64, rng: &mut Rng| Vector3::from_fn(|_, _| s * rng.normal());
        if k % 10 == 0 {
            let z = truth.fixed_rows::<3>(0) + noise(0.02, &mut rng);
            e.update_vehicle_position(z).unwrap();
            e.update_platform_position(pad + noise(0.02, &mut rng))
                .unwrap();
        }
        let q = quat::boxplus(
            &truth.fixed_rows::<4>(3).into_owned(),
            &noise(0.01, &mut rng),
        );
        e.update_vehicle_attitude(&q).unwrap();
        if t > 1.0 {
            let x = e.vehicle();
            sum_p += (x.fixed_rows::<3>(0) - truth.fixed_rows::<3>(0)).norm_squared();
            sum_v += (x.fixed_rows::<3>(7) - truth.fixed_rows::<3>(7)).norm_squared();
            n += 1;
        }
    }
    let errors = Errors {
        position_m: (sum_p / n as f64).sqrt(),
        velocity_mps: (sum_v / n as f64).sqrt(),
        final_body_z: quat::body_z(&truth.fixed_rows::<4>(3).into_owned()),
    };
    (e, errors)
}

fn imu_config() -> EstimatorConfig {
    let mut c = EstimatorConfig::default();
    c.prediction = Prediction::Imu;
    c.estimate_disturbance = true;
    c.vehicle_position_sigma_m = 0.02;
    c
}

/// A flight controller's IMU: noise, biases, 2 cm off the centre.
fn flight_imu() -> ImuSpec {
    ImuSpec {
        steps_per_sample: 4,
        gyro_noise_radps_per_sqrt_hz: 0.0015,
        accel_noise_mps2_per_sqrt_hz: 0.035,
        gyro_bias_radps: Vector3::new(0.008, -0.006, 0.004),
        accel_bias_mps2: Vector3::new(0.08, -0.05, 0.1),
        gyro_bias_walk_radps_per_sqrt_s: 1e-4,
        accel_bias_walk_mps2_per_sqrt_s: 3e-4,
        lever_arm_m: Vector3::new(0.02, 0.0, -0.01),
    }
}

/// A vehicle 12 % heavier than its model, rolling back and forth, pushed
/// by gusts of 1 m/s^2 that come and go every 2 s: the rotor model (with
/// its disturbance estimate) sees the weight and the gusts only through
/// 10 Hz positions; the IMU feels them. Its position estimate is at least
/// twice as close, its velocity's at least three times. What it reads at
/// the end: the thrust's shortfall along the thrust axis, g (1 - 1 / 1.12),
/// to 0.05 m/s^2, and the gust beside it within 0.1 m/s^2; or, with the
/// shortfall read as a world-fixed force, both together within 0.1 m/s^2.
#[test]
fn an_imu_feels_what_the_rotor_model_cannot() {
    let model = quad();
    let mut heavy = QuadParams::paper();
    heavy.mass_kg *= 1.12;
    let truth_quad = Quadrotor::new(heavy).unwrap();
    let hover = model.hover_input();
    let rolling = |t: f64| hover + Vector4::new(0.0, 0.02 * (3.0 * t).cos(), 0.0, 0.0);
    let gusts = |t: f64| Vector3::new(if (t / 2.0) as u64 % 2 == 1 { 1.0 } else { 0.0 }, 0.0, 0.0);
    let mut rotor = imu_config();
    rotor.prediction = Prediction::RotorModel;
    let seconds = 11.5;
    let fly_with = |c: &EstimatorConfig| fly(c, &truth_quad, flight_imu(), seconds, rolling, gusts);
    let (_, by_model) = fly_with(&rotor);
    let (e, by_imu) = fly_with(&imu_config());
    assert!(
        by_imu.position_m < 0.5 * by_model.position_m,
        "IMU {} m, rotor model {} m",
        by_imu.position_m,
        by_model.position_m
    );
    assert!(
        by_imu.velocity_mps < by_model.velocity_mps / 3.0,
        "IMU {} m/s, rotor model {} m/s",
        by_imu.velocity_mps,
        by_model.velocity_mps
    );
    // The hover thrust holds 1 / 1.12 of the weight: g (1 - 1 / 1.12)
    // short along the thrust axis; the gust, on since 10 s (three of the
    // reading's time constants).
    let short = 9.8 * (1.0 - 1.0 / 1.12);
    let (along, d) = (e.along_thrust_mps2(), e.disturbance_mps2());
    assert!((along + short).abs() < 0.05, "along the thrust {along}");
    assert!((d - gusts(seconds)).amax() < 0.1, "read {d:?}");
    let mut fixed = imu_config();
    fixed.imu.read_along_thrust = false;
    let (e, by_imu) = fly_with(&fixed);
    let d = e.disturbance_mps2();
    let expected = gusts(seconds) - by_imu.final_body_z * short;
    assert_eq!(e.along_thrust_mps2(), 0.0);
    assert!(
        (d - expected).amax() < 0.1,
        "read {d:?}, expected {expected:?}"
    );
}

/// A vehicle standing still, its IMU biased: after 30 s the estimated
/// biases are the true ones to 0.002 rad/s and 0.02 m/s^2 an axis (from
/// 0.008 rad/s and 0.1 m/s^2), by the UKF and by the EKF on the numeric
/// Jacobian.
#[test]
fn the_bias_estimate_converges_on_a_stationary_vehicle() {
    let q = quad();
    let spec = flight_imu();
    for method in [EstimatorConfig::default().method, Method::Extended] {
        let mut c = imu_config();
        c.method = method;
        let (e, _) = fly(
            &c,
            &q,
            spec,
            30.0,
            |_| q.hover_input(),
            |_| Vector3::zeros(),
        );
        let (accel, gyro) = e.imu_biases();
        let (true_accel, true_gyro) = (spec.accel_bias_mps2, spec.gyro_bias_radps);
        assert!(
            (gyro - true_gyro).amax() < 0.002,
            "{method:?}: gyro bias {gyro:?}, true {true_gyro:?}"
        );
        assert!(
            (accel - true_accel).amax() < 0.02,
            "{method:?}: accelerometer bias {accel:?}, true {true_accel:?}"
        );
    }
}

/// Ticks without an IMU sample are predicted from the rotor model: a
/// hovering vehicle whose IMU goes quiet for half a second is estimated as
/// if the IMU had gone on showing hover, and a bad sample is refused and
/// changes nothing.
#[test]
fn a_tick_without_an_imu_sample_is_predicted_from_the_model() {
    let q = quad();
    let start = Vector3::new(0.0, 0.0, 2.0);
    let new = || {
        Estimator::new(
            &q,
            &imu_config(),
            &start,
            &quat::identity(),
            &Vector3::zeros(),
        )
        .unwrap()
    };
    let (mut quiet, mut heard) = (new(), new());
    let g = q.params().gravity_mps2;
    let level = ImuSample::constant(&Vector3::zeros(), &Vector3::new(0.0, 0.0, g), DT);
    for k in 0..100 {
        heard
            .predict_with_imu(&q.hover_input(), &level, DT)
            .unwrap();
        if k < 50 {
            quiet
                .predict_with_imu(&q.hover_input(), &level, DT)
                .unwrap();
        } else {
            quiet.predict(&q.hover_input(), DT).unwrap();
        }
        for e in [&mut quiet, &mut heard] {
            e.update_vehicle_attitude(&quat::identity()).unwrap();
        }
    }
    let x: State = quiet.vehicle();
    assert!((x - heard.vehicle()).amax() < 1e-9, "{x:?}");
    let mut bad = level;
    bad.delta_velocity_mps[0] = f64::NAN;
    assert!(quiet.predict_with_imu(&q.hover_input(), &bad, DT).is_err());
    assert_eq!(quiet.vehicle(), x);
}

/// What a caller puts back along the thrust axis: a finite value within
/// the limit is taken; NaN, infinity or beyond the limit is refused and
/// changes nothing.
#[test]
fn the_shortfall_put_back_is_checked() {
    let start = Vector3::new(0.0, 0.0, 2.0);
    let pad = Vector3::new(1.0, 0.0, 0.0);
    let c = imu_config();
    let mut e = Estimator::new(&quad(), &c, &start, &quat::identity(), &pad).unwrap();
    e.set_along_thrust(-1.2).unwrap();
    let limit = c.imu.along_thrust_limit_mps2;
    for bad in [f64::NAN, f64::INFINITY, limit + 0.1, -limit - 0.1] {
        assert!(e.set_along_thrust(bad).is_err(), "{bad}");
        assert_eq!(e.along_thrust_mps2(), -1.2);
    }
}

//! Strapdown navigation against a trajectory known in closed form.

use nalgebra::{Vector3, Vector4};
use quad_model::{ImuSample, POS, QUAT, State, VEL, quat, strapdown_step};

const G: f64 = 9.81;

/// Roll, pitch, yaw (ZYX) and their rates at `t`: a vehicle rolling and
/// pitching through 0.3 and 0.2 rad while it turns.
fn euler(t: f64) -> ([f64; 3], [f64; 3]) {
    let angles = [
        0.3 * (0.9 * t).sin(),
        0.2 * (1.3 * t + 0.4).sin(),
        0.4 * t + 0.5 * (0.7 * t).sin(),
    ];
    let rates = [
        0.27 * (0.9 * t).cos(),
        0.26 * (1.3 * t + 0.4).cos(),
        0.4 + 0.35 * (0.7 * t).cos(),
    ];
    (angles, rates)
}

fn attitude(t: f64) -> Vector4<f64> {
    let ([r, p, y], _) = euler(t);
    quat::from_euler(r, p, y)
}

/// The body rate (FLU) of the ZYX Euler angles' rates.
fn body_rate(t: f64) -> Vector3<f64> {
    let ([r, p, _], [dr, dp, dy]) = euler(t);
    Vector3::new(
        dr - dy * p.sin(),
        dp * r.cos() + dy * p.cos() * r.sin(),
        -dp * r.sin() + dy * p.cos() * r.cos(),
    )
}

/// Position, velocity and acceleration (ENU) at `t`: an accelerating curve
/// that climbs.
fn motion(t: f64) -> [Vector3<f64>; 3] {
    let (s, c) = (0.5 * t).sin_cos();
    [
        Vector3::new(
            3.0 * s + 0.05 * t * t,
            2.0 * (1.0 - c),
            0.5 * (0.3 * t).sin(),
        ),
        Vector3::new(1.5 * c + 0.1 * t, s, 0.15 * (0.3 * t).cos()),
        Vector3::new(-0.75 * s + 0.1, 0.5 * c, -0.045 * (0.3 * t).sin()),
    ]
}

fn specific_force(t: f64) -> Vector3<f64> {
    let a = motion(t)[2];
    quat::rotation_matrix(&attitude(t)).transpose() * (a + Vector3::z() * G)
}

fn state(t: f64) -> State {
    let [p, v, _] = motion(t);
    let mut s = State::zeros();
    s.fixed_rows_mut::<3>(POS).copy_from(&p);
    s.fixed_rows_mut::<4>(QUAT).copy_from(&attitude(t));
    s.fixed_rows_mut::<3>(VEL).copy_from(&v);
    s
}

/// What a noiseless IMU integrates over `[t, t + dt]` (five-point
/// Gauss-Legendre, exact to far below the test's tolerance).
fn imu(t: f64, dt: f64) -> ImuSample {
    const NODES: [(f64, f64); 5] = [
        (0.0, 128.0 / 225.0),
        (0.538_469_310_105_683, 0.478_628_670_499_366_5),
        (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let mut sample = ImuSample {
        interval_s: dt,
        ..ImuSample::default()
    };
    for (x, w) in NODES {
        let tau = t + 0.5 * dt * (1.0 + x);
        sample.delta_angle_rad += body_rate(tau) * (0.5 * dt * w);
        sample.delta_velocity_mps += specific_force(tau) * (0.5 * dt * w);
    }
    sample
}

/// The Euler-rate mapping above is the quaternion's own rate.
#[test]
fn the_reference_body_rate_is_the_attitude_rate() {
    for t in [0.0, 1.3, 4.7, 9.1] {
        let h = 1e-5;
        let dq = (attitude(t + h) - attitude(t - h)) / (2.0 * h);
        let w = quat::multiply(&quat::conjugate(&attitude(t)), &dq) * 2.0;
        assert!((Vector3::new(w[1], w[2], w[3]) - body_rate(t)).norm() < 1e-8);
    }
}

/// A noiseless 250 Hz IMU on a vehicle that turns, tilts and accelerates:
/// within a millimetre of the true position after 10 s.
#[test]
fn a_noiseless_imu_follows_a_turning_accelerating_vehicle() {
    let dt = 1.0 / 250.0;
    let mut s = state(0.0);
    let steps = 2500;
    for k in 0..steps {
        let sample = imu(k as f64 * dt, dt);
        s = strapdown_step(
            &s,
            &sample.rate_radps(),
            &sample.specific_force_mps2(),
            G,
            dt,
        );
    }
    let truth = state(steps as f64 * dt);
    let position_error = (s.fixed_rows::<3>(POS) - truth.fixed_rows::<3>(POS)).norm();
    let velocity_error = (s.fixed_rows::<3>(VEL) - truth.fixed_rows::<3>(VEL)).norm();
    let attitude_error = quat::boxminus(
        &s.fixed_rows::<4>(QUAT).into_owned(),
        &truth.fixed_rows::<4>(QUAT).into_owned(),
    )
    .norm();
    assert!(position_error < 1e-3, "position off by {position_error} m");
    assert!(
        velocity_error < 1e-3,
        "velocity off by {velocity_error} m/s"
    );
    assert!(
        attitude_error < 1e-4,
        "attitude off by {attitude_error} rad"
    );
}

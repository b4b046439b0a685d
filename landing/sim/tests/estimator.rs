//! The joint estimator: its Jacobians (what the EKF runs on) against
//! finite differences in every layout, the platform velocity it recovers,
//! the unmodelled accelerations it finds, the measurement delay it
//! compensates; the samples it fuses at their reported accuracies.

use approx::assert_relative_eq;
use aukf::{Adaptation, Method, ProcessModel};
use landing::estimator::{
    AngularFaultDetection, Estimator, EstimatorConfig, JointLayout, JointModel, ManoeuvreDetection,
    PlatformModel, PositionFix,
};
use landing_sim::Rng;
use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use quad_model::{Disturbance, QuadParams, Quadrotor, quat};

fn quad() -> Quadrotor {
    Quadrotor::new(QuadParams::paper()).unwrap()
}

/// `d (f(x ⊞ dx) ⊟ f(x)) / d dx` by central differences against the analytic one.
fn check_jacobian<const X: usize, const D: usize>(layout: JointLayout)
where
    JointModel: ProcessModel<X, D, 10>,
{
    check_jacobian_with::<X, D>(layout, 0.0, |_| {});
}

/// The coordinated turn's Jacobian with the platform driving a curve at
/// 1.4 m/s, where its tangential acceleration acts in full.
fn check_turn_jacobian_at_speed() {
    let layout = JointLayout {
        disturbance: true,
        turn: true,
        imu: false,
    };
    check_jacobian_with::<28, 27>(layout, 0.0, |x| {
        let o = 13 + 6;
        x.fixed_rows_mut::<6>(o + 3)
            .copy_from_slice(&[1.2, -0.7, 0.1, 0.4, 0.3, 0.05]);
    });
}

/// The constant-acceleration layout with a platform partly holding its
/// course ([`PlatformModel::SteadyOrManoeuvring`]), below and above the
/// speed at which its implied turn stops fading.
fn check_steered_jacobians() {
    let layout = JointLayout {
        disturbance: true,
        turn: false,
        imu: false,
    };
    check_jacobian_with::<28, 27>(layout, 0.6, |_| {});
    check_jacobian_with::<28, 27>(layout, 0.6, |x| {
        let o = 13 + 6;
        x.fixed_rows_mut::<6>(o + 3)
            .copy_from_slice(&[1.2, -0.7, 0.1, 0.4, 0.6, 0.05]);
    });
}

/// [`check_jacobian`] at the state `set` makes of the default one.
fn check_jacobian_with<const X: usize, const D: usize>(
    layout: JointLayout,
    steady_probability: f64,
    set: impl Fn(&mut SVector<f64, X>),
) where
    JointModel: ProcessModel<X, D, 10>,
{
    let q = quad();
    // With a rotor's loss read from the angular disturbance: the state's
    // alpha below fits one rotor, so its thrust term is checked too; and
    // with the torque following the thrust, which the input below is
    // above hover.
    let model = JointModel {
        quad: q.clone(),
        layout,
        rotor_loss: layout.disturbance,
        torque_follows_thrust: layout.disturbance,
        steady_probability,
    };
    let mut x = SVector::<f64, X>::from_fn(|i, _| 0.1 * ((i * 7 % 5) as f64 - 2.0));
    x.fixed_rows_mut::<4>(3)
        .copy_from(&quat::from_euler(0.2, -0.1, 0.7));
    set(&mut x);
    let mut u = landing::estimator::JointInput::zeros();
    u.fixed_rows_mut::<4>(0)
        .copy_from(&(q.hover_input() + nalgebra::Vector4::new(1.0, 0.02, -0.01, 0.005)));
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
    let layout = |disturbance, turn| JointLayout {
        disturbance,
        turn,
        imu: false,
    };
    check_jacobian::<19, 18>(layout(false, false));
    check_jacobian::<22, 21>(layout(false, false));
    check_jacobian::<25, 24>(layout(true, false));
    check_jacobian::<28, 27>(layout(true, false));
    // The coordinated turn, below and above the speed at which its
    // tangential acceleration stops fading.
    check_jacobian::<22, 21>(layout(false, true));
    check_jacobian::<28, 27>(layout(true, true));
    check_turn_jacobian_at_speed();
    check_steered_jacobians();
}

/// A vehicle at hover thrust pushed by a constant, unmodelled 0.22 m/s^2,
/// and a platform driving straight at (0.4, -0.2) m/s; positions measured
/// at 100 Hz with sigma = 0.1 m, attitude with 0.01 rad. The filter is told
/// the hover input plus `told_extra`, which the vehicle does not feel (what
/// a weak rotor's lost thrust and torque look like from the filter).
fn run(
    config: &EstimatorConfig,
    seconds: f64,
    told_extra: nalgebra::Vector4<f64>,
) -> (Estimator, Vector3<f64>) {
    run_with(config, seconds, told_extra, 0.0, |_, _| {})
}

/// [`run`], told of `told_extra` only from `extra_from_s` on, and `watch`
/// called after each step's updates with the time.
fn run_with(
    config: &EstimatorConfig,
    seconds: f64,
    told_extra: nalgebra::Vector4<f64>,
    extra_from_s: f64,
    mut watch: impl FnMut(f64, &Estimator),
) -> (Estimator, Vector3<f64>) {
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
        let t = k as f64 * dt;
        let told = if t > extra_from_s { u + told_extra } else { u };
        truth = q.step_disturbed(&truth, &u, &d, dt).unwrap();
        e.predict(&told, dt).unwrap();
        e.update_vehicle_position(noisy(truth.fixed_rows::<3>(0).into_owned(), 0.1, &mut rng))
            .unwrap();
        e.update_vehicle_attitude(&quat::boxplus(
            &truth.fixed_rows::<4>(3).into_owned(),
            &Vector3::from_fn(|_, _| 0.01 * rng.normal()),
        ))
        .unwrap();
        e.update_platform_position(noisy(pad0 + pad_v * t, 0.1, &mut rng))
            .unwrap();
        watch(t, &e);
    }
    (e, push)
}

/// What the filter is told beyond hover when `rotor` makes a fifth less
/// than it is commanded (commanded a quarter over its hover share), and
/// the thrust that rotor loses, N.
fn weak_rotor(rotor: usize) -> (nalgebra::Vector4<f64>, f64) {
    let q = quad();
    let g = *q.allocation().matrix();
    let mut commanded = q.allocation().thrusts(&q.hover_input());
    commanded[rotor] /= 0.8;
    (g * commanded - q.hover_input(), 0.2 * commanded[rotor])
}

/// The angular acceleration the filter is told of and the vehicle does not
/// feel, rad/s^2 (a fifth of one rotor's hover thrust on the paper's vehicle
/// is about 6.6 about roll and pitch).
const ALPHA_LOST: Vector3<f64> = Vector3::new(0.5, -0.3, 0.1);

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
            let config = {
                let mut c = EstimatorConfig::default();
                c.method = method;
                c.platform_model = model;
                c
            };
            let (e, _) = run(&config, 8.0, nalgebra::Vector4::zeros());
            let v = e.platform().velocity_mps;
            // sigma = 0.1 m at 100 Hz: the filter's own velocity sigma is a
            // few cm/s; 0.1 m/s is over three of them.
            let sigma_v = e.platform_sigma().velocity_mps;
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
    // Slow random walks, so that the steady error is small enough to
    // tell what the filter finds. (At the defaults, 0.15 and 1.0, which
    // follow a failing rotor within a fraction of a second, the steady
    // errors over 30 seeds are 0.08 m/s^2 and 0.2 rad/s^2 in the median,
    // 0.13 and 0.42 at most: measured.)
    let config = {
        let mut c = EstimatorConfig::default();
        c.estimate_disturbance = true;
        c.adaptation = Adaptation::None;
        c.disturbance_drift_sigma = 0.05;
        c.angular_disturbance_drift_sigma = 0.2;
        // The told torque has no lost thrust with it.
        c.rotor_loss_thrust = false;
        c
    };
    let tau = quad().params().inertia_kgm2 * ALPHA_LOST;
    let (e, push) = run(
        &config,
        20.0,
        nalgebra::Vector4::new(0.0, tau[0], tau[1], tau[2]),
    );
    assert_eq!(e.tangent_dim(), 24);
    let d = e.disturbance_mps2();
    // A random walk of 0.05 m/s^2/sqrt(s) against 0.1 m position noise
    // settles to about 0.02 m/s^2 of error; 0.05 leaves room.
    assert!((d - push).norm() < 0.05, "estimated {d:?}, true {push:?}");
    // A random walk of 0.2 rad/s^2/sqrt(s) against 0.01 rad attitude noise
    // at 100 Hz: the steady error is a few hundredths; 0.1 is a fifth of
    // the largest component.
    let alpha = e.angular_disturbance_radps2();
    assert!(
        (alpha + ALPHA_LOST).norm() < 0.1,
        "estimated {alpha:?}, true {:?}",
        -ALPHA_LOST
    );
    // Without the states the filter has nothing to put them in.
    let plain = run(&EstimatorConfig::default(), 1.0, nalgebra::Vector4::zeros()).0;
    assert_eq!(plain.disturbance_mps2(), Vector3::zeros());
    assert_eq!(plain.angular_disturbance_radps2(), Vector3::zeros());
    assert_eq!(plain.tangent_dim(), 18);
}

/// A centre of mass 2 cm off the rotors' centre (a torque of 15 rad/s^2 at
/// hover), cancelled by the command while the collective swings 30 % either
/// way at 1 Hz: the filter is told the torque the vehicle does not feel.
/// Read as following the thrust, the angular disturbance keeps up with the
/// swing and its value at hover holds still; held constant, it trails it.
#[test]
fn reads_a_torque_that_follows_the_thrust() {
    let q = quad();
    let offset_m = Vector3::new(0.02, -0.01, 0.0);
    let truth_quad = {
        let mut p = QuadParams::paper();
        for r in &mut p.rotors {
            r.position_m -= offset_m;
        }
        Quadrotor::new(p).unwrap()
    };
    let j_inv = q.params().inertia_kgm2.try_inverse().unwrap();
    let hover_n = q.hover_input()[0];
    // What the offset leaves unmodelled at collective `t`.
    let alpha_at = |t: f64| -(j_inv * offset_m.cross(&Vector3::new(0.0, 0.0, t)));
    let worst_error = |follows: bool| {
        let mut c = EstimatorConfig::default();
        c.estimate_disturbance = true;
        c.adaptation = Adaptation::None;
        c.rotor_loss_thrust = false;
        c.torque_follows_thrust = follows;
        let mut rng = Rng::new(11);
        let start = Vector3::new(0.0, 0.0, 3.0);
        let pad = Vector3::new(1.0, 0.0, 0.1);
        let mut e = Estimator::new(&q, &c, &start, &quat::identity(), &pad).unwrap();
        let mut truth = Quadrotor::hover_state(&start);
        let (dt, mut worst) = (0.01, (0.0f64, 0.0f64));
        for k in 1..=1000 {
            let t = k as f64 * dt;
            let thrust = hover_n * (1.0 + 0.3 * (std::f64::consts::TAU * t).sin());
            let cancel = -(q.params().inertia_kgm2 * alpha_at(thrust));
            let told = nalgebra::Vector4::new(thrust, cancel[0], cancel[1], cancel[2]);
            let felt = truth_quad.allocation().matrix() * q.allocation().thrusts(&told);
            truth = truth_quad.step(&truth, &felt, dt).unwrap();
            e.predict(&told, dt).unwrap();
            let noisy = |s: f64, rng: &mut Rng| Vector3::from_fn(|_, _| s * rng.normal());
            e.update_vehicle_position(truth.fixed_rows::<3>(0) + noisy(0.01, &mut rng))
                .unwrap();
            e.update_vehicle_attitude(&quat::boxplus(
                &truth.fixed_rows::<4>(3).into_owned(),
                &noisy(0.005, &mut rng),
            ))
            .unwrap();
            e.update_platform_position(pad + noisy(0.01, &mut rng))
                .unwrap();
            if t > 5.0 {
                let now = (e.angular_disturbance_radps2() - alpha_at(thrust)).norm();
                let at_hover = (e.angular_disturbance_at_hover_radps2() - alpha_at(hover_n)).norm();
                worst = (worst.0.max(now), worst.1.max(at_hover));
            }
        }
        worst
    };
    // The swing is 4.5 rad/s^2 either way; followed, what is left is the
    // random walk's jitter against 5 mrad attitude noise.
    let (now, at_hover) = worst_error(true);
    assert!(
        now < 0.5 && at_hover < 0.5,
        "followed: {now}, {at_hover} rad/s^2"
    );
    let (now, _) = worst_error(false);
    assert!(now > 2.0, "held constant: {now} rad/s^2");
}

/// Rotor 0 makes 80 % of its command, and the commands make up for it: the
/// vehicle feels hover, the filter is told a fifth more on rotor 0 than it
/// makes. Read as a rotor's loss, the torque it finds accounts for the
/// missing thrust too, and the linear disturbance is the push alone; not
/// read so, the linear disturbance takes up the lost thrust.
#[test]
fn reads_a_weak_rotor_from_its_torque() {
    let q = quad();
    let (told_extra, lost_n) = weak_rotor(0);
    let config = |rotor_loss_thrust| {
        let mut c = EstimatorConfig::default();
        c.estimate_disturbance = true;
        c.adaptation = Adaptation::None;
        c.rotor_loss_thrust = rotor_loss_thrust;
        c
    };
    let (e, push) = run(&config(true), 10.0, told_extra);
    // The torque is estimated to a few per cent (0.2 rad/s^2 of about 9
    // at the default random walk, see `finds_the_unmodelled_acceleration`),
    // and the reading's dead band fades 2 / |alpha| off it: 2 of about 9
    // rad/s^2 at this torque.
    let faded = 1.0 - 2.0 / e.angular_disturbance_radps2().norm();
    assert_relative_eq!(e.lost_thrust_n(), faded * lost_n, max_relative = 0.05);
    // At the default random walk the steady error of the linear estimate
    // is 0.08 m/s^2 in the median and 0.13 at most (30 seeds, see
    // `finds_the_unmodelled_acceleration`); the lost lift alone would be
    // 0.61 m/s^2 in z.
    let d = e.disturbance_mps2();
    assert!((d - push).norm() < 0.15, "estimated {d:?}, push {push:?}");
    let (e, push) = run(&config(false), 10.0, told_extra);
    assert_eq!(e.lost_thrust_n(), 0.0);
    let m = q.params().mass_kg;
    let d = e.disturbance_mps2();
    assert!(
        (d[2] + lost_n / m).abs() < 0.15,
        "estimated {d:?}, lost {lost_n} N"
    );
    assert!(
        (d.xy() - push.xy()).norm() < 0.15,
        "estimated {d:?}, push {push:?}"
    );
}

/// A rotor that weakens after 3 s of hover: the torque it leaves shows in
/// the attitude innovations, and the fault detection re-opens the angular
/// disturbance, which then takes the torque up more than twice as fast as
/// the random walk does alone. Nothing is declared before the fault.
#[test]
fn a_sudden_torque_is_taken_up_at_once() {
    let (told_extra, _) = weak_rotor(1);
    let fault_s = 3.0;
    let take_up = |detection| {
        let config = {
            let mut c = EstimatorConfig::default();
            c.estimate_disturbance = true;
            c.angular_fault_detection = detection;
            c
        };
        let mut faults_before = None;
        let mut reached_s = None;
        let (e, _) = run_with(&config, 5.0, told_extra, fault_s, |t, e| {
            if t <= fault_s {
                faults_before = Some(e.angular_faults());
            }
            // Most of the torque (11.7 rad/s^2: a quarter of rotor 1's
            // hover thrust, told and not made).
            if reached_s.is_none() && e.angular_disturbance_radps2().norm() > 10.0 {
                reached_s = Some(t - fault_s);
            }
        });
        (
            reached_s.unwrap_or(f64::INFINITY),
            faults_before,
            e.angular_faults(),
        )
    };
    let (with_s, before, after) = take_up(Some(AngularFaultDetection::default()));
    let (without_s, _, none) = take_up(None);
    assert_eq!(before, Some(0), "false alarm before the fault");
    assert!(after >= 1);
    assert_eq!(none, 0);
    // Measured: declared 0.13 s after the fault, 10 rad/s^2 at 0.20 s;
    // 0.50 s at the random walk alone.
    assert!(with_s < 0.25, "10 rad/s^2 after {with_s} s");
    assert!(
        without_s > 2.0 * with_s,
        "{without_s} s without, {with_s} s with"
    );
}

/// A vehicle cruising at 1 m/s whose measurements arrive 50 ms late. Told
/// the delay, the filter's estimate of the present is unbiased; not told,
/// it trails the vehicle by the distance flown in the delay, 5 cm.
#[test]
fn compensates_the_measurement_delay() {
    let q = quad();
    let (dt, delay_steps) = (0.01, 5usize);
    let velocity = Vector3::new(1.0, 0.0, 0.0);
    let truth_at = |k: usize| {
        let mut s = Quadrotor::hover_state(&(velocity * (k as f64 * dt)));
        s.fixed_rows_mut::<3>(quad_model::VEL).copy_from(&velocity);
        s
    };
    let mut mean_lag = [0.0; 2];
    for (slot, delay_s) in [(0, 0.05), (1, 0.0)] {
        let config = {
            let mut c = EstimatorConfig::default();
            c.measurement_delay_s = delay_s;
            c
        };
        let mut rng = Rng::new(3);
        let pad = Vector3::new(4.0, 6.0, 0.1);
        let mut e =
            Estimator::new(&q, &config, &Vector3::zeros(), &quat::identity(), &pad).unwrap();
        let u = q.hover_input();
        let (mut sum, mut n) = (0.0, 0);
        for k in 1..=600usize {
            e.predict(&u, dt).unwrap();
            let seen = truth_at(k.saturating_sub(delay_steps));
            let noise = Vector3::from_fn(|_, _| 0.1 * rng.normal());
            e.update_vehicle_position(seen.fixed_rows::<3>(0) + noise)
                .unwrap();
            e.update_vehicle_attitude(&quat::identity()).unwrap();
            e.update_platform_position(pad).unwrap();
            if k > 400 {
                sum += e.vehicle()[0] - truth_at(k)[0];
                n += 1;
            }
        }
        mean_lag[slot] = sum / n as f64;
        // Bad input is refused and changes nothing, the held inputs included.
        let before = e.vehicle();
        assert!(e.predict(&u, f64::NAN).is_err());
        assert!(e.predict(&(u * f64::NAN), dt).is_err());
        assert_eq!(e.vehicle(), before);
    }
    // The mean over 2 s of a position estimate with ~2 cm of noise whose
    // errors stay correlated for about a second: about 1 cm of spread.
    assert!(mean_lag[0].abs() < 0.015, "told the delay: {mean_lag:?}");
    assert!((mean_lag[1] + 0.05).abs() < 0.015, "not told: {mean_lag:?}");
}

/// The platform velocity error 0.3 s after a platform cruising at 0.5 m/s
/// starts to accelerate at 2 m/s^2, under 0.086 m position noise at 100
/// Hz (the fault Monte Carlo's seed 770), with its own velocity measured
/// (sigma `velocity_sigma`) or not; `LanderConfig::robust`'s platform
/// model (constant acceleration, jerk 2 m/s^3).
fn velocity_error_after_a_step(velocity_sigma: Option<f64>) -> f64 {
    let q = quad();
    let mut rng = Rng::new(11);
    let config = {
        let mut c = EstimatorConfig::default();
        c.platform_model = PlatformModel::ConstantAcceleration;
        c.platform_manoeuvre_sigma = 2.0;
        c.platform_position_sigma_m = 0.086;
        c.platform_velocity_sigma_mps = velocity_sigma.unwrap_or(0.1);
        // What the platform's own velocity shows, without the detection of
        // a manoeuvre in its positions.
        c.platform_manoeuvre_detection = None;
        c
    };
    let hover = Vector3::new(0.0, 0.0, 2.0);
    let pad0 = Vector3::new(0.0, 0.0, 0.1);
    let mut e = Estimator::new(&q, &config, &hover, &quat::identity(), &pad0).unwrap();
    let (cruise_s, step_s, dt) = (6.0, 0.3, 0.01);
    let (v0, a) = (0.5, 2.0);
    let truth = |t: f64| {
        let late = (t - cruise_s).max(0.0);
        (
            pad0 + Vector3::x() * (v0 * t + 0.5 * a * late * late),
            Vector3::x() * (v0 + a * late),
        )
    };
    let noisy = |s: f64, rng: &mut Rng| Vector3::from_fn(|_, _| s * rng.normal());
    let steps = ((cruise_s + step_s) / dt).round() as usize;
    for k in 1..=steps {
        let t = k as f64 * dt;
        let (p, v) = truth(t);
        hover_step(&mut e, &mut rng, &hover, &p, 0.086, dt);
        if let Some(s) = velocity_sigma {
            e.update_platform_velocity(&(v + noisy(s, &mut rng)))
                .unwrap();
        }
    }
    (e.platform().velocity_mps - truth(cruise_s + step_s).1).norm()
}

#[test]
fn a_platform_velocity_measurement_shows_a_manoeuvre_at_once() {
    // Of the 0.6 m/s gained, the filter has taken up less than half from
    // the position alone (the README's seed 770: 0.4-0.6 m/s behind half
    // a second in), and all but a quarter with the velocity measured at
    // 0.05 m/s (the model's jerk of 2 m/s^3 still has to build the
    // acceleration: about 0.1 m/s behind).
    let blind = velocity_error_after_a_step(None);
    let told = velocity_error_after_a_step(Some(0.05));
    assert!(blind > 0.3, "position only: {blind} m/s behind");
    assert!(told < 0.15, "with velocity: {told} m/s behind");
}

/// A platform on a 1 m/s line that brakes to a stop or accelerates to
/// 2 m/s at `accel_mps2` from 20 s on (0: it holds its speed), its position
/// sampled at 10 Hz under 0.03 m of noise (RTK over a radio link), followed
/// with `LanderConfig::robust`'s platform model and `detection`: over the
/// 1.5 s from the change, the largest position error (m) and the RMS
/// velocity error (m/s); the manoeuvres declared.
fn after_a_platform_manoeuvre(
    detection: Option<ManoeuvreDetection>,
    accel_mps2: f64,
) -> (f64, f64, u32) {
    after_a_platform_manoeuvre_watched(detection, accel_mps2, true)
}

/// [`after_a_platform_manoeuvre`], the estimator told whether to watch.
fn after_a_platform_manoeuvre_watched(
    detection: Option<ManoeuvreDetection>,
    accel_mps2: f64,
    watch: bool,
) -> (f64, f64, u32) {
    let q = quad();
    let mut rng = Rng::new(17);
    let sigma = 0.03;
    let mut c = EstimatorConfig::default();
    c.platform_model = PlatformModel::ConstantAcceleration;
    c.platform_manoeuvre_sigma = 2.0;
    c.platform_position_sigma_m = sigma;
    c.platform_manoeuvre_detection = detection;
    let hover = Vector3::new(0.0, 0.0, 2.0);
    let pad0 = Vector3::new(0.0, 0.0, 0.1);
    let mut e = Estimator::new(&q, &c, &hover, &quat::identity(), &pad0).unwrap();
    e.watch_platform_manoeuvres(watch);
    let (change_s, window_s, dt) = (20.0, 1.5, 0.01);
    let truth = |t: f64| {
        let late = (t - change_s).max(0.0);
        let changing = late.min(if accel_mps2 == 0.0 {
            0.0
        } else {
            1.0 / accel_mps2.abs()
        });
        let v = 1.0 + accel_mps2 * changing;
        let x =
            t - late + changing + 0.5 * accel_mps2 * changing * changing + v * (late - changing);
        (pad0 + Vector3::x() * x, Vector3::x() * v)
    };
    let (mut worst_m, mut sum, mut n) = (0.0_f64, 0.0, 0);
    for k in 1..=((change_s + window_s) / dt).round() as usize {
        let t = k as f64 * dt;
        let (p, v) = truth(t);
        let mut noisy = |s: f64| Vector3::from_fn(|_, _| s * rng.normal());
        e.predict(&q.hover_input(), dt).unwrap();
        e.update_vehicle_position(hover + noisy(0.1)).unwrap();
        e.update_vehicle_attitude(&quat::identity()).unwrap();
        if k % 10 == 0 {
            e.update_platform_position(p + noisy(sigma)).unwrap();
        }
        if t > change_s {
            worst_m = worst_m.max((e.platform().position_m - p).norm());
            sum += (e.platform().velocity_mps - v).norm_squared();
            n += 1;
        }
    }
    (worst_m, (sum / n as f64).sqrt(), e.platform_manoeuvres())
}

#[test]
fn a_manoeuvre_in_the_platform_positions_reopens_its_motion() {
    let seen = |accel| after_a_platform_manoeuvre(Some(ManoeuvreDetection::default()), accel);
    // Braking to a stop at 2 m/s^2: the quiet model alone trails it, its
    // gate refusing the samples that show it until its reopening forces
    // one in, the pad's estimate half a metre off; re-opened, less than
    // half that, and its velocity nearer.
    let (blind_m, blind_mps, _) = after_a_platform_manoeuvre(None, -2.0);
    let (seen_m, seen_mps, declared) = seen(-2.0);
    assert!(blind_m > 0.4, "braking unseen: {blind_m} m off");
    assert!(seen_m < 0.55 * blind_m, "braking seen: {seen_m} m off");
    assert!(
        seen_mps < 0.9 * blind_mps,
        "braking: {seen_mps} against {blind_mps} m/s"
    );
    assert!(declared >= 1);
    // Accelerating to twice its speed: the quiet model keeps its samples
    // and trails by 8 cm; re-opened, no worse.
    let (blind_m, _, _) = after_a_platform_manoeuvre(None, 2.0);
    let (seen_m, _, declared) = seen(2.0);
    assert!(
        seen_m <= blind_m + 0.01,
        "accelerating: {seen_m} against {blind_m} m"
    );
    assert!(declared >= 1);
    // Not watched (the lander away from a descent): as if unseen.
    let unwatched =
        after_a_platform_manoeuvre_watched(Some(ManoeuvreDetection::default()), -2.0, false);
    assert_eq!(unwatched, after_a_platform_manoeuvre(None, -2.0));
    // A platform that holds its line for 21.5 s: nothing declared.
    let (_, steady_mps, declared) = seen(0.0);
    assert_eq!(
        declared, 0,
        "false alarms on a straight line ({steady_mps} m/s RMS)"
    );
}

/// The platform velocity error (RMS, m/s) of `config` over 20 s to 60 s
/// on the horizontal path `truth` (position and velocity at a time),
/// positions under 0.072 m of noise at 100 Hz.
fn velocity_error_on(
    config: &EstimatorConfig,
    truth: impl Fn(f64) -> (Vector3<f64>, Vector3<f64>),
) -> f64 {
    let q = quad();
    let mut rng = Rng::new(23);
    let hover = Vector3::new(0.0, 0.0, 2.0);
    let mut e = Estimator::new(&q, config, &hover, &quat::identity(), &truth(0.0).0).unwrap();
    let (mut sum, mut n) = (0.0, 0);
    for k in 1..=6000 {
        let t = k as f64 * 0.01;
        let (p, v) = truth(t);
        hover_step(&mut e, &mut rng, &hover, &p, 0.072, 0.01);
        if t > 20.0 {
            sum += (e.platform().velocity_mps - v).norm_squared();
            n += 1;
        }
    }
    (sum / n as f64).sqrt()
}

#[test]
fn a_platform_judged_steady_or_manoeuvring_follows_circles_and_figure_eights() {
    // A 1.4 m/s circle of radius 2.1 m, and a 4.2 m figure-eight lapped in
    // 12.6 s (up to 1.5 m/s and 1.4 m/s^2, its turn reversing twice a lap).
    let circle = |t: f64| {
        let (s, c) = (t / 1.5).sin_cos();
        (
            Vector3::new(2.1 * s, 2.1 * (1.0 - c), 0.1),
            Vector3::new(c, s, 0.0) * 1.4,
        )
    };
    let eight = |t: f64| {
        let (a, w) = (2.1, std::f64::consts::TAU / 12.6);
        let (s, c) = (w * t).sin_cos();
        let (s2, c2) = (2.0 * w * t).sin_cos();
        (
            Vector3::new(a * s, 0.5 * a * s2, 0.1),
            Vector3::new(a * c, a * c2, 0.0) * w,
        )
    };
    let with = |model, manoeuvre_sigma| {
        let mut c = EstimatorConfig::default();
        c.platform_model = model;
        c.platform_manoeuvre_sigma = manoeuvre_sigma;
        c.platform_position_sigma_m = 0.072;
        c
    };
    // Constant acceleration at robust's former jerk of 2 m/s^3, and both
    // regimes: holding course at that jerk, manoeuvring at 4.
    let plain = with(PlatformModel::ConstantAcceleration, 2.0);
    let judged = with(PlatformModel::SteadyOrManoeuvring, 4.0);
    let (plain_circle, judged_circle) = (
        velocity_error_on(&plain, circle),
        velocity_error_on(&judged, circle),
    );
    let (plain_eight, judged_eight) = (
        velocity_error_on(&plain, eight),
        velocity_error_on(&judged, eight),
    );
    // A model of the circle is left with the noise alone (about 0.07 m/s
    // on a straight line); the constant acceleration trails it by twice that.
    assert!(
        judged_circle < 0.6 * plain_circle,
        "circle: judged {judged_circle}, constant acceleration {plain_circle} m/s"
    );
    // On the eight the manoeuvring model carries it: no worse.
    assert!(
        judged_eight < plain_eight,
        "eight: judged {judged_eight}, constant acceleration {plain_eight} m/s"
    );
}

/// The mean platform acceleration error over the last 5 s of 15 s on a
/// 1.4 m/s circle of radius 2.1 m (a turn rate of 0.67 rad/s), positions
/// under 0.07 m of noise at 100 Hz: `model` with its own noise figures.
fn acceleration_error_on_a_circle(model: PlatformModel, manoeuvre_sigma: f64) -> f64 {
    let q = quad();
    let mut rng = Rng::new(17);
    let config = {
        let mut c = EstimatorConfig::default();
        c.platform_model = model;
        c.platform_manoeuvre_sigma = manoeuvre_sigma;
        c.platform_position_sigma_m = 0.07;
        c
    };
    let (radius, speed, dt) = (2.1, 1.4, 0.01);
    let w = speed / radius;
    let truth = |t: f64| {
        let (s, c) = (w * t).sin_cos();
        let p = Vector3::new(radius * c, radius * s, 0.1);
        (p, Vector3::new(-c, -s, 0.0) * (speed * w))
    };
    let hover = Vector3::new(0.0, 0.0, 2.0);
    let mut e = Estimator::new(&q, &config, &hover, &quat::identity(), &truth(0.0).0).unwrap();
    let (mut sum, mut n) = (0.0, 0);
    for k in 1..=1500 {
        let t = k as f64 * dt;
        let (p, a) = truth(t);
        hover_step(&mut e, &mut rng, &hover, &p, 0.07, dt);
        if t > 10.0 {
            sum += (e.platform().acceleration_mps2 - a).norm();
            n += 1;
        }
    }
    sum / n as f64
}

#[test]
fn a_coordinated_turn_follows_a_circle_the_acceleration_model_trails() {
    // The centripetal acceleration is 0.93 m/s^2. The constant-acceleration
    // model (robust's former jerk of 2 m/s^3) sees its direction turn only
    // through noisy positions and trails it by about half its size; the
    // turn model holds the turn rate, and the acceleration turns with the
    // velocity.
    let trailing = acceleration_error_on_a_circle(PlatformModel::ConstantAcceleration, 2.0);
    let turning = acceleration_error_on_a_circle(PlatformModel::CoordinatedTurn, 0.5);
    assert!(turning < 0.25, "coordinated turn: {turning} m/s^2 off");
    assert!(
        turning < 0.5 * trailing,
        "turn {turning}, acceleration {trailing} m/s^2 off"
    );
}

/// One step of `dt` of the paper's vehicle hovering at `hover` (its
/// position measured under 0.1 m of noise, its attitude exactly) over a
/// platform at `platform_m`, measured under `platform_sigma_m`.
fn hover_step(
    e: &mut Estimator,
    rng: &mut Rng,
    hover: &Vector3<f64>,
    platform_m: &Vector3<f64>,
    platform_sigma_m: f64,
    dt: f64,
) {
    hover_step_reported(e, rng, hover, platform_m, platform_sigma_m, None, dt);
}

/// [`hover_step`], the platform's sample reporting `accuracy_m`.
fn hover_step_reported(
    e: &mut Estimator,
    rng: &mut Rng,
    hover: &Vector3<f64>,
    platform_m: &Vector3<f64>,
    platform_sigma_m: f64,
    accuracy_m: Option<f64>,
    dt: f64,
) {
    let mut noisy = |s: f64| Vector3::from_fn(|_, _| s * rng.normal());
    e.predict(&quad().hover_input(), dt).unwrap();
    e.update_vehicle_position(hover + noisy(0.1)).unwrap();
    e.update_vehicle_attitude(&quat::identity()).unwrap();
    e.update_platform_position(PositionFix {
        position_m: platform_m + noisy(platform_sigma_m),
        accuracy_m: accuracy_m.map(|a| Vector2::new(a, a)),
    })
    .unwrap();
}

/// The pad's error and sigma, m, over the last second of each 2 s block
/// of a pad at rest whose receiver alternates between an RTK fix (1 cm)
/// and a float solution (30 cm), reporting its accuracy with each sample
/// when `reported`: `(rms error in the fixed blocks, in the float blocks,
/// largest sigma the filter gave in the fixed blocks)`.
fn pad_error_through_fix_changes(reported: bool) -> (f64, f64, f64) {
    let (hover, pad) = (Vector3::new(0.0, 0.0, 3.0), Vector3::new(2.0, 1.0, 0.0));
    let mut rng = Rng::new(17);
    let q = quad();
    let mut e = Estimator::new(
        &q,
        &EstimatorConfig::default(),
        &hover,
        &quat::identity(),
        &pad,
    )
    .unwrap();
    let (mut fixed, mut float, mut fixed_sigma) = ((0.0, 0), (0.0, 0), 0.0f64);
    for k in 0..1200 {
        let t = k as f64 * 0.01;
        let sigma = if ((t / 2.0) as usize).is_multiple_of(2) {
            0.01
        } else {
            0.3
        };
        let report = reported.then_some(sigma);
        hover_step_reported(&mut e, &mut rng, &hover, &pad, sigma, report, 0.01);
        if t % 2.0 < 1.0 {
            continue;
        }
        let err2 = (e.platform().position_m - pad).norm_squared();
        let block = if sigma < 0.1 { &mut fixed } else { &mut float };
        *block = (block.0 + err2, block.1 + 1);
        if sigma < 0.1 {
            fixed_sigma = fixed_sigma.max(e.platform_sigma().position_m.max());
        }
    }
    let rms = |(sum, n): (f64, usize)| (sum / n as f64).sqrt();
    (rms(fixed), rms(float), fixed_sigma)
}

#[test]
fn reported_accuracies_weight_each_sample() {
    let (fixed, float, sigma) = pad_error_through_fix_changes(true);
    let (fixed_blind, float_blind, _) = pad_error_through_fix_changes(false);
    // Told of each change, the filter averages 1 cm samples in the fixed
    // blocks and all but ignores the float ones; its own sigma says so.
    assert!(fixed < 0.01, "{fixed} m in the fixed blocks");
    assert!(sigma < 0.01, "sigma {sigma} m in the fixed blocks");
    assert!(fixed < 0.5 * fixed_blind, "{fixed} against {fixed_blind} m");
    assert!(float < float_blind, "{float} against {float_blind} m");
}

/// A vehicle hovering for 6 s over a pad that sends its velocity,
/// `velocity(k)` at tick `k`, at 8 Hz under 2 cm/s of noise; `watch` sees
/// each tick, the estimate and whether that tick's velocity sample was
/// rejected (none without one).
fn hover_over_sent_velocity(
    c: &EstimatorConfig,
    seed: u64,
    velocity: impl Fn(usize) -> f64,
    mut watch: impl FnMut(usize, &Estimator, Option<bool>),
) {
    let (hover, pad) = (Vector3::new(0.0, 0.0, 3.0), Vector3::new(2.0, 1.0, 0.0));
    let mut rng = Rng::new(seed);
    let q = quad();
    let mut e = Estimator::new(&q, c, &hover, &quat::identity(), &pad).unwrap();
    for k in 0..600usize {
        e.predict(&q.hover_input(), 0.01).unwrap();
        e.update_vehicle_position(hover + Vector3::from_fn(|_, _| 0.01 * rng.normal()))
            .unwrap();
        e.update_vehicle_attitude(&quat::identity()).unwrap();
        let rejected = k.is_multiple_of(12).then(|| {
            let v =
                Vector3::new(velocity(k), 0.0, 0.0) + Vector3::from_fn(|_, _| 0.02 * rng.normal());
            e.update_platform_velocity(&v).unwrap().rejected
        });
        watch(k, &e, rejected);
    }
}

/// Rejections of an 8 Hz platform velocity that stepped by 1 m/s (the
/// estimate left behind by a sudden manoeuvre) before its gate reopens.
fn rejections_of_a_stepped_velocity(agreeing: u32) -> usize {
    let mut c = EstimatorConfig::default();
    c.platform_gate_reopen_agreeing = agreeing;
    let mut rejected = 0;
    let step = |k: usize| if k < 400 { 0.0 } else { 1.0 };
    hover_over_sent_velocity(&c, 23, step, |_, _, r| {
        rejected += usize::from(r == Some(true));
    });
    rejected
}

/// A platform velocity at 8 Hz that the estimate has lost is rejoined
/// after one rejected sample that the next agrees with (an eighth of a
/// second), not after five in a row (more than half a second).
#[test]
fn a_slow_platform_velocity_is_rejoined_after_one_agreeing_rejection() {
    let c = EstimatorConfig::default();
    assert_eq!(
        rejections_of_a_stepped_velocity(c.platform_gate_reopen_agreeing),
        1
    );
    assert_eq!(
        rejections_of_a_stepped_velocity(0),
        c.gate_reopen_after as usize
    );
}

/// A lone 1 m/s outlier in an 8 Hz platform velocity is rejected, and the
/// estimate does not follow it: the sample after it does not agree.
#[test]
fn a_lone_platform_velocity_outlier_is_not_followed() {
    let mut worst_mps = 0.0f64;
    let outlier = |k: usize| if k == 408 { 1.0 } else { 0.0 };
    hover_over_sent_velocity(&EstimatorConfig::default(), 29, outlier, |k, e, r| {
        if let Some(rejected) = r {
            assert_eq!(rejected, k == 408, "sample at tick {k}");
        }
        if k > 300 {
            worst_mps = worst_mps.max(e.platform().velocity_mps.norm());
        }
    });
    assert!(worst_mps < 0.1, "{worst_mps} m/s");
}

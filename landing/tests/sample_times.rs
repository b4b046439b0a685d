//! Time-stamped samples in the estimator: a late sample within the fusion
//! horizon gives exactly the estimate it gives on time, in any order of
//! arrival; an older one is refused and changes nothing.

use landing::estimator::{
    Estimator, EstimatorConfig, Fusion, LatePlatformSamples, Measurement, PlatformModel,
    PositionFix,
};
use nalgebra::{Vector2, Vector3, Vector4};
use quad_model::{Input, QuadParams, Quadrotor, quat};

const DT_S: f64 = 0.01;
const HORIZON_S: f64 = 0.1;

/// A repeatable noise in (-1, 1) (a linear congruential generator).
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn vector(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.next(), self.next(), self.next()) * sigma
    }
}

/// One step's samples: vehicle position and attitude, platform position
/// (a pad driving a curve) and velocity, each with noise; the vehicle's
/// position with its reported accuracy.
fn samples(k: usize, noise: &mut Noise) -> [Measurement; 4] {
    let t = k as f64 * DT_S;
    let pad = Vector3::new(2.0 + 0.8 * t, 0.5 * (0.4 * t).sin(), 0.0);
    let pad_v = Vector3::new(0.8, 0.2 * (0.4 * t).cos(), 0.0);
    let q = quat::normalized(&Vector4::new(
        1.0,
        0.01 * noise.next(),
        0.01 * noise.next(),
        0.0,
    ))
    .unwrap();
    [
        // With a reported accuracy that varies, as a GNSS receiver's does.
        Measurement::VehiclePosition(PositionFix {
            position_m: Vector3::new(0.0, 0.0, 1.0) + noise.vector(0.02),
            accuracy_m: Some(Vector2::new(0.025 + 0.01 * noise.next(), 0.04)),
        }),
        Measurement::VehicleAttitude(q),
        Measurement::PlatformPosition((pad + noise.vector(0.03)).into()),
        Measurement::PlatformVelocity(pad_v + noise.vector(0.05)),
    ]
}

fn estimator() -> (Estimator, Input) {
    let quad = Quadrotor::new(QuadParams::paper()).unwrap();
    let mut config = EstimatorConfig::default();
    config.platform_model = PlatformModel::ConstantAcceleration;
    config.estimate_disturbance = true;
    config.fusion_horizon_s = HORIZON_S;
    let e = Estimator::new(
        &quad,
        &config,
        &Vector3::new(0.0, 0.0, 1.0),
        &quat::identity(),
        &Vector3::new(2.0, 0.0, 0.0),
    )
    .unwrap();
    (e, quad.hover_input())
}

/// Flies 3 s; `delivery(k)` says at which steps (with which ages) step
/// `k`'s samples arrive: the order within a step is the one given.
fn fly(delivery: impl Fn(usize) -> Vec<(usize, usize)>) -> Estimator {
    let (mut e, hover) = estimator();
    let mut noise = Noise(7);
    let all: Vec<[Measurement; 4]> = (0..=300).map(|k| samples(k, &mut noise)).collect();
    for k in 1..=300 {
        e.predict(&hover, DT_S).unwrap();
        // (step taken, sensor) pairs arriving now.
        for (taken, sensor) in delivery(k) {
            let age = (k - taken) as f64 * DT_S;
            let fused = e.fuse(all[taken][sensor], age).unwrap();
            assert!(
                !matches!(fused, Fusion::TooOld | Fusion::QueueFull),
                "{fused:?}"
            );
        }
    }
    e
}

fn assert_same(a: &Estimator, b: &Estimator) {
    let (va, vb) = (a.vehicle(), b.vehicle());
    let (pa, pb) = (a.platform(), b.platform());
    for i in 0..13 {
        assert!(
            (va[i] - vb[i]).abs() < 1e-9,
            "vehicle {i}: {} {}",
            va[i],
            vb[i]
        );
    }
    assert!((pa.position_m - pb.position_m).norm() < 1e-9);
    assert!((pa.velocity_mps - pb.velocity_mps).norm() < 1e-9);
    assert!((pa.acceleration_mps2 - pb.acceleration_mps2).norm() < 1e-9);
}

/// Every sensor's sample of step `k`, on time.
fn on_time(k: usize) -> Vec<(usize, usize)> {
    (0..4).map(|s| (k, s)).collect()
}

#[test]
fn a_late_sample_gives_the_estimate_it_gives_on_time() {
    let reference = fly(on_time);
    // The platform's samples arrive 60 ms late (a radio link), the
    // vehicle's on time.
    let late = fly(|k| {
        let mut d = vec![(k, 0), (k, 1)];
        if k > 6 {
            d.extend([(k - 6, 2), (k - 6, 3)]);
        }
        d
    });
    assert_same(&reference, &late);
}

#[test]
fn samples_out_of_order_within_the_horizon_are_fused_in_the_order_taken() {
    let reference = fly(on_time);
    // The platform's samples in pairs, 20 and 30 ms late, the newer first.
    let shuffled = fly(|k| {
        let mut d = vec![(k, 0), (k, 1)];
        if k % 2 == 0 && k >= 4 {
            d.extend([(k - 2, 2), (k - 3, 2), (k - 2, 3), (k - 3, 3)]);
        }
        d
    });
    assert_same(&reference, &shuffled);
}

#[test]
fn a_sample_older_than_the_horizon_is_refused_and_changes_nothing() {
    let mut e = fly(on_time);
    let before = (e.vehicle(), e.platform(), e.queued());
    let old = Measurement::VehiclePosition(Vector3::new(9.0, 9.0, 0.0).into());
    assert_eq!(e.fuse(old, HORIZON_S + 0.02).unwrap(), Fusion::TooOld);
    let pad = Measurement::PlatformPosition(Vector3::new(9.0, 9.0, 0.0).into());
    let too_far = HORIZON_S + EstimatorConfig::default().max_platform_shift_s + 0.02;
    assert_eq!(e.fuse(pad, too_far).unwrap(), Fusion::TooOld);
    assert_eq!((e.vehicle(), e.platform(), e.queued()), before);
    assert!(e.fuse(old, -0.01).is_err());
    assert!(e.fuse(old, f64::NAN).is_err());
    assert_eq!((e.vehicle(), e.platform(), e.queued()), before);
}

#[test]
fn a_constant_delay_is_a_horizon_with_every_sample_that_old() {
    // Unstamped samples under `measurement_delay_s` are fused at the filter
    // step at once, as stamped ones of exactly that age.
    let (mut e, hover) = estimator();
    for _ in 0..50 {
        e.predict(&hover, DT_S).unwrap();
    }
    let mut f = Noise(3);
    let z = Measurement::PlatformPosition((Vector3::new(2.0, 0.0, 0.0) + f.vector(0.03)).into());
    assert!(matches!(e.fuse(z, HORIZON_S).unwrap(), Fusion::Fused(_)));
    assert_eq!(e.fuse(z, 0.5 * HORIZON_S).unwrap(), Fusion::Queued);
}

/// A platform sample older than the filter is compared with the platform's
/// state predicted back to when it was taken: on a pad the filter has
/// followed, the sample where the pad was 0.2 s before the filter's time
/// has (nearly) no innovation; the same sample fused as if taken at the
/// filter's time would be 0.16 m off.
#[test]
fn a_platform_sample_older_than_the_horizon_is_compared_where_the_pad_was() {
    let mut e = fly(on_time);
    let t_filter = 300.0 * DT_S - HORIZON_S;
    let back_s = 0.2;
    let t = t_filter - back_s;
    let pad_then = Vector3::new(2.0 + 0.8 * t, 0.5 * (0.4 * t).sin(), 0.0);
    let sample = Measurement::PlatformPosition(pad_then.into());
    match e.fuse(sample, HORIZON_S + back_s).unwrap() {
        Fusion::Shifted(r) => assert!(r.innovation.norm() < 0.03, "{:?}", r.innovation),
        other => panic!("{other:?}"),
    }
    let pad_now = Vector3::new(2.0 + 0.8 * t_filter, 0.5 * (0.4 * t_filter).sin(), 0.0);
    assert!((pad_now - pad_then).norm() > 0.15);
}

/// A pad at 1 m/s that brakes at 2 m/s^2 to a stop at 2 s, and its velocity.
fn braking_pad(t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let (t_brake, a) = (1.5, 2.0);
    let d = (t - t_brake).clamp(0.0, 0.5);
    let s = t.min(t_brake) + d - 0.5 * a * d * d;
    let v = 1.0 - a * d;
    (Vector3::new(2.0 + s, 0.0, 0.0), Vector3::new(v, 0.0, 0.0))
}

/// Flies the braking pad 4 s with its position and velocity at 8 Hz, each
/// delivered 0.25 s after it was taken, the filter `horizon_s` behind, the
/// later ones fused as `late`; the platform's estimated velocity now at
/// every step, m/s.
fn braking_velocity_estimates(horizon_s: f64, late: LatePlatformSamples) -> Vec<Vector3<f64>> {
    let quad = Quadrotor::new(QuadParams::paper()).unwrap();
    let mut config = EstimatorConfig::default();
    config.platform_model = PlatformModel::ConstantAcceleration;
    config.platform_manoeuvre_sigma = 2.0;
    config.platform_manoeuvre_detection = None;
    config.fusion_horizon_s = horizon_s;
    config.max_platform_shift_s = 0.3;
    config.late_platform_samples = late;
    let at = |p| Measurement::VehiclePosition(PositionFix::from(p));
    let vehicle = Vector3::new(0.0, 0.0, 1.0);
    let mut e = Estimator::new(
        &quad,
        &config,
        &vehicle,
        &quat::identity(),
        &braking_pad(0.0).0,
    )
    .unwrap();
    let hover = quad.hover_input();
    let mut noise = Noise(11);
    let (every, late) = (12, 25);
    (1..=400)
        .map(|k| {
            e.predict(&hover, DT_S).unwrap();
            e.fuse(at(vehicle), 0.0).unwrap();
            if k >= late && (k - late) % every == 0 {
                let (p, v) = braking_pad((k - late) as f64 * DT_S);
                let age_s = late as f64 * DT_S;
                let z = Measurement::PlatformPosition((p + noise.vector(0.02)).into());
                e.fuse(z, age_s).unwrap();
                e.fuse(Measurement::PlatformVelocity(v + noise.vector(0.03)), age_s)
                    .unwrap();
            }
            e.platform().velocity_mps
        })
        .collect()
}

/// A platform link 0.25 s late, past a fusion horizon of 0.02 s: each
/// sample is compared with the platform's state predicted back to when it
/// was taken. Through a pad that brakes to a stop, the estimate stays within
/// 4 cm/s of the one a filter held back to the link's latency gives, which
/// fuses every sample at its own step (exact; the retrodiction leaves out
/// only the process noise over the sample's age). Moved forward along the
/// estimated motion instead ([`LatePlatformSamples::Shifted`]), every sample
/// carries the estimate's own velocity and acceleration back into it: more
/// than 0.15 m/s off the exact estimate, ringing after the stop.
#[test]
fn a_late_platform_link_follows_a_pad_that_brakes_as_a_filter_that_waited() {
    let exact = braking_velocity_estimates(0.25, LatePlatformSamples::Retrodicted);
    let off_exact = |late| {
        braking_velocity_estimates(0.02, late)
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
    };
    let retrodicted = off_exact(LatePlatformSamples::Retrodicted);
    assert!(
        retrodicted < 0.04,
        "{retrodicted} m/s from the exact estimate"
    );
    let shifted = off_exact(LatePlatformSamples::Shifted);
    assert!(
        shifted > 0.15,
        "shifted: {shifted} m/s from the exact estimate"
    );
}

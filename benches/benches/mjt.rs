//! `mjt/*`: plan + full feasibility check of typical landing descents, and
//! the shortest-feasible-duration search.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use mjt::{
    BoundaryState, DeckProfile, TorqueModel, Trajectory, VehicleLimits, check,
    shortest_feasible_duration,
};
use nalgebra::Vector3;

/// The paper's vehicle (rotors 0.5-11.5 N), with the torque bound enabled.
fn limits() -> VehicleLimits {
    VehicleLimits {
        mass_kg: 2.3,
        gravity_mps2: 9.8,
        thrust_min_n: 2.0,
        thrust_max_n: 46.0,
        tilt_max_rad: 35f64.to_radians(),
        body_rate_max_radps: 3.0,
        // Single-axis authority of the paper vehicle at hover is about 3.6 N m
        // roll/pitch and 0.33 N m yaw; the box keeps a margin below that.
        torque_max_nm: Vector3::new(2.0, 2.0, 0.3),
        torque_model: Some(TorqueModel {
            inertia_norm_kgm2: 0.06,
            kappa0: 0.5,
            kappa1: 0.2,
            kappa2: 0.1,
        }),
    }
}

/// Eight descents of 1.5 s from 0.6-1.4 m above a pad moving at up to
/// 0.5 m/s, with the vehicle up to 0.3 m off and 0.2 m/s out of sync.
fn descents() -> Vec<(BoundaryState, BoundaryState)> {
    (0..8)
        .map(|k| {
            let f = k as f64 / 7.0;
            let pad_v = Vector3::new(0.5 * f - 0.1, 0.3 * (1.0 - f), 0.0);
            let start = BoundaryState {
                position_m: Vector3::new(0.3 * f, -0.2 + 0.1 * f, 0.7 + 0.8 * f),
                velocity_mps: pad_v + Vector3::new(0.2 - 0.4 * f, 0.1, -0.1 * f),
                acceleration_mps2: Vector3::new(0.1, -0.1 * f, 0.0),
            };
            let end = BoundaryState::new(pad_v * 1.5 + Vector3::new(0.0, 0.0, 0.1), pad_v);
            (start, end)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let lim = limits();
    let deck = DeckProfile::new(0.1, 0.0, 0.0, 0.0, 0.0).expect("finite");
    let cases = descents();
    let mut g = c.benchmark_group("mjt");
    let mut k = 0;
    g.bench_function("plan_check", |b| {
        b.iter(|| {
            k = (k + 1) % cases.len();
            let (s, e) = &cases[k];
            let traj = Trajectory::new(black_box(s), black_box(e), 1.5).expect("valid");
            check(&traj, &lim, Some(&deck)).expect("valid limits")
        })
    });
    g.bench_function("plan", |b| {
        b.iter(|| {
            k = (k + 1) % cases.len();
            let (s, e) = &cases[k];
            Trajectory::new(black_box(s), black_box(e), 1.5)
        })
    });
    g.bench_function("shortest_duration", |b| {
        b.iter(|| {
            k = (k + 1) % cases.len();
            let (s, e) = cases[k];
            let target = |t: f64| BoundaryState {
                position_m: e.position_m + e.velocity_mps * (t - 1.5),
                ..e
            };
            // 10 ms resolution: one tick of the 100 Hz controller that flies it.
            shortest_feasible_duration(black_box(&s), target, &lim, Some(&deck), 0.3, 4.0, 1e-2)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

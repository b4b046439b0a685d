//! `landing/*`: the whole per-tick call of the lander (joint estimator,
//! phase logic, descent planning, NMPC with N = 80, command), replaying the
//! measurements of the paper's simulated landing in order from the first
//! tick (a fresh lander each pass), with the paper's input weight and with
//! the one an IMU's configuration flies; and the joint estimator's share of a
//! tick on its own (predict, then updates with vehicle position, vehicle
//! attitude and platform position): the paper's, `robust()`'s, and
//! `robust()`'s with the platform judged steady or manoeuvring.

use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use landing::config::IMU_INPUT_WEIGHT;
use landing::estimator::{Estimator, PlatformModel};
use landing::{Lander, LanderConfig};
use landing_sim::tracking::record_landing_inputs;
use nalgebra::SMatrix;
use quad_model::Quadrotor;

fn lander_tick(c: &mut Criterion) {
    lander_tick_with(c, "landing/tick_n80", LanderConfig::default());
    // The input weight an IMU's configuration flies (`with_imu`): a stiffer
    // NMPC whose QPs take more iterations.
    let mut stiff = LanderConfig::default();
    stiff.input_weight = SMatrix::identity() * IMU_INPUT_WEIGHT;
    lander_tick_with(c, "landing/tick_n80_imu_input_weight", stiff);
}

fn lander_tick_with(c: &mut Criterion, name: &str, config: LanderConfig) {
    let inputs = record_landing_inputs(1).expect("the paper's landing flies");
    let mut lander = Lander::new(config.clone()).expect("valid");
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if k == inputs.len() {
                    lander = Lander::new(config.clone()).expect("valid");
                    k = 0;
                }
                let start = Instant::now();
                let out = lander.tick(&inputs[k]).expect("recorded input is valid");
                total += start.elapsed();
                std::hint::black_box(out);
                k += 1;
            }
            total
        })
    });
}

fn estimator_tick(c: &mut Criterion) {
    estimator_tick_with(c, "landing/estimator_tick", LanderConfig::default());
    // The constant-acceleration platform and the disturbances; then the
    // platform judged steady or manoeuvring.
    let robust = LanderConfig::robust();
    estimator_tick_with(c, "landing/estimator_tick_robust", robust.clone());
    let mut judged = robust;
    judged.estimator.platform_model = PlatformModel::SteadyOrManoeuvring;
    judged.estimator.platform_manoeuvre_sigma = 4.0;
    estimator_tick_with(c, "landing/estimator_tick_steady_or_manoeuvring", judged);
}

fn estimator_tick_with(c: &mut Criterion, name: &str, config: LanderConfig) {
    let inputs = record_landing_inputs(1).expect("the paper's landing flies");
    let quad = Quadrotor::new(config.vehicle.clone()).expect("valid");
    let first = &inputs[0];
    let new = || {
        Estimator::new(
            &quad,
            &config.estimator,
            &first.vehicle_position_m.expect("first tick measures"),
            &first.vehicle_attitude.expect("first tick measures"),
            &first.platform_position_m.expect("first tick measures"),
        )
        .expect("valid")
    };
    let mut estimator = new();
    let hover = quad.hover_input();
    let mut k = 1;
    c.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if k == inputs.len() {
                    estimator = new();
                    k = 1;
                }
                let inp = &inputs[k];
                let start = Instant::now();
                let _ = estimator.predict(&hover, config.control_period_s);
                if let Some(z) = inp.vehicle_position_m {
                    let _ = estimator.update_vehicle_position(z);
                }
                if let Some(z) = inp.vehicle_attitude {
                    let _ = estimator.update_vehicle_attitude(&z);
                }
                if let Some(z) = inp.platform_position_m {
                    let _ = estimator.update_platform_position(z);
                }
                total += start.elapsed();
                k += 1;
            }
            total
        })
    });
}

criterion_group!(benches, lander_tick, estimator_tick);
criterion_main!(benches);

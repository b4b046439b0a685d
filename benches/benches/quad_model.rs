//! `quad_model/*`: one RK4 step and the discrete Jacobians of the paper's vehicle.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use quad_model::{Input, QuadParams, Quadrotor, quat};

fn bench(c: &mut Criterion) {
    let quad = Quadrotor::new(QuadParams::paper()).expect("paper preset is valid");
    // A tilted, spinning, moving state: no zero entries for the arithmetic to skip.
    let mut s = Quadrotor::hover_state(&Vector3::new(1.0, -2.0, 3.0));
    s.fixed_rows_mut::<4>(quad_model::QUAT)
        .copy_from(&quat::from_euler(0.2, -0.1, 0.7));
    s.fixed_rows_mut::<3>(quad_model::VEL)
        .copy_from(&Vector3::new(0.5, -0.3, 0.2));
    s.fixed_rows_mut::<3>(quad_model::RATE)
        .copy_from(&Vector3::new(0.3, 0.2, -0.1));
    let u = Input::new(24.0, 0.05, -0.03, 0.01);
    let dt = 0.01;
    let mut g = c.benchmark_group("quad_model");
    g.bench_function("rk4_step", |b| {
        b.iter(|| quad.step(black_box(&s), black_box(&u), black_box(dt)))
    });
    g.bench_function("step_jacobians", |b| {
        b.iter(|| quad.step_jacobians(black_box(&s), black_box(&u), black_box(dt)))
    });
    g.bench_function("step_tangent_jacobians", |b| {
        b.iter(|| quad.step_tangent_jacobians(black_box(&s), black_box(&u), black_box(dt)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

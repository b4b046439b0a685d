//! `nmpc/*`: one full controller tick (shift, linearise, condense, solve)
//! on the paper's problem, replaying a closed-loop tracking run: the vehicle
//! starts hovering at the origin, the reference moves along +x at 0.5 m/s
//! from 2 m ahead and 1 m below. Every tick of the first 4 s is timed in
//! order, the first one the warm-up (the cold solve: the controller is reset
//! each pass) included.

use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use landing::control::QuadNmpcModel;
use landing_sim::tracking::{
    TRACKING_TICKS, record_tracking_run, tracking_controller, tracking_reference,
};
use nmpc::{Backend, Condensing, DiscreteModel, Nmpc, NmpcError, Reference, TickOutput};
use quad_model::State;

/// A tick, or the warm-up when the controller has no plan.
fn tick(
    nmpc: &mut Nmpc<QuadNmpcModel, 13, 12, 4, 4, 0>,
    x: &State,
    reference: &Reference<'_, 13, 4>,
) -> Result<TickOutput<4>, NmpcError> {
    if nmpc.is_warm() {
        nmpc.tick(x, reference)
    } else {
        nmpc.warm_up(x, reference)
    }
}

fn replay(c: &mut Criterion, id: &str, horizon: usize, condensing: Condensing) {
    // Ids naming Clarabel or a condensing mode use the Clarabel backend.
    let clarabel = id.contains("clarabel") || id.contains("partial") || id.contains("full");
    let backend = if clarabel {
        Backend::Clarabel
    } else {
        Backend::default()
    };
    // Recorded lazily, so that a filtered run only pays for what it measures.
    let mut setup = None;
    let mut k = 0;
    c.bench_function(id, |b| {
        let (run, nmpc, states, inputs, hover) = setup.get_or_insert_with(|| {
            let run = record_tracking_run(horizon, backend, condensing)
                .expect("the tracking scenario flies");
            let nmpc =
                tracking_controller(horizon, backend, condensing).expect("a valid controller");
            let hover = nmpc.model().quad.hover_input();
            (
                run,
                nmpc,
                vec![State::zeros(); horizon + 1],
                vec![hover; horizon],
                hover,
            )
        });
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if k == 0 {
                    nmpc.reset();
                }
                tracking_reference(k, horizon, states, inputs, *hover);
                let start = Instant::now();
                let out = tick(nmpc, &run[k], &Reference { states, inputs });
                total += start.elapsed();
                std::hint::black_box(out.expect("valid input"));
                k = (k + 1) % TRACKING_TICKS;
            }
            total
        })
    });
}

/// `nmpc/qp_n80`: the QP time inside each tick of the replay (default
/// backend), as the controller reports it; `nmpc/linearize_n80`: the 80
/// model linearisations (step and error-state Jacobians) along the plan.
fn parts(c: &mut Criterion) {
    let horizon = 80;
    let mut setup = None;
    let mut k = 0;
    let mut init = || {
        let run = record_tracking_run(horizon, Backend::default(), Condensing::default())
            .expect("the tracking scenario flies");
        let nmpc = tracking_controller(horizon, Backend::default(), Condensing::default())
            .expect("a valid controller");
        let hover = nmpc.model().quad.hover_input();
        (
            run,
            nmpc,
            vec![State::zeros(); horizon + 1],
            vec![hover; horizon],
            hover,
        )
    };
    c.bench_function("nmpc/qp_n80", |b| {
        let (run, nmpc, states, inputs, hover) = setup.get_or_insert_with(&mut init);
        b.iter_custom(|iters| {
            let mut total = 0.0;
            for _ in 0..iters {
                if k == 0 {
                    nmpc.reset();
                }
                tracking_reference(k, horizon, states, inputs, *hover);
                total += tick(nmpc, &run[k], &Reference { states, inputs })
                    .expect("valid input")
                    .qp_time_s;
                k = (k + 1) % TRACKING_TICKS;
            }
            Duration::from_secs_f64(total)
        })
    });
    let (_, nmpc, ..) = setup.get_or_insert_with(&mut init);
    let plan_x = nmpc.predicted_states().to_vec();
    let plan_u = nmpc.predicted_inputs().to_vec();
    let model = nmpc.model().clone();
    c.bench_function("nmpc/linearize_n80", |b| {
        b.iter(|| {
            for (x, u) in plan_x.iter().zip(&plan_u) {
                std::hint::black_box(model.linearize(x, u));
            }
        })
    });
}

fn bench(c: &mut Criterion) {
    replay(c, "nmpc/tick_n80", 80, Condensing::default());
    replay(c, "nmpc/tick_n20", 20, Condensing::default());
    replay(c, "nmpc/tick_n80_clarabel", 80, Condensing::default());
    replay(c, "nmpc/tick_n80_clarabel_none", 80, Condensing::None);
    replay(c, "nmpc/tick_n80_partial8", 80, Condensing::Partial(8));
    replay(c, "nmpc/tick_n80_full", 80, Condensing::Full);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench, parts
}
criterion_main!(benches);

//! `nmpc/*`: one full controller tick (shift, linearise, condense, solve)
//! on the paper's problem, replaying a closed-loop tracking run: the vehicle
//! starts hovering at the origin, the reference moves along +x at 0.5 m/s
//! from 2 m ahead and 1 m below. Every tick of the first 4 s is timed in
//! order, the cold first tick included (the controller is reset each pass).

use std::time::{Duration, Instant};

use benches::{TRACKING_TICKS, record_tracking_run, tracking_controller, tracking_reference};
use criterion::{Criterion, criterion_group, criterion_main};
use nmpc::{Backend, Condensing, Reference};
use quad_model::State;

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
            let run = record_tracking_run(horizon, backend, condensing);
            let nmpc = tracking_controller(horizon, backend, condensing);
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
                let out = nmpc.tick(&run[k], &Reference { states, inputs });
                total += start.elapsed();
                std::hint::black_box(out.expect("valid input"));
                k = (k + 1) % TRACKING_TICKS;
            }
            total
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
    targets = bench
}
criterion_main!(benches);

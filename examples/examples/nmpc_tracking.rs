//! The paper's NMPC (N = 80, Ts = 0.01 s) tracking a reference that moves
//! along +x at 0.5 m/s from 2 m ahead and 1 m below, on the plant, for each
//! backend and condensing mode: the distribution of tick times (release build) and the
//! tracking error, drawn to `out/nmpc_tracking.svg`.
//!
//! Run: `cargo run --release --example nmpc_tracking`

use examples::svg::{Chart, Series};
use landing_sim::tracking::{TRACKING_TICKS, TS, fly_tracking, tracking_controller};
use nmpc::{Backend, Condensing, TickStatus};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n = 80;
    let mut chart = Chart::new(
        "NMPC tracking, N = 80 (reference +x at 0.5 m/s)",
        "time [s]",
        "position error [m]",
    );
    let mut timing = Chart::new("NMPC tick time per tick, N = 80", "tick", "tick time [ms]");
    println!(
        "{:<14} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10} {:>8}",
        "backend", "median", "p99", "max", "cold", "QP iters", "fallbacks", "final e"
    );
    for (name, backend, mode, color) in [
        ("Riccati", Backend::Riccati, Condensing::None, "crimson"),
        (
            "Clarabel none",
            Backend::Clarabel,
            Condensing::None,
            "steelblue",
        ),
        (
            "Clarabel M=4",
            Backend::Clarabel,
            Condensing::Partial(4),
            "darkorange",
        ),
        (
            "Clarabel full",
            Backend::Clarabel,
            Condensing::Full,
            "seagreen",
        ),
    ] {
        let mut nmpc = tracking_controller(n, backend, mode)?;
        let (mut times, mut errors, mut iters, mut fallbacks) =
            (Vec::new(), Vec::new(), 0u32, 0usize);
        fly_tracking(&mut nmpc, |t| {
            times.push(t.elapsed_s * 1e3);
            if !matches!(
                t.output.status,
                TickStatus::Solved | TickStatus::SolvedInaccurate
            ) {
                fallbacks += 1;
            }
            iters += t.output.qp_iterations;
            // Position error at the tick, against the reference of that tick.
            let e = t.state.fixed_rows::<3>(0) - t.references[0].fixed_rows::<3>(0);
            errors.push((t.k as f64 * TS, e.norm()));
        })?;
        let cold = times[0];
        let mut sorted = times.clone();
        sorted.sort_by(f64::total_cmp);
        let q = |p: f64| examples::stats::quantile(&sorted, p);
        println!(
            "{:<14} {:>7.3}ms {:>7.3}ms {:>7.3}ms {:>7.3}ms {:>9.1} {:>10} {:>7.3}m",
            name,
            q(0.5),
            q(0.99),
            sorted[sorted.len() - 1],
            cold,
            iters as f64 / TRACKING_TICKS as f64,
            fallbacks,
            errors.last().map_or(f64::NAN, |e| e.1)
        );
        chart.series.push(Series::line(name, color, errors));
        timing.series.push(Series::line(
            name,
            color,
            times
                .iter()
                .enumerate()
                .map(|(k, &t)| (k as f64, t))
                .collect(),
        ));
    }
    chart.save("out/nmpc_tracking.svg")?;
    timing.save("out/nmpc_tick_times.svg")?;
    println!("wrote out/nmpc_tracking.svg and out/nmpc_tick_times.svg");
    Ok(())
}

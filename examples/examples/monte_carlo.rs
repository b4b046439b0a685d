//! Monte Carlo landings: N seeded trials drawn from `ScenarioRanges`
//! (platform motion and speed, start, noise, wind, latency), flown with
//! `LanderConfig::robust()` on both cores, told each trial's sensor latency
//! (`EstimatorConfig::measurement_delay_s`).
//!
//! Run: `cargo run --release --example monte_carlo -- [--trials 200] [--seed 1]
//! [--scenario full|paper] [--faults] [--platform-velocity SIGMA] [--no-deadline] [--json PATH]`
//!
//! `--no-deadline` lifts the NMPC's wall-clock time limit (to `NO_DEADLINE_S`),
//! so that the outcomes do not depend on the machine's load: two builds are
//! compared trial by trial with it.
//!
//! `--faults` adds to every trial a random mix of faults
//! (`landing_sim::with_random_faults`) and judges it as landed, aborted
//! safely (no contact at the end, or a safe contact it lifted off from) or
//! unsafe (any contact, a bounce's too, off the pad, with a vertical speed
//! above `UNSAFE_VERTICAL_MPS` or a tilt above `UNSAFE_TILT_DEG`).
//!
//! `--platform-velocity SIGMA` gives every trial's platform a velocity
//! sensor (noise SIGMA m/s, the platform position's rate, latency and link
//! outages, none of its outliers or bursts), and tells the lander so
//! (`EstimatorConfig::platform_velocity_sigma_mps`).
//!
//! A trial succeeds when the vehicle comes down on the pad with a relative
//! speed under `MAX_SPEED_MPS` and a tilt under `MAX_TILT_DEG`, and the
//! lander ends landed (go-arounds on the way are counted, not failures).
//! Writes `out/monte_carlo/touchdowns.svg`, the touchdown points on the pad.

use std::fmt::Write as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use examples::cli;
use examples::stats::{max, mean, quantile};
use examples::svg::{Chart, Series};
use landing::{LanderConfig, Phase};
use landing_sim::{Contact, ScenarioRanges, SimResult, Simulation};

/// Largest relative speed at contact of a success, m/s: a firm landing on skids.
const MAX_SPEED_MPS: f64 = 1.0;
/// Largest tilt at contact of a success, deg.
const MAX_TILT_DEG: f64 = 10.0;
/// With `--faults`: vertical speed relative to the pad above which a contact is unsafe, m/s.
const UNSAFE_VERTICAL_MPS: f64 = 0.5;
/// With `--faults`: tilt above which a contact is unsafe, deg.
const UNSAFE_TILT_DEG: f64 = 30.0;
/// With `--no-deadline`: the NMPC's time limit, s (no tick comes near it).
const NO_DEADLINE_S: f64 = 1e3;

struct Args {
    trials: usize,
    seed: u64,
    paper: bool,
    faults: bool,
    platform_velocity_sigma_mps: Option<f64>,
    no_deadline: bool,
    json: Option<String>,
}

fn args() -> Result<Args, Box<dyn std::error::Error>> {
    let scenario = cli::value("--scenario")?.unwrap_or_else(|| "full".into());
    if scenario != "full" && scenario != "paper" {
        return Err(format!("--scenario must be full or paper, got {scenario}").into());
    }
    let platform_velocity_sigma_mps: Option<f64> = cli::parsed("--platform-velocity")?;
    if platform_velocity_sigma_mps.is_some_and(|s| !(s.is_finite() && s > 0.0)) {
        return Err("--platform-velocity must be a positive sigma, m/s".into());
    }
    Ok(Args {
        trials: cli::parsed("--trials")?.unwrap_or(200),
        seed: cli::parsed("--seed")?.unwrap_or(1),
        paper: scenario == "paper",
        faults: cli::flag("--faults"),
        platform_velocity_sigma_mps,
        no_deadline: cli::flag("--no-deadline"),
        json: cli::value("--json")?,
    })
}

/// One trial's outcome and figures.
struct Trial {
    seed: u64,
    scenario: String,
    outcome: &'static str,
    distance_m: Option<f64>,
    offset_m: Option<(f64, f64)>,
    rel_speed_mps: Option<f64>,
    vertical_speed_mps: Option<f64>,
    tilt_deg: Option<f64>,
    time_error_s: Option<f64>,
    go_arounds: u32,
    solve_ms: Vec<f64>,
    faults: Vec<&'static str>,
}

fn judge(seed: u64, scenario: String, r: &SimResult, faults: Vec<&'static str>) -> Trial {
    let go_arounds = r.log.last().map_or(0, |x| x.output.telemetry.go_arounds);
    let solve_ms = r.solve_times_s().iter().map(|s| s * 1e3).collect();
    let unsafe_contact = |c: &Contact| {
        !c.on_pad
            || c.relative_velocity_mps.z.abs() > UNSAFE_VERTICAL_MPS
            || c.tilt_rad.to_degrees() > UNSAFE_TILT_DEG
    };
    // Every contact counts, not only the last: a hard first contact that
    // bounces and settles is still a hard contact. The figures are the
    // unsafe one's, or the final landing's.
    let first_unsafe = r.contacts.iter().copied().find(|c| unsafe_contact(c));
    let c = first_unsafe.or(r.contact);
    let fault_outcome = match c {
        Some(_) if first_unsafe.is_some() => "unsafe",
        Some(_) if r.final_phase == Phase::Landed => "landed",
        _ => "aborted safely",
    };
    let outcome = match c {
        _ if !faults.is_empty() => fault_outcome,
        None if r.final_phase == Phase::Hold => "aborted",
        None => "timeout",
        Some(c) if !c.on_pad => "off-pad",
        Some(c) if c.relative_velocity_mps.norm() > MAX_SPEED_MPS => "hard",
        Some(c) if c.tilt_rad.to_degrees() > MAX_TILT_DEG => "tilted",
        Some(_) if r.final_phase != Phase::Landed => "not-landed",
        Some(_) => "success",
    };
    Trial {
        seed,
        scenario,
        outcome,
        distance_m: c.map(|c| c.distance_m),
        offset_m: c.map(|c| (c.offset_on_pad_m.x, c.offset_on_pad_m.y)),
        rel_speed_mps: c.map(|c| c.relative_velocity_mps.norm()),
        vertical_speed_mps: c.map(|c| c.relative_velocity_mps.z),
        tilt_deg: c.map(|c| c.tilt_rad.to_degrees()),
        time_error_s: c.zip(r.prescribed_touchdown_s).map(|(c, t)| c.time_s - t),
        go_arounds,
        solve_ms,
        faults,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = args()?;
    let ranges = if a.paper {
        ScenarioRanges::paper()
    } else {
        ScenarioRanges::full()
    };
    let mut config = LanderConfig::robust();
    if a.no_deadline {
        config.solver_time_limit_s = NO_DEADLINE_S;
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results = Mutex::new(Vec::with_capacity(a.trials));
    let workers = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(a.trials.max(1));
    eprintln!(
        "{} trials, scenario {}, {workers} threads",
        a.trials,
        if a.paper { "paper" } else { "full" }
    );
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= a.trials {
                        break;
                    }
                    let seed = a.seed + i as u64;
                    let mut scenario = ranges.sample(seed);
                    let mut faults = Vec::new();
                    if a.faults {
                        (scenario, faults) = landing_sim::with_random_faults(scenario, seed);
                    }
                    if let Some(sigma) = a.platform_velocity_sigma_mps {
                        scenario.platform_velocity = Some(scenario.platform_velocity_sensor(sigma));
                    }
                    let name = describe(&scenario);
                    // The delay is a calibrated property of the sensor link
                    // (as PX4's EKF2_EV_DELAY): the lander is told it.
                    let mut config = config.clone();
                    config.estimator.measurement_delay_s = scenario.vehicle_position.latency_s;
                    if let Some(sigma) = a.platform_velocity_sigma_mps {
                        config.estimator.platform_velocity_sigma_mps = sigma;
                    }
                    let trial = match Simulation::new(config, scenario).and_then(|sim| sim.run()) {
                        Ok(r) => judge(seed, name, &r, faults),
                        Err(e) => Trial {
                            seed,
                            scenario: format!("{name} (error: {e})"),
                            outcome: "error",
                            distance_m: None,
                            offset_m: None,
                            rel_speed_mps: None,
                            vertical_speed_mps: None,
                            tilt_deg: None,
                            time_error_s: None,
                            go_arounds: 0,
                            solve_ms: Vec::new(),
                            faults,
                        },
                    };
                    results.lock().expect("no worker panics").push(trial);
                    let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress(n, a.trials);
                }
            });
        }
    });
    eprintln!();
    let mut trials = results.into_inner().expect("no worker panics");
    trials.sort_by_key(|t| t.seed);
    let summary = Summary::of(&trials);
    summary.print(&trials);
    plot(&trials, a.paper)?;
    if let Some(path) = &a.json {
        std::fs::write(path, json(&summary, &trials))?;
        println!("wrote {path}");
    }
    Ok(())
}

fn describe(s: &landing_sim::Scenario) -> String {
    use landing_sim::PlatformMotion as M;
    let speed = match s.platform {
        M::Stationary => 0.0,
        M::Line { speed_mps, .. } | M::Circle { speed_mps, .. } | M::Turtle { speed_mps, .. } => {
            speed_mps
        }
        M::FigureEight { size_m, period_s } => {
            0.5 * size_m * 2f64.sqrt() * std::f64::consts::TAU / period_s
        }
    };
    use landing_sim::NoiseSigma as N;
    let sigma = match s.vehicle_position.sigma {
        N::Constant(v) => format!("{v:.3} m"),
        N::Step {
            before,
            at_s,
            after,
        } => format!("{before:.3} m, {after:.3} from {at_s:.1} s"),
        N::Burst {
            base,
            factor,
            from_s,
            to_s,
        } => format!("{base:.3} m, x{factor:.0} over {from_s:.1}-{to_s:.1} s"),
        N::DistanceRamp { near, far, .. } => format!("{near:.3}-{far:.3} m with distance"),
    };
    format!(
        "{} {:.2} m/s, sigma {}, wind {:.1} m/s, latency {:.0} ms",
        s.platform.name(),
        speed,
        sigma,
        s.wind.steady_mps.norm(),
        s.vehicle_position.latency_s * 1e3
    )
}

fn progress(done: usize, total: usize) {
    let width = 40;
    let filled = done * width / total.max(1);
    eprint!(
        "\r[{}{}] {done}/{total}",
        "#".repeat(filled),
        " ".repeat(width - filled)
    );
}

struct Summary {
    trials: usize,
    successes: usize,
    aborts: usize,
    unsafe_: usize,
    go_arounds: u32,
    distance: Vec<f64>,
    speed: Vec<f64>,
    tilt: Vec<f64>,
    time_error: Vec<f64>,
    solve_ms: Vec<f64>,
}

impl Summary {
    fn of(trials: &[Trial]) -> Self {
        let ok: Vec<&Trial> = trials
            .iter()
            .filter(|t| t.outcome == "success" || t.outcome == "landed")
            .collect();
        let mut distance: Vec<f64> = ok.iter().filter_map(|t| t.distance_m).collect();
        distance.sort_by(f64::total_cmp);
        let mut solve_ms: Vec<f64> = trials
            .iter()
            .flat_map(|t| t.solve_ms.iter().copied())
            .collect();
        solve_ms.sort_by(f64::total_cmp);
        Self {
            trials: trials.len(),
            successes: ok.len(),
            aborts: trials
                .iter()
                .filter(|t| t.outcome == "aborted" || t.outcome == "aborted safely")
                .count(),
            unsafe_: trials.iter().filter(|t| t.outcome == "unsafe").count(),
            go_arounds: trials.iter().map(|t| t.go_arounds).sum(),
            distance,
            speed: ok.iter().filter_map(|t| t.rel_speed_mps).collect(),
            tilt: ok.iter().filter_map(|t| t.tilt_deg).collect(),
            time_error: ok
                .iter()
                .filter_map(|t| t.time_error_s.map(f64::abs))
                .collect(),
            solve_ms,
        }
    }

    fn print(&self, trials: &[Trial]) {
        let mut outcomes: Vec<(&str, usize)> = Vec::new();
        for t in trials {
            match outcomes.iter_mut().find(|(o, _)| *o == t.outcome) {
                Some((_, n)) => *n += 1,
                None => outcomes.push((t.outcome, 1)),
            }
        }
        println!("\noutcomes: {outcomes:?}");
        for t in trials
            .iter()
            .filter(|t| t.outcome != "success" && t.outcome != "landed")
        {
            println!(
                "  seed {} {}: {} {:?}",
                t.seed, t.outcome, t.scenario, t.faults
            );
        }
        println!("\n| figure | value |\n|---|---|");
        println!("| trials | {} |", self.trials);
        println!(
            "| success rate | {:.1} % ({} of {}) |",
            100.0 * self.successes as f64 / self.trials.max(1) as f64,
            self.successes,
            self.trials
        );
        println!("| aborts | {} |", self.aborts);
        println!("| unsafe | {} |", self.unsafe_);
        println!("| go-arounds | {} |", self.go_arounds);
        println!(
            "| touchdown error, mean / p95 / max | {:.4} / {:.4} / {:.4} m |",
            mean(&self.distance),
            quantile(&self.distance, 0.95),
            max(&self.distance)
        );
        println!(
            "| relative speed at contact, mean / max | {:.3} / {:.3} m/s |",
            mean(&self.speed),
            max(&self.speed)
        );
        println!("| tilt at contact, max | {:.2} deg |", max(&self.tilt));
        println!(
            "| touchdown time error, mean / max abs | {:.3} / {:.3} s |",
            mean(&self.time_error),
            max(&self.time_error)
        );
        println!(
            "| NMPC tick time, median / p99 / max | {:.3} / {:.3} / {:.3} ms |",
            quantile(&self.solve_ms, 0.5),
            quantile(&self.solve_ms, 0.99),
            max(&self.solve_ms)
        );
    }
}

fn plot(trials: &[Trial], paper: bool) -> std::io::Result<()> {
    let half = 0.25;
    let mut chart = Chart::new(
        &format!(
            "Touchdown points on the 0.5 m x 0.5 m pad ({} trials, {} scenario)",
            trials.len(),
            if paper { "paper" } else { "full" }
        ),
        "pad x (forward) [m]",
        "pad y (left) [m]",
    );
    chart.equal_axes = true;
    chart.series.push(Series::line(
        "pad edge",
        "gray",
        vec![
            (-half, -half),
            (half, -half),
            (half, half),
            (-half, half),
            (-half, -half),
        ],
    ));
    let points = |ok: bool| {
        trials
            .iter()
            .filter(|t| (t.outcome == "success") == ok)
            .filter_map(|t| t.offset_m)
            .collect::<Vec<_>>()
    };
    chart
        .series
        .push(Series::scatter("success", "steelblue", points(true)));
    chart
        .series
        .push(Series::scatter("other contact", "crimson", points(false)));
    let name = if paper {
        "touchdowns_paper.svg"
    } else {
        "touchdowns.svg"
    };
    chart.save(format!("out/monte_carlo/{name}"))?;
    println!("wrote out/monte_carlo/{name}");
    Ok(())
}

/// The JSON report, written by hand: flat numbers and strings need no
/// serialisation crate.
fn json(s: &Summary, trials: &[Trial]) -> String {
    let num = |v: Option<f64>| match v {
        Some(x) if x.is_finite() => format!("{x:.6}"),
        _ => "null".into(),
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{{\n  \"trials\": {},\n  \"successes\": {},\n  \"success_rate\": {:.6},\n  \"aborts\": {},\n  \"unsafe\": {},\n  \"go_arounds\": {},",
        s.trials,
        s.successes,
        s.successes as f64 / s.trials.max(1) as f64,
        s.aborts,
        s.unsafe_,
        s.go_arounds
    );
    let _ = writeln!(
        out,
        "  \"touchdown_error_m\": {{\"mean\": {}, \"p95\": {}, \"max\": {}}},",
        num(Some(mean(&s.distance))),
        num(Some(quantile(&s.distance, 0.95))),
        num(Some(max(&s.distance)))
    );
    let _ = writeln!(
        out,
        "  \"touchdown_rel_speed_mps\": {{\"mean\": {}, \"max\": {}}},\n  \"touchdown_tilt_deg\": {{\"max\": {}}},",
        num(Some(mean(&s.speed))),
        num(Some(max(&s.speed))),
        num(Some(max(&s.tilt)))
    );
    let _ = writeln!(
        out,
        "  \"touchdown_time_error_s\": {{\"mean_abs\": {}, \"max_abs\": {}}},",
        num(Some(mean(&s.time_error))),
        num(Some(max(&s.time_error)))
    );
    let _ = writeln!(
        out,
        "  \"nmpc_solve_ms\": {{\"median\": {}, \"p99\": {}, \"max\": {}}},\n  \"records\": [",
        num(Some(quantile(&s.solve_ms, 0.5))),
        num(Some(quantile(&s.solve_ms, 0.99))),
        num(Some(max(&s.solve_ms)))
    );
    for (i, t) in trials.iter().enumerate() {
        let _ = writeln!(
            out,
            "    {{\"seed\": {}, \"scenario\": \"{}\", \"outcome\": \"{}\", \"touchdown_error_m\": {}, \"rel_speed_mps\": {}, \"tilt_deg\": {}, \"time_error_s\": {}, \"vertical_speed_mps\": {}, \"go_arounds\": {}, \"faults\": [{}]}}{}",
            t.seed,
            t.scenario.replace('\\', "\\\\").replace('"', "\\\""),
            t.outcome,
            num(t.distance_m),
            num(t.rel_speed_mps),
            num(t.tilt_deg),
            num(t.time_error_s),
            num(t.vertical_speed_mps),
            t.go_arounds,
            t.faults
                .iter()
                .map(|f| format!("\"{f}\""))
                .collect::<Vec<_>>()
                .join(", "),
            if i + 1 < trials.len() { "," } else { "" }
        );
    }
    out.push_str("  ]\n}\n");
    out
}

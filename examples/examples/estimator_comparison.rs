//! The paper's estimator comparison, honestly: the same measurement streams
//! fed to four filters with the same nominal tuning (the paper's
//! constant-velocity joint model, 18-dimensional), and the platform-velocity
//! RMSE per axis in the paper's format.
//!
//! - AUKF (fading memory): this crate's default adaptive filter;
//! - AUKF (paper's 1/k MAP): the paper's estimator as printed;
//! - UKF: fixed noise;
//! - EKF: fixed noise, analytic Jacobians.
//!
//! Scenarios: (a) the paper's conditions (TurtleBot-like motion at
//! 0.26 m/s, sigma = 0.1 m constant); (b) the same motion with noise that
//! changes: the vehicle's position sigma steps from 0.02 m to 0.2 m at
//! 6 s, the platform's grows with distance from 0.02 m (at 0.5 m) to
//! 0.2 m (at 5 m). The filters are told 0.1 m in both.
//!
//! The streams are recorded from closed-loop landings (the lander flies
//! with its own estimator); each filter then replays the measurements and
//! the commands. RMSE over every tick from 2 s to touchdown, pooled over
//! `--seeds` flights (default 10).
//!
//! Then, per sensor suite (`landing_sim::SensorSuite`: motion capture,
//! RTK GNSS with an IMU, vision), the platform-velocity RMSE per axis of
//! the lander's own estimator as it flew trials of the full range
//! (`TrialSpec`, `LanderConfig::robust`, told the suite's sensors), pooled
//! over the same number of flights.
//!
//! Run: `cargo run --release --example estimator_comparison -- [--seeds 10] [--json PATH]`

use aukf::{Adaptation, Method, SigmaParams};
use clap::Parser;
use examples::svg::{Chart, Series};
use landing::LanderConfig;
use landing::estimator::{Estimator, EstimatorConfig};
use landing_sim::trial::TrialSpec;
use landing_sim::{LogRow, NoiseSigma, Scenario, SensorSuite, Simulation};
use nalgebra::Vector3;
use quad_model::{Input, Quadrotor};
use serde_json::{Map, Value, json};

/// Ticks before this are the filters' convergence, not their accuracy, s.
const SKIP_S: f64 = 2.0;

const FILTERS: [&str; 4] = ["AUKF (fading memory)", "AUKF (paper 1/k MAP)", "UKF", "EKF"];

fn filter_config(i: usize) -> EstimatorConfig {
    let base = EstimatorConfig::default();
    let ukf = Method::Unscented(SigmaParams::default());
    let (method, adaptation) = match i {
        0 => (ukf, Adaptation::default()),
        1 => (ukf, Adaptation::PaperMap),
        2 => (ukf, Adaptation::None),
        _ => (Method::Extended, Adaptation::None),
    };
    {
        let mut c = base;
        c.method = method;
        c.adaptation = adaptation;
        c
    }
}

fn scenario(name: &str, seed: u64) -> Scenario {
    let mut s = Scenario::paper_like(seed);
    if name == "changing_noise" {
        s.vehicle_position.sigma = NoiseSigma::Step {
            before: 0.02,
            at_s: 6.0,
            after: 0.2,
        };
        s.platform_position.sigma = NoiseSigma::DistanceRamp {
            near: 0.02,
            far: 0.2,
            near_m: 0.5,
            far_m: 5.0,
        };
    }
    s
}

/// Squared platform-velocity errors per axis, their count, and whether the filter failed.
#[derive(Clone, Default)]
struct Score {
    sum_sq: Vector3<f64>,
    n: usize,
    faults: usize,
    diverged: bool,
}

/// Replays one flight's measurements and commands through filter `i`.
fn replay(
    i: usize,
    log: &[LogRow],
    quad: &Quadrotor,
    score: &mut Score,
    trace: Option<&mut Vec<(f64, f64)>>,
) {
    let first = &log[0].input;
    let (Some(p), Some(q), Some(pp)) = (
        first.vehicle_position_m,
        first.vehicle_attitude,
        first.platform_position_m,
    ) else {
        score.diverged = true;
        return;
    };
    let Ok(mut e) = Estimator::new(quad, &filter_config(i), &p, &q, &pp) else {
        score.diverged = true;
        return;
    };
    let mut trace = trace;
    for w in log.windows(2) {
        let (prev, row) = (&w[0], &w[1]);
        if row.output.command.motors_off {
            break;
        }
        let c = &prev.output.command;
        let u = Input::new(c.thrust_n, c.torque_nm.x, c.torque_nm.y, c.torque_nm.z);
        let mut ok = e.predict(&u, row.time_s - prev.time_s).is_ok();
        if let Some(z) = row.input.vehicle_position_m {
            ok &= e.update_vehicle_position(z).is_ok();
        }
        if let Some(z) = row.input.vehicle_attitude {
            ok &= e.update_vehicle_attitude(&z).is_ok();
        }
        if let Some(z) = row.input.platform_position_m {
            ok &= e.update_platform_position(z).is_ok();
        }
        score.faults += (!ok) as usize;
        let err = e.platform().velocity_mps - row.platform.velocity_mps;
        if !err.iter().all(|x| x.is_finite()) || err.norm() > 100.0 {
            score.diverged = true;
            return;
        }
        if row.time_s >= SKIP_S {
            score.sum_sq += err.component_mul(&err);
            score.n += 1;
            if let Some(t) = trace.as_deref_mut() {
                t.push((row.time_s, err.norm()));
            }
        }
    }
}

/// The paper's filter and its variants replayed on recorded flights.
#[derive(Debug, Parser)]
struct Args {
    /// Flights per scenario.
    #[arg(long, default_value_t = 10)]
    seeds: u64,
    /// Write the RMSE table as JSON to this path.
    #[arg(long, value_name = "PATH")]
    json: Option<std::path::PathBuf>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let seeds = args.seeds;
    let quad = Quadrotor::new(LanderConfig::default().vehicle)?;
    let mut scenarios = Map::new();
    for name in ["paper", "changing_noise"] {
        let mut scores = vec![Score::default(); FILTERS.len()];
        let mut traces: Vec<Vec<(f64, f64)>> = vec![Vec::new(); FILTERS.len()];
        for seed in 1..=seeds {
            let flight = Simulation::new(LanderConfig::robust(), scenario(name, seed))?.run()?;
            for i in 0..FILTERS.len() {
                let trace = (seed == 1).then_some(&mut traces[i]);
                replay(i, &flight.log, &quad, &mut scores[i], trace);
            }
        }
        let rmse: Vec<Option<Vector3<f64>>> = scores
            .iter()
            .map(|s| (!s.diverged && s.n > 0).then(|| (s.sum_sq / s.n as f64).map(f64::sqrt)))
            .collect();
        print_table(name, seeds, &rmse, &scores);
        plot(name, &traces)?;
        let filters: Map<String, Value> = FILTERS
            .iter()
            .zip(&rmse)
            .map(|(f, r)| {
                let value = match r {
                    Some(r) => json!({ "rmse_mps": [r.x, r.y, r.z] }),
                    None => json!({ "rmse_mps": null, "diverged": true }),
                };
                (f.to_string(), value)
            })
            .collect();
        scenarios.insert(name.to_string(), Value::Object(filters));
    }
    let suites = suite_table(seeds)?;
    if let Some(path) = args.json {
        let report = json!({ "scenarios": scenarios, "suites": suites });
        std::fs::write(&path, serde_json::to_string_pretty(&report)?)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// The lander's own platform-velocity RMSE per axis under each sensor
/// suite, printed and returned as JSON.
fn suite_table(seeds: u64) -> Result<Map<String, Value>, Box<dyn std::error::Error>> {
    println!(
        "\nthe lander's estimator per sensor suite: platform-velocity RMSE, m/s, over {seeds} flights of the full range (from {SKIP_S} s to touchdown)"
    );
    println!("| suite | x | y | z | mean |");
    println!("|---|---|---|---|---|");
    let mut out = Map::new();
    for suite in [SensorSuite::Mocap, SensorSuite::Gnss, SensorSuite::Vision] {
        let spec = TrialSpec {
            sensors: suite,
            no_deadline: true,
            ..TrialSpec::default()
        };
        let (mut sum_sq, mut n) = (Vector3::zeros(), 0usize);
        for seed in 1..=seeds {
            let (scenario, _) = spec.scenario(seed);
            let config = spec.config(LanderConfig::robust(), &scenario);
            let flight = Simulation::new(config, scenario)?.run()?;
            for row in &flight.log {
                if row.output.command.motors_off {
                    break;
                }
                if row.time_s >= SKIP_S {
                    let err =
                        row.output.telemetry.platform.velocity_mps - row.platform.velocity_mps;
                    sum_sq += err.component_mul(&err);
                    n += 1;
                }
            }
        }
        let r = (sum_sq / n.max(1) as f64).map(f64::sqrt);
        println!(
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} |",
            suite.name(),
            r.x,
            r.y,
            r.z,
            r.mean()
        );
        out.insert(suite.name().into(), json!({ "rmse_mps": [r.x, r.y, r.z] }));
    }
    Ok(out)
}

fn print_table(name: &str, seeds: u64, rmse: &[Option<Vector3<f64>>], scores: &[Score]) {
    println!(
        "\nscenario {name}: platform-velocity RMSE, m/s, over {seeds} flights (from {SKIP_S} s to touchdown)"
    );
    println!("| filter | x | y | z | mean | vs UKF | vs EKF | steps refused |");
    println!("|---|---|---|---|---|---|---|---|");
    let mean = |r: &Vector3<f64>| r.mean();
    for (i, r) in rmse.iter().enumerate() {
        match r {
            Some(r) => {
                let rel = |j: usize| match &rmse[j] {
                    Some(b) if j != i => format!("{:+.1} %", 100.0 * (mean(r) - mean(b)) / mean(b)),
                    _ => "".into(),
                };
                println!(
                    "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {} |",
                    FILTERS[i],
                    r.x,
                    r.y,
                    r.z,
                    mean(r),
                    rel(2),
                    rel(3),
                    scores[i].faults
                );
            }
            None => println!(
                "| {} | diverged | | | | | | {} |",
                FILTERS[i], scores[i].faults
            ),
        }
    }
    println!(
        "(paper, its Table: AUKF 0.025 / 0.026 / 0.022, UKF 0.038 / 0.039 / 0.028, EKF 0.067 / 0.096 / 0.048)"
    );
}

/// Two charts: all four filters, and without the paper's 1/k estimator,
/// whose errors would flatten the others'.
fn plot(name: &str, traces: &[Vec<(f64, f64)>]) -> std::io::Result<()> {
    let colors = ["steelblue", "darkorange", "seagreen", "crimson"];
    for (suffix, filters, note) in [
        ("", &[0usize, 1, 2, 3][..], ""),
        ("_zoom", &[0, 2, 3][..], ", without the paper's 1/k AUKF"),
    ] {
        let mut chart = Chart::new(
            &format!("Platform velocity error, scenario {name}, seed 1{note}"),
            "time [s]",
            "|v_est - v_true| [m/s]",
        );
        for &i in filters {
            chart
                .series
                .push(Series::line(FILTERS[i], colors[i], traces[i].clone()));
        }
        let path = format!("out/estimator_comparison/{name}{suffix}.svg");
        chart.save(&path)?;
        println!("wrote {path}");
    }
    Ok(())
}

//! Monte Carlo landings: N seeded trials drawn from `ScenarioRanges`
//! (platform motion and speed, start, noise, wind, latency), flown with
//! `LanderConfig::robust()` on both cores (`LanderConfig::ship()` for
//! `--scenario deck`), told each trial's sensor latency
//! (`EstimatorConfig::measurement_delay_s`).
//!
//! Run: `cargo run --release --example monte_carlo -- [--trials 200] [--seed 1]
//! [--scenario full|paper|deck] [--sensors mocap|gnss|vision] [--faults]
//! [--platform-velocity SIGMA] [--platform-attitude SIGMA]
//! [--no-deadline | --qp-time-limit-ms MS] [--config PATH] [--json PATH]`
//!
//! `--config PATH` flies a JSON object of configuration fields in place of
//! the preset's own (`examples::campaign::patched`): the same trials under
//! another threshold or a rule switched off.
//!
//! `--sensors gnss` fits every trial with RTK GNSS on vehicle and platform
//! (`landing_sim::SensorSuite::Gnss`: the platform's fix and velocity over a
//! radio link, late, jittered and lossy), every sample time-stamped and the
//! lander's fusion horizon set to the largest latency.
//!
//! `--no-deadline` lifts the NMPC's wall-clock time limit (to `landing_sim::trial::NO_DEADLINE_S`),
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
//! `--platform-attitude SIGMA` gives it an attitude and angular-velocity
//! sensor too (a ship's INS: noise SIGMA rad and rad/s, over the same
//! link), and tells the lander so (`DeckPredictorConfig::attitude_sigma_rad`,
//! with the deck predictor the ship preset runs).
//!
//! A trial succeeds when the vehicle comes down on the pad with a relative
//! speed under `MAX_SPEED_MPS` and a tilt under `MAX_TILT_DEG`, and the
//! lander ends landed (go-arounds on the way are counted, not failures).
//! Writes `out/monte_carlo/touchdowns.svg`, the touchdown points on the pad,
//! and with `--json PATH` the report (`examples::campaign::Report`).

use clap::{Parser, ValueEnum};
use examples::campaign::{Campaign, Drive, Report, Trial, TrialSpec};
use landing_sim::SensorSuite;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ActuationArg {
    /// Body rate and throttle through PX4's default rate loop, mixer and motors.
    RateLoop,
    /// Rotor thrusts straight to the motors.
    RotorThrusts,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SensorsArg {
    /// Motion capture: the scenario ranges' noise and latency.
    Mocap,
    /// RTK GNSS on vehicle and platform, the platform's over a radio link;
    /// an IMU.
    Gnss,
    /// A camera on a fiducial, a rangefinder and an IMU; coarse GNSS.
    Vision,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Ranges {
    /// `ScenarioRanges::full`: every motion, noise, wind and latency.
    Full,
    /// `ScenarioRanges::paper`: the paper's conditions.
    Paper,
    /// `ScenarioRanges::deck`: a ship's deck heaving, pitching and rolling
    /// under way.
    Deck,
}

/// Seeded Monte Carlo landings with `LanderConfig::robust()` (`ship()` on decks).
#[derive(Debug, Parser)]
struct Args {
    /// Number of trials.
    #[arg(long, default_value_t = 200)]
    trials: usize,
    /// Seed of the first trial (trial i has seed + i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Which scenario ranges to draw from.
    #[arg(long, value_enum, default_value_t = Ranges::Full)]
    scenario: Ranges,
    /// The sensors every trial carries.
    #[arg(long, value_enum, default_value_t = SensorsArg::Mocap)]
    sensors: SensorsArg,
    /// Add a random mix of faults to every trial and judge safety.
    #[arg(long)]
    faults: bool,
    /// Give every platform a velocity sensor of this sigma, m/s.
    #[arg(long = "platform-velocity", value_name = "SIGMA", value_parser = positive_sigma)]
    platform_velocity: Option<f64>,
    /// Give every platform an attitude and angular-velocity sensor of this
    /// sigma, rad and rad/s (a ship's INS).
    #[arg(long = "platform-attitude", value_name = "SIGMA", value_parser = positive_sigma)]
    platform_attitude: Option<f64>,
    /// Lift the NMPC's wall-clock time limit (outcomes then do not depend
    /// on the machine's load).
    #[arg(long = "no-deadline")]
    no_deadline: bool,
    /// The NMPC's QP time limit, ms (a tighter one stands for a slower computer).
    #[arg(long = "qp-time-limit-ms", value_name = "MS", conflicts_with = "no_deadline",
          value_parser = positive_ms)]
    qp_time_limit_ms: Option<f64>,
    /// How the command reaches the motors (default: the scenario ranges'
    /// own: rate loop for full, rotor thrusts for paper).
    #[arg(long, value_enum)]
    actuation: Option<ActuationArg>,
    /// Fly the vehicle exactly as the lander's model of it (full draws it
    /// apart: mass, inertia, thrust curve, motors, centre of mass, rate gains).
    #[arg(long = "nominal-vehicle")]
    nominal_vehicle: bool,
    /// Write the report as JSON to this path.
    #[arg(long, value_name = "PATH")]
    json: Option<std::path::PathBuf>,
    /// A JSON object of configuration fields to fly in place of the
    /// preset's own (`{"abort": {"lateral_gate_m": 0.4}}`).
    #[arg(long, value_name = "PATH")]
    config: Option<std::path::PathBuf>,
}

fn positive_sigma(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s} is not a positive sigma, m/s")),
    }
}

fn positive_ms(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s} is not a positive time, ms")),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = Args::parse();
    let paper = a.scenario == Ranges::Paper;
    let campaign = Campaign {
        trials: a.trials,
        seed: a.seed,
        trial: TrialSpec {
            paper,
            deck: a.scenario == Ranges::Deck,
            faults: a.faults,
            platform_velocity_sigma_mps: a.platform_velocity,
            platform_attitude_sigma_rad: a.platform_attitude,
            no_deadline: a.no_deadline,
            qp_time_limit_s: a.qp_time_limit_ms.map(|ms| ms * 1e-3),
            actuation: a.actuation.map(|d| match d {
                ActuationArg::RateLoop => Drive::RateLoop,
                ActuationArg::RotorThrusts => Drive::RotorThrusts,
            }),
            nominal_vehicle: a.nominal_vehicle,
            sensors: match a.sensors {
                SensorsArg::Mocap => SensorSuite::Mocap,
                SensorsArg::Gnss => SensorSuite::Gnss,
                SensorsArg::Vision => SensorSuite::Vision,
            },
        },
    };
    eprintln!(
        "{} trials, scenario {}, {} threads",
        a.trials,
        a.scenario.name(),
        rayon::current_num_threads()
    );
    let preset = if a.scenario == Ranges::Deck {
        landing::LanderConfig::ship()
    } else {
        landing::LanderConfig::robust()
    };
    let base = match &a.config {
        Some(path) => examples::campaign::patched(&preset, &std::fs::read_to_string(path)?)
            .map_err(|e| format!("{}: {e}", path.display()))?,
        None => preset,
    };
    let report = Report::of(examples::campaign::fly_with(&campaign, &base));
    print(&report);
    plot(&report.records, a.scenario)?;
    if let Some(path) = &a.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)?)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn print(r: &Report) {
    println!("\noutcomes: {:?}", r.outcomes());
    for t in r.records.iter().filter(|t| !t.landed()) {
        println!(
            "  seed {} {}: {} {:?}",
            t.seed, t.outcome, t.scenario, t.faults
        );
    }
    print!("\n{}", r.figure_table());
}

impl Ranges {
    fn name(self) -> &'static str {
        match self {
            Ranges::Full => "full",
            Ranges::Paper => "paper",
            Ranges::Deck => "deck",
        }
    }
}

fn plot(trials: &[Trial], ranges: Ranges) -> std::io::Result<()> {
    let (campaign, name) = match ranges {
        Ranges::Paper => ("paper scenario", "touchdowns_paper.svg"),
        Ranges::Deck => ("deck scenario", "touchdowns_deck.svg"),
        Ranges::Full => ("full scenario", "touchdowns.svg"),
    };
    examples::campaign::touchdown_chart(trials, campaign)
        .save(format!("out/monte_carlo/{name}"))?;
    println!("wrote out/monte_carlo/{name}");
    Ok(())
}

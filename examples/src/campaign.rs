//! Monte Carlo campaigns: seeded trials drawn from `ScenarioRanges`, flown
//! in parallel with `LanderConfig::robust()`, judged, summarised, and
//! written as the JSON report that `monte_carlo --json` and `results` share.

use indicatif::{ProgressBar, ProgressStyle};
use landing::{LanderConfig, Phase};
use landing_sim::{
    Actuation, Contact, RateLoopConfig, Scenario, ScenarioRanges, SimResult, Simulation,
    VehicleMismatch,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::stats::{max, mean, quantile};
use crate::svg::{Chart, Series};

/// Largest relative speed at contact of a success, m/s: a firm landing on skids.
pub const MAX_SPEED_MPS: f64 = 1.0;
/// Largest tilt at contact of a success, deg.
pub const MAX_TILT_DEG: f64 = 10.0;
/// With faults: vertical speed relative to the pad above which a contact is unsafe, m/s.
pub const UNSAFE_VERTICAL_MPS: f64 = 0.5;
/// With faults: tilt above which a contact is unsafe, deg.
pub const UNSAFE_TILT_DEG: f64 = 30.0;
/// Without a deadline: the NMPC's time limit, s (no tick comes near it).
pub const NO_DEADLINE_S: f64 = 1e3;

/// What a campaign flies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Campaign {
    /// Number of trials.
    pub trials: usize,
    /// Seed of the first trial; trial `i` has seed `seed + i`.
    pub seed: u64,
    /// The paper's conditions (`ScenarioRanges::paper`) instead of the full range.
    pub paper: bool,
    /// A random mix of faults on every trial (`with_random_faults`).
    pub faults: bool,
    /// A platform velocity sensor of this sigma (m/s) on every trial.
    pub platform_velocity_sigma_mps: Option<f64>,
    /// Lift the NMPC's wall-clock limit, so that outcomes do not depend on
    /// the machine's load.
    pub no_deadline: bool,
    /// The NMPC's QP time limit, s, instead of the default: a tighter one
    /// stands for a slower computer.
    pub qp_time_limit_s: Option<f64>,
    /// How the command reaches the motors, instead of the ranges' own.
    pub actuation: Option<Drive>,
    /// The simulated vehicle exactly as the lander's model of it.
    pub nominal_vehicle: bool,
}

/// How a campaign's command reaches the motors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// Through PX4's default rate loop (`RateLoopConfig::default`).
    RateLoop,
    /// Rotor thrusts straight to the motors.
    RotorThrusts,
}

impl Drive {
    /// Its `--actuation` value.
    pub fn name(&self) -> &'static str {
        match self {
            Drive::RateLoop => "rate-loop",
            Drive::RotorThrusts => "rotor-thrusts",
        }
    }
}

impl Campaign {
    /// The `monte_carlo` flags that fly this campaign.
    pub fn flags(&self) -> String {
        let mut f = format!("--trials {}", self.trials);
        if self.seed != 1 {
            f += &format!(" --seed {}", self.seed);
        }
        if self.paper {
            f += " --scenario paper";
        }
        if self.faults {
            f += " --faults";
        }
        if let Some(sigma) = self.platform_velocity_sigma_mps {
            f += &format!(" --platform-velocity {sigma}");
        }
        if self.no_deadline {
            f += " --no-deadline";
        }
        if let Some(limit) = self.qp_time_limit_s {
            f += &format!(" --qp-time-limit-ms {}", limit * 1e3);
        }
        if let Some(d) = self.actuation {
            f += &format!(" --actuation {}", d.name());
        }
        if self.nominal_vehicle {
            f += " --nominal-vehicle";
        }
        f
    }
}

/// One trial's outcome and figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// Its seed.
    pub seed: u64,
    /// What was flown, in words.
    pub scenario: String,
    /// `success`, `hard`, `tilted`, `off-pad`, `not-landed`, `aborted`,
    /// `timeout`, `error`; with faults `landed`, `aborted safely`, `unsafe`.
    pub outcome: String,
    /// Distance from the pad's centre at contact, m.
    pub touchdown_error_m: Option<f64>,
    /// Relative speed at contact, m/s.
    pub rel_speed_mps: Option<f64>,
    /// Tilt at contact, deg.
    pub tilt_deg: Option<f64>,
    /// Contact time less the prescribed touchdown time, s.
    pub time_error_s: Option<f64>,
    /// Vertical speed relative to the pad at contact, m/s.
    pub vertical_speed_mps: Option<f64>,
    /// Go-arounds flown.
    pub go_arounds: u32,
    /// The faults injected.
    pub faults: Vec<String>,
    /// Contact point on the pad (forward, left), m.
    #[serde(default)]
    pub offset_m: Option<(f64, f64)>,
    /// Every NMPC tick's time, ms.
    #[serde(skip)]
    pub solve_ms: Vec<f64>,
}

impl Trial {
    /// Whether the vehicle landed.
    pub fn landed(&self) -> bool {
        self.outcome == "success" || self.outcome == "landed"
    }
}

/// Mean, 95th percentile and largest value (null where there is none).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanP95Max {
    /// Mean.
    pub mean: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

/// Mean and largest value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanMax {
    /// Mean.
    pub mean: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

/// Largest value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Max {
    /// Largest value.
    pub max: Option<f64>,
}

/// Mean and largest magnitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanAbsMaxAbs {
    /// Mean magnitude.
    pub mean_abs: Option<f64>,
    /// Largest magnitude.
    pub max_abs: Option<f64>,
}

/// Median, 99th percentile and largest value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MedianP99Max {
    /// Median.
    pub median: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

/// A campaign's report: the summary and every trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Trials flown.
    pub trials: usize,
    /// Trials that landed.
    pub successes: usize,
    /// Their fraction.
    pub success_rate: f64,
    /// Trials that ended aborted (safely, with faults).
    pub aborts: usize,
    /// Trials with an unsafe contact.
    #[serde(rename = "unsafe")]
    pub unsafe_: usize,
    /// Go-arounds over all trials.
    pub go_arounds: u32,
    /// Landed trials' distance from the pad's centre, m: mean, p95, max.
    pub touchdown_error_m: MeanP95Max,
    /// Landed trials' relative speed at contact, m/s: mean, max.
    pub touchdown_rel_speed_mps: MeanMax,
    /// Landed trials' tilt at contact, deg: max.
    pub touchdown_tilt_deg: Max,
    /// Landed trials' touchdown time error, s: mean and max magnitude.
    pub touchdown_time_error_s: MeanAbsMaxAbs,
    /// Every NMPC tick of every trial, ms: median, p99, max.
    pub nmpc_solve_ms: MedianP99Max,
    /// Every trial.
    pub records: Vec<Trial>,
}

/// Flies the campaign on every core, with a progress bar on stderr.
pub fn fly(c: &Campaign) -> Vec<Trial> {
    let bar = ProgressBar::new(c.trials as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut trials: Vec<Trial> = (0..c.trials)
        .into_par_iter()
        .map(|i| {
            let trial = fly_one(c, c.seed + i as u64);
            bar.inc(1);
            trial
        })
        .collect();
    bar.finish();
    trials.sort_by_key(|t| t.seed);
    trials
}

/// One trial: its scenario drawn from `seed`, flown and judged.
pub fn fly_one(c: &Campaign, seed: u64) -> Trial {
    let mut ranges = if c.paper {
        ScenarioRanges::paper()
    } else {
        ScenarioRanges::full()
    };
    match c.actuation {
        Some(Drive::RateLoop) => ranges.actuation = Actuation::RateLoop(RateLoopConfig::default()),
        Some(Drive::RotorThrusts) => ranges.actuation = Actuation::RotorThrusts,
        None => {}
    }
    if c.nominal_vehicle {
        ranges.mismatch = VehicleMismatch::none();
    }
    let mut scenario = ranges.sample(seed);
    let mut faults = Vec::new();
    if c.faults {
        let (s, f) = landing_sim::with_random_faults(scenario, seed);
        scenario = s;
        faults = f.into_iter().map(String::from).collect();
    }
    let mut config = LanderConfig::robust();
    if c.no_deadline {
        config.solver_time_limit_s = NO_DEADLINE_S;
        config.tick_time_limit_s = NO_DEADLINE_S;
    }
    if let Some(limit) = c.qp_time_limit_s {
        config.solver_time_limit_s = limit;
    }
    if let Some(sigma) = c.platform_velocity_sigma_mps {
        scenario.platform_velocity = Some(scenario.platform_velocity_sensor(sigma));
        config.estimator.platform_velocity_sigma_mps = sigma;
    }
    // The delay is a calibrated property of the sensor link (as PX4's
    // EKF2_EV_DELAY): the lander is told it.
    config.estimator.measurement_delay_s = scenario.vehicle_position.latency_s;
    let name = describe(&scenario);
    match Simulation::new(config, scenario).and_then(|sim| sim.run()) {
        Ok(r) => judge(seed, name, &r, faults),
        Err(e) => Trial {
            seed,
            scenario: format!("{name} (error: {e})"),
            outcome: "error".into(),
            touchdown_error_m: None,
            rel_speed_mps: None,
            tilt_deg: None,
            time_error_s: None,
            vertical_speed_mps: None,
            go_arounds: 0,
            faults,
            offset_m: None,
            solve_ms: Vec::new(),
        },
    }
}

/// The outcome of a flight. Every contact counts, not only the last: a
/// hard first contact that bounces and settles is still a hard contact.
/// The figures are the unsafe contact's, or the final landing's.
fn judge(seed: u64, scenario: String, r: &SimResult, faults: Vec<String>) -> Trial {
    let unsafe_contact = |c: &Contact| {
        !c.on_pad
            || c.relative_velocity_mps.z.abs() > UNSAFE_VERTICAL_MPS
            || c.tilt_rad.to_degrees() > UNSAFE_TILT_DEG
    };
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
        outcome: outcome.into(),
        touchdown_error_m: c.map(|c| c.distance_m),
        rel_speed_mps: c.map(|c| c.relative_velocity_mps.norm()),
        tilt_deg: c.map(|c| c.tilt_rad.to_degrees()),
        time_error_s: c.zip(r.prescribed_touchdown_s).map(|(c, t)| c.time_s - t),
        vertical_speed_mps: c.map(|c| c.relative_velocity_mps.z),
        go_arounds: r.log.last().map_or(0, |x| x.output.telemetry.go_arounds),
        faults,
        offset_m: c.map(|c| (c.offset_on_pad_m.x, c.offset_on_pad_m.y)),
        solve_ms: r.solve_times_s().iter().map(|s| s * 1e3).collect(),
    }
}

/// The scenario in words: platform motion and speed, noise, wind, latency.
pub fn describe(s: &Scenario) -> String {
    use landing_sim::NoiseSigma as N;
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
    let actuation = match s.actuation {
        Actuation::RotorThrusts => String::from("rotor thrusts"),
        Actuation::RateLoop(c) => format!("rate loop {:.0} ms", c.time_constant_s() * 1e3),
    };
    format!(
        "{} {:.2} m/s, sigma {}, wind {:.1} m/s, latency {:.0} ms, {actuation}, mass {:.2} kg",
        s.platform.name(),
        speed,
        sigma,
        s.wind.steady_mps.norm(),
        s.vehicle_position.latency_s * 1e3,
        s.vehicle.mass_kg,
    )
}

/// `f(values)`, or `None` (null in JSON) when there are none.
fn stat(values: &[f64], f: impl Fn(&[f64]) -> f64) -> Option<f64> {
    (!values.is_empty())
        .then(|| f(values))
        .filter(|x| x.is_finite())
}

impl Report {
    /// The summary of `trials` (sorted by seed).
    pub fn of(trials: Vec<Trial>) -> Self {
        let ok: Vec<&Trial> = trials.iter().filter(|t| t.landed()).collect();
        let mut distance: Vec<f64> = ok.iter().filter_map(|t| t.touchdown_error_m).collect();
        distance.sort_by(f64::total_cmp);
        let speed: Vec<f64> = ok.iter().filter_map(|t| t.rel_speed_mps).collect();
        let tilt: Vec<f64> = ok.iter().filter_map(|t| t.tilt_deg).collect();
        let time_error: Vec<f64> = ok
            .iter()
            .filter_map(|t| t.time_error_s.map(f64::abs))
            .collect();
        let mut solve_ms: Vec<f64> = trials
            .iter()
            .flat_map(|t| t.solve_ms.iter().copied())
            .collect();
        solve_ms.sort_by(f64::total_cmp);
        let count = |o: &[&str]| {
            trials
                .iter()
                .filter(|t| o.contains(&t.outcome.as_str()))
                .count()
        };
        Self {
            trials: trials.len(),
            successes: ok.len(),
            success_rate: ok.len() as f64 / trials.len().max(1) as f64,
            aborts: count(&["aborted", "aborted safely"]),
            unsafe_: count(&["unsafe"]),
            go_arounds: trials.iter().map(|t| t.go_arounds).sum(),
            touchdown_error_m: MeanP95Max {
                mean: stat(&distance, mean),
                p95: stat(&distance, |v| quantile(v, 0.95)),
                max: stat(&distance, max),
            },
            touchdown_rel_speed_mps: MeanMax {
                mean: stat(&speed, mean),
                max: stat(&speed, max),
            },
            touchdown_tilt_deg: Max {
                max: stat(&tilt, max),
            },
            touchdown_time_error_s: MeanAbsMaxAbs {
                mean_abs: stat(&time_error, mean),
                max_abs: stat(&time_error, max),
            },
            nmpc_solve_ms: MedianP99Max {
                median: stat(&solve_ms, |v| quantile(v, 0.5)),
                p99: stat(&solve_ms, |v| quantile(v, 0.99)),
                max: stat(&solve_ms, max),
            },
            records: trials,
        }
    }

    /// The summary as a Markdown table of figures.
    pub fn figure_table(&self) -> String {
        let (e, v) = (self.touchdown_error_m, self.touchdown_rel_speed_mps);
        let (t, n) = (self.touchdown_time_error_s, self.nmpc_solve_ms);
        let landed = format!("{} ({:.1} %)", self.successes, 100.0 * self.success_rate);
        let rows = [
            ("trials", self.trials.to_string()),
            ("landed", landed),
            ("aborted", self.aborts.to_string()),
            ("unsafe", self.unsafe_.to_string()),
            ("go-arounds", self.go_arounds.to_string()),
            (
                "touchdown error, mean / p95 / max",
                format!(
                    "{} / {} / {} m",
                    num(e.mean, 4),
                    num(e.p95, 4),
                    num(e.max, 4)
                ),
            ),
            (
                "relative speed at contact, mean / max",
                format!("{} / {} m/s", num(v.mean, 3), num(v.max, 3)),
            ),
            (
                "tilt at contact, max",
                format!("{} deg", num(self.touchdown_tilt_deg.max, 2)),
            ),
            (
                "touchdown time error, mean / max abs",
                format!("{} / {} s", num(t.mean_abs, 3), num(t.max_abs, 3)),
            ),
            (
                "NMPC tick, median / p99 / max",
                format!(
                    "{} / {} / {} ms",
                    num(n.median, 3),
                    num(n.p99, 3),
                    num(n.max, 3)
                ),
            ),
        ];
        let mut s = String::from("| figure | value |\n|---|---|\n");
        for (k, v) in rows {
            s += &format!("| {k} | {v} |\n");
        }
        s
    }

    /// Each outcome with its count, in order of first appearance.
    pub fn outcomes(&self) -> Vec<(&str, usize)> {
        let mut outcomes: Vec<(&str, usize)> = Vec::new();
        for t in &self.records {
            match outcomes.iter_mut().find(|(o, _)| *o == t.outcome) {
                Some((_, n)) => *n += 1,
                None => outcomes.push((&t.outcome, 1)),
            }
        }
        outcomes
    }
}

/// The contact points of `trials` on the 0.5 m x 0.5 m pad: landed ones
/// and every other contact.
pub fn touchdown_chart(trials: &[Trial], campaign: &str) -> Chart {
    let half = 0.25;
    let mut chart = Chart::new(
        &format!(
            "Touchdown points on the 0.5 m x 0.5 m pad ({} trials, {campaign})",
            trials.len()
        ),
        "pad x (forward) [m]",
        "pad y (left) [m]",
    );
    chart.equal_axes = true;
    let edge = [(-half, -half), (half, -half), (half, half), (-half, half)];
    let mut edge = edge.to_vec();
    edge.push(edge[0]);
    chart.series.push(Series::line("pad edge", "gray", edge));
    let points = |landed: bool| {
        trials
            .iter()
            .filter(|t| t.landed() == landed)
            .filter_map(|t| t.offset_m)
            .collect::<Vec<_>>()
    };
    chart
        .series
        .push(Series::scatter("landed", "steelblue", points(true)));
    chart
        .series
        .push(Series::scatter("other contact", "crimson", points(false)));
    chart
}

/// `x` with `digits` decimals, `-` when there is none.
pub fn num(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.digits$}"))
}

//! Monte Carlo campaigns: seeded trials (`landing_sim::trial`) flown in
//! parallel, summarised, and written as the JSON report that `monte_carlo
//! --json` and `results` share.

use indicatif::{ProgressBar, ProgressStyle};
use landing::LanderConfig;
pub use landing_sim::trial::{Drive, Trial, TrialSpec};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::stats::{max, mean, quantile};
use crate::svg::{Chart, Series};

/// What a campaign flies: `trials` trials of one specification, seeds
/// `seed`, `seed + 1`, ...
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Campaign {
    /// Number of trials.
    pub trials: usize,
    /// Seed of the first trial; trial `i` has seed `seed + i`.
    pub seed: u64,
    /// What each trial flies.
    pub trial: TrialSpec,
}

impl Campaign {
    /// The `monte_carlo` flags that fly this campaign.
    pub fn flags(&self) -> String {
        let mut f = format!("--trials {}", self.trials);
        if self.seed != 1 {
            f += &format!(" --seed {}", self.seed);
        }
        f + &self.trial.flags()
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

/// Flies the campaign on every core with [`LanderConfig::robust`], with a
/// progress bar on stderr.
pub fn fly(c: &Campaign) -> Vec<Trial> {
    fly_with(c, &LanderConfig::robust())
}

/// [`fly`] with `base` in place of [`LanderConfig::robust`] (each trial
/// adapts it to its sensors, as [`TrialSpec::config`] says).
pub fn fly_with(c: &Campaign, base: &LanderConfig) -> Vec<Trial> {
    let bar = ProgressBar::new(c.trials as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {elapsed} ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut trials: Vec<Trial> = (0..c.trials)
        .into_par_iter()
        .map(|i| {
            let trial = c.trial.fly_with(base.clone(), c.seed + i as u64);
            bar.inc(1);
            trial
        })
        .collect();
    bar.finish();
    trials.sort_by_key(|t| t.seed);
    trials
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

/// [`LanderConfig::robust`] with the fields of the JSON object `patch` in
/// its place, nested objects field by field (`{"abort": {"lateral_gate_m":
/// 0.4}}` changes that one threshold). A field robust's configuration does
/// not have is refused by name, as is a configuration that does not
/// validate.
pub fn robust_with(patch: &str) -> Result<LanderConfig, String> {
    patched(&LanderConfig::robust(), patch)
}

/// [`robust_with`] over `base`.
pub fn patched(base: &LanderConfig, patch: &str) -> Result<LanderConfig, String> {
    let patch: serde_json::Value = serde_json::from_str(patch).map_err(|e| e.to_string())?;
    let mut config = serde_json::to_value(base).map_err(|e| e.to_string())?;
    merge(&mut config, patch, "")?;
    let config: LanderConfig = serde_json::from_value(config).map_err(|e| e.to_string())?;
    config.validate().map_err(|e| e.to_string())?;
    Ok(config)
}

/// `patch` over `into`, objects key by key; a key `into` lacks is an error.
fn merge(into: &mut serde_json::Value, patch: serde_json::Value, at: &str) -> Result<(), String> {
    use serde_json::Value;
    match (into, patch) {
        (Value::Object(into), Value::Object(patch)) => {
            for (key, value) in patch {
                let path = format!("{at}{key}");
                let slot = into
                    .get_mut(&key)
                    .ok_or_else(|| format!("unknown configuration field {path}"))?;
                merge(slot, value, &format!("{path}."))?;
            }
            Ok(())
        }
        (into, patch) => {
            *into = patch;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_patch_changes_its_fields_and_refuses_unknown_ones() {
        let c = robust_with(r#"{"abort": {"lateral_gate_m": 0.4}, "horizon": 40}"#).unwrap();
        let mut expected = LanderConfig::robust();
        expected.abort.lateral_gate_m = 0.4;
        expected.horizon = 40;
        assert_eq!(c, expected);
        assert_eq!(robust_with("{}").unwrap(), LanderConfig::robust());
        let e = robust_with(r#"{"abort": {"lateral_gate": 0.4}}"#).unwrap_err();
        assert!(e.contains("abort.lateral_gate"), "{e}");
        let e = robust_with(r#"{"horizon": 0}"#).unwrap_err();
        assert!(e.contains("horizon"), "{e}");
    }
}

//! Deck heave forecast: linear predictors of the pad's height, averaged
//! into bins, one per bin ahead, identified online by exponentially
//! weighted least squares on the last bins, into a table the heave is
//! interpolated from.
//!
//! A ship's deck at the pad moves by its heave and by its pitch and roll
//! times the pad's lever arm: two dozen components spread from 0.6 to 2.5
//! times each peak's frequency. A handful of oscillators cannot hold that
//! many; a linear predictor on the last seconds of the record can: the
//! least-squares predictor of the record's own spectrum, learnt as it goes.
//! Each bin ahead has its own predictor (direct, not the one-step model
//! iterated): a one-step fit to a noisy record is not the best many steps
//! on, and an iterated model whose fit is unstable diverges where a direct
//! one cannot. On a seven-component seaway under 5 cm of noise
//! (`forecasts_a_seaway_closer_than_the_oscillators`) it is off by 0.12 m
//! a second ahead where the oscillators are off by 0.20 m.

use nalgebra::{SMatrix, SVector};

use crate::LanderError;
use crate::config::{POSITIVE, positive, require};

/// Past bins the prediction is a linear combination of.
pub const FORECAST_LAGS: usize = 15;
/// Nodes of a [`Forecast`]'s table: the last closed bin, then the bins ahead.
pub const FORECAST_NODES: usize = 32;

/// Regressors: the lags and a constant (the mean level).
const REGRESSORS: usize = FORECAST_LAGS + 1;
/// Open bins kept for samples that arrive late.
const OPEN_BINS: usize = 8;
/// Bins ahead the table forecasts.
const LEADS: usize = FORECAST_NODES - 1;
/// Rows a lead's regression needs before its forecast is trusted: twice
/// its regressors.
const MIN_ROWS: usize = 2 * REGRESSORS;
/// Ridge added to the weighted normal equations, relative to their mean
/// diagonal: enough to solve them on a record that does not move (a
/// truck's level pad) and on a noise-free one, too little to bias a
/// seaway's fit. (Recursive least squares from a finite prior is the
/// same ridge at the prior's weight, which holds back the weak directions
/// of a many-component record.)
const RIDGE: f64 = 1e-9;

type Regressors = SVector<f64, REGRESSORS>;

/// The forecast's settings ([`crate::estimator::DeckPredictorConfig::forecast`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct ForecastConfig {
    /// Width of the bins the height samples are averaged into, s: the
    /// predictor's step. Default 0.2 (a sixth of the shortest swell a
    /// small vessel shows at its pad; 0.15 and 0.25 did as well).
    pub bin_s: f64,
    /// Weight a bin's squared error keeps per bin that follows: the
    /// record's memory is `bin_s / (1 - forgetting)`. Default 0.995 (40 s).
    pub forgetting: f64,
    /// How long after its end a bin waits for late samples before it is
    /// closed, s; later samples are left out of the forecast. Default 0.05
    /// (a ship's navigation system over a radio link is later than that
    /// by its latency: set it to the platform's latency).
    pub max_sample_age_s: f64,
    /// Time constant over which the forecast is drawn to the height the
    /// oscillator bank estimates now, s (the bins are at least a bin and
    /// [`Self::max_sample_age_s`] old, the bank has every sample): its
    /// offset fades as `(1 + t / T) exp(-t / T)`, which leaves the
    /// forecast's rate now as it is. Default 0.6 (0.3 and 1 did as well on the
    /// simulator's seaways, 0 a third worse now); 0 does not draw it.
    pub anchor_s: f64,
}

impl Default for ForecastConfig {
    fn default() -> Self {
        Self {
            bin_s: 0.2,
            forgetting: 0.995,
            max_sample_age_s: 0.05,
            anchor_s: 0.6,
        }
    }
}

impl ForecastConfig {
    /// Checks every field; the error names the first that is wrong.
    pub fn validate(&self) -> Result<(), LanderError> {
        let c = self;
        require!("estimator.deck.forecast.", c.bin_s, positive, POSITIVE);
        require!(
            "estimator.deck.forecast.",
            c.forgetting,
            |v: f64| v.is_finite() && v > 0.5 && v <= 1.0,
            "must be in (0.5, 1]"
        );
        require!(
            "estimator.deck.forecast.",
            c.max_sample_age_s,
            |v: f64| v.is_finite() && v >= 0.0 && v < (OPEN_BINS - 2) as f64 * c.bin_s,
            "must be at least 0 and under six bins"
        );
        require!(
            "estimator.deck.forecast.",
            c.anchor_s,
            |v: f64| v.is_finite() && v >= 0.0,
            "must be finite and not negative"
        );
        Ok(())
    }
}

/// The heave ahead as a table: what [`super::Heave`] carries when the
/// forecast is warm. Node `i` is at `first_node_s + i step_s` from now.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Forecast {
    /// Time of node 0 from now, s (negative: the last closed bin's centre).
    pub first_node_s: f64,
    /// Spacing of the nodes, s.
    pub step_s: f64,
    /// Height at each node, m.
    pub heights_m: [f64; FORECAST_NODES],
    /// Standard deviation of the forecast's error at each node, m.
    pub sigma_m: [f64; FORECAST_NODES],
    /// The nodes in use, at least 2: a lead's regression is trusted once
    /// it has twice as many rows as regressors, the nearer leads first.
    pub nodes: usize,
    /// The height offset that draws it to the present estimate, m, at
    /// `offset_at_s` from now, fading over `anchor_s`
    /// ([`ForecastConfig::anchor_s`]).
    pub offset_m: f64,
    /// When the offset was taken, s from now.
    pub offset_at_s: f64,
    /// Its time constant, s.
    pub anchor_s: f64,
}

impl Forecast {
    /// Height (m), vertical velocity (m/s) and acceleration (m/s^2)
    /// `ahead_s` from now, on the Catmull-Rom spline through the nodes;
    /// none beyond the table.
    pub fn ahead(&self, ahead_s: f64) -> Option<[f64; 3]> {
        let mut out = self.table_at(ahead_s)?;
        let (t, big_t) = ((ahead_s - self.offset_at_s).max(0.0), self.anchor_s);
        if big_t > 0.0 {
            let fade = (-t / big_t).exp() * self.offset_m;
            out[0] += (1.0 + t / big_t) * fade;
            out[1] -= t / (big_t * big_t) * fade;
            out[2] += (t / big_t - 1.0) / (big_t * big_t) * fade;
        }
        Some(out)
    }

    /// Time of the table's last node from now, s.
    pub fn end_s(&self) -> f64 {
        self.first_node_s + (self.nodes.clamp(2, FORECAST_NODES) - 1) as f64 * self.step_s
    }

    /// [`Self::ahead`] on the table alone, without the offset.
    pub fn table_at(&self, ahead_s: f64) -> Option<[f64; 3]> {
        let u = (ahead_s - self.first_node_s) / self.step_s;
        let n = self.nodes.clamp(2, FORECAST_NODES);
        let last = (n - 1) as f64;
        if !(u.is_finite() && u <= last) {
            return None;
        }
        let h = &self.heights_m;
        if u < 0.0 {
            // Before the first node: along its tangent.
            let rate = (h[1] - h[0]) / self.step_s;
            return Some([h[0] + rate * u * self.step_s, rate, 0.0]);
        }
        let i = (u.floor() as usize).min(n - 2);
        let s = u - i as f64;
        let at = |j: isize| h[(i as isize + j).clamp(0, last as isize) as usize];
        let (p0, p1, p2, p3) = (at(-1), at(0), at(1), at(2));
        let a = 0.5 * (-p0 + 3.0 * p1 - 3.0 * p2 + p3);
        let b = 0.5 * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3);
        let c = 0.5 * (p2 - p0);
        let dt = self.step_s;
        Some([
            ((a * s + b) * s + c) * s + p1,
            ((3.0 * a * s + 2.0 * b) * s + c) / dt,
            (6.0 * a * s + 2.0 * b) / (dt * dt),
        ])
    }

    /// The forecast's error `ahead_s` from now, m (linear between nodes);
    /// none beyond the table.
    pub fn sigma_at(&self, ahead_s: f64) -> Option<f64> {
        let n = self.nodes.clamp(2, FORECAST_NODES);
        let u = ((ahead_s - self.first_node_s) / self.step_s).max(0.0);
        if !(u.is_finite() && u <= (n - 1) as f64) {
            return None;
        }
        let i = (u.floor() as usize).min(n - 2);
        let s = u - i as f64;
        Some(self.sigma_m[i] + (self.sigma_m[i + 1] - self.sigma_m[i]) * s)
    }
}

/// One bin being filled: its index and the sum and count of its samples.
#[derive(Debug, Clone, Copy, Default)]
struct OpenBin {
    index: i64,
    sum: f64,
    count: u32,
}

/// The online forecaster of a scalar record (the pad's height).
#[derive(Debug, Clone)]
pub(crate) struct HeaveForecaster {
    config: ForecastConfig,
    /// Time since the first sample, s.
    clock_s: f64,
    /// Heights are kept relative to the first one, for conditioning.
    origin_m: f64,
    open: [OpenBin; OPEN_BINS],
    /// Index of the next bin to close.
    next_bin: i64,
    /// The last closed bins, newest first (relative heights).
    history: [f64; FORECAST_LAGS],
    closed: usize,
    /// The regressors after each of the last closed bins, newest first,
    /// and whether the record was long enough to fill them.
    regressors: [(Regressors, bool); FORECAST_NODES],
    /// The normal equations of the one-bin lead: every regressor but the
    /// newest, each weighted by the forgetting since.
    normal: SMatrix<f64, REGRESSORS, REGRESSORS>,
    /// Per lead, the weighted moments of its regressors and targets, its
    /// coefficients and its errors' mean square.
    moments: [Regressors; LEADS],
    coefficients: [Regressors; LEADS],
    error_variance: [f64; LEADS],
    /// Per lead, the newest regressors' leverage on its fit: how far
    /// outside the record they lie (a ramp after a level stretch).
    leverage: [f64; LEADS],
    /// Running mean and variance of the record.
    mean_m: f64,
    variance: f64,
    table: Option<Forecast>,
    /// When the table was built (the clock then), s.
    table_s: f64,
}

impl HeaveForecaster {
    /// A forecaster whose record starts at `height_m`.
    pub(crate) fn new(config: &ForecastConfig, height_m: f64) -> Result<Self, LanderError> {
        config.validate()?;
        if !height_m.is_finite() {
            return Err(LanderError::BadMeasurement("deck height"));
        }
        Ok(Self::unfilled(config, height_m))
    }

    /// A forecaster with no record, its first bin starting now.
    fn unfilled(config: &ForecastConfig, origin_m: f64) -> Self {
        Self {
            config: *config,
            clock_s: 0.0,
            origin_m,
            open: core::array::from_fn(|k| OpenBin {
                index: k as i64,
                ..OpenBin::default()
            }),
            next_bin: 0,
            history: [0.0; FORECAST_LAGS],
            closed: 0,
            regressors: [(Regressors::zeros(), false); FORECAST_NODES],
            normal: SMatrix::zeros(),
            moments: [Regressors::zeros(); LEADS],
            coefficients: [Regressors::zeros(); LEADS],
            error_variance: [0.0; LEADS],
            leverage: [0.0; LEADS],
            mean_m: 0.0,
            variance: 0.0,
            table: None,
            table_s: 0.0,
        }
    }

    /// The clock moves on by `dt_s`; the bins that can take no more samples close.
    pub(crate) fn step(&mut self, dt_s: f64) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        self.clock_s += dt_s;
        let c = self.config;
        let due = ((self.clock_s - c.max_sample_age_s) / c.bin_s).floor() as i64;
        if due - self.next_bin > (FORECAST_LAGS + FORECAST_NODES) as i64 {
            // A gap longer than the record it forecasts from: start again.
            *self = Self {
                clock_s: self.clock_s,
                next_bin: due,
                open: core::array::from_fn(|k| OpenBin {
                    index: due + k as i64,
                    ..OpenBin::default()
                }),
                ..Self::unfilled(&c, self.origin_m)
            };
            return;
        }
        while self.next_bin < due {
            self.close_bin();
        }
    }

    /// A height sample (m) taken `age_s` ago (finite, not negative: the
    /// caller checks); one too late for its bin is left out.
    pub(crate) fn add(&mut self, height_m: f64, age_s: f64) {
        let index = ((self.clock_s - age_s) / self.config.bin_s).floor() as i64;
        if index < self.next_bin || index >= self.next_bin + OPEN_BINS as i64 {
            return;
        }
        let bin = &mut self.open[index.rem_euclid(OPEN_BINS as i64) as usize];
        if bin.index != index {
            *bin = OpenBin {
                index,
                sum: 0.0,
                count: 0,
            };
        }
        bin.sum += height_m - self.origin_m;
        bin.count += 1;
    }

    /// The heave's table, from now on; none before the record is long enough.
    pub(crate) fn forecast(&self) -> Option<Forecast> {
        let mut f = self.table?;
        f.first_node_s -= self.clock_s - self.table_s;
        f.offset_at_s = 0.0;
        for h in &mut f.heights_m {
            *h += self.origin_m;
        }
        Some(f)
    }

    /// Closes the oldest open bin: its mean (or, without samples, the
    /// last forecast of it, which is not learnt from) joins the record,
    /// the regressions learn from it, and the table is rebuilt.
    fn close_bin(&mut self) {
        let slot = self.next_bin.rem_euclid(OPEN_BINS as i64) as usize;
        let bin = self.open[slot];
        let measured =
            (bin.index == self.next_bin && bin.count > 0).then(|| bin.sum / bin.count as f64);
        let value = match (measured, &self.table) {
            (Some(v), _) => v,
            (None, Some(t)) => t.heights_m[1],
            (None, None) => self.history[0],
        };
        if measured.is_some() {
            self.learn(value);
        }
        self.open[slot] = OpenBin {
            index: self.next_bin + OPEN_BINS as i64,
            sum: 0.0,
            count: 0,
        };
        self.next_bin += 1;
        self.history.rotate_right(1);
        self.history[0] = value;
        self.closed += 1;
        self.track_spread(value);
        let mut phi = Regressors::zeros();
        phi.fixed_rows_mut::<FORECAST_LAGS>(0)
            .copy_from_slice(&self.history);
        phi[FORECAST_LAGS] = 1.0;
        self.regressors.rotate_right(1);
        self.regressors[0] = (phi, self.closed >= FORECAST_LAGS);
        let leads = self.leads();
        if leads > 0 {
            self.solve(leads);
            self.build_table(leads);
        }
    }

    /// The leads whose regressions have enough rows to be solved: the
    /// lead of `h` bins has `h` fewer than the regressors filled so far.
    fn leads(&self) -> usize {
        self.solves(0).min(LEADS)
    }

    /// How many times lead `h` (0: one bin ahead) has been solved so far.
    fn solves(&self, h: usize) -> usize {
        let filled = (self.closed + 1).saturating_sub(FORECAST_LAGS);
        filled.saturating_sub(MIN_ROWS + h)
    }

    /// Each lead's regression takes in the bin `value` that its regressor
    /// of that many bins ago forecasts; the leads solved so far score their
    /// forecast of it.
    fn learn(&mut self, value: f64) {
        let lambda = self.config.forgetting;
        for h in 0..LEADS {
            let (phi, filled) = self.regressors[h];
            if !filled {
                continue;
            }
            self.moments[h] = self.moments[h] * lambda + phi * value;
            let solves = self.solves(h);
            if solves > 0 {
                let error = value - self.coefficients[h].dot(&phi);
                let w = (1.0 - lambda).max(1.0 / solves as f64);
                self.error_variance[h] += w * (error * error - self.error_variance[h]);
            }
        }
        let (phi, filled) = self.regressors[0];
        if filled {
            self.normal = self.normal * lambda + phi * phi.transpose();
        }
    }

    /// The first `leads` leads' coefficients (the rest have too few rows
    /// yet) from their weighted normal equations (those
    /// of the one-bin lead less the regressors too recent to have a target
    /// that far on), by Cholesky; a lead whose equations do not factor
    /// keeps its coefficients.
    fn solve(&mut self, leads: usize) {
        let lambda = self.config.forgetting;
        let newest = self.regressors[0].0;
        let mut normal = self.normal;
        for h in 0..leads {
            let scale = normal.trace() / REGRESSORS as f64;
            let ridged = normal + SMatrix::identity() * (RIDGE * scale).max(f64::MIN_POSITIVE);
            if let Some(c) = ridged.cholesky() {
                let (solved, spread) = (c.solve(&self.moments[h]), c.solve(&newest));
                if solved.iter().chain(spread.iter()).all(|v| v.is_finite()) {
                    self.coefficients[h] = solved;
                    self.leverage[h] = newest.dot(&spread).max(0.0);
                }
            }
            let (phi, filled) = self.regressors[h + 1];
            if filled {
                normal = (normal - phi * phi.transpose()) / lambda;
            }
        }
    }

    /// The running mean and variance of the record.
    fn track_spread(&mut self, value: f64) {
        let w = (1.0 - self.config.forgetting).max(1.0 / self.closed as f64);
        self.mean_m += w * (value - self.mean_m);
        self.variance += w * ((value - self.mean_m).powi(2) - self.variance);
    }

    /// The table: the last closed bin, then each lead's forecast from the
    /// newest regressors, with its standard deviation as a regression's
    /// prediction has it (its errors' spread, widened by the regressors'
    /// leverage), never above twice the record's spread.
    fn build_table(&mut self, leads: usize) {
        let spread = self.variance.max(0.0).sqrt();
        let phi = self.regressors[0].0;
        let mut heights = [0.0; FORECAST_NODES];
        let mut sigma = [0.0; FORECAST_NODES];
        heights[0] = self.history[0];
        sigma[0] = self.error_variance[0].max(0.0).sqrt().min(spread);
        for h in 0..leads {
            heights[h + 1] = self.coefficients[h].dot(&phi);
            let variance = self.error_variance[h].max(0.0) * (1.0 + self.leverage[h]);
            sigma[h + 1] = variance.sqrt().min(2.0 * spread);
        }
        let centre_s = (self.next_bin as f64 - 0.5) * self.config.bin_s;
        self.table = Some(Forecast {
            first_node_s: centre_s - self.clock_s,
            step_s: self.config.bin_s,
            heights_m: heights,
            sigma_m: sigma,
            nodes: leads + 1,
            offset_m: 0.0,
            offset_at_s: 0.0,
            anchor_s: self.config.anchor_s,
        });
        self.table_s = self.clock_s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::{DeckPredictor, DeckPredictorConfig, Heave};
    use core::f64::consts::TAU;

    /// A pad on a deck: heave at 7 and 4.5 s, and a pitch at 2.2 s and
    /// 1.6 s seen through a lever arm: more components than the bank has
    /// oscillators, as the simulator's seaways have.
    fn seaway(t: f64) -> f64 {
        1.0 + 0.20 * (TAU * t / 7.0).sin()
            + 0.10 * (TAU * t / 4.5 + 1.0).sin()
            + 0.08 * (TAU * t / 2.2 + 2.0).sin()
            + 0.05 * (TAU * t / 1.6 + 0.5).sin()
            + 0.04 * (TAU * t / 11.0 + 2.0).sin()
            + 0.03 * (TAU * t / 3.1 + 4.0).sin()
            + 0.03 * (TAU * t / 1.3 + 3.0).sin()
    }

    /// Gaussian noise of `sigma`, the same every run: a sum of twelve
    /// uniform draws of a hash of `k` (a forecaster would learn to predict
    /// a sum of sines as noise, and be judged on it).
    fn noise(k: usize, sigma: f64) -> f64 {
        let mut x = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let sum: f64 = (0..12)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 11) as f64 / (1u64 << 53) as f64
            })
            .sum();
        sigma * (sum - 6.0)
    }

    /// RMS error of `config`'s predictor `ahead_s` ahead over `height`,
    /// fed at 100 Hz under 5 cm of noise, each sample `age_s` late, from
    /// 30 s to 90 s.
    fn rms_error(
        config: &DeckPredictorConfig,
        height: impl Fn(f64) -> f64,
        ahead_s: f64,
        age_s: f64,
    ) -> f64 {
        let mut deck = DeckPredictor::new(config, height(0.0)).unwrap();
        let (mut sum, mut n) = (0.0, 0.0);
        for k in 1..=9000 {
            let t = k as f64 * 0.01;
            deck.predict(0.01).unwrap();
            deck.update_at(height(t - age_s) + noise(k, 0.05), age_s)
                .unwrap();
            if t > 30.0 {
                sum += (deck.ahead(ahead_s).height_m - height(t + ahead_s)).powi(2);
                n += 1.0;
            }
        }
        (sum / n).sqrt()
    }

    /// The oscillators and the forecast.
    fn with_forecast() -> DeckPredictorConfig {
        DeckPredictorConfig {
            forecast: Some(ForecastConfig::default()),
            ..DeckPredictorConfig::default()
        }
    }

    #[test]
    fn forecasts_a_seaway_closer_than_the_oscillators() {
        // The seaway's standard deviation is 0.17 m.
        let with = with_forecast();
        for (ahead_s, bound_m, ratio) in [(1.0, 0.14, 0.7), (2.0, 0.12, 0.85)] {
            let (forecast, oscillators) = (
                rms_error(&with, seaway, ahead_s, 0.0),
                rms_error(&DeckPredictorConfig::default(), seaway, ahead_s, 0.0),
            );
            assert!(
                forecast < bound_m && forecast < ratio * oscillators,
                "{ahead_s} s ahead: {forecast} m against {oscillators} m"
            );
        }
    }

    #[test]
    fn a_late_sample_joins_the_bin_of_its_time() {
        // 50 ms late: fused at its age the forecast is as close as on time.
        let with = with_forecast();
        let (on_time, late) = (
            rms_error(&with, seaway, 1.0, 0.0),
            rms_error(&with, seaway, 1.0, 0.05),
        );
        assert!(late < 1.2 * on_time, "{late} m against {on_time} m");
    }

    #[test]
    fn a_truck_is_forecast_as_it_drives() {
        // Flat, a 2 % ramp at 1 m/s, flat again, under 5 cm of noise: the
        // forecast stays within 2 (1 s ahead) and 3.5 (2 s ahead) noise
        // sigmas of the pad, within its own sigma (and one noise sigma)
        // where the road goes on as it was, and its top near its level.
        let truck = |t: f64| 0.5 + 0.02 * (t - 20.0).clamp(0.0, 15.0);
        let mut deck = DeckPredictor::new(&with_forecast(), truck(0.0)).unwrap();
        let mut worst = [0.0f64; 2];
        for k in 1..=6000 {
            let t = k as f64 * 0.01;
            deck.predict(0.01).unwrap();
            deck.update(truck(t) + noise(k, 0.05)).unwrap();
            if t < 16.0 {
                continue;
            }
            for (i, ahead) in [1.0, 2.0].into_iter().enumerate() {
                let p = deck.ahead(ahead);
                let e = (p.height_m - truck(t + ahead)).abs();
                worst[i] = worst[i].max(e);
                let steady = t + ahead < 20.0 || t > 38.0;
                assert!(
                    !steady || e < p.sigma_m + 0.05,
                    "{e} m, sigma {} m at {t} s",
                    p.sigma_m
                );
            }
        }
        assert!(
            worst[0] < 0.1 && worst[1] < 0.18,
            "worst errors {worst:?} m"
        );
        let heave = deck.heave();
        assert!(heave.forecast.is_some());
        assert!(heave.top_m() - truck(60.0) < 0.1, "{heave:?}");
    }

    /// `deck` fed the noise-free seaway at 100 Hz for `seconds`.
    fn feed(deck: &mut DeckPredictor, seconds: f64) {
        for k in 1..=(seconds * 100.0) as usize {
            deck.predict(0.01).unwrap();
            deck.update(seaway(k as f64 * 0.01)).unwrap();
        }
    }

    #[test]
    fn the_table_is_a_smooth_curve_with_its_own_derivatives() {
        let mut deck = DeckPredictor::new(&with_forecast(), 1.0).unwrap();
        feed(&mut deck, 30.0);
        let heave = deck.heave();
        let f = heave.forecast.expect("warm after 30 s");
        for t in [-0.05, 0.013, 0.37, 1.01, 2.55, 5.03] {
            let [z, vz, az] = heave.ahead(t);
            let h = 1e-5;
            let (lo, hi) = (heave.ahead(t - h), heave.ahead(t + h));
            approx::assert_abs_diff_eq!(vz, (hi[0] - lo[0]) / (2.0 * h), epsilon = 1e-6);
            if t >= 0.0 {
                approx::assert_abs_diff_eq!(az, (hi[1] - lo[1]) / (2.0 * h), epsilon = 1e-4);
            }
            approx::assert_abs_diff_eq!(
                heave.turned(t).ahead(0.5)[0],
                heave.ahead(t + 0.5)[0],
                epsilon = 1e-12
            );
            if t >= 0.0 {
                assert_eq!(z, deck.ahead(t).height_m);
            }
        }
        // Beyond the table, the oscillators.
        let beyond = f.first_node_s + f.step_s * FORECAST_NODES as f64 + 1.0;
        assert!(f.ahead(beyond).is_none());
        let oscillators = Heave {
            forecast: None,
            ..heave
        };
        assert_eq!(heave.ahead(beyond), oscillators.ahead(beyond));
    }

    #[test]
    fn a_long_gap_starts_the_record_again() {
        let mut deck = DeckPredictor::new(&with_forecast(), 1.0).unwrap();
        feed(&mut deck, 30.0);
        assert!(deck.heave().forecast.is_some());
        // A day without samples is one step, not half a million bins.
        deck.predict(86_400.0).unwrap();
        assert!(deck.heave().forecast.is_none());
        feed(&mut deck, 15.0);
        assert!(deck.heave().forecast.is_some());
    }

    #[test]
    fn bad_settings_are_refused() {
        for bad in [
            ForecastConfig {
                bin_s: 0.0,
                ..ForecastConfig::default()
            },
            ForecastConfig {
                forgetting: 1.5,
                ..ForecastConfig::default()
            },
            ForecastConfig {
                max_sample_age_s: f64::NAN,
                ..ForecastConfig::default()
            },
            ForecastConfig {
                max_sample_age_s: 5.0,
                ..ForecastConfig::default()
            },
            ForecastConfig {
                anchor_s: -1.0,
                ..ForecastConfig::default()
            },
        ] {
            let config = DeckPredictorConfig {
                forecast: Some(bad),
                ..DeckPredictorConfig::default()
            };
            assert!(config.validate().is_err(), "{bad:?}");
            assert!(DeckPredictor::new(&config, 1.0).is_err());
        }
    }
}

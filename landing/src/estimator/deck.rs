//! Deck heave prediction: the pad's height as a slowly drifting level plus
//! a few harmonic oscillators whose amplitudes, phases and frequencies are
//! estimated online (an unscented Kalman filter on the pad's height
//! samples), predicted ahead in closed form.
//!
//! A constant-velocity or constant-acceleration model extrapolates a heaving
//! deck along its tangent and is wrong by the heave's amplitude within a
//! quarter period. Ship motion is narrow-band: a few oscillators whose
//! amplitudes and phases drift slowly follow it. Their frequencies are
//! estimated, not fixed on a grid: a grid fine enough to hold each
//! component has more oscillators than the samples can tell apart.

use aukf::{
    Adaptation, Filter, FilterConfig, FilterError, Gate, MeasurementModel, Method, ProcessModel,
    Sensor,
};
use nalgebra::{SMatrix, SVector};

use super::forecast::{Forecast, ForecastConfig, HeaveForecaster};
use crate::LanderError;
use crate::config::{POSITIVE, positive, require};

/// Oscillators in the bank.
pub const DECK_OSCILLATORS: usize = 6;

/// State size: level, level rate, and per oscillator its cosine and sine
/// parts and its frequency.
const N: usize = 2 + 3 * DECK_OSCILLATORS;

/// Standard deviations of the heave over its level that [`Heave::top_m`]
/// takes for its highest: a narrow-band sea's crests exceed three in about
/// one in a hundred (Rayleigh: `exp(-9/2)`).
pub const HEAVE_PEAK_FACTOR: f64 = 3.0;

/// Time over which the heave passes from the forecast's table to the
/// oscillators where the table ends, s.
const FORECAST_HANDOVER_S: f64 = 1.0;

/// Slowest frequency an oscillator's estimate may take, rad/s (a 60 s period).
const MIN_FREQUENCY_RADPS: f64 = core::f64::consts::TAU / 60.0;

type DeckState = SVector<f64, N>;

/// The deck predictor's settings ([`DeckPredictor`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct DeckPredictorConfig {
    /// Shortest period the oscillators start at, s. Default 3: the
    /// shortest a small vessel's heave and pitch show.
    pub shortest_period_s: f64,
    /// Longest, s. Default 14; the starting periods between are spaced
    /// geometrically, each uncertain by a third of its frequency.
    pub longest_period_s: f64,
    /// Noise of the height samples, m. Default 0.1.
    pub height_sigma_m: f64,
    /// Noise of the vertical speed samples ([`DeckPredictor::update_rate_at`]),
    /// m/s. Default 0.1.
    pub rate_sigma_mps: f64,
    /// Noise of the deck's attitude samples
    /// ([`crate::LanderInput::platform_attitude`]), rad. Default 0.005
    /// (0.3 degrees: a small vessel's INS).
    pub attitude_sigma_rad: f64,
    /// Noise of its angular velocity samples
    /// ([`crate::LanderInput::platform_rates_radps`]), rad/s. Default 0.005.
    pub angular_rate_sigma_radps: f64,
    /// Initial uncertainty of each tilt oscillator part, rad. Default 0.05
    /// (on simulated seaways of 2 to 8 degrees, a second ahead, 0.1 and
    /// 0.02 were worse);
    /// the tilt's drifts are the heave's scaled by its ratio to
    /// [`Self::initial_wave_sigma_m`] ([`super::DeckTilt`]).
    pub initial_tilt_sigma_rad: f64,
    /// Drift of each oscillator's cosine and sine parts, m per sqrt(s).
    /// Default 0.03: a wave group's amplitude changes over tens of seconds.
    pub wave_drift_sigma: f64,
    /// Drift of the mean level's rate, m/s per sqrt(s). Default 0.01.
    pub level_drift_sigma: f64,
    /// Drift of each oscillator's frequency, rad/s per sqrt(s). Default
    /// 0.005: a seaway's spectrum changes over minutes.
    pub frequency_drift_sigma: f64,
    /// Initial uncertainty of each oscillator part, m. Default 0.3.
    pub initial_wave_sigma_m: f64,
    /// Time step of [`DeckPredictor::predict`], s. Default 0.01.
    pub nominal_dt_s: f64,
    /// Unscented (the default) or extended filter: on simulated decks the
    /// unscented one predicts a second ahead a fifth closer.
    pub method: Method,
    /// The heave ahead from a linear forecast of the height samples once
    /// it has a record long enough ([`ForecastConfig`]); the oscillators
    /// before that and beyond its table. Default None (the oscillators
    /// alone): on the simulator's seaways the forecast predicts the pad a
    /// second ahead with about half the oscillators' error, but the
    /// lander's descent does not yet land more with it (`docs/departures.md`).
    pub forecast: Option<ForecastConfig>,
}

impl Default for DeckPredictorConfig {
    fn default() -> Self {
        Self {
            shortest_period_s: 3.0,
            longest_period_s: 14.0,
            height_sigma_m: 0.1,
            rate_sigma_mps: 0.1,
            attitude_sigma_rad: 0.005,
            angular_rate_sigma_radps: 0.005,
            initial_tilt_sigma_rad: 0.05,
            wave_drift_sigma: 0.03,
            level_drift_sigma: 0.01,
            frequency_drift_sigma: 0.005,
            initial_wave_sigma_m: 0.3,
            nominal_dt_s: 0.01,
            method: Method::Unscented(aukf::SigmaParams::default()),
            forecast: None,
        }
    }
}

impl DeckPredictorConfig {
    /// Checks every field; the error names the first that is wrong.
    pub fn validate(&self) -> Result<(), LanderError> {
        let c = self;
        require!("estimator.deck.", c.shortest_period_s, positive, POSITIVE);
        require!(
            "estimator.deck.",
            c.longest_period_s,
            |v| positive(v) && v > c.shortest_period_s,
            "must be finite and longer than shortest_period_s"
        );
        require!("estimator.deck.", c.height_sigma_m, positive, POSITIVE);
        require!("estimator.deck.", c.rate_sigma_mps, positive, POSITIVE);
        require!("estimator.deck.", c.attitude_sigma_rad, positive, POSITIVE);
        require!(
            "estimator.deck.",
            c.angular_rate_sigma_radps,
            positive,
            POSITIVE
        );
        require!(
            "estimator.deck.",
            c.initial_tilt_sigma_rad,
            positive,
            POSITIVE
        );
        require!("estimator.deck.", c.wave_drift_sigma, positive, POSITIVE);
        require!("estimator.deck.", c.level_drift_sigma, positive, POSITIVE);
        require!(
            "estimator.deck.",
            c.frequency_drift_sigma,
            positive,
            POSITIVE
        );
        require!(
            "estimator.deck.",
            c.initial_wave_sigma_m,
            positive,
            POSITIVE
        );
        require!("estimator.deck.", c.nominal_dt_s, positive, POSITIVE);
        match &c.forecast {
            Some(f) => f.validate(),
            None => Ok(()),
        }
    }

    /// The settings of a tilt component's predictor ([`super::DeckTilt`]):
    /// the same periods, the attitude's noises, the heave's drifts scaled
    /// to the tilt's size.
    pub(crate) fn tilt_config(&self) -> DeckPredictorConfig {
        let scale = self.initial_tilt_sigma_rad / self.initial_wave_sigma_m;
        DeckPredictorConfig {
            height_sigma_m: self.attitude_sigma_rad,
            rate_sigma_mps: self.angular_rate_sigma_radps,
            wave_drift_sigma: self.wave_drift_sigma * scale,
            level_drift_sigma: self.level_drift_sigma * scale,
            initial_wave_sigma_m: self.initial_tilt_sigma_rad,
            forecast: None,
            ..*self
        }
    }

    /// The oscillators' starting angular frequencies, rad/s, longest period first.
    fn frequencies_radps(&self) -> [f64; DECK_OSCILLATORS] {
        let ratio = self.shortest_period_s / self.longest_period_s;
        core::array::from_fn(|k| {
            let x = k as f64 / (DECK_OSCILLATORS - 1) as f64;
            core::f64::consts::TAU / (self.longest_period_s * ratio.powf(x))
        })
    }
}

/// The heave as the predictor last estimated it, without its
/// uncertainty: what [`crate::estimator::PlatformEstimate`] carries so that
/// its prediction follows the deck ([`Heave::ahead`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Heave {
    /// The mean level, m.
    pub level_m: f64,
    /// Its rate, m/s.
    pub level_rate_mps: f64,
    /// Per oscillator: its cosine part (what it adds to the height now, m),
    /// its sine part (m) and its angular frequency (rad/s).
    pub oscillators: [[f64; 3]; DECK_OSCILLATORS],
    /// The forecast's table, where it is warm ([`DeckPredictorConfig::forecast`]):
    /// within it the heave ahead is the forecast's.
    #[cfg_attr(feature = "serde", serde(default))]
    pub forecast: Option<Forecast>,
}

impl Heave {
    /// Height (m), vertical velocity (m/s) and acceleration (m/s^2)
    /// `ahead_s` from now (negative: before): on the forecast's table where
    /// there is one, otherwise the oscillators' closed form.
    pub fn ahead(&self, ahead_s: f64) -> [f64; 3] {
        let Some((f, forecast)) = self
            .forecast
            .and_then(|f| f.ahead(ahead_s).map(|out| (f, out)))
        else {
            return self.oscillators_ahead(ahead_s);
        };
        // Over the table's last stretch, handed on to the oscillators
        // linearly in time (and the derivatives with it).
        let left = (f.end_s() - ahead_s) / FORECAST_HANDOVER_S;
        if left >= 1.0 {
            return forecast;
        }
        let (w, dw) = (left.max(0.0), -1.0 / FORECAST_HANDOVER_S);
        let bank = self.oscillators_ahead(ahead_s);
        let d: [f64; 3] = core::array::from_fn(|i| forecast[i] - bank[i]);
        [
            bank[0] + w * d[0],
            bank[1] + w * d[1] + dw * d[0],
            bank[2] + w * d[2] + 2.0 * dw * d[1],
        ]
    }

    /// [`Self::ahead`] by the level and the oscillators alone.
    fn oscillators_ahead(&self, ahead_s: f64) -> [f64; 3] {
        let t = ahead_s;
        let mut out = [
            self.level_m + self.level_rate_mps * t,
            self.level_rate_mps,
            0.0,
        ];
        for [c, s, w] in self.oscillators {
            let w = w.max(MIN_FREQUENCY_RADPS);
            let (sn, cs) = (w * t).sin_cos();
            let (ct, st) = (c * cs - s * sn, c * sn + s * cs);
            out[0] += ct;
            out[1] -= w * st;
            out[2] -= w * w * ct;
        }
        out
    }

    /// The highest the heave reaches, m: the level plus the smaller of the
    /// oscillators' amplitudes summed (what they reach in phase, a strict
    /// bound) and [`HEAVE_PEAK_FACTOR`] times their standard deviation
    /// (what a sea of many components, which rarely fall in phase, reaches).
    pub fn top_m(&self) -> f64 {
        let amplitudes = self.oscillators.map(|[c, s, _]| c.hypot(s));
        let sum: f64 = amplitudes.iter().sum();
        let sigma = (amplitudes.iter().map(|a| a * a).sum::<f64>() / 2.0).sqrt();
        self.level_m + sum.min(HEAVE_PEAK_FACTOR * sigma)
    }

    /// The same heave `ahead_s` on: its level moved and its oscillators
    /// turned.
    pub fn turned(&self, ahead_s: f64) -> Heave {
        let t = ahead_s;
        Heave {
            level_m: self.level_m + self.level_rate_mps * t,
            level_rate_mps: self.level_rate_mps,
            oscillators: self.oscillators.map(|[c, s, w]| {
                let (sn, cs) = (w.max(MIN_FREQUENCY_RADPS) * t).sin_cos();
                [c * cs - s * sn, c * sn + s * cs, w]
            }),
            forecast: self.forecast.map(|mut f| {
                f.first_node_s -= t;
                f.offset_at_s -= t;
                f
            }),
        }
    }
}

/// The deck's predicted height at some time ahead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeckPrediction {
    /// Height, m.
    pub height_m: f64,
    /// Vertical velocity, m/s.
    pub rate_mps: f64,
    /// Standard deviation of the height, m.
    pub sigma_m: f64,
}

/// The process: the level drifts, each oscillator turns at its own frequency.
#[derive(Debug, Clone, Copy)]
struct Bank;

/// Oscillator `k`'s (cosine, sine, frequency) indices.
fn oscillator(k: usize) -> (usize, usize, usize) {
    let i = 2 + 3 * k;
    (i, i + 1, i + 2)
}

/// Oscillator `k`'s frequency in `x`, kept above [`MIN_FREQUENCY_RADPS`], rad/s.
fn frequency(x: &DeckState, k: usize) -> f64 {
    x[oscillator(k).2].max(MIN_FREQUENCY_RADPS)
}

/// Oscillator `k` of `x` turned on by `tau` seconds: its cosine and sine
/// parts, and the turn's (sine, cosine).
fn turned(x: &DeckState, k: usize, tau: f64) -> ((f64, f64), (f64, f64)) {
    let (c, s, _) = oscillator(k);
    let (sn, cs) = (frequency(x, k) * tau).sin_cos();
    ((x[c] * cs - x[s] * sn, x[c] * sn + x[s] * cs), (sn, cs))
}

impl ProcessModel<N, N, 0> for Bank {
    fn propagate(&self, x: &DeckState, _u: &SVector<f64, 0>, dt_s: f64) -> DeckState {
        let mut y = *x;
        y[0] += x[1] * dt_s;
        for k in 0..DECK_OSCILLATORS {
            let (c, s, _) = oscillator(k);
            (y[c], y[s]) = turned(x, k, dt_s).0;
        }
        y
    }

    fn jacobian(
        &self,
        x: &DeckState,
        _u: &SVector<f64, 0>,
        dt_s: f64,
    ) -> Option<SMatrix<f64, N, N>> {
        let mut f = SMatrix::<f64, N, N>::identity();
        f[(0, 1)] = dt_s;
        for k in 0..DECK_OSCILLATORS {
            let (c, s, w) = oscillator(k);
            let ((ct, st), (sn, cs)) = turned(x, k, dt_s);
            f[(c, c)] = cs;
            f[(c, s)] = -sn;
            f[(s, c)] = sn;
            f[(s, s)] = cs;
            f[(c, w)] = -dt_s * st;
            f[(s, w)] = dt_s * ct;
        }
        Some(f)
    }
}

/// The height, or its rate, `lag_s` before the state's time: the level
/// and every oscillator turned back by the lag (a late sample's model).
#[derive(Debug, Clone, Copy)]
struct DeckSample {
    lag_s: f64,
    rate: bool,
}

impl MeasurementModel<N, N, 1, 1> for DeckSample {
    fn measure(&self, x: &DeckState) -> SVector<f64, 1> {
        SVector::from([heave(x).ahead(-self.lag_s)[usize::from(self.rate)]])
    }

    fn jacobian(&self, x: &DeckState) -> Option<SMatrix<f64, 1, N>> {
        let g = if self.rate {
            rate_gradient(x, -self.lag_s)
        } else {
            height_gradient(x, -self.lag_s)
        };
        Some(g.transpose())
    }
}

/// The heave state `x` holds.
fn heave(x: &DeckState) -> Heave {
    Heave {
        level_m: x[0],
        level_rate_mps: x[1],
        oscillators: core::array::from_fn(|k| {
            let (c, s, _) = oscillator(k);
            [x[c], x[s], frequency(x, k)]
        }),
        forecast: None,
    }
}

/// The gradient of the height `tau` seconds on with respect to the state.
fn height_gradient(x: &DeckState, tau: f64) -> DeckState {
    let mut g = DeckState::zeros();
    g[0] = 1.0;
    g[1] = tau;
    for k in 0..DECK_OSCILLATORS {
        let (c, s, w) = oscillator(k);
        let ((_, st), (sn, cs)) = turned(x, k, tau);
        (g[c], g[s], g[w]) = (cs, -sn, -tau * st);
    }
    g
}

/// The gradient of the vertical rate `tau` seconds on with respect to the
/// state (a frequency held at its floor has none).
fn rate_gradient(x: &DeckState, tau: f64) -> DeckState {
    let mut g = DeckState::zeros();
    g[1] = 1.0;
    for k in 0..DECK_OSCILLATORS {
        let (c, s, w) = oscillator(k);
        let ((ct, st), (sn, cs)) = turned(x, k, tau);
        let omega = frequency(x, k);
        let free = if x[w] > MIN_FREQUENCY_RADPS { 1.0 } else { 0.0 };
        (g[c], g[s], g[w]) = (-omega * sn, -omega * cs, -(st + omega * tau * ct) * free);
    }
    g
}

/// Estimates a deck's heave from its height samples (and, where it is
/// measured, its vertical speed) and predicts it ahead.
///
/// ```
/// use landing::estimator::{DeckPredictor, DeckPredictorConfig};
/// let mut deck = DeckPredictor::new(&DeckPredictorConfig::default(), 1.0)?;
/// // A deck heaving 0.3 m at an 8 s period about 1 m.
/// let height = |t: f64| 1.0 + 0.3 * (core::f64::consts::TAU * t / 8.0).sin();
/// for k in 1..=6000 {
///     deck.predict(0.01)?;
///     deck.update(height(k as f64 * 0.01))?;
/// }
/// // Two seconds ahead, a quarter period: within 5 cm of the 0.3 m swell.
/// let ahead = deck.ahead(2.0);
/// assert!((ahead.height_m - height(62.0)).abs() < 0.05);
/// # Ok::<(), landing::LanderError>(())
/// ```
#[derive(Debug, Clone)]
pub struct DeckPredictor {
    filter: Filter<Bank, N, N, 0>,
    height: Sensor<DeckSample, 1, 1>,
    rate: Sensor<DeckSample, 1, 1>,
    forecaster: Option<HeaveForecaster>,
    config: DeckPredictorConfig,
}

impl DeckPredictor {
    /// A predictor at rest at `height_m`, its waves unknown.
    pub fn new(config: &DeckPredictorConfig, height_m: f64) -> Result<Self, LanderError> {
        config.validate()?;
        if !height_m.is_finite() {
            return Err(LanderError::BadMeasurement("deck height"));
        }
        let dt = config.nominal_dt_s;
        let mut q = SMatrix::<f64, N, N>::zeros();
        q[(1, 1)] = config.level_drift_sigma.powi(2) * dt;
        let mut p = SMatrix::<f64, N, N>::zeros();
        p[(0, 0)] = config.height_sigma_m.powi(2);
        // The level's rate starts uncertain by ten of its drifts (0.1 m/s).
        p[(1, 1)] = (10.0 * config.level_drift_sigma).powi(2);
        let mut x0 = DeckState::zeros();
        x0[0] = height_m;
        for (k, w0) in config.frequencies_radps().into_iter().enumerate() {
            let (c, s, w) = oscillator(k);
            for i in [c, s] {
                q[(i, i)] = config.wave_drift_sigma.powi(2) * dt;
                p[(i, i)] = config.initial_wave_sigma_m.powi(2);
            }
            q[(w, w)] = config.frequency_drift_sigma.powi(2) * dt;
            p[(w, w)] = (w0 / 3.0).powi(2);
            x0[w] = w0;
        }
        let filter = Filter::new(
            Bank,
            FilterConfig {
                method: config.method,
                adaptation: Adaptation::None,
                process_noise: q,
            },
            x0,
            p,
        )?;
        let sensor = |rate: bool, sigma: f64| {
            let model = DeckSample { lag_s: 0.0, rate };
            let r = SMatrix::<f64, 1, 1>::new(sigma * sigma);
            Ok::<_, FilterError>(
                Sensor::new(model, r, Gate::ChiSquare(0.9999))?.with_gate_reopening(5),
            )
        };
        Ok(Self {
            filter,
            height: sensor(false, config.height_sigma_m)?,
            rate: sensor(true, config.rate_sigma_mps)?,
            forecaster: config
                .forecast
                .map(|f| HeaveForecaster::new(&f, height_m))
                .transpose()?,
            config: *config,
        })
    }

    /// Moves the estimate `dt_s` on (the process noise is built for
    /// [`DeckPredictorConfig::nominal_dt_s`]).
    pub fn predict(&mut self, dt_s: f64) -> Result<(), LanderError> {
        Ok(self.step(dt_s)?)
    }

    /// [`Self::predict`], with the filter's error.
    pub(crate) fn step(&mut self, dt_s: f64) -> Result<(), FilterError> {
        self.filter.predict(&SVector::zeros(), dt_s)?;
        if let Some(f) = &mut self.forecaster {
            f.step(dt_s);
        }
        Ok(())
    }

    /// Corrects with one sample of the pad's height, m, taken now; whether
    /// the gate took it.
    pub fn update(&mut self, height_m: f64) -> Result<bool, LanderError> {
        self.update_at(height_m, 0.0)
    }

    /// Corrects with a sample of the pad's height (m) taken `age_s` ago
    /// (not negative): compared with the heave turned back by its age, so a
    /// late sample does not drag the estimate behind the deck.
    pub fn update_at(&mut self, height_m: f64, age_s: f64) -> Result<bool, LanderError> {
        self.correct_at(false, height_m, age_s).map_err(bad_sample)
    }

    /// Corrects with a sample of the pad's vertical speed (m/s, up) taken
    /// `age_s` ago, from the ship's own navigation: the heave's phase,
    /// which its noisy heights show only late.
    pub fn update_rate_at(&mut self, rate_mps: f64, age_s: f64) -> Result<bool, LanderError> {
        self.correct_at(true, rate_mps, age_s).map_err(bad_sample)
    }

    /// [`Self::update_at`] (`rate` false) or [`Self::update_rate_at`],
    /// with the filter's error.
    pub(crate) fn correct_at(
        &mut self,
        rate: bool,
        value: f64,
        age_s: f64,
    ) -> Result<bool, FilterError> {
        if !value.is_finite() {
            return Err(FilterError::NonFinite("deck height or rate"));
        }
        if !(age_s.is_finite() && age_s >= 0.0) {
            return Err(FilterError::NonFinite("deck sample's age"));
        }
        let sensor = if rate {
            &mut self.rate
        } else {
            &mut self.height
        };
        sensor.model.lag_s = age_s;
        let report = self.filter.update(sensor, &SVector::from([value]))?;
        if let Some(f) = &mut self.forecaster
            && !rate
            && !report.rejected
        {
            f.add(value, age_s);
        }
        Ok(!report.rejected)
    }

    /// The filter's state: level, level rate, and per oscillator its
    /// cosine and sine parts (m) and its frequency (rad/s).
    pub fn state(&self) -> &SVector<f64, N> {
        self.filter.state()
    }

    /// The heave as estimated now.
    pub fn heave(&self) -> Heave {
        let mut h = heave(self.filter.state());
        h.forecast = self.forecast(&h);
        h
    }

    /// The forecast, drawn to the height `bank` (the oscillators' heave)
    /// puts the pad at now.
    fn forecast(&self, bank: &Heave) -> Option<Forecast> {
        let mut f = self.forecaster.as_ref()?.forecast()?;
        f.offset_m = bank.ahead(0.0)[0] - f.table_at(0.0)?[0];
        Some(f)
    }

    /// The height now and its rate.
    pub fn now(&self) -> DeckPrediction {
        self.ahead(0.0)
    }

    /// The height `ahead_s` from now (not negative), in closed form; its
    /// uncertainty to first order.
    pub fn ahead(&self, ahead_s: f64) -> DeckPrediction {
        let tau = ahead_s.max(0.0);
        let x = self.filter.state();
        let heave = self.heave();
        let [height, rate, _] = heave.ahead(tau);
        let g = height_gradient(x, tau);
        let c = &self.config;
        let drift = c.level_drift_sigma.powi(2) * tau.powi(3) / 3.0
            + DECK_OSCILLATORS as f64 * c.wave_drift_sigma.powi(2) * tau;
        let variance = (g.transpose() * self.filter.covariance() * g)[(0, 0)] + drift;
        let mut sigma_m = variance.max(0.0).sqrt();
        if let Some(f) = heave.forecast
            && let Some(forecast_m) = f.sigma_at(tau)
        {
            let w = ((f.end_s() - tau) / FORECAST_HANDOVER_S).clamp(0.0, 1.0);
            sigma_m += w * (forecast_m - sigma_m);
        }
        DeckPrediction {
            height_m: height,
            rate_mps: rate,
            sigma_m,
        }
    }
}

/// A filter's refusal of a bad sample as the lander's.
fn bad_sample(e: FilterError) -> LanderError {
    match e {
        FilterError::NonFinite(what) => LanderError::BadMeasurement(what),
        e => e.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two swells and a slow one about 1 m: the kind of sum a deck heaves by.
    fn multi_sine(t: f64) -> f64 {
        use core::f64::consts::TAU;
        1.0 + 0.25 * (TAU * t / 7.0).sin()
            + 0.12 * (TAU * t / 4.5 + 1.0).sin()
            + 0.05 * (TAU * t / 12.0 + 2.0).sin()
    }

    /// Deterministic noise of about `sigma`: a sum of incommensurate sines.
    fn noise(k: usize, sigma: f64) -> f64 {
        let k = k as f64;
        sigma * ((k * 0.7).sin() + (k * 1.9 + 0.3).sin() + (k * 3.7 + 1.1).sin()) * 0.8
    }

    /// A predictor fed `height` for `seconds` at 100 Hz, each sample
    /// `age_s` late and fused at its age (or as if taken now).
    fn fed(
        height: impl Fn(f64) -> f64,
        seconds: f64,
        age_s: f64,
        at_its_age: bool,
    ) -> DeckPredictor {
        let mut deck = DeckPredictor::new(&DeckPredictorConfig::default(), height(0.0)).unwrap();
        for k in 1..=(seconds * 100.0) as usize {
            let t = k as f64 * 0.01;
            deck.predict(0.01).unwrap();
            let z = height(t - age_s) + noise(k, 0.05);
            let age = if at_its_age { age_s } else { 0.0 };
            deck.update_at(z, age).unwrap();
        }
        deck
    }

    #[test]
    fn the_heave_predicts_in_closed_form_as_the_predictor_does() {
        let deck = fed(multi_sine, 60.0, 0.0, true);
        let heave = deck.heave();
        for t in [0.0, 0.3, 1.0, 2.5] {
            let [z, vz, az] = heave.ahead(t);
            assert_eq!(z, deck.ahead(t).height_m);
            assert_eq!(vz, deck.ahead(t).rate_mps);
            // Its own derivatives, by central differences.
            let h = 1e-4;
            let (lo, hi) = (heave.ahead(t - h), heave.ahead(t + h));
            approx::assert_abs_diff_eq!(vz, (hi[0] - lo[0]) / (2.0 * h), epsilon = 1e-6);
            approx::assert_abs_diff_eq!(az, (hi[1] - lo[1]) / (2.0 * h), epsilon = 1e-6);
            // Turned on, it predicts the rest of the way.
            let turned = heave.turned(t).ahead(1.0);
            for (a, b) in turned.iter().zip(heave.ahead(t + 1.0)) {
                approx::assert_abs_diff_eq!(*a, b, epsilon = 1e-12);
            }
        }
        // Its top bounds it, and is near the sum's own top (0.42 m above 1 m).
        let top = heave.top_m();
        assert!((0..6000).all(|k| heave.ahead(k as f64 * 0.01)[0] <= top + 1e-12));
        assert!((top - 1.42).abs() < 0.15, "top {top}");
    }

    #[test]
    fn the_samples_gradients_are_their_derivatives() {
        let deck = fed(multi_sine, 30.0, 0.0, true);
        let x = *deck.state();
        for tau in [-0.2, 0.0, 0.7] {
            for rate in [false, true] {
                let model = DeckSample { lag_s: -tau, rate };
                let g = model.jacobian(&x).unwrap();
                for j in 0..N {
                    let h = 1e-6 * x[j].abs().max(1.0);
                    let (mut hi, mut lo) = (x, x);
                    hi[j] += h;
                    lo[j] -= h;
                    let numeric = (model.measure(&hi)[0] - model.measure(&lo)[0]) / (2.0 * h);
                    approx::assert_abs_diff_eq!(g[j], numeric, epsilon = 1e-6);
                }
            }
        }
    }

    #[test]
    fn a_measured_rate_shows_the_heave_s_phase() {
        // Heights under 5 cm of noise, and the same deck's vertical speed
        // under 5 cm/s: the rate estimate follows the swell several times
        // closer than from the heights alone.
        let rate = |t: f64| (multi_sine(t + 1e-5) - multi_sine(t - 1e-5)) / 2e-5;
        let error = |with_rate: bool| {
            let mut deck = DeckPredictor::new(&DeckPredictorConfig::default(), 1.0).unwrap();
            let (mut sum, mut n) = (0.0, 0.0);
            for k in 1..=6000 {
                let t = k as f64 * 0.01;
                deck.predict(0.01).unwrap();
                deck.update(multi_sine(t) + noise(k, 0.05)).unwrap();
                if with_rate {
                    deck.update_rate_at(rate(t) + noise(k + 7, 0.05), 0.0)
                        .unwrap();
                }
                if t > 30.0 {
                    sum += (deck.now().rate_mps - rate(t)).powi(2);
                    n += 1.0;
                }
            }
            (sum / n).sqrt()
        };
        let (with, without) = (error(true), error(false));
        assert!(with < 0.4 * without, "{with} against {without} m/s");
    }

    #[test]
    fn a_late_sample_is_fused_at_its_time() {
        // 0.2 s late: taken as now, the estimate trails the deck by 0.2 s
        // (up to 0.25 m / s x 0.2 s of the swell's rate, 7 cm); fused at
        // its age, it does not.
        let error = |at_its_age: bool| {
            let deck = fed(multi_sine, 90.0, 0.2, at_its_age);
            (deck.now().height_m - multi_sine(90.0)).abs()
                + (deck.ahead(1.0).height_m - multi_sine(91.0)).abs()
        };
        let (at_age, as_now) = (error(true), error(false));
        assert!(
            at_age < 0.05 && at_age < 0.5 * as_now,
            "{at_age} against {as_now}"
        );
    }

    #[test]
    fn a_pad_that_does_not_heave_is_predicted_as_it_is() {
        // A truck: flat, then up a 2 % ramp at 1 m/s, then flat again, under
        // 5 cm of noise. The oscillators take up some of the ramp's kinks,
        // so the prediction is off by up to 3 noise sigmas two seconds
        // ahead (2 one second ahead), never by more than its own sigma,
        // and the heave's top stays within a few centimetres of its level.
        let truck = |t: f64| 0.5 + 0.02 * (t - 20.0).clamp(0.0, 15.0);
        let mut deck = DeckPredictor::new(&DeckPredictorConfig::default(), truck(0.0)).unwrap();
        let mut worst = [0.0f64; 2];
        for k in 1..=6000 {
            let t = k as f64 * 0.01;
            deck.predict(0.01).unwrap();
            deck.update(truck(t) + noise(k, 0.05)).unwrap();
            if t > 10.0 {
                for (i, ahead) in [1.0, 2.0].into_iter().enumerate() {
                    let p = deck.ahead(ahead);
                    let e = (p.height_m - truck(t + ahead)).abs();
                    assert!(
                        e < p.sigma_m,
                        "{e} m against sigma {} m at {t} s",
                        p.sigma_m
                    );
                    worst[i] = worst[i].max(e);
                }
            }
        }
        let heave = deck.heave();
        assert!(
            worst[0] < 0.1 && worst[1] < 0.16,
            "worst errors {worst:?} m"
        );
        assert!(heave.top_m() - heave.level_m < 0.05, "{heave:?}");
    }

    #[test]
    fn bad_samples_and_settings_are_refused_and_change_nothing() {
        let mut deck = DeckPredictor::new(&DeckPredictorConfig::default(), 1.0).unwrap();
        for _ in 0..100 {
            deck.predict(0.01).unwrap();
            deck.update(1.1).unwrap();
        }
        let before = (*deck.state(), deck.now());
        for bad in [f64::NAN, f64::INFINITY] {
            assert!(matches!(
                deck.update(bad),
                Err(LanderError::BadMeasurement(_))
            ));
        }
        assert!(deck.predict(-0.01).is_err());
        assert!(deck.update_rate_at(f64::NAN, 0.0).is_err());
        assert!(deck.update_at(1.0, -0.1).is_err());
        assert_eq!((*deck.state(), deck.now()), before);
        assert!(DeckPredictor::new(&DeckPredictorConfig::default(), f64::NAN).is_err());
        let inverted = DeckPredictorConfig {
            longest_period_s: 2.0,
            ..DeckPredictorConfig::default()
        };
        let e = inverted.validate().unwrap_err().to_string();
        assert!(e.contains("longest_period_s"), "{e}");
    }
}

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
    Adaptation, Filter, FilterConfig, Gate, MeasurementModel, Method, ProcessModel, Sensor,
};
use nalgebra::{SMatrix, SVector};

use crate::LanderError;
use crate::config::{POSITIVE, positive, require};

/// Oscillators in the bank.
pub const DECK_OSCILLATORS: usize = 6;

/// State size: level, level rate, and per oscillator its cosine and sine
/// parts and its frequency.
const N: usize = 2 + 3 * DECK_OSCILLATORS;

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
}

impl Default for DeckPredictorConfig {
    fn default() -> Self {
        Self {
            shortest_period_s: 3.0,
            longest_period_s: 14.0,
            height_sigma_m: 0.1,
            wave_drift_sigma: 0.03,
            level_drift_sigma: 0.01,
            frequency_drift_sigma: 0.005,
            initial_wave_sigma_m: 0.3,
            nominal_dt_s: 0.01,
            method: Method::Unscented(aukf::SigmaParams::default()),
        }
    }
}

impl DeckPredictorConfig {
    /// Checks every field; the error names the first that is wrong.
    pub fn validate(&self) -> Result<(), LanderError> {
        let c = self;
        require!("deck.", c.shortest_period_s, positive, POSITIVE);
        require!(
            "deck.",
            c.longest_period_s,
            |v| positive(v) && v > c.shortest_period_s,
            "must be finite and longer than shortest_period_s"
        );
        require!("deck.", c.height_sigma_m, positive, POSITIVE);
        require!("deck.", c.wave_drift_sigma, positive, POSITIVE);
        require!("deck.", c.level_drift_sigma, positive, POSITIVE);
        require!("deck.", c.frequency_drift_sigma, positive, POSITIVE);
        require!("deck.", c.initial_wave_sigma_m, positive, POSITIVE);
        require!("deck.", c.nominal_dt_s, positive, POSITIVE);
        Ok(())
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

/// The height: the level plus every oscillator's cosine part.
#[derive(Debug, Clone, Copy)]
struct Height;

fn height_row() -> SMatrix<f64, 1, N> {
    SMatrix::from_fn(|_, j| {
        if j == 0 || (j >= 2 && (j - 2) % 3 == 0) {
            1.0
        } else {
            0.0
        }
    })
}

impl MeasurementModel<N, N, 1, 1> for Height {
    fn measure(&self, x: &DeckState) -> SVector<f64, 1> {
        height_row() * x
    }

    fn jacobian(&self, _x: &DeckState) -> Option<SMatrix<f64, 1, N>> {
        Some(height_row())
    }
}

/// Estimates a deck's heave from its height samples and predicts it ahead.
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
    sensor: Sensor<Height, 1, 1>,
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
        p[(1, 1)] = 0.1f64.powi(2);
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
        let r = SMatrix::<f64, 1, 1>::new(config.height_sigma_m.powi(2));
        let sensor = Sensor::new(Height, r, Gate::ChiSquare(0.9999))?.with_gate_reopening(5);
        Ok(Self {
            filter,
            sensor,
            config: *config,
        })
    }

    /// Moves the estimate `dt_s` on (the process noise is built for
    /// [`DeckPredictorConfig::nominal_dt_s`]).
    pub fn predict(&mut self, dt_s: f64) -> Result<(), LanderError> {
        Ok(self.filter.predict(&SVector::zeros(), dt_s)?)
    }

    /// Corrects with one sample of the pad's height, m; whether the gate
    /// took it.
    pub fn update(&mut self, height_m: f64) -> Result<bool, LanderError> {
        if !height_m.is_finite() {
            return Err(LanderError::BadMeasurement("deck height"));
        }
        let report = self
            .filter
            .update(&mut self.sensor, &SVector::from([height_m]))?;
        Ok(!report.rejected)
    }

    /// The filter's state: level, level rate, and per oscillator its
    /// cosine and sine parts (m) and its frequency (rad/s).
    pub fn state(&self) -> &SVector<f64, N> {
        self.filter.state()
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
        let mut g = SVector::<f64, N>::zeros();
        g[0] = 1.0;
        g[1] = tau;
        let (mut height, mut rate) = (x[0] + x[1] * tau, x[1]);
        for k in 0..DECK_OSCILLATORS {
            let (c, s, w) = oscillator(k);
            let ((ct, st), (sn, cs)) = turned(x, k, tau);
            height += ct;
            rate -= frequency(x, k) * st;
            (g[c], g[s], g[w]) = (cs, -sn, -tau * st);
        }
        let c = &self.config;
        let drift = c.level_drift_sigma.powi(2) * tau.powi(3) / 3.0
            + DECK_OSCILLATORS as f64 * c.wave_drift_sigma.powi(2) * tau;
        let variance = (g.transpose() * self.filter.covariance() * g)[(0, 0)] + drift;
        DeckPrediction {
            height_m: height,
            rate_mps: rate,
            sigma_m: variance.max(0.0).sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

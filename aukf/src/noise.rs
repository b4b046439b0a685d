//! Noise-statistic adaptation and innovation gating settings.

use crate::FilterError;
#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};

/// How the filter estimates its noise statistics online.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Adaptation {
    /// Fixed Q and R: the standard filter.
    None,
    /// The paper's MAP estimator (after Zhao 2009 and Xing 2011), as
    /// printed: running 1/k averages of the state correction
    /// `x_k ⊟ x_k|k-1` (mean q, covariance Q) and of the innovation
    /// `z_k ⊟ z_k|k-1` (mean r, covariance R), the means added to the
    /// predicted state and measurement. It weights all history equally, so
    /// it cannot follow noise that changes (paper-notes, erratum 8), and its
    /// R estimate is the innovation covariance, which includes the state's
    /// own uncertainty.
    PaperMap,
    /// Sage-Husa with fading memory, guarded (the default).
    FadingMemory(FadingMemory),
}

impl Default for Adaptation {
    fn default() -> Self {
        Adaptation::FadingMemory(FadingMemory::default())
    }
}

/// Fading-memory noise estimation with weight `d_k = (1 - b) / (1 - b^(k+1))`:
/// for a sensor's R, k counts that sensor's own adapting updates after
/// [`FadingMemory::prior_samples`] (its configured noise weighs as that many
/// samples), so that a sensor at 5 Hz learns its noise in as few of its
/// samples as one at 100 Hz; for Q, the filter's updates after the warm-up.
///
/// Positive-semidefinite-by-construction forms (Akhlaghi, Zhou and Huang,
/// 2017): `R <- (1 - d) R + d (e e' + H P+ H')` with `e` the post-fit
/// residual `z ⊟ h(x+)`, and `Q <- (1 - d) Q + d K v v' K'` with `v` the
/// innovation; no mean terms (their Sage-Husa estimates destabilise the
/// filter, see the notes). Guards: every update adds `floor * I`, so both
/// stay at or above the floor; a ceiling on the largest diagonal entry
/// scales an estimate back if it runs away.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct FadingMemory {
    /// Forgetting factor b in [0.9, 1). Default 0.98 (a memory of ~50 updates).
    pub forgetting: f64,
    /// Updates before adapting, while P converges. Default 200 (2 s at 100 Hz).
    pub warmup_updates: u64,
    /// How many of a sensor's own samples its configured noise weighs as
    /// when its estimate starts. Default 10: a noise configured wrong is
    /// left within about five times that many samples, one configured right
    /// is not swung by the first few residuals of a manoeuvre.
    pub prior_samples: u64,
    /// Adapt the process noise Q. Default false: Q and R from the same
    /// innovation are not jointly identifiable without a guard, and the
    /// measurement noise is the one that changes in practice.
    pub adapt_q: bool,
    /// Adapt the measurement noise R of every sensor that allows it. Default true.
    pub adapt_r: bool,
    /// Eigenvalue floor added each update, in the covariance's units. Default 1e-9.
    pub floor: f64,
    /// Largest allowed diagonal entry. Default 1e6.
    pub ceiling: f64,
}

impl Default for FadingMemory {
    fn default() -> Self {
        Self {
            forgetting: 0.98,
            warmup_updates: 200,
            prior_samples: 10,
            adapt_q: false,
            adapt_r: true,
            floor: 1e-9,
            ceiling: 1e6,
        }
    }
}

impl FadingMemory {
    pub(crate) fn validate(&self) -> Result<(), FilterError> {
        if !(self.forgetting >= 0.9 && self.forgetting < 1.0) {
            return Err(FilterError::InvalidConfig(
                "fading-memory forgetting factor must lie in [0.9, 1)",
            ));
        }
        if !(self.floor.is_finite()
            && self.floor >= 0.0
            && self.ceiling.is_finite()
            && self.ceiling > self.floor)
        {
            return Err(FilterError::InvalidConfig(
                "fading-memory floor and ceiling need 0 <= floor < ceiling",
            ));
        }
        Ok(())
    }

    /// The weight of the newest sample after `k` adapting updates (k = 0 first).
    pub fn weight(&self, k: u64) -> f64 {
        let b = self.forgetting;
        (1.0 - b) / (1.0 - b.powi((k + 1).min(i32::MAX as u64) as i32))
    }
}

/// A chi-square gate on the normalised innovation squared `v' S^-1 v`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Gate {
    /// Accept every measurement.
    Off,
    /// Reject when the NIS exceeds the chi-square quantile of this
    /// probability for the residual's dimension (e.g. 0.999).
    ChiSquare(f64),
}

/// Chi-square quantile: Wilson-Hilferty's approximation refined by Newton
/// steps on the exact CDF (the regularised lower incomplete gamma function),
/// to a relative accuracy of 1e-12.
pub fn chi_square_quantile(probability: f64, dof: usize) -> f64 {
    let k = dof.max(1) as f64;
    let z = normal_quantile(probability);
    let h = 2.0 / (9.0 * k);
    let mut x = (k * (1.0 - h + z * h.sqrt()).powi(3)).max(1e-3);
    for _ in 0..50 {
        let f = lower_gamma_regularized(0.5 * k, 0.5 * x) - probability;
        // Density of chi-square(k) at x.
        let pdf = ((0.5 * k - 1.0) * x.ln()
            - 0.5 * x
            - 0.5 * k * core::f64::consts::LN_2
            - ln_gamma(0.5 * k))
        .exp();
        let step = f / pdf;
        let next = (x - step).max(0.5 * x);
        if (next - x).abs() <= 1e-12 * x {
            return next;
        }
        x = next;
    }
    x
}

/// `P(a, x)`: series below `a + 1`, continued fraction above (Numerical Recipes 6.2).
fn lower_gamma_regularized(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let ln_front = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..500 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        sum * ln_front.exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..500 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        1.0 - ln_front.exp() * h
    }
}

/// `ln Gamma(x)` for x > 0 (Lanczos, g = 7, n = 9; relative error ~1e-15).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.5203681218851,
        -1259.1392167224028,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507343278686905,
        -0.13857109526572012,
        9.984_369_578_019_572e-6,
        1.5056327351493116e-7,
    ];
    if x < 0.5 {
        let pi = core::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let series = C[1..]
        .iter()
        .enumerate()
        .fold(C[0], |acc, (i, c)| acc + c / (x + i as f64 + 1.0));
    0.5 * (2.0 * core::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + series.ln()
}

/// Standard normal quantile (Acklam's rational approximation, relative
/// error below 1.2e-9).
#[allow(clippy::excessive_precision)] // the published coefficients, digit for digit
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383577518672690e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi_square_quantiles_match_scipy() {
        // scipy.stats.chi2.ppf(p, k), printed to full precision.
        for (p, k, q) in [
            (0.999, 3, 16.26623619623813),
            (0.99, 9, 21.665994333461924),
            (0.9999, 1, 15.136705226623606),
        ] {
            let got = chi_square_quantile(p, k);
            assert!((got - q).abs() < 1e-9 * q, "p {p} k {k}: {got} vs {q}");
        }
    }

    #[test]
    fn fading_weight_starts_at_one_and_tends_to_one_minus_b() {
        let fm = FadingMemory::default();
        assert!((fm.weight(0) - 1.0).abs() < 1e-15);
        assert!((fm.weight(100_000) - (1.0 - fm.forgetting)).abs() < 1e-12);
    }
}

//! Scaled (van der Merwe) sigma points and a covariance square root that
//! recovers from lost positive definiteness.

use nalgebra::SMatrix;
#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};

use crate::FilterError;

/// Parameters of the scaled unscented transform.
///
/// Weights (van der Merwe 2004), for tangent dimension n:
/// `lambda = alpha^2 (n + kappa) - n`, `w0_m = lambda / (n + lambda)`,
/// `w0_c = w0_m + 1 - alpha^2 + beta`, `w_i = 1 / (2 (n + lambda))`.
/// The paper prints `w_i = 1 / (2 (n + kappa))`, which does not sum to one
/// (paper-notes, erratum 2); these do.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SigmaParams {
    /// Spread of the points, in (0, 1]. Default 1.
    pub alpha: f64,
    /// Prior knowledge of the distribution; 2 is optimal for a Gaussian. Default 2.
    pub beta: f64,
    /// Secondary scaling, >= 0 in practice. Default 0.
    pub kappa: f64,
}

impl Default for SigmaParams {
    /// `alpha = 1, beta = 2, kappa = 0`: all weights but `w0_m = 0` positive,
    /// so the predicted covariance stays positive definite by construction.
    fn default() -> Self {
        Self {
            alpha: 1.0,
            beta: 2.0,
            kappa: 0.0,
        }
    }
}

impl SigmaParams {
    /// The paper's values `alpha (its delta) = 0.15, beta = 2, kappa = 0`.
    ///
    /// With n = 18 they give `w0_c ~ -38`: the predicted covariance can lose
    /// positive definiteness, which [`sqrt_covariance`] then repairs or reports.
    pub fn paper() -> Self {
        Self {
            alpha: 0.15,
            beta: 2.0,
            kappa: 0.0,
        }
    }
}

/// The weights of one sigma-point set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaWeights {
    /// Mean weight of the central point.
    pub mean0: f64,
    /// Covariance weight of the central point.
    pub cov0: f64,
    /// Weight of every other point (mean and covariance).
    pub other: f64,
    /// `sqrt(n + lambda)`: the columns of the Cholesky factor of P are scaled by it.
    pub spread: f64,
}

impl SigmaWeights {
    /// Sum of the covariance weights, `2 - alpha^2 + beta` (the mean
    /// weights sum to one, so the other points share `1 - mean0`).
    pub fn total_cov(&self) -> f64 {
        self.cov0 + 1.0 - self.mean0
    }

    /// Weights for tangent dimension `n`; errors where they are undefined.
    pub fn new(params: &SigmaParams, n: usize) -> Result<Self, FilterError> {
        let SigmaParams { alpha, beta, kappa } = *params;
        if !(alpha.is_finite() && alpha > 0.0 && alpha <= 1.0) {
            return Err(FilterError::InvalidConfig(
                "sigma-point alpha must lie in (0, 1]",
            ));
        }
        if !(beta.is_finite() && kappa.is_finite()) {
            return Err(FilterError::InvalidConfig(
                "sigma-point beta and kappa must be finite",
            ));
        }
        let n = n as f64;
        let lambda = alpha * alpha * (n + kappa) - n;
        if n + lambda <= 0.0 {
            return Err(FilterError::InvalidConfig(
                "sigma-point scaling n + lambda must be positive",
            ));
        }
        let mean0 = lambda / (n + lambda);
        Ok(Self {
            mean0,
            cov0: mean0 + 1.0 - alpha * alpha + beta,
            other: 0.5 / (n + lambda),
            spread: (n + lambda).sqrt(),
        })
    }
}

/// Jitter ladder, relative to the mean diagonal: tried in order when a
/// Cholesky factorisation fails. The top rung (1e-6) perturbs a covariance
/// far less than any process noise a real system has; past it the matrix is
/// genuinely indefinite and the step is refused.
pub const JITTER_LADDER: [f64; 4] = [1e-12, 1e-10, 1e-8, 1e-6];

/// Lower Cholesky factor of the symmetrised `p`, with the jitter ladder as
/// recovery. Returns the factor and the (possibly jittered) matrix it factors.
pub fn sqrt_covariance<const D: usize>(
    p: &SMatrix<f64, D, D>,
    what: &'static str,
) -> Result<(SMatrix<f64, D, D>, SMatrix<f64, D, D>), FilterError> {
    if p.iter().any(|x| !x.is_finite()) {
        return Err(FilterError::NonFinite(what));
    }
    let mut sym = *p;
    for i in 0..D {
        for j in 0..i {
            let m = 0.5 * (sym[(i, j)] + sym[(j, i)]);
            sym[(i, j)] = m;
            sym[(j, i)] = m;
        }
    }
    if let Some(c) = sym.cholesky() {
        return Ok((c.l(), sym));
    }
    let scale = (sym.trace() / D as f64).abs().max(f64::MIN_POSITIVE);
    for eps in JITTER_LADDER {
        let mut j = sym;
        for i in 0..D {
            j[(i, i)] += eps * scale;
        }
        if let Some(c) = j.cholesky() {
            return Ok((c.l(), j));
        }
    }
    Err(FilterError::NotPositiveDefinite(what))
}

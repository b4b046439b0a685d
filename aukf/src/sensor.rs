//! One sensor: its measurement model, noise, gate and noise estimates.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{SMatrix, SVector};

use crate::{FilterError, Gate};

/// A sensor the filter can be updated with. Each sensor keeps its own
/// measurement-noise estimate, so sensors at different rates adapt apart,
/// and a tick on which a sensor has no sample simply skips its update.
#[derive(Debug, Clone)]
pub struct Sensor<M, const Z: usize, const R: usize> {
    /// The measurement model.
    pub model: M,
    noise: SMatrix<f64, R, R>,
    noise0: SMatrix<f64, R, R>,
    gate: Gate,
    gate_threshold: f64,
    adapt: bool,
    // The paper's MAP estimator: running sums of innovations.
    pub(crate) count: u64,
    pub(crate) sum: SVector<f64, R>,
    pub(crate) sum_outer: SMatrix<f64, R, R>,
}

/// What one update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateReport<const R: usize> {
    /// The innovation `z ⊟ z_predicted`.
    pub innovation: SVector<f64, R>,
    /// Normalised innovation squared `v' S^-1 v`.
    pub nis: f64,
    /// Whether the gate rejected the measurement (the estimate is then unchanged).
    pub rejected: bool,
}

impl<M, const Z: usize, const R: usize> Sensor<M, Z, R> {
    /// A sensor with measurement-noise covariance `noise` (R x R), which
    /// must be symmetric positive definite.
    pub fn new(model: M, noise: SMatrix<f64, R, R>, gate: Gate) -> Result<Self, FilterError> {
        if noise.iter().any(|x| !x.is_finite()) {
            return Err(FilterError::NonFinite("measurement noise"));
        }
        if (noise - noise.transpose()).abs().max() > 1e-12 * noise.abs().max()
            || noise.cholesky().is_none()
        {
            return Err(FilterError::NotPositiveDefinite("measurement noise"));
        }
        let gate_threshold = match gate {
            Gate::Off => f64::INFINITY,
            Gate::ChiSquare(p) if p > 0.0 && p < 1.0 => crate::noise::chi_square_quantile(p, R),
            Gate::ChiSquare(_) => {
                return Err(FilterError::InvalidConfig(
                    "gate probability must lie in (0, 1)",
                ));
            }
        };
        Ok(Self {
            model,
            noise,
            noise0: noise,
            gate,
            gate_threshold,
            adapt: true,
            count: 0,
            sum: SVector::zeros(),
            sum_outer: SMatrix::zeros(),
        })
    }

    /// Excludes this sensor from noise adaptation (or includes it again).
    pub fn with_adaptation(mut self, adapt: bool) -> Self {
        self.adapt = adapt;
        self
    }

    /// The current measurement-noise covariance (the estimate, when adapting).
    pub fn noise(&self) -> &SMatrix<f64, R, R> {
        &self.noise
    }

    /// The gate, and its NIS threshold.
    pub fn gate(&self) -> (Gate, f64) {
        (self.gate, self.gate_threshold)
    }

    /// Whether the filter may adapt this sensor's noise.
    pub fn adapts(&self) -> bool {
        self.adapt
    }

    /// The paper's MAP estimate of the innovation mean `r`, if any update ran.
    pub fn innovation_mean(&self) -> Option<SVector<f64, R>> {
        (self.count > 0).then(|| self.sum / self.count as f64)
    }

    /// Forgets the noise estimates and returns to the configured noise.
    pub fn reset_noise(&mut self) {
        self.noise = self.noise0;
        self.count = 0;
        self.sum = SVector::zeros();
        self.sum_outer = SMatrix::zeros();
    }

    pub(crate) fn set_noise(&mut self, noise: SMatrix<f64, R, R>) {
        self.noise = noise;
    }

    pub(crate) fn threshold(&self) -> f64 {
        self.gate_threshold
    }
}

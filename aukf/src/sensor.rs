//! One sensor: its measurement model, noise, gate and noise estimates.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{SMatrix, SVector};

use crate::{FilterError, Gate};

/// How closely rejected innovations must agree to reopen the gate
/// ([`Sensor::with_gate_reopening_on_agreement`]): the length of the mean
/// of their whitened unit directions. Three independent directions come
/// this close together three times in a hundred in three dimensions,
/// eight in two and one in four for a one-dimensional sensor, whose
/// directions are signs; an estimate that has left its samples gives near 1.
pub const AGREEMENT: f64 = 0.9;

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
    /// Largest ratio of an adapted variance to the configured one.
    max_inflation: f64,
    /// Consecutive rejections after which the gate opens (0: never).
    reopen_after: u32,
    /// Consecutive rejections that agree after which the gate opens (0: never).
    reopen_agreeing: u32,
    /// Rejections (or updates the open gate forced) since the last
    /// measurement the gate passed.
    pub(crate) rejection_streak: u32,
    /// The sum of the whitened directions of the innovations the gate
    /// failed (rejected, or forced in once reopened) since the last
    /// measurement it passed.
    pub(crate) rejected_directions: SVector<f64, R>,
    /// Fading memory: the updates that adapted this sensor's noise, its
    /// own weight's index (a sensor at 5 Hz beside one at 100 Hz starts its
    /// estimate as fast, in its own samples, as the other).
    pub(crate) adapted: u64,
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
    /// Whether the measurement was fused although it failed the gate,
    /// because the gate had reopened ([`Sensor::with_gate_reopening`]).
    pub forced: bool,
}

impl<M, const Z: usize, const R: usize> Sensor<M, Z, R> {
    /// A sensor with measurement-noise covariance `noise` (R x R), which
    /// must be symmetric positive definite.
    pub fn new(model: M, noise: SMatrix<f64, R, R>, gate: Gate) -> Result<Self, FilterError> {
        check_noise(&noise)?;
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
            max_inflation: f64::INFINITY,
            reopen_after: 0,
            reopen_agreeing: 0,
            rejection_streak: 0,
            rejected_directions: SVector::zeros(),
            adapted: 0,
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

    /// Bounds the adapted noise: no variance may grow past `ratio` times
    /// the configured one (the whole estimate is scaled back when one
    /// would). Without a bound, a model that stops matching the vehicle
    /// (a rotor losing thrust) makes the residuals grow, the adapted
    /// noise follows them, the filter trusts the sensor less, the
    /// residuals grow further: the estimate leaves the measurements behind
    /// for good. A sensor whose noise cannot really grow much (an attitude
    /// from an IMU) should say so. `ratio` must be at least 1; the default
    /// is unbounded.
    pub fn with_noise_ceiling(mut self, ratio: f64) -> Result<Self, FilterError> {
        if ratio.is_nan() || ratio < 1.0 {
            return Err(FilterError::InvalidConfig(
                "noise ceiling ratio must be at least 1 (infinity: unbounded)",
            ));
        }
        self.max_inflation = ratio;
        Ok(self)
    }

    /// Opens the gate after `rejections` consecutive rejections, until a
    /// measurement passes it again. A gate that rejects everything from
    /// some moment on is not seeing outliers: the estimate has left the
    /// measurements (a model that stopped matching, a jump after a
    /// dropout), and a gate that stays shut keeps it lost for good. The
    /// reopened gate fuses with the filter's own gain (reported as
    /// [`UpdateReport::forced`]): an over-confident filter rejoins the
    /// measurements slowly rather than jumping (scaling the prior up for
    /// those updates, as a strong-tracking filter does, made the landing
    /// controller's estimate jump and was measured worse). With
    /// independent outliers in one sample in a hundred, five in a row come
    /// once in 10^10 samples. `0` keeps the gate shut (the default).
    pub fn with_gate_reopening(mut self, rejections: u32) -> Self {
        self.reopen_after = rejections;
        self
    }

    /// Opens the gate also after `rejections` consecutive rejections that
    /// agree: the next sample is fused if the whitened innovations of the
    /// streak and its own point the same way (their unit vectors' mean at
    /// least [`AGREEMENT`] long). Samples that agree with one another and
    /// not with the estimate say the estimate has left them (a model that
    /// stopped matching, a platform's manoeuvre taken up with an outlier),
    /// and a slow sensor's five rejections in a row would leave it lost
    /// for most of a second; a noise burst's samples scatter around the
    /// estimate and keep the gate shut. `0` (the default) waits for
    /// [`Sensor::with_gate_reopening`]'s count alone.
    pub fn with_gate_reopening_on_agreement(mut self, rejections: u32) -> Self {
        self.reopen_agreeing = rejections;
        self
    }

    /// Whether a measurement the gate fails, its whitened innovation
    /// pointing along `direction` (unit length), is rejected now (and
    /// counts towards reopening), rather than fused by the reopened gate.
    pub(crate) fn rejects(&self, direction: &SVector<f64, R>) -> bool {
        let streak = self.rejection_streak;
        let counted = self.reopen_after != 0 && streak >= self.reopen_after;
        let agreeing = self.reopen_agreeing != 0
            && streak >= self.reopen_agreeing
            && (self.rejected_directions + direction).norm() >= AGREEMENT * f64::from(streak + 1);
        !(counted || agreeing)
    }

    /// The largest ratio of an adapted variance to the configured one
    /// ([`Sensor::with_noise_ceiling`]).
    pub fn noise_ceiling(&self) -> f64 {
        self.max_inflation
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

    /// Forgets the noise estimates and returns to the configured noise
    /// (and a shut gate).
    pub fn reset_noise(&mut self) {
        self.noise = self.noise0;
        self.rejection_streak = 0;
        self.rejected_directions = SVector::zeros();
        self.adapted = 0;
        self.count = 0;
        self.sum = SVector::zeros();
        self.sum_outer = SMatrix::zeros();
    }

    /// Replaces the configured noise (symmetric positive definite; on error
    /// the sensor is unchanged), and the estimate returns to it: for a
    /// sensor whose noise follows its geometry, a camera's with the range
    /// to what it sees, set before each update (such a sensor should not
    /// adapt).
    pub fn set_configured_noise(&mut self, noise: SMatrix<f64, R, R>) -> Result<(), FilterError> {
        check_noise(&noise)?;
        self.noise0 = noise;
        self.noise = noise;
        Ok(())
    }

    /// Replaces the configured noise (symmetric positive definite; on error
    /// the sensor is unchanged) and carries the adapted estimate over to it
    /// in proportion: with `L` the Cholesky factors, the estimate becomes
    /// `T N T'` for `T = L_new L_old^-1`, so its ratio to the configured
    /// noise is kept. For a sensor that reports each sample's accuracy (a
    /// GNSS receiver's): the reports set the noise at once, and the
    /// adaptation learns how far they are off, not the noise itself. The
    /// same noise again changes nothing.
    pub fn refer_noise(&mut self, noise: SMatrix<f64, R, R>) -> Result<(), FilterError> {
        if noise == self.noise0 {
            return Ok(());
        }
        check_noise(&noise)?;
        let (Some(old), Some(new)) = (self.noise0.cholesky(), noise.cholesky()) else {
            return Err(FilterError::NotPositiveDefinite("measurement noise"));
        };
        let old_l_inv = old
            .l()
            .solve_lower_triangular(&SMatrix::<f64, R, R>::identity())
            .ok_or(FilterError::NotPositiveDefinite("measurement noise"))?;
        let t = new.l() * old_l_inv;
        let carried = t * self.noise * t.transpose();
        if carried.iter().any(|x| !x.is_finite()) {
            return Err(FilterError::NonFinite("measurement noise"));
        }
        self.noise0 = noise;
        self.noise = (carried + carried.transpose()) * 0.5;
        Ok(())
    }

    /// The configured noise: the constructor's, or the last one set
    /// ([`Sensor::set_configured_noise`], [`Sensor::refer_noise`]).
    pub fn configured_noise(&self) -> &SMatrix<f64, R, R> {
        &self.noise0
    }

    /// Takes a new noise estimate, scaled back under the ceiling.
    pub(crate) fn set_noise(&mut self, mut noise: SMatrix<f64, R, R>) {
        let worst = (0..R)
            .map(|i| noise[(i, i)] / self.noise0[(i, i)])
            .fold(0.0, f64::max);
        if worst > self.max_inflation {
            noise *= self.max_inflation / worst;
        }
        self.noise = noise;
    }

    pub(crate) fn threshold(&self) -> f64 {
        self.gate_threshold
    }
}

/// A measurement-noise covariance: finite, symmetric, positive definite.
fn check_noise<const R: usize>(noise: &SMatrix<f64, R, R>) -> Result<(), FilterError> {
    if noise.iter().any(|x| !x.is_finite()) {
        return Err(FilterError::NonFinite("measurement noise"));
    }
    if (noise - noise.transpose()).abs().max() > 1e-12 * noise.abs().max()
        || noise.cholesky().is_none()
    {
        return Err(FilterError::NotPositiveDefinite("measurement noise"));
    }
    Ok(())
}

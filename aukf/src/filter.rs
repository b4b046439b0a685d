//! The filter: unscented (UKF / adaptive UKF) or extended (EKF), on one
//! model trait, with per-sensor updates.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{SMatrix, SVector};

use crate::sigma::{SigmaWeights, sqrt_covariance};
use crate::{
    Adaptation, FilterError, MeasurementModel, ProcessModel, Sensor, SigmaParams, UpdateReport,
};

/// Unscented or extended propagation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Method {
    /// The unscented transform with these sigma-point parameters.
    Unscented(SigmaParams),
    /// First-order linearisation with the models' analytic Jacobians.
    Extended,
}

/// Filter settings. Plain data; [`Filter::new`] validates it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FilterConfig<const D: usize> {
    /// Unscented (the default of [`FilterConfig::new`], with
    /// [`SigmaParams::default`]) or extended.
    pub method: Method,
    /// Noise adaptation (the default of [`FilterConfig::new`]:
    /// [`Adaptation::FadingMemory`]).
    pub adaptation: Adaptation,
    /// Process-noise covariance per step (D x D, symmetric positive
    /// semi-definite), the adaptive estimate's start.
    pub process_noise: SMatrix<f64, D, D>,
}

impl<const D: usize> FilterConfig<D> {
    /// The defaults: unscented with [`SigmaParams::default`] and
    /// fading-memory noise adaptation, around this process noise.
    pub fn new(process_noise: SMatrix<f64, D, D>) -> Self {
        Self {
            method: Method::Unscented(SigmaParams::default()),
            adaptation: Adaptation::default(),
            process_noise,
        }
    }
}

/// A Kalman filter on a (possibly manifold) state with `X` stored numbers,
/// a `D`-dimensional tangent space and `U` inputs.
///
/// Construction allocates the sigma-point buffer (`2 D + 1` states); a
/// predict or update allocates nothing. Every step validates its input and,
/// on error, leaves the filter as it was.
#[derive(Debug, Clone)]
pub struct Filter<P, const X: usize, const D: usize, const U: usize> {
    model: P,
    config: FilterConfig<D>,
    weights: Option<SigmaWeights>,
    x: SVector<f64, X>,
    p: SMatrix<f64, D, D>,
    /// Lower Cholesky factor of `p`, kept in step with it: every step
    /// validates its covariance by factoring it, and the next step reuses it.
    p_sqrt: SMatrix<f64, D, D>,
    q: SMatrix<f64, D, D>,
    updates: u64,
    // The paper's MAP process statistics: sums of corrections x_k ⊟ x_k|k-1.
    map_count: u64,
    map_sum: SVector<f64, D>,
    map_sum_outer: SMatrix<f64, D, D>,
}

impl<P: ProcessModel<X, D, U>, const X: usize, const D: usize, const U: usize> Filter<P, X, D, U> {
    /// A filter starting from mean `x0` and covariance `p0` (D x D, symmetric
    /// positive definite).
    pub fn new(
        model: P,
        config: FilterConfig<D>,
        x0: SVector<f64, X>,
        p0: SMatrix<f64, D, D>,
    ) -> Result<Self, FilterError> {
        if x0.iter().any(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite("initial state"));
        }
        check_spd(&p0, "initial covariance")?;
        check_psd(&config.process_noise, "process noise")?;
        let weights = match config.method {
            Method::Unscented(params) => Some(SigmaWeights::new(&params, D)?),
            Method::Extended => None,
        };
        if let Adaptation::FadingMemory(fm) = config.adaptation {
            fm.validate()?;
        }
        let (p_sqrt, p0) = sqrt_covariance(&p0, "initial covariance")?;
        Ok(Self {
            model,
            config,
            weights,
            x: x0,
            p: p0,
            p_sqrt,
            q: config.process_noise,
            updates: 0,
            map_count: 0,
            map_sum: SVector::zeros(),
            map_sum_outer: SMatrix::zeros(),
        })
    }

    /// The state estimate.
    pub fn state(&self) -> &SVector<f64, X> {
        &self.x
    }

    /// Its covariance, in the tangent space.
    pub fn covariance(&self) -> &SMatrix<f64, D, D> {
        &self.p
    }

    /// The process-noise covariance in use (the estimate, when adapting Q).
    pub fn process_noise(&self) -> &SMatrix<f64, D, D> {
        &self.q
    }

    /// Replaces the process-noise covariance (D x D, symmetric positive
    /// semi-definite; an adapted estimate starts again from it): for a
    /// model whose noise changes with a judged regime. On error the filter
    /// is unchanged.
    pub fn set_process_noise(&mut self, q: SMatrix<f64, D, D>) -> Result<(), FilterError> {
        check_psd(&q, "process noise")?;
        self.q = q;
        Ok(())
    }

    /// The paper's MAP estimate of the process-noise mean `q`, if any.
    pub fn process_noise_mean(&self) -> Option<SVector<f64, D>> {
        (self.map_count > 0).then(|| self.map_sum / self.map_count as f64)
    }

    /// The configuration.
    pub fn config(&self) -> &FilterConfig<D> {
        &self.config
    }

    /// The process model.
    pub fn model(&self) -> &P {
        &self.model
    }

    /// The process model, to change its parameters between steps.
    pub fn model_mut(&mut self) -> &mut P {
        &mut self.model
    }

    /// Accepted measurement updates so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Replaces mean and covariance (re-initialisation), keeping noise estimates.
    pub fn reset(&mut self, x: SVector<f64, X>, p: SMatrix<f64, D, D>) -> Result<(), FilterError> {
        if x.iter().any(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite("state"));
        }
        check_spd(&p, "covariance")?;
        let (p_sqrt, p) = sqrt_covariance(&p, "covariance")?;
        self.x = x;
        self.p = p;
        self.p_sqrt = p_sqrt;
        Ok(())
    }

    /// Propagates the estimate over `dt_s` with input `u`.
    ///
    /// ```
    /// use aukf::{Adaptation, Filter, FilterConfig, Gate, MeasurementModel, Method,
    ///            ProcessModel, Sensor, SigmaParams};
    /// use nalgebra::{SMatrix, SVector, Vector2};
    ///
    /// struct Cv; // 1-D position and velocity
    /// impl ProcessModel<2, 2, 0> for Cv {
    ///     fn propagate(&self, x: &Vector2<f64>, _u: &SVector<f64, 0>, dt: f64) -> Vector2<f64> {
    ///         Vector2::new(x[0] + dt * x[1], x[1])
    ///     }
    /// }
    /// struct Pos; // position only
    /// impl MeasurementModel<2, 2, 1, 1> for Pos {
    ///     fn measure(&self, x: &Vector2<f64>) -> SVector<f64, 1> {
    ///         SVector::from([x[0]])
    ///     }
    /// }
    /// let config = FilterConfig {
    ///     method: Method::Unscented(SigmaParams::default()),
    ///     adaptation: Adaptation::None,
    ///     process_noise: SMatrix::identity() * 1e-6,
    /// };
    /// let mut ukf = Filter::new(Cv, config, Vector2::new(0.0, 1.0), SMatrix::identity() * 0.01)?;
    /// ukf.predict(&SVector::zeros(), 0.5)?;
    /// assert!((ukf.state()[0] - 0.5).abs() < 1e-12);
    /// let mut sensor = Sensor::new(Pos, SMatrix::identity() * 1e-4, Gate::Off)?;
    /// let report = ukf.update(&mut sensor, &SVector::from([0.52]))?;
    /// assert!(!report.rejected);
    /// assert!((ukf.state()[0] - 0.52).abs() < 0.005);
    /// # Ok::<(), aukf::FilterError>(())
    /// ```
    pub fn predict(&mut self, u: &SVector<f64, U>, dt_s: f64) -> Result<(), FilterError> {
        check_step(u, dt_s)?;
        let bias = self.map_bias();
        let (x, p) = match self.weights {
            Some(w) => unscented_predict(&self.model, &w, &self.x, &self.p_sqrt, &self.q, u, dt_s)?,
            None => extended_predict(&self.model, &self.x, &self.p, &self.q, u, dt_s)?,
        };
        let x = match bias {
            Some(b) => self.model.boxplus(&x, &b),
            None => x,
        };
        if x.iter().any(|v| !v.is_finite()) {
            return Err(FilterError::ModelDiverged("process"));
        }
        // Strongly negative w0_c (the paper's alpha) can make P- indefinite:
        // repaired here or refused before anything is committed.
        let (p_sqrt, p) = sqrt_covariance(&p, "predicted covariance")?;
        self.x = x;
        self.p = p;
        self.p_sqrt = p_sqrt;
        Ok(())
    }

    /// Moves the mean onto a constraint the model cannot express (a
    /// surface the state cannot pass): `project` changes the mean in
    /// place, the covariance is kept (estimate projection; projecting the
    /// sigma points instead would collapse the covariance along the
    /// constraint and bias the mean near it). A projection to a non-finite
    /// mean is refused and changes nothing.
    pub fn project(
        &mut self,
        project: impl FnOnce(&mut SVector<f64, X>),
    ) -> Result<(), FilterError> {
        let mut x = self.x;
        project(&mut x);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(FilterError::ModelDiverged("projection"));
        }
        self.x = x;
        Ok(())
    }

    /// Predicted means `steps` ahead (`out[k]` is `k + 1` steps of `dt_s`),
    /// input held, the filter untouched. Allocation-free: `out` is the
    /// caller's. This is what a predictive controller needs over its horizon.
    pub fn lookahead_mean(
        &self,
        u: &SVector<f64, U>,
        dt_s: f64,
        out: &mut [SVector<f64, X>],
    ) -> Result<(), FilterError> {
        check_step(u, dt_s)?;
        let mut x = self.x;
        for slot in out.iter_mut() {
            x = self.model.propagate(&x, u, dt_s);
            if x.iter().any(|v| !v.is_finite()) {
                return Err(FilterError::ModelDiverged("process"));
            }
            *slot = x;
        }
        Ok(())
    }

    /// Predicted means and covariances ahead by the filter's own method
    /// (process noise added every step), the filter untouched.
    pub fn lookahead(
        &self,
        u: &SVector<f64, U>,
        dt_s: f64,
        means: &mut [SVector<f64, X>],
        covariances: &mut [SMatrix<f64, D, D>],
    ) -> Result<(), FilterError> {
        check_step(u, dt_s)?;
        let (mut x, mut p) = (self.x, self.p);
        for (m, c) in means.iter_mut().zip(covariances.iter_mut()) {
            (x, p) = match self.weights {
                Some(w) => unscented_predict(
                    &self.model,
                    &w,
                    &x,
                    &sqrt_covariance(&p, "covariance")?.0,
                    &self.q,
                    u,
                    dt_s,
                )?,
                None => extended_predict(&self.model, &x, &p, &self.q, u, dt_s)?,
            };
            *m = x;
            *c = p;
        }
        Ok(())
    }

    fn map_bias(&self) -> Option<SVector<f64, D>> {
        match self.config.adaptation {
            Adaptation::PaperMap => self.process_noise_mean(),
            _ => None,
        }
    }

    /// Corrects the estimate with one measurement of `sensor`.
    ///
    /// A measurement the gate rejects changes nothing and is reported (see
    /// the example of [`Filter::predict`]).
    pub fn update<M, const Z: usize, const R: usize>(
        &mut self,
        sensor: &mut Sensor<M, Z, R>,
        z: &SVector<f64, Z>,
    ) -> Result<UpdateReport<R>, FilterError>
    where
        M: MeasurementModel<X, D, Z, R>,
    {
        if z.iter().any(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite("measurement"));
        }
        let map_r = match self.config.adaptation {
            Adaptation::PaperMap => sensor.innovation_mean(),
            _ => None,
        };
        let lin = match self.weights {
            Some(w) => {
                unscented_measurement(&self.model, &w, &self.x, &self.p_sqrt, &sensor.model)?
            }
            None => extended_measurement(&self.model, &self.x, &self.p, &sensor.model)?,
        };
        let z_pred = match map_r {
            Some(r) => sensor.model.boxplus(&lin.z_mean, &r),
            None => lin.z_mean,
        };
        let innovation = sensor.model.residual(z, &z_pred);
        let s = lin.pzz + sensor.noise();
        let (s_chol, _) = sqrt_covariance(&s, "innovation covariance")?;
        let s_inv = cholesky_inverse(&s_chol);
        let nis = innovation.dot(&(s_inv * innovation));
        if !nis.is_finite() {
            return Err(FilterError::ModelDiverged("measurement"));
        }
        let forced = nis > sensor.threshold();
        // The innovation's direction in the innovation covariance's metric.
        let direction = s_chol
            .solve_lower_triangular(&innovation)
            .map_or_else(SVector::zeros, |u| u / nis.sqrt().max(f64::MIN_POSITIVE));
        if forced && sensor.rejects(&direction) {
            sensor.rejection_streak = sensor.rejection_streak.saturating_add(1);
            sensor.rejected_directions += direction;
            return Ok(UpdateReport {
                innovation,
                nis,
                rejected: true,
                forced: false,
            });
        }
        let k = lin.pxz * s_inv;
        let correction = k * innovation;
        let x_new = self.model.boxplus(&self.x, &correction);
        // K S K' = Pxz S^-1 Pxz' = K Pxz': one product fewer.
        let p_new = self.p - k * lin.pxz.transpose();
        let (p_sqrt, p_new) = sqrt_covariance(&p_new, "posterior covariance")?;
        if x_new.iter().any(|v| !v.is_finite()) {
            return Err(FilterError::ModelDiverged("update"));
        }
        // Noise adaptation from this update: every new estimate is computed
        // and checked first, so that an overflow (a huge correction squared)
        // is an error that changes nothing rather than a NaN noise kept.
        let mut new_q = None;
        let mut new_r = None;
        let mut map_sums = None;
        let mut sensor_sums = None;
        match self.config.adaptation {
            Adaptation::None => {}
            Adaptation::PaperMap => {
                // Corrections x_k ⊟ x_k|k-1 and innovations z_k ⊟ h-mean, as printed.
                let corr = self.model.boxminus(&x_new, &self.x);
                let count = self.map_count + 1;
                let sum = self.map_sum + corr;
                let mut sum_outer = self.map_sum_outer;
                sum_outer.ger(1.0, &corr, &corr, 1.0);
                let n = count as f64;
                let mean = sum / n;
                new_q = Some(sum_outer / n - mean * mean.transpose());
                map_sums = Some((count, sum, sum_outer));
                if sensor.adapts() {
                    let e = sensor.model.residual(z, &lin.z_mean);
                    let count = sensor.count + 1;
                    let sum = sensor.sum + e;
                    let sum_outer = sensor.sum_outer + e * e.transpose();
                    let n = count as f64;
                    let r = sum / n;
                    new_r = Some(sum_outer / n - r * r.transpose());
                    sensor_sums = Some((count, sum, sum_outer));
                }
            }
            Adaptation::FadingMemory(fm) => {
                if self.updates >= fm.warmup_updates {
                    if fm.adapt_r && sensor.adapts() {
                        // Each sensor in its own samples, after its
                        // configured noise's.
                        let d = fm.weight(sensor.adapted.saturating_add(fm.prior_samples));
                        // H P+ H' ~ C - C S^-1 C with C the state's share of S.
                        let c = lin.pzz;
                        let hph = c - c * s_inv * c;
                        let post = sensor.model.residual(z, &sensor.model.measure(&x_new));
                        let mut r =
                            sensor.noise() * (1.0 - d) + (post * post.transpose() + hph) * d;
                        guard(&mut r, fm.floor * d, fm.ceiling);
                        new_r = Some(r);
                    }
                    if fm.adapt_q {
                        // Q is the filter's: in its updates of every sensor.
                        let d = fm.weight(self.updates - fm.warmup_updates);
                        let mut q = self.q * (1.0 - d) + correction * correction.transpose() * d;
                        guard(&mut q, fm.floor * d, fm.ceiling);
                        new_q = Some(q);
                    }
                }
            }
        }
        // The estimates are built from the sums: an overflowed sum makes
        // its estimate non-finite, so checking the estimates suffices.
        let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
        if new_q.is_some_and(|q| !finite(q.as_slice()))
            || new_r.is_some_and(|r| !finite(r.as_slice()))
        {
            return Err(FilterError::ModelDiverged("noise estimate"));
        }
        if let Some(q) = new_q {
            self.q = q;
        }
        if let Some((count, sum, sum_outer)) = map_sums {
            (self.map_count, self.map_sum, self.map_sum_outer) = (count, sum, sum_outer);
        }
        if let Some(r) = new_r {
            sensor.set_noise(r);
            sensor.adapted += 1;
        }
        if let Some((count, sum, sum_outer)) = sensor_sums {
            (sensor.count, sensor.sum, sensor.sum_outer) = (count, sum, sum_outer);
        }
        self.x = x_new;
        self.p = p_new;
        self.p_sqrt = p_sqrt;
        self.updates += 1;
        // The gate stays open until a measurement passes it.
        if forced {
            sensor.rejection_streak = sensor.rejection_streak.saturating_add(1);
            sensor.rejected_directions += direction;
        } else {
            sensor.rejection_streak = 0;
            sensor.rejected_directions = SVector::zeros();
        }
        Ok(UpdateReport {
            innovation,
            nis,
            rejected: false,
            forced,
        })
    }
}

/// Symmetrises, adds `floor I` and scales back below `ceiling` on the diagonal.
fn guard<const N: usize>(m: &mut SMatrix<f64, N, N>, floor: f64, ceiling: f64) {
    *m = (*m + m.transpose()) * 0.5;
    for i in 0..N {
        m[(i, i)] += floor;
    }
    let top = (0..N).map(|i| m[(i, i)]).fold(0.0, f64::max);
    if top > ceiling {
        *m *= ceiling / top;
    }
}

/// The check every prediction makes of its input and time step: a finite
/// input and a finite, positive step. Public for callers that hold inputs
/// before predicting with them (a delayed-fusion buffer), so that they
/// refuse a bad one when it arrives.
pub fn check_step<const U: usize>(u: &SVector<f64, U>, dt_s: f64) -> Result<(), FilterError> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(FilterError::InvalidTimeStep(dt_s));
    }
    if u.iter().any(|v| !v.is_finite()) {
        return Err(FilterError::NonFinite("input"));
    }
    Ok(())
}

fn check_spd<const D: usize>(
    p: &SMatrix<f64, D, D>,
    what: &'static str,
) -> Result<(), FilterError> {
    if p.iter().any(|v| !v.is_finite()) {
        return Err(FilterError::NonFinite(what));
    }
    let scale = p.abs().max();
    if (p - p.transpose()).abs().max() > 1e-9 * scale || p.cholesky().is_none() {
        return Err(FilterError::NotPositiveDefinite(what));
    }
    Ok(())
}

/// Symmetric positive semi-definite: a rank-deficient Q (white-noise
/// acceleration, say) is normal. Tested as positive definiteness after the
/// jitter ladder's top rung.
fn check_psd<const D: usize>(
    q: &SMatrix<f64, D, D>,
    what: &'static str,
) -> Result<(), FilterError> {
    if q.iter().any(|v| !v.is_finite()) {
        return Err(FilterError::NonFinite(what));
    }
    let scale = q.abs().max();
    if (q - q.transpose()).abs().max() > 1e-9 * scale {
        return Err(FilterError::NotPositiveDefinite(what));
    }
    let mut j = *q;
    for i in 0..D {
        j[(i, i)] +=
            crate::JITTER_LADDER[crate::JITTER_LADDER.len() - 1] * scale.max(f64::MIN_POSITIVE);
    }
    j.cholesky()
        .map(|_| ())
        .ok_or(FilterError::NotPositiveDefinite(what))
}

fn cholesky_inverse<const N: usize>(l: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    // (L L')^-1 = L'^-1 L^-1, by two triangular solves against I.
    let mut inv = SMatrix::<f64, N, N>::identity();
    l.solve_lower_triangular_mut(&mut inv);
    l.transpose().solve_upper_triangular_mut(&mut inv);
    inv
}

/// Unscented prediction of `(x, P)`, in one pass over the sigma points.
///
/// Each propagated point is compared once, with the central point `y0`:
/// `e_i = y_i ⊟ y0`. The mean is the Gauss-Newton step `y0 ⊞ dm` with
/// `dm = sum w_i e_i`, and the covariance is re-centred on it as
/// `sum w_i (e_i - dm)(e_i - dm)'`, expanded so that no second pass (and no
/// second `⊟` per point) is needed: `e_0 = 0` and the weights of the other
/// points are equal, so `sum w_i e_i = dm` and the expansion reduces to
/// `sum w_i e_i e_i' + (W - 2) dm dm'` with `W` the sum of covariance
/// weights. For vector states this is exactly the textbook transform; on a
/// manifold it takes `y_i ⊟ mean` as `e_i - dm`, which differs at second
/// order in the (small) mean shift `dm` -- the same approximation as the
/// Gauss-Newton mean itself.
fn unscented_predict<P: ProcessModel<X, D, U>, const X: usize, const D: usize, const U: usize>(
    model: &P,
    w: &SigmaWeights,
    x: &SVector<f64, X>,
    l: &SMatrix<f64, D, D>,
    q: &SMatrix<f64, D, D>,
    u: &SVector<f64, U>,
    dt_s: f64,
) -> Result<(SVector<f64, X>, SMatrix<f64, D, D>), FilterError> {
    let y0 = model.propagate(x, u, dt_s);
    let mut sum = SVector::<f64, D>::zeros();
    let mut cov = *q;
    for j in 0..D {
        let (plus, minus) = model.boxplus_pair(x, &(l.column(j) * w.spread));
        for point in [plus, minus] {
            let e = model.boxminus(&model.propagate(&point, u, dt_s), &y0);
            sum += e;
            add_outer_lower(&mut cov, w.other, &e);
        }
    }
    let dmean = sum * w.other;
    add_outer_lower(&mut cov, w.total_cov() - 2.0, &dmean);
    mirror_lower(&mut cov);
    let mean = model.boxplus(&y0, &dmean);
    if cov.iter().chain(mean.iter()).any(|v| !v.is_finite()) {
        return Err(FilterError::ModelDiverged("process"));
    }
    Ok((mean, cov))
}

fn extended_predict<P: ProcessModel<X, D, U>, const X: usize, const D: usize, const U: usize>(
    model: &P,
    x: &SVector<f64, X>,
    p: &SMatrix<f64, D, D>,
    q: &SMatrix<f64, D, D>,
    u: &SVector<f64, U>,
    dt_s: f64,
) -> Result<(SVector<f64, X>, SMatrix<f64, D, D>), FilterError> {
    let f = model
        .jacobian(x, u, dt_s)
        .ok_or(FilterError::MissingJacobian("process"))?;
    let mean = model.propagate(x, u, dt_s);
    let cov = f * p * f.transpose() + q;
    if cov.iter().chain(mean.iter()).any(|v| !v.is_finite()) {
        return Err(FilterError::ModelDiverged("process"));
    }
    Ok((mean, (cov + cov.transpose()) * 0.5))
}

/// `m += a e e'` on the lower triangle only: covariances are symmetric, and
/// half the products suffice (see [`mirror_lower`]).
fn add_outer_lower<const N: usize>(m: &mut SMatrix<f64, N, N>, a: f64, e: &SVector<f64, N>) {
    for c in 0..N {
        let ec = a * e[c];
        for r in c..N {
            m[(r, c)] += e[r] * ec;
        }
    }
}

/// Copies the lower triangle onto the upper: the result is exactly symmetric.
fn mirror_lower<const N: usize>(m: &mut SMatrix<f64, N, N>) {
    for c in 0..N {
        for r in c + 1..N {
            m[(c, r)] = m[(r, c)];
        }
    }
}

/// The measurement's predicted mean, its covariance without noise, and the
/// state-measurement cross-covariance.
struct Linearised<const D: usize, const Z: usize, const R: usize> {
    z_mean: SVector<f64, Z>,
    pzz: SMatrix<f64, R, R>,
    pxz: SMatrix<f64, D, R>,
}

fn unscented_measurement<
    P,
    M,
    const X: usize,
    const D: usize,
    const U: usize,
    const Z: usize,
    const R: usize,
>(
    model: &P,
    w: &SigmaWeights,
    x: &SVector<f64, X>,
    l: &SMatrix<f64, D, D>,
    sensor: &M,
) -> Result<Linearised<D, Z, R>, FilterError>
where
    P: ProcessModel<X, D, U>,
    M: MeasurementModel<X, D, Z, R>,
{
    // Points are redrawn from (x, P): the prediction's points do not carry Q.
    // One pass, re-centred on the mean as in `unscented_predict`; the
    // cross-covariance needs no re-centring, as the offsets sum to zero.
    let g0 = sensor.measure(x);
    let mut sum = SVector::<f64, R>::zeros();
    let mut pzz = SMatrix::<f64, R, R>::zeros();
    let mut pxz = SMatrix::<f64, D, R>::zeros();
    for j in 0..D {
        let di = l.column(j) * w.spread;
        let (plus, minus) = model.boxplus_pair(x, &di);
        let ep = sensor.residual(&sensor.measure(&plus), &g0);
        let em = sensor.residual(&sensor.measure(&minus), &g0);
        sum += ep + em;
        add_outer_lower(&mut pzz, w.other, &ep);
        add_outer_lower(&mut pzz, w.other, &em);
        // The pair's offsets are +di and -di.
        pxz.ger(w.other, &di, &(ep - em), 1.0);
    }
    let dz = sum * w.other;
    add_outer_lower(&mut pzz, w.total_cov() - 2.0, &dz);
    mirror_lower(&mut pzz);
    let z_mean = sensor.boxplus(&g0, &dz);
    if pzz.iter().chain(z_mean.iter()).any(|v| !v.is_finite()) {
        return Err(FilterError::ModelDiverged("measurement"));
    }
    Ok(Linearised { z_mean, pzz, pxz })
}

fn extended_measurement<
    P,
    M,
    const X: usize,
    const D: usize,
    const U: usize,
    const Z: usize,
    const R: usize,
>(
    _model: &P,
    x: &SVector<f64, X>,
    p: &SMatrix<f64, D, D>,
    sensor: &M,
) -> Result<Linearised<D, Z, R>, FilterError>
where
    P: ProcessModel<X, D, U>,
    M: MeasurementModel<X, D, Z, R>,
{
    let h = sensor
        .jacobian(x)
        .ok_or(FilterError::MissingJacobian("measurement"))?;
    let pxz = p * h.transpose();
    Ok(Linearised {
        z_mean: sensor.measure(x),
        pzz: h * pxz,
        pxz,
    })
}

//! Sensor models: noise with a schedule, rate, latency, dropouts, outliers.

use std::collections::VecDeque;

use nalgebra::SVector;

use super::Rng;

/// The noise standard deviation a sensor has, possibly changing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoiseSigma {
    /// The same sigma throughout.
    Constant(f64),
    /// `before` until `at_s`, then `after` (a step).
    Step {
        /// Sigma before the step.
        before: f64,
        /// Time of the step, s.
        at_s: f64,
        /// Sigma after it.
        after: f64,
    },
    /// `base`, times `factor` over `[from_s, to_s)`: a noise burst.
    Burst {
        /// Sigma outside the burst.
        base: f64,
        /// Multiplier inside it.
        factor: f64,
        /// Start, s.
        from_s: f64,
        /// End, s.
        to_s: f64,
    },
    /// Sigma growing linearly with the vehicle-platform distance, from
    /// `near` at `near_m` to `far` at `far_m` (clamped outside): e.g. a
    /// camera seeing the pad.
    DistanceRamp {
        /// Sigma at `near_m`.
        near: f64,
        /// Sigma at `far_m`.
        far: f64,
        /// Distance where the ramp starts, m.
        near_m: f64,
        /// Distance where it ends, m.
        far_m: f64,
    },
}

impl NoiseSigma {
    /// The sigma a sensor that reports its accuracy would report: the
    /// sigma, but outside a burst (multipath, a corrupted link: noise its
    /// own estimate does not see).
    pub fn reported_at(&self, t_s: f64, distance_m: f64) -> f64 {
        match *self {
            NoiseSigma::Burst { base, .. } => base,
            _ => self.at(t_s, distance_m),
        }
    }

    /// Sigma at time `t_s` and vehicle-platform distance `distance_m`.
    pub fn at(&self, t_s: f64, distance_m: f64) -> f64 {
        match *self {
            NoiseSigma::Constant(s) => s,
            NoiseSigma::Step {
                before,
                at_s,
                after,
            } => {
                if t_s < at_s {
                    before
                } else {
                    after
                }
            }
            NoiseSigma::Burst {
                base,
                factor,
                from_s,
                to_s,
            } => {
                if t_s >= from_s && t_s < to_s {
                    base * factor
                } else {
                    base
                }
            }
            NoiseSigma::DistanceRamp {
                near,
                far,
                near_m,
                far_m,
            } => {
                let x = ((distance_m - near_m) / (far_m - near_m).max(1e-9)).clamp(0.0, 1.0);
                near + (far - near) * x
            }
        }
    }
}

/// One sensor's behaviour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSpec {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Noise per axis (m, or rad for attitude).
    pub sigma: NoiseSigma,
    /// Delay from sampling to delivery, s.
    pub latency_s: f64,
    /// Each sample's extra delay, uniform in `[0, latency_jitter_s)`, s: a
    /// radio link's. Samples then arrive out of order.
    pub latency_jitter_s: f64,
    /// Probability that a sample is lost.
    pub dropout_probability: f64,
    /// Probability that a sample is an outlier.
    pub outlier_probability: f64,
    /// Size of an outlier's error per axis (uniform in +-), same unit as sigma.
    pub outlier_magnitude: f64,
    /// A window `[from, to)` of simulated time, s, in which every sample is lost.
    pub blackout_s: Option<(f64, f64)>,
    /// The accuracy each sample reports, as a multiple of the sigma it
    /// would report ([`NoiseSigma::reported_at`]): a receiver's own
    /// estimate, off by this factor. `None`: no report.
    pub accuracy_report: Option<f64>,
}

impl SensorSpec {
    /// A 100 Hz sensor with constant Gaussian noise and nothing else.
    pub fn gaussian(sigma: f64) -> Self {
        Self {
            rate_hz: 100.0,
            sigma: NoiseSigma::Constant(sigma),
            latency_s: 0.0,
            latency_jitter_s: 0.0,
            dropout_probability: 0.0,
            outlier_probability: 0.0,
            outlier_magnitude: 0.0,
            blackout_s: None,
            accuracy_report: None,
        }
    }
}

/// A sensor in flight: samples on its own clock and delivers after its
/// latency, each sample with the time it was taken.
#[derive(Debug, Clone)]
pub(crate) struct Sensor<const N: usize> {
    spec: SensorSpec,
    /// Noise as a body-frame rotation of a quaternion (N = 4) instead of added per axis.
    rotation: bool,
    next_sample_s: f64,
    /// (time due, time taken, sample, reported accuracy).
    queue: VecDeque<(f64, f64, SVector<f64, N>, Option<f64>)>,
}

impl<const N: usize> Sensor<N> {
    pub(crate) fn new(spec: SensorSpec, rotation: bool) -> Self {
        // Enough room for the samples in flight during the latency.
        let cap = ((spec.latency_s + spec.latency_jitter_s) * spec.rate_hz).ceil() as usize + 4;
        Self {
            spec,
            rotation: rotation && N == 4,
            next_sample_s: 0.0,
            queue: VecDeque::with_capacity(cap),
        }
    }

    /// Samples `truth` if a sample is due at `t_s`, with noise from `rng`.
    pub(crate) fn sample(
        &mut self,
        t_s: f64,
        truth: &SVector<f64, N>,
        distance_m: f64,
        rng: &mut Rng,
    ) {
        self.sample_seen(t_s, truth, distance_m, 1.0, rng);
    }

    /// [`Self::sample`] of something seen with probability `seen` (a
    /// fiducial a camera may miss): a sample not seen is lost.
    pub(crate) fn sample_seen(
        &mut self,
        t_s: f64,
        truth: &SVector<f64, N>,
        distance_m: f64,
        seen: f64,
        rng: &mut Rng,
    ) {
        // Half a microsecond of slack: sample clocks and tick clocks are both
        // sums of floats.
        if t_s + 5e-7 < self.next_sample_s {
            return;
        }
        self.next_sample_s += 1.0 / self.spec.rate_hz;
        // No draw for what is always seen: the other sensors' noise stays as it was.
        if seen < 1.0 && !rng.chance(seen) {
            return;
        }
        let sigma = self.spec.sigma.at(t_s, distance_m);
        let dims = if self.rotation { 3 } else { N };
        let mut err = [0.0; 8];
        let outlier = rng.chance(self.spec.outlier_probability);
        for e in err.iter_mut().take(dims) {
            *e = sigma * rng.normal();
            if outlier {
                *e += rng.range(-1.0, 1.0) * self.spec.outlier_magnitude;
            }
        }
        let z = if self.rotation {
            let q = quad_model::quat::boxplus(
                &nalgebra::Vector4::from_fn(|i, _| truth[i]),
                &nalgebra::Vector3::new(err[0], err[1], err[2]),
            );
            SVector::from_fn(|i, _| q[i])
        } else {
            SVector::from_fn(|i, _| truth[i] + err[i])
        };
        let blacked_out = self
            .spec
            .blackout_s
            .is_some_and(|(from, to)| t_s >= from && t_s < to);
        if rng.chance(self.spec.dropout_probability) || blacked_out {
            return;
        }
        // No draw without jitter: the other sensors' noise stays as it was.
        let jitter = match self.spec.latency_jitter_s {
            j if j > 0.0 => rng.range(0.0, j),
            _ => 0.0,
        };
        let reported = self
            .spec
            .accuracy_report
            .map(|k| k * self.spec.sigma.reported_at(t_s, distance_m));
        self.queue
            .push_back((t_s + self.spec.latency_s + jitter, t_s, z, reported));
    }

    /// The newest sample (by the time it was taken) of those due by `t_s`,
    /// with that time; the other due ones are superseded. With jitter a
    /// sample may come after a newer one.
    pub(crate) fn deliver(&mut self, t_s: f64) -> Option<(f64, SVector<f64, N>)> {
        self.deliver_reported(t_s).map(|(t, z, _)| (t, z))
    }

    /// [`Self::deliver`], with the sample's reported accuracy
    /// ([`SensorSpec::accuracy_report`]).
    pub(crate) fn deliver_reported(
        &mut self,
        t_s: f64,
    ) -> Option<(f64, SVector<f64, N>, Option<f64>)> {
        let mut out: Option<(f64, SVector<f64, N>, Option<f64>)> = None;
        self.queue.retain(|&(due, taken, z, reported)| {
            if due > t_s + 5e-7 {
                return true;
            }
            if out.is_none_or(|(t, _, _)| taken > t) {
                out = Some((taken, z, reported));
            }
            false
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A link whose jitter exceeds its sample spacing: samples come after
    /// newer ones, each with the time it was taken, none lost but those
    /// superseded in the same tick, none before its latency.
    #[test]
    fn a_jittered_link_delivers_out_of_order_with_each_samples_time() {
        let spec = SensorSpec {
            rate_hz: 10.0,
            latency_s: 0.05,
            latency_jitter_s: 0.3,
            ..SensorSpec::gaussian(0.0)
        };
        let mut sensor = Sensor::<1>::new(spec, false);
        let mut rng = Rng::new(1);
        let (mut newest, mut out_of_order, mut delivered) = (f64::NEG_INFINITY, 0, 0);
        for k in 0..2000 {
            let t = k as f64 * 0.01;
            sensor.sample(t, &SVector::from([t]), 0.0, &mut rng);
            if let Some((taken, z)) = sensor.deliver(t) {
                // The value is the truth when it was taken, at least the latency ago.
                assert_eq!(z[0], taken);
                assert!(taken + 0.05 <= t + 1e-6 && taken + 0.35 + 0.01 > t);
                out_of_order += usize::from(taken < newest);
                newest = newest.max(taken);
                delivered += 1;
            }
        }
        assert!(out_of_order > 10, "{out_of_order} of {delivered}");
        assert!(delivered > 150, "{delivered}");
    }
}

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
    /// Probability that a sample is lost.
    pub dropout_probability: f64,
    /// Probability that a sample is an outlier.
    pub outlier_probability: f64,
    /// Size of an outlier's error per axis (uniform in +-), same unit as sigma.
    pub outlier_magnitude: f64,
    /// A window `[from, to)` of simulated time, s, in which every sample is lost.
    pub blackout_s: Option<(f64, f64)>,
}

impl SensorSpec {
    /// A 100 Hz sensor with constant Gaussian noise and nothing else.
    pub fn gaussian(sigma: f64) -> Self {
        Self {
            rate_hz: 100.0,
            sigma: NoiseSigma::Constant(sigma),
            latency_s: 0.0,
            dropout_probability: 0.0,
            outlier_probability: 0.0,
            outlier_magnitude: 0.0,
            blackout_s: None,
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
    queue: VecDeque<(f64, SVector<f64, N>)>,
}

impl<const N: usize> Sensor<N> {
    pub(crate) fn new(spec: SensorSpec, rotation: bool) -> Self {
        // Enough room for the samples in flight during the latency.
        let cap = (spec.latency_s * spec.rate_hz).ceil() as usize + 4;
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
        // Half a microsecond of slack: sample clocks and tick clocks are both
        // sums of floats.
        if t_s + 5e-7 < self.next_sample_s {
            return;
        }
        self.next_sample_s += 1.0 / self.spec.rate_hz;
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
        self.queue.push_back((t_s, z));
    }

    /// The newest sample delivered by `t_s` (older ones are superseded),
    /// with the time it was taken.
    pub(crate) fn deliver(&mut self, t_s: f64) -> Option<(f64, SVector<f64, N>)> {
        let mut out = None;
        while let Some((taken, _)) = self.queue.front() {
            if taken + self.spec.latency_s > t_s + 5e-7 {
                break;
            }
            out = self.queue.pop_front();
        }
        out
    }
}

//! Noise bursts judged against each position sensor's own recent noise.

use super::Lander;
use crate::{NoiseEstimates, TouchdownConfig};

impl Lander {
    /// Whether a position sensor's adapted noise is above
    /// [`TouchdownConfig::max_noise_ratio`] times its configured sigma.
    pub(super) fn noise_too_high(&self) -> bool {
        let n = self.estimator.noise();
        let e = self.estimator.config();
        let ratio = self.config.touchdown.max_noise_ratio;
        n.vehicle_position_sigma_m.max() > ratio * e.vehicle_position_sigma_m
            || n.platform_position_sigma_m.max() > ratio * e.platform_position_sigma_m
    }

    /// Whether a noise burst may be leading the estimates astray: the
    /// noise too high for the configured sigmas, or risen over a sensor's
    /// own baseline ([`TouchdownConfig::max_noise_rise`]).
    pub(super) fn noise_burst(&self) -> bool {
        let n = self.estimator.noise();
        self.noise_too_high() || self.flight.noise_baseline.risen(&n, &self.config.touchdown)
    }
}

/// The recent position noise of the vehicle and platform sensors (largest
/// axis of the adapted estimate), m: it follows a fall of the adapted
/// noise at once and a rise slowly, so a burst stands out against it for
/// as long as it lasts, while a sensor that stays noisier is accepted in
/// time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct NoiseBaseline {
    vehicle_m: f64,
    platform_m: f64,
}

fn largest(noise: &NoiseEstimates) -> [f64; 2] {
    [
        noise.vehicle_position_sigma_m.max(),
        noise.platform_position_sigma_m.max(),
    ]
}

impl NoiseBaseline {
    /// Starts at the estimates as they are (the configured sigmas after a
    /// (re-)initialisation).
    pub(super) fn new(noise: &NoiseEstimates) -> Self {
        let [vehicle_m, platform_m] = largest(noise);
        Self {
            vehicle_m,
            platform_m,
        }
    }

    /// Follows the adapted estimates over `dt_s`.
    pub(super) fn update(&mut self, noise: &NoiseEstimates, dt_s: f64, td: &TouchdownConfig) {
        let weight = (dt_s / td.noise_baseline_s).min(1.0);
        let [v, p] = largest(noise);
        let follow = |b: &mut f64, now: f64| *b = now.min(*b + (now - *b) * weight);
        follow(&mut self.vehicle_m, v);
        follow(&mut self.platform_m, p);
    }

    /// Whether either sensor's adapted noise is over
    /// [`TouchdownConfig::max_noise_rise`] times its baseline (floored at
    /// [`TouchdownConfig::noise_baseline_floor_m`]).
    pub(super) fn risen(&self, noise: &NoiseEstimates, td: &TouchdownConfig) -> bool {
        let [v, p] = largest(noise);
        let over = |now: f64, b: f64| now > td.max_noise_rise * b.max(td.noise_baseline_floor_m);
        over(v, self.vehicle_m) || over(p, self.platform_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn noise(v: f64, p: f64) -> NoiseEstimates {
        NoiseEstimates {
            vehicle_position_sigma_m: Vector3::new(0.5 * v, v, 0.2 * v),
            vehicle_attitude_sigma_rad: Vector3::repeat(0.01),
            platform_position_sigma_m: Vector3::repeat(p),
            platform_velocity_sigma_mps: Vector3::repeat(0.1),
        }
    }

    #[test]
    fn a_burst_stands_out_and_a_lasting_rise_is_accepted() {
        let td = TouchdownConfig::default();
        let mut b = NoiseBaseline::new(&noise(0.1, 0.1));
        // Down to a quiet sensor at once.
        b.update(&noise(0.012, 0.1), 0.01, &td);
        assert!(!b.risen(&noise(0.012, 0.1), &td));
        // A burst to 0.03 on the quiet one is over twice its baseline.
        assert!(b.risen(&noise(0.03, 0.1), &td));
        // Held for 3 time constants, the baseline has risen to within
        // e^-3 of it (5 % of the step), and the rise is accepted.
        for _ in 0..(3.0 * td.noise_baseline_s / 0.01) as usize {
            b.update(&noise(0.03, 0.1), 0.01, &td);
        }
        assert!(!b.risen(&noise(0.03, 0.1), &td));
        approx::assert_relative_eq!(
            b.vehicle_m,
            0.03 - 0.018 * (-3.0f64).exp(),
            max_relative = 0.01
        );
    }

    #[test]
    fn a_rise_under_the_floor_is_no_burst() {
        let td = TouchdownConfig::default();
        let b = NoiseBaseline::new(&noise(0.002, 0.1));
        assert!(!b.risen(&noise(0.015, 0.1), &td));
        assert!(b.risen(&noise(0.021, 0.1), &td));
    }
}

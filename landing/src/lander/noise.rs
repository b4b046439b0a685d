//! Noise bursts judged against each position sensor's expected noise.

use super::Lander;

impl Lander {
    /// Whether a position sensor's adapted noise is above
    /// [`crate::config::TouchdownConfig::max_noise_ratio`] times the noise
    /// its samples were fused against (their reported accuracy, or the
    /// configured sigma) and above
    /// [`crate::config::TouchdownConfig::min_noisy_sigma_m`]: a noise burst
    /// outruns the adaptation, and meanwhile the filter follows the noise.
    pub(super) fn noise_too_high(&self) -> bool {
        let t = &self.config.touchdown;
        let n = self.estimator.noise();
        let sigmas = [
            n.vehicle_position_sigma_m.max(),
            n.platform_position_sigma_m.max(),
        ];
        self.estimator
            .position_noise_ratios()
            .into_iter()
            .zip(sigmas)
            .any(|(r, sigma_m)| r > t.max_noise_ratio && sigma_m > t.min_noisy_sigma_m)
    }
}

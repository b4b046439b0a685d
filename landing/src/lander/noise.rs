//! Noise bursts judged against each position sensor's configured sigma.

use super::Lander;

impl Lander {
    /// Whether a position sensor's adapted noise is above
    /// [`crate::config::TouchdownConfig::max_noise_ratio`] times its configured
    /// sigma: a noise burst outruns the adaptation, and meanwhile the
    /// filter follows the noise.
    pub(super) fn noise_too_high(&self) -> bool {
        let n = self.estimator.noise();
        let e = self.estimator.config();
        let ratio = self.config.touchdown.max_noise_ratio;
        n.vehicle_position_sigma_m.max() > ratio * e.vehicle_position_sigma_m
            || n.platform_position_sigma_m.max() > ratio * e.platform_position_sigma_m
    }
}

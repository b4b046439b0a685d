//! Detection of a sudden torque (a rotor losing thrust) from the attitude
//! sensor's innovations, which re-opens the angular disturbance's
//! uncertainty so that the filter takes the new torque up in a few samples
//! instead of at the random walk's pace.

/// When an angular fault is declared and what it does.
///
/// Each attitude update's normalised innovation squared (NIS, chi-square
/// with 3 degrees of freedom for a consistent filter, mean 3) goes through
/// a first-order low-pass; once that is over [`Self::nis_threshold`], the
/// angular disturbance's standard deviation is raised to at least
/// [`Self::reopen_sigma_radps2`] and the low-pass starts again from 3.
/// One sample alone cannot trigger it: each is clipped where it would
/// just reach the threshold from the mean, so it takes a run of large
/// innovations, which an outlier is not.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct AngularFaultDetection {
    /// Smoothed attitude NIS over which a fault is declared, over 3 (its
    /// mean). Default 8: rare without a fault, crossed 0.13 s after a rotor
    /// starts making a quarter less thrust than it is told
    /// (`landing/sim/tests/estimator.rs`).
    pub nis_threshold: f64,
    /// Weight of each new sample in the low-pass, in (0, 1]. Default 0.2
    /// (a memory of about five samples, 50 ms at 100 Hz).
    pub nis_weight: f64,
    /// Standard deviation the angular disturbance is re-opened to, rad/s^2.
    /// Default 3: a rotor losing a fifth of its thrust is 7-10 rad/s^2 on the
    /// paper's vehicle, which the random walk alone takes a fifth of a second
    /// to reach.
    pub reopen_sigma_radps2: f64,
}

impl Default for AngularFaultDetection {
    fn default() -> Self {
        Self {
            nis_threshold: 8.0,
            nis_weight: 0.2,
            reopen_sigma_radps2: 3.0,
        }
    }
}

impl AngularFaultDetection {
    /// Whether the figures make sense: a threshold over the mean, a weight
    /// in (0, 1], a positive sigma, all finite.
    pub(crate) fn is_valid(&self) -> bool {
        self.nis_threshold.is_finite()
            && self.nis_threshold > NIS_MEAN
            && self.nis_weight.is_finite()
            && self.nis_weight > 0.0
            && self.nis_weight <= 1.0
            && self.reopen_sigma_radps2.is_finite()
            && self.reopen_sigma_radps2 > 0.0
    }
}

/// The mean of a chi-square variable with 3 degrees of freedom.
const NIS_MEAN: f64 = 3.0;

/// The low-passed attitude NIS.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NisMonitor {
    smoothed: f64,
}

impl NisMonitor {
    pub(crate) fn new() -> Self {
        Self { smoothed: NIS_MEAN }
    }

    /// Takes one sample's NIS; true when a fault is declared (the monitor
    /// then starts again). A non-finite NIS is ignored.
    pub(crate) fn observe(&mut self, nis: f64, d: &AngularFaultDetection) -> bool {
        if !nis.is_finite() {
            return false;
        }
        let w = d.nis_weight;
        // The sample that alone takes the mean exactly to the threshold.
        let clip = NIS_MEAN + (d.nis_threshold - NIS_MEAN) / w;
        self.smoothed += w * (nis.clamp(0.0, clip) - self.smoothed);
        if self.smoothed > d.nis_threshold {
            self.smoothed = NIS_MEAN;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_outlier_alone_is_no_fault() {
        let d = AngularFaultDetection::default();
        let mut m = NisMonitor::new();
        assert!(!m.observe(1e9, &d));
        // Back to consistent samples: it decays without triggering.
        for _ in 0..50 {
            assert!(!m.observe(NIS_MEAN, &d));
        }
    }

    #[test]
    fn a_run_of_large_innovations_is_a_fault_once() {
        let d = AngularFaultDetection::default();
        let mut m = NisMonitor::new();
        // Twice the threshold each sample: the low-pass passes 8 on the
        // third (3 -> 5.6 -> 7.7 -> 9.4).
        let fired: Vec<bool> = (0..3).map(|_| m.observe(16.0, &d)).collect();
        assert_eq!(fired, [false, false, true]);
        // Restarted from the mean.
        assert!(!m.observe(16.0, &d));
    }

    #[test]
    fn consistent_noise_does_not_trigger() {
        let d = AngularFaultDetection::default();
        let mut m = NisMonitor::new();
        // Samples of a chi-square(3) variable's typical range.
        for k in 0..10_000 {
            let nis = [0.6, 2.4, 4.1, 1.2, 7.8, 3.0, 0.2, 5.5][k % 8];
            assert!(!m.observe(nis, &d), "sample {k}");
        }
    }

    #[test]
    fn rejects_nonsense_settings() {
        let ok = AngularFaultDetection::default();
        assert!(ok.is_valid());
        for bad in [
            AngularFaultDetection {
                nis_threshold: 2.0,
                ..ok
            },
            AngularFaultDetection {
                nis_weight: 0.0,
                ..ok
            },
            AngularFaultDetection {
                nis_weight: 1.5,
                ..ok
            },
            AngularFaultDetection {
                reopen_sigma_radps2: f64::NAN,
                ..ok
            },
        ] {
            assert!(!bad.is_valid(), "{bad:?}");
        }
    }
}

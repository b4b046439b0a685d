//! Detection of sudden changes the filter's random walks follow too slowly,
//! from runs of large innovations: a torque (a rotor losing thrust) in the
//! attitude's, a manoeuvre (the platform braking, accelerating, swerving)
//! in the platform position's. Each re-opens the uncertainty of what
//! changed, so that the filter takes the change up in a few samples.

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
        threshold_is_valid(self.nis_threshold, ATTITUDE_NIS_MEAN)
            && positive(self.nis_weight)
            && self.nis_weight <= 1.0
            && positive(self.reopen_sigma_radps2)
    }
}

/// When a platform manoeuvre is declared and what it does.
///
/// Each platform position sample's horizontal NIS (chi-square with 2
/// degrees of freedom for a consistent filter, mean 2) goes through the same
/// clipped low-pass as [`AngularFaultDetection`]'s, its memory set in time
/// (a sample's weight `1 - exp(-dt / memory)` after `dt` without one), so
/// that a link at 100 Hz is not declared manoeuvring ten times as often as
/// one at 10 Hz, and shows a manoeuvre as soon; each sample is judged
/// against the recent samples' level ([`Self::level_memory_s`]); once over
/// [`Self::nis_threshold`], the platform's horizontal velocity and
/// acceleration (a coordinated turn's tangential acceleration) standard
/// deviations are raised to at least the `reopen` figures. A platform's
/// quiet kinematic model (tuned to hold a straight line or a steady turn)
/// takes an acceleration step of 2 m/s^2 up over a second, trailing it by
/// 0.7 m/s; re-opened, it has the new motion within a few samples.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
// Fields a file leaves out take their defaults.
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct ManoeuvreDetection {
    /// Smoothed horizontal NIS over which a manoeuvre is declared, over 2
    /// (its mean). Default 8: about once in a thousand samples of a
    /// consistent filter; crossed two samples after a 2 m/s^2 step shows.
    pub nis_threshold: f64,
    /// Time constant of the low-pass, s. Default 0.15: a platform's
    /// position comes at 5-10 Hz over a radio link, where that is a
    /// sample's weight of a half to three quarters (two samples in a row
    /// of a manoeuvre's size declare it); a longer memory would declare
    /// the manoeuvre after it has moved the pad off the vehicle.
    pub memory_s: f64,
    /// Standard deviation the horizontal velocity is re-opened to, m/s.
    /// Default 0.5: what 2 m/s^2 builds over the quarter of a second the
    /// detection takes.
    pub reopen_velocity_sigma_mps: f64,
    /// Standard deviation the horizontal acceleration is re-opened to,
    /// m/s^2. Default 2: a road vehicle braking firmly, a ground robot's
    /// hardest start.
    pub reopen_acceleration_sigma_mps2: f64,
    /// Memory of the NIS's own level, s: each sample's NIS is judged against
    /// the mean of the recent ones (when that is above the consistent
    /// filter's 2), so that a filter a little optimistic about its platform
    /// (accuracies reported too small, a model that trails a steady turn)
    /// is not declared manoeuvring at every third sample's tail; a
    /// manoeuvre is a change in the innovations, not their level. Default
    /// 5: long against the quarter of a second a declaration takes (and
    /// the level takes each sample only a few samples later, so that a
    /// manoeuvre does not raise its own bar).
    pub level_memory_s: f64,
    /// After a declaration, how long no other is, s. Default 1: a platform
    /// whose motion its model cannot follow (a fast turn, which a
    /// constant-acceleration model trails) would otherwise be re-opened
    /// every other sample, its estimate jumping to each late, noisy fix.
    pub hold_off_s: f64,
}

impl Default for ManoeuvreDetection {
    fn default() -> Self {
        Self {
            nis_threshold: 8.0,
            memory_s: 0.15,
            level_memory_s: 5.0,
            reopen_velocity_sigma_mps: 0.5,
            reopen_acceleration_sigma_mps2: 2.0,
            hold_off_s: 1.0,
        }
    }
}

impl ManoeuvreDetection {
    /// Whether the figures make sense: a threshold over the mean, a
    /// positive memory and sigmas, a hold-off not negative, all finite.
    pub(crate) fn is_valid(&self) -> bool {
        threshold_is_valid(self.nis_threshold, PLATFORM_NIS_MEAN)
            && positive(self.memory_s)
            && positive(self.level_memory_s)
            && self.hold_off_s.is_finite()
            && self.hold_off_s >= 0.0
            && positive(self.reopen_velocity_sigma_mps)
            && positive(self.reopen_acceleration_sigma_mps2)
    }
}

/// A NIS threshold over the consistent filter's mean, finite.
fn threshold_is_valid(threshold: f64, mean: f64) -> bool {
    threshold.is_finite() && threshold > mean
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// The mean of the attitude's NIS (chi-square, 3 degrees of freedom).
pub(crate) const ATTITUDE_NIS_MEAN: f64 = 3.0;

/// The mean of the platform's horizontal NIS (chi-square, 2 degrees of freedom).
pub(crate) const PLATFORM_NIS_MEAN: f64 = 2.0;

/// A low-pass's weight for a sample `dt_s` after the one before, its memory
/// `memory_s` set in time: `1 - exp(-dt / memory)` (none for a `dt_s` not
/// positive).
pub(crate) fn weight_after(dt_s: f64, memory_s: f64) -> f64 {
    -(-dt_s.max(0.0) / memory_s).exp_m1()
}

/// Samples a NIS waits before its monitor's level takes it
/// ([`NisMonitor::observe_change`]): more than the two or three in which a
/// change is declared, so that a change in progress does not raise its own
/// bar.
const LEVEL_DELAY_SAMPLES: usize = 4;

/// A low-passed NIS.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NisMonitor {
    mean: f64,
    smoothed: f64,
    /// The NIS's slow mean ([`Self::observe_change`]).
    level: f64,
    /// The samples waiting to enter the level, oldest first, with their
    /// weights in it.
    waiting: [(f64, f64); LEVEL_DELAY_SAMPLES],
    waiting_len: usize,
}

impl NisMonitor {
    /// A monitor of a NIS whose mean, for a consistent filter, is `mean`
    /// (the residual's dimension).
    pub(crate) fn new(mean: f64) -> Self {
        Self {
            mean,
            smoothed: mean,
            level: mean,
            waiting: [(0.0, 0.0); LEVEL_DELAY_SAMPLES],
            waiting_len: 0,
        }
    }

    /// [`Self::observe`] with the NIS judged against its own level where
    /// that is above the consistent filter's mean: `nis * mean / level`,
    /// the level a low-pass (weight `level_weight`) of the NIS clipped at
    /// twice `threshold` (an outlier does not raise it far). A sample enters
    /// the level [`LEVEL_DELAY_SAMPLES`] samples later, and not at all if a
    /// change is declared before: the level is the background's.
    pub(crate) fn observe_change(
        &mut self,
        nis: f64,
        threshold: f64,
        weight: f64,
        level_weight: f64,
    ) -> bool {
        if !nis.is_finite() {
            return false;
        }
        let scaled = nis * self.mean / self.level.max(self.mean);
        if self.observe(scaled, threshold, weight) {
            self.waiting_len = 0;
            return true;
        }
        if self.waiting_len == LEVEL_DELAY_SAMPLES {
            let (old, w) = self.waiting[0];
            self.level += w * (old - self.level);
            self.waiting.copy_within(1.., 0);
            self.waiting_len -= 1;
        }
        self.waiting[self.waiting_len] = (nis.clamp(0.0, 2.0 * threshold), level_weight);
        self.waiting_len += 1;
        false
    }

    /// Takes one sample's NIS; true when it declares a change (and starts
    /// again from the mean). One sample is clipped where it would just take
    /// the mean to `threshold`, so that it takes a run of large innovations,
    /// which an outlier is not. A non-finite NIS is ignored.
    pub(crate) fn observe(&mut self, nis: f64, threshold: f64, weight: f64) -> bool {
        if !nis.is_finite() {
            return false;
        }
        let clip = self.mean + (threshold - self.mean) / weight;
        self.smoothed += weight * (nis.clamp(0.0, clip) - self.smoothed);
        if self.smoothed > threshold {
            self.smoothed = self.mean;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn attitude() -> (NisMonitor, impl FnMut(&mut NisMonitor, f64) -> bool) {
        let d = AngularFaultDetection::default();
        (
            NisMonitor::new(ATTITUDE_NIS_MEAN),
            move |m: &mut NisMonitor, nis| m.observe(nis, d.nis_threshold, d.nis_weight),
        )
    }

    #[test]
    fn an_outlier_alone_is_no_fault() {
        let (mut m, mut observe) = attitude();
        assert!(!observe(&mut m, 1e9));
        // Back to consistent samples: it decays without triggering.
        for _ in 0..50 {
            assert!(!observe(&mut m, ATTITUDE_NIS_MEAN));
        }
    }

    #[test]
    fn a_run_of_large_innovations_is_a_fault_once() {
        let (mut m, mut observe) = attitude();
        // Twice the threshold each sample: the low-pass passes 8 on the
        // third (3 -> 5.6 -> 7.7 -> 9.4).
        let fired: Vec<bool> = (0..3).map(|_| observe(&mut m, 16.0)).collect();
        assert_eq!(fired, [false, false, true]);
        // Restarted from the mean.
        assert!(!observe(&mut m, 16.0));
    }

    #[test]
    fn consistent_noise_does_not_trigger() {
        let (mut m, mut observe) = attitude();
        // Samples of a chi-square(3) variable's typical range.
        for k in 0..10_000 {
            let nis = [0.6, 2.4, 4.1, 1.2, 7.8, 3.0, 0.2, 5.5][k % 8];
            assert!(!observe(&mut m, nis), "sample {k}");
        }
    }

    /// The platform's monitor: an outlier alone, however large, declares
    /// nothing; two samples in a row of a manoeuvre's size do.
    #[test]
    fn a_manoeuvre_takes_two_large_samples() {
        let d = ManoeuvreDetection::default();
        let mut m = NisMonitor::new(PLATFORM_NIS_MEAN);
        let mut observe = |nis| m.observe(nis, d.nis_threshold, 0.5);
        assert!(!observe(1e6));
        for _ in 0..20 {
            assert!(!observe(PLATFORM_NIS_MEAN));
        }
        // 13 each: 2 -> 7.5 -> 10.25.
        assert!(!observe(13.0));
        assert!(observe(13.0));
    }

    /// A filter a little optimistic about its platform (its NIS half as
    /// large again as a consistent one's, chi-square tails and all), at
    /// 8 Hz: judged against the consistent mean its tails declare a
    /// manoeuvre eleven times as often as a consistent filter's; against
    /// its own level, under twice as often, and a manoeuvre's two large
    /// samples still do.
    #[test]
    fn an_optimistic_filter_is_judged_against_its_own_level() {
        let d = ManoeuvreDetection::default();
        let dt = 0.125;
        let weight = weight_after(dt, d.memory_s);
        let level_weight = weight_after(dt, d.level_memory_s);
        let mut state = 7u64;
        // 1.5 x chi-square(2) = 3 x Exp(1), by inversion of a uniform.
        let mut exp = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
            -u.ln()
        };
        let mut plain = NisMonitor::new(PLATFORM_NIS_MEAN);
        let mut judged = NisMonitor::new(PLATFORM_NIS_MEAN);
        let mut consistent = NisMonitor::new(PLATFORM_NIS_MEAN);
        let (mut plain_fired, mut judged_fired, mut consistent_fired) = (0, 0, 0);
        let samples = 20_000;
        for _ in 0..samples {
            let x = exp();
            plain_fired += plain.observe(3.0 * x, d.nis_threshold, weight) as u32;
            judged_fired +=
                judged.observe_change(3.0 * x, d.nis_threshold, weight, level_weight) as u32;
            consistent_fired += consistent.observe(2.0 * x, d.nis_threshold, weight) as u32;
        }
        // 307, 47 and 28 of 20 000.
        let rates = format!("{plain_fired}, {judged_fired}, consistent {consistent_fired}");
        assert!(plain_fired > 5 * consistent_fired, "{rates}");
        assert!(judged_fired <= 2 * consistent_fired, "{rates}");
        // A manoeuvre: the other test's 13 a sample, on a filter whose level
        // is 3, declared on the second.
        let fired: Vec<bool> = (0..2)
            .map(|_| judged.observe_change(19.5, d.nis_threshold, weight, level_weight))
            .collect();
        assert_eq!(fired, [false, true]);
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
        let ok = ManoeuvreDetection::default();
        assert!(ok.is_valid());
        for bad in [
            ManoeuvreDetection {
                nis_threshold: 2.0,
                ..ok
            },
            ManoeuvreDetection {
                memory_s: f64::INFINITY,
                ..ok
            },
            ManoeuvreDetection {
                level_memory_s: 0.0,
                ..ok
            },
            ManoeuvreDetection {
                reopen_velocity_sigma_mps: 0.0,
                ..ok
            },
            ManoeuvreDetection {
                reopen_acceleration_sigma_mps2: -1.0,
                ..ok
            },
            ManoeuvreDetection {
                hold_off_s: -1.0,
                ..ok
            },
        ] {
            assert!(!bad.is_valid(), "{bad:?}");
        }
    }
}

//! Time-stamped samples. The filter runs a fusion horizon behind the
//! present (PX4 EKF2's delayed horizon); a sample that arrives late but
//! within the horizon waits, in the order it was taken, until the filter
//! reaches the step it belongs to, and is fused there. A late sample thus
//! gives exactly the estimate it would have given on time.

use aukf::UpdateReport;
use nalgebra::{Vector2, Vector3, Vector4};

/// A position sample and, where its sensor reports one, the accuracy it
/// gives that sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionFix {
    /// Position, ENU, m.
    pub position_m: Vector3<f64>,
    /// One-sigma accuracy `[horizontal, vertical]`, m, as the sensor
    /// reports it for this sample (a GNSS receiver's `eph` and `epv`);
    /// `None`: the configured sigma.
    pub accuracy_m: Option<Vector2<f64>>,
}

impl From<Vector3<f64>> for PositionFix {
    fn from(position_m: Vector3<f64>) -> Self {
        Self {
            position_m,
            accuracy_m: None,
        }
    }
}

impl From<&Vector3<f64>> for PositionFix {
    fn from(position_m: &Vector3<f64>) -> Self {
        Self::from(*position_m)
    }
}

/// One sample for the joint filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measurement {
    /// Vehicle position, ENU, m.
    VehiclePosition(PositionFix),
    /// Vehicle attitude, Hamilton `[w, x, y, z]`, body FLU to ENU.
    VehicleAttitude(Vector4<f64>),
    /// Platform (pad centre) position, ENU, m.
    PlatformPosition(PositionFix),
    /// Platform velocity, ENU, m/s.
    PlatformVelocity(Vector3<f64>),
    /// The pad centre in the camera's optical frame, m
    /// ([`super::CameraConfig`]).
    PadInCamera(Vector3<f64>),
    /// The rangefinder's range along the body's down axis, m
    /// ([`super::RangefinderConfig`]).
    Range(f64),
}

/// How many sensors the joint filter has ([`Measurement::sensor`]).
pub const SENSORS: usize = 6;

impl Measurement {
    /// Its sensor's index: vehicle position, vehicle attitude, platform
    /// position, platform velocity, camera, rangefinder.
    pub fn sensor(&self) -> usize {
        match self {
            Measurement::VehiclePosition(_) => 0,
            Measurement::VehicleAttitude(_) => 1,
            Measurement::PlatformPosition(_) => 2,
            Measurement::PlatformVelocity(_) => 3,
            Measurement::PadInCamera(_) => 4,
            Measurement::Range(_) => 5,
        }
    }
}

/// What became of a sample handed to [`super::Estimator::fuse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fusion {
    /// Fused now, at the filter's step where it was taken.
    Fused(UpdateReport<3>),
    /// A platform sample taken before the filter's time (by at most
    /// [`super::EstimatorConfig::max_platform_shift_s`]): fused at the
    /// filter's time against the platform's state predicted back to when it
    /// was taken.
    Shifted(UpdateReport<3>),
    /// Taken after the filter's time: it waits and is fused when the
    /// filter gets there ([`super::Estimator::take_deferred`] reports how).
    Queued,
    /// Taken before the filter's time (the fusion horizon,
    /// [`super::EstimatorConfig::fusion_horizon_s`]), and no platform
    /// sample to shift: refused, the estimate unchanged.
    TooOld,
    /// As many samples wait as the queue holds (samples arriving faster
    /// than four per step over the horizon): refused, the estimate unchanged.
    QueueFull,
}

/// What the samples fused from the queue did, since it was last taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Deferred {
    /// Per sensor (as [`Measurement::sensor`]): whether the innovation gate
    /// rejected one of its samples.
    pub gated: [bool; SENSORS],
    /// Samples whose update failed numerically (each dropped).
    pub faults: u32,
}

/// The waiting samples, oldest first, in a queue allocated once.
#[derive(Debug, Clone)]
pub(super) struct Pending {
    /// (time taken on the estimator's clock, s; the sample).
    samples: Vec<(f64, Measurement)>,
}

impl Pending {
    pub(super) fn with_capacity(capacity: usize) -> Self {
        Self {
            samples: Vec::with_capacity(capacity),
        }
    }

    /// Queues a sample after those taken at or before it; false when full.
    pub(super) fn push(&mut self, time_s: f64, m: Measurement) -> bool {
        if self.samples.len() == self.samples.capacity() {
            return false;
        }
        let at = self.samples.partition_point(|(t, _)| *t <= time_s);
        self.samples.insert(at, (time_s, m));
        true
    }

    /// The oldest sample taken before `before_s`, taken off the queue.
    pub(super) fn pop_before(&mut self, before_s: f64) -> Option<Measurement> {
        match self.samples.first() {
            Some(&(t, m)) if t < before_s => {
                self.samples.remove(0);
                Some(m)
            }
            _ => None,
        }
    }

    pub(super) fn clear(&mut self) {
        self.samples.clear();
    }

    pub(super) fn len(&self) -> usize {
        self.samples.len()
    }
}

//! Sensors that see the pad from the vehicle: a downward camera on a
//! fiducial, and a rangefinder along the body's down axis.

use nalgebra::{Matrix3, Vector3};
use quad_model::{POS, QUAT, State, quat};

use crate::{PlatformState, SensorSpec};

/// A downward camera that finds a fiducial on the pad, mounted at the
/// centre of mass as [`landing::estimator::CameraConfig::default`] says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraSpec {
    /// Rate, latency, losses; its noise per coordinate
    /// ([`crate::NoiseSigma::DistanceRamp`] grows it with the range).
    pub sensor: SensorSpec,
    /// Half the field of view about the optical axis, rad.
    pub half_fov_rad: f64,
    /// Closer than this the fiducial fills more than the image, m.
    pub min_range_m: f64,
    /// Farther than this it is too small to decode, m.
    pub max_range_m: f64,
    /// Probability that a fiducial in view is found, at zero range; it
    /// falls with the square of the range to zero at the maximum.
    pub detection_probability: f64,
}

impl CameraSpec {
    /// The pad centre in the optical frame of a camera on `vehicle`, and the
    /// probability that it is found (zero outside the view).
    pub(crate) fn view(&self, vehicle: &State, pad: &PlatformState) -> (Vector3<f64>, f64) {
        let axes = landing::estimator::CameraConfig::default()
            .axes()
            .unwrap_or_else(Matrix3::identity);
        let r = quat::rotation_matrix(&vehicle.fixed_rows::<4>(QUAT).into_owned());
        let seen =
            axes.transpose() * (r.transpose() * (pad.position_m - vehicle.fixed_rows::<3>(POS)));
        let range = seen.norm();
        let off_axis = (seen[2] / range.max(1e-9)).clamp(-1.0, 1.0).acos();
        let p = if off_axis <= self.half_fov_rad
            && (self.min_range_m..=self.max_range_m).contains(&range)
        {
            self.detection_probability * (1.0 - (range / self.max_range_m).powi(2))
        } else {
            0.0
        };
        (seen, p)
    }
}

/// A rangefinder along the body's down axis at the centre of mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangefinderSpec {
    /// Rate, latency, noise, losses and outliers.
    pub sensor: SensorSpec,
    /// Longest range it returns, m: past it there is no sample.
    pub max_range_m: f64,
}

impl RangefinderSpec {
    /// The range from `vehicle` along its down axis to the pad (a square of
    /// half side `half_size_m` in its own frame) or the ground, if it
    /// points down and is in range.
    pub(crate) fn range(
        &self,
        vehicle: &State,
        pad: &PlatformState,
        half_size_m: f64,
    ) -> Option<f64> {
        let r = quat::rotation_matrix(&vehicle.fixed_rows::<4>(QUAT).into_owned());
        let down = -r.column(2).into_owned();
        if down[2] > -0.1 {
            return None;
        }
        let p = vehicle.fixed_rows::<3>(POS).into_owned();
        let to_deck = (p[2] - pad.position_m[2]) / -down[2];
        let hit = p + down * to_deck - pad.position_m;
        let (s, c) = pad.heading_rad.sin_cos();
        let on_pad = (c * hit[0] + s * hit[1]).abs() <= half_size_m
            && (-s * hit[0] + c * hit[1]).abs() <= half_size_m;
        let range = if on_pad && to_deck > 0.0 {
            to_deck
        } else {
            p[2] / -down[2]
        };
        (range > 0.0 && range < self.max_range_m).then_some(range)
    }
}

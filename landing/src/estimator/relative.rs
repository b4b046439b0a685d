//! Sensors that see the pad from the vehicle: a camera on a fiducial and a
//! rangefinder along the body's down axis.

use nalgebra::{Matrix3, Vector3, Vector4};

use crate::LanderError;

/// A camera on the vehicle that reports the pad centre's position in its
/// optical frame (x right, y down, z along the optical axis), as a
/// fiducial detector (AprilTag, ArUco) does.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct CameraConfig {
    /// The camera's position, body FLU, m. Default zero.
    pub position_m: Vector3<f64>,
    /// The rotation from the camera's optical frame to the body FLU,
    /// Hamilton `[w, x, y, z]`. Default: looking straight down, the image's
    /// top towards the nose (optical x along body -y, y along -x, z along -z).
    pub attitude: Vector4<f64>,
    /// Noise of each coordinate at zero range, m. Default 0.01.
    pub sigma_m: f64,
    /// Noise growth with the range to the pad, m per m. Default 0.01: a
    /// fiducial's corners located to a pixel or so.
    pub sigma_per_m: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        // Columns: optical x, y, z in body FLU.
        let down = Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(down),
        );
        Self {
            position_m: Vector3::zeros(),
            attitude: Vector4::new(q.w, q.i, q.j, q.k),
            sigma_m: 0.01,
            sigma_per_m: 0.01,
        }
    }
}

impl CameraConfig {
    /// The optical axes in the body frame (columns x, y, z), if the
    /// attitude is a rotation.
    pub fn axes(&self) -> Option<Matrix3<f64>> {
        quad_model::quat::normalized(&self.attitude).map(|q| quad_model::quat::rotation_matrix(&q))
    }

    /// The noise of a sample at `range_m`, m.
    pub fn sigma_at_m(&self, range_m: f64) -> f64 {
        self.sigma_m + self.sigma_per_m * range_m
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), LanderError> {
        use crate::config::{NOT_NEGATIVE, POSITIVE, not_negative, positive, require};
        let c = self;
        require!("estimator.camera.", c.sigma_m, positive, POSITIVE);
        require!(
            "estimator.camera.",
            c.sigma_per_m,
            not_negative,
            NOT_NEGATIVE
        );
        require!("estimator.camera.", c.position_m, mounted, MOUNTED);
        require!(
            "estimator.camera.",
            c.attitude,
            |q: Vector4<f64>| quad_model::quat::normalized(&q).is_some(),
            "must be a finite quaternion of non-zero length"
        );
        Ok(())
    }
}

/// A rangefinder along the body's down axis (a lidar or sonar altimeter).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct RangefinderConfig {
    /// Its position, body FLU, m. Default zero.
    pub position_m: Vector3<f64>,
    /// Range noise, m. Default 0.02.
    pub sigma_m: f64,
    /// Longest range it reports, m: a sample at or past it is no return.
    /// Default 8.
    pub max_range_m: f64,
    /// Half the side of the square pad, m. Default 0.25 (the paper's pad).
    pub pad_half_size_m: f64,
    /// Where the ray's estimated hit is within this distance of the pad's
    /// edge (either side), which surface it meets is not known and the
    /// sample is not fused, m. Default 0.05. The pad's heading is not
    /// estimated: its edge is taken to lie between the inscribed and the
    /// circumscribed circle.
    pub edge_margin_m: f64,
}

impl Default for RangefinderConfig {
    fn default() -> Self {
        Self {
            position_m: Vector3::zeros(),
            sigma_m: 0.02,
            max_range_m: 8.0,
            pad_half_size_m: 0.25,
            edge_margin_m: 0.05,
        }
    }
}

/// How far from the centre of mass [`CameraConfig::validate`],
/// [`RangefinderConfig::validate`] and [`super::ImuConfig::validate`]
/// accept a sensor, m.
pub const MAX_MOUNT_OFFSET_M: f64 = 1.0;

/// Whether a sensor's position on the body is finite and near the centre.
pub(super) fn mounted(p: Vector3<f64>) -> bool {
    p.iter().all(|x| x.is_finite()) && p.norm() <= MAX_MOUNT_OFFSET_M
}

pub(super) const MOUNTED: &str =
    "must be finite and within MAX_MOUNT_OFFSET_M (1 m) of the centre of mass";

impl RangefinderConfig {
    /// Which surface a ray that would meet the pad's plane `hit_m` from
    /// the pad's centre (horizontally) meets: the pad (`Some(true)`), the
    /// ground (`Some(false)`), or not known (`None`).
    pub fn surface(&self, hit_m: f64) -> Option<bool> {
        let (inside, outside) = (
            self.pad_half_size_m - self.edge_margin_m,
            self.pad_half_size_m * core::f64::consts::SQRT_2 + self.edge_margin_m,
        );
        if hit_m < inside {
            Some(true)
        } else if hit_m > outside {
            Some(false)
        } else {
            None
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), LanderError> {
        use crate::config::{NOT_NEGATIVE, POSITIVE, not_negative, positive, require};
        let c = self;
        require!("estimator.rangefinder.", c.sigma_m, positive, POSITIVE);
        require!("estimator.rangefinder.", c.max_range_m, positive, POSITIVE);
        require!(
            "estimator.rangefinder.",
            c.pad_half_size_m,
            positive,
            POSITIVE
        );
        require!(
            "estimator.rangefinder.",
            c.edge_margin_m,
            not_negative,
            NOT_NEGATIVE
        );
        require!("estimator.rangefinder.", c.position_m, mounted, MOUNTED);
        Ok(())
    }
}

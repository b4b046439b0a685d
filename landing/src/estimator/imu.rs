//! Prediction from an IMU: its settings, and the unmodelled accelerations
//! read from what it measures beyond the rotor model.

use nalgebra::Vector3;
use quad_model::{Disturbance, ImuSample, Input, RATE, State, VEL, quat};

use super::JointModel;
use super::relative::{MOUNTED, mounted};
use crate::LanderError;

/// How the vehicle's motion is predicted between position and attitude samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum Prediction {
    /// From the wrench the rotors were commanded (the paper's): the
    /// rigid-body model, with the estimated unmodelled accelerations
    /// ([`super::EstimatorConfig::estimate_disturbance`]). The default.
    #[default]
    RotorModel,
    /// From an IMU's body rate and specific force (strapdown,
    /// [`quad_model::strapdown_step`]), its biases estimated in the state
    /// ([`ImuConfig`]): what moves the vehicle is measured, not modelled, so
    /// a heavier vehicle, a weak rotor or a gust show within a step. Each
    /// tick then takes an [`ImuSample`]; a tick without one is predicted
    /// from the rotor model.
    Imu,
}

/// The IMU's noise, biases and mounting, for [`Prediction::Imu`]. Noise
/// densities are of the samples as the estimator gets them, vibration
/// included.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
#[non_exhaustive]
pub struct ImuConfig {
    /// Gyro rate noise density, rad/s/sqrt(Hz). Default 0.0015 (PX4's
    /// `EKF2_GYR_NOISE`, 0.015 rad/s, at its 100 Hz prediction).
    pub gyro_noise_radps_per_sqrt_hz: f64,
    /// Accelerometer noise density, m/s^2/sqrt(Hz). Default 0.035 (PX4's
    /// `EKF2_ACC_NOISE`, 0.35 m/s^2, at 100 Hz).
    pub accel_noise_mps2_per_sqrt_hz: f64,
    /// Gyro bias random walk, rad/s per sqrt(s). Default 1e-4.
    pub gyro_bias_walk_radps_per_sqrt_s: f64,
    /// Accelerometer bias random walk, m/s^2 per sqrt(s). Default 3e-4.
    pub accel_bias_walk_mps2_per_sqrt_s: f64,
    /// Initial uncertainty of the gyro bias, rad/s. Default 0.1 (PX4's
    /// `EKF2_GBIAS_INIT`).
    pub initial_gyro_bias_sigma_radps: f64,
    /// Initial uncertainty of the accelerometer bias, m/s^2. Default 0.2
    /// (PX4's `EKF2_ABIAS_INIT`).
    pub initial_accel_bias_sigma_mps2: f64,
    /// Where the IMU sits, from the centre of mass, body FLU, m (PX4's
    /// `EKF2_IMU_POS_*`, in FLU). Default zero.
    pub lever_arm_m: Vector3<f64>,
    /// Time constant over which the unmodelled linear acceleration is read
    /// from the accelerometer, s (with
    /// [`super::EstimatorConfig::estimate_disturbance`]). Default 0.5.
    pub disturbance_time_constant_s: f64,
    /// The same for the unmodelled angular acceleration, read from the
    /// gyro's change, s. Default 1: behind an autopilot's rate loop the
    /// torque the lander asks for is not the one applied, and the gyro's
    /// change against it swings by a few rad/s^2 as the vehicle manoeuvres.
    pub angular_disturbance_time_constant_s: f64,
    /// Read the unmodelled acceleration along the thrust axis apart, as a
    /// shortfall (or excess) of the thrust that turns with the vehicle,
    /// not as a force fixed in the world: a vehicle heavier than its
    /// model, or rotors weaker than its thrust map, fall short along the
    /// thrust whichever way it points, and a world-fixed force in its place
    /// leaves the sideways share of the shortfall unmodelled each time the
    /// vehicle tilts (1.6 m/s^2 short, at 3 degrees, is 0.08 m/s^2
    /// sideways). Default true.
    pub read_along_thrust: bool,
    /// Largest shortfall or excess read along the thrust, m/s^2; what lies
    /// beyond stays a world-fixed force. Default 5 (half of gravity).
    pub along_thrust_limit_mps2: f64,
}

impl Default for ImuConfig {
    fn default() -> Self {
        Self {
            gyro_noise_radps_per_sqrt_hz: 0.0015,
            accel_noise_mps2_per_sqrt_hz: 0.035,
            gyro_bias_walk_radps_per_sqrt_s: 1e-4,
            accel_bias_walk_mps2_per_sqrt_s: 3e-4,
            initial_gyro_bias_sigma_radps: 0.1,
            initial_accel_bias_sigma_mps2: 0.2,
            lever_arm_m: Vector3::zeros(),
            disturbance_time_constant_s: 0.5,
            angular_disturbance_time_constant_s: 1.0,
            read_along_thrust: true,
            along_thrust_limit_mps2: 5.0,
        }
    }
}

impl ImuConfig {
    /// Checks every field; the error names the first that is wrong.
    pub fn validate(&self) -> Result<(), LanderError> {
        use crate::config::{NOT_NEGATIVE, POSITIVE, not_negative, positive, require};
        let c = self;
        require!(
            "estimator.imu.",
            c.gyro_noise_radps_per_sqrt_hz,
            positive,
            POSITIVE
        );
        require!(
            "estimator.imu.",
            c.accel_noise_mps2_per_sqrt_hz,
            positive,
            POSITIVE
        );
        require!(
            "estimator.imu.",
            c.gyro_bias_walk_radps_per_sqrt_s,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.imu.",
            c.accel_bias_walk_mps2_per_sqrt_s,
            not_negative,
            NOT_NEGATIVE
        );
        require!(
            "estimator.imu.",
            c.initial_gyro_bias_sigma_radps,
            positive,
            POSITIVE
        );
        require!(
            "estimator.imu.",
            c.initial_accel_bias_sigma_mps2,
            positive,
            POSITIVE
        );
        require!(
            "estimator.imu.",
            c.disturbance_time_constant_s,
            positive,
            POSITIVE
        );
        require!(
            "estimator.imu.",
            c.angular_disturbance_time_constant_s,
            positive,
            POSITIVE
        );
        require!(
            "estimator.imu.",
            c.along_thrust_limit_mps2,
            not_negative,
            NOT_NEGATIVE
        );
        require!("estimator.imu.", c.lever_arm_m, mounted, MOUNTED);
        Ok(())
    }
}

/// What the IMU showed beyond the rotor model, and what a step needs of
/// the samples before it.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ImuReading {
    /// The unmodelled linear acceleration, ENU, m/s^2.
    pub linear_mps2: Vector3<f64>,
    /// The unmodelled angular acceleration, body FLU, rad/s^2: at the hover
    /// thrust where it follows the thrust ([`JointModel::torque_scale`]).
    pub angular_radps2: Vector3<f64>,
    /// The unmodelled acceleration along the thrust axis, m/s^2
    /// ([`ImuConfig::read_along_thrust`]).
    pub along_thrust_mps2: f64,
    /// The previous sample's bias-corrected mean rate, rad/s, and its interval, s.
    previous_rate: Option<(Vector3<f64>, f64)>,
}

/// Below this share of gravity the commanded thrust is too small to read
/// its shortfall from (motors idling on the pad, a vehicle let fall).
const LEAST_SPECIFIC_THRUST_TO_READ: f64 = 0.25;

/// An IMU sample's mean rate and specific force at the centre of mass,
/// biases `(b_a, b_g)` taken off.
pub(crate) struct Corrected {
    pub rate_radps: Vector3<f64>,
    pub specific_force_mps2: Vector3<f64>,
    pub angular_acceleration_radps2: Vector3<f64>,
}

impl ImuReading {
    /// Takes the biases off a sample and moves its specific force to the
    /// centre of mass (the angular acceleration from the change of the mean
    /// rate since the previous sample).
    pub fn correct(
        &mut self,
        sample: &ImuSample,
        biases: &(Vector3<f64>, Vector3<f64>),
        lever_arm_m: &Vector3<f64>,
    ) -> Corrected {
        let rate = sample.rate_radps() - biases.1;
        let dt = sample.interval_s;
        let alpha = self
            .previous_rate
            .map_or(Vector3::zeros(), |(w, h)| (rate - w) / (0.5 * (h + dt)));
        self.previous_rate = Some((rate, dt));
        let f = sample.specific_force_mps2() - biases.0;
        Corrected {
            rate_radps: rate,
            specific_force_mps2: quad_model::specific_force_at_centre(
                &f,
                lever_arm_m,
                &rate,
                &alpha,
            ),
            angular_acceleration_radps2: alpha,
        }
    }

    /// Moves the readings towards what the sample shows beyond the model
    /// of vehicle `x` under wrench `u` (low-pass with the time constants of
    /// `c`): the part along the thrust axis apart, if `c` reads it, the
    /// rest into the world-fixed linear acceleration.
    pub fn observe(
        &mut self,
        m: &JointModel,
        x: &State,
        u: &Input,
        imu: &Corrected,
        dt_s: f64,
        c: &ImuConfig,
    ) {
        let (model_acceleration, model_rate_change) = self.model(m, x, u);
        let r = quat::rotation_matrix(&x.fixed_rows::<4>(quad_model::QUAT).into_owned());
        let gravity = m.quad.params().gravity_mps2;
        let measured = r * imu.specific_force_mps2 - Vector3::z() * gravity;
        let gain = |tau: f64| (dt_s / tau).min(1.0);
        let (linear_gain, mut residual) = (
            gain(c.disturbance_time_constant_s),
            measured - model_acceleration,
        );
        let specific_mps2 = u[0] / m.quad.params().mass_kg;
        if c.read_along_thrust && specific_mps2 > LEAST_SPECIFIC_THRUST_TO_READ * gravity {
            let z = r.column(2).into_owned();
            let limit = c.along_thrust_limit_mps2;
            let wanted = self.along_thrust_mps2 + residual.dot(&z) * linear_gain;
            let along = wanted.clamp(-limit, limit);
            // What the axis took, as the acceleration the gain would have moved.
            residual -= z * ((along - self.along_thrust_mps2) / linear_gain);
            self.along_thrust_mps2 = along;
        }
        self.linear_mps2 += residual * linear_gain;
        // A torque that follows the thrust is read back to the hover
        // thrust's, where there is thrust enough to read it from.
        let scale = m.torque_scale(u);
        if scale > LEAST_SPECIFIC_THRUST_TO_READ {
            self.angular_radps2 += (imu.angular_acceleration_radps2 - model_rate_change)
                * (gain(c.angular_disturbance_time_constant_s) / scale);
        }
    }

    /// The model's linear (ENU) and angular (body) acceleration of `x`
    /// under `u` and the readings.
    fn model(&self, m: &JointModel, x: &State, u: &Input) -> (Vector3<f64>, Vector3<f64>) {
        let quad = &m.quad;
        let mut felt = m.felt(u, &self.angular_radps2);
        felt[0] += self.along_thrust_mps2 * quad.params().mass_kg;
        let push = Disturbance {
            force_n: self.linear_mps2 * quad.params().mass_kg,
            wind_mps: Vector3::zeros(),
        };
        let d = quad.derivative_disturbed(x, &felt, &push);
        (
            d.fixed_rows::<3>(VEL).into_owned(),
            d.fixed_rows::<3>(RATE).into_owned(),
        )
    }

    /// A sample the model would have shown over `dt_s` (biases in): for a
    /// tick whose IMU sample did not arrive.
    pub fn modelled_sample(
        &self,
        m: &JointModel,
        x: &State,
        u: &Input,
        biases: &(Vector3<f64>, Vector3<f64>),
        dt_s: f64,
    ) -> ImuSample {
        let (acceleration, rate_change) = self.model(m, x, u);
        let r = quat::rotation_matrix(&x.fixed_rows::<4>(quad_model::QUAT).into_owned());
        let g = Vector3::z() * m.quad.params().gravity_mps2;
        let rate = x.fixed_rows::<3>(RATE) + rate_change * (0.5 * dt_s);
        let force = r.transpose() * (acceleration + g);
        ImuSample::constant(&(rate + biases.1), &(force + biases.0), dt_s)
    }

    /// A step without a sample: the next sample's rate change is not taken
    /// across the gap.
    pub fn skip(&mut self) {
        self.previous_rate = None;
    }

    /// Forgets the samples and the readings.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

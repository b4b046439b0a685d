//! A simulated IMU: the plant's body rate and specific force where the IMU
//! sits, with white noise and random-walk biases, integrated over its
//! samples and summed over a control tick (PX4's `vehicle_imu`).

use nalgebra::Vector3;
use quad_model::{ImuSample, QUAT, RATE, State, VEL, quat};

use crate::Rng;

/// The simulated gyro's range on each axis, rad/s (2000 deg/s).
const GYRO_RANGE_RADPS: f64 = 34.9;
/// The simulated accelerometer's range on each axis, m/s^2 (16 g).
const ACCEL_RANGE_MPS2: f64 = 16.0 * 9.81;

/// An IMU's rate, noise, biases and mounting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSpec {
    /// Physics steps (1 ms) per sample: 1, 2, 4 or 5 for 1000, 500, 250 or 200 Hz.
    pub steps_per_sample: usize,
    /// Gyro noise density, rad/s/sqrt(Hz).
    pub gyro_noise_radps_per_sqrt_hz: f64,
    /// Accelerometer noise density, m/s^2/sqrt(Hz).
    pub accel_noise_mps2_per_sqrt_hz: f64,
    /// Gyro bias at the start, body FLU, rad/s.
    pub gyro_bias_radps: Vector3<f64>,
    /// Accelerometer bias at the start, body FLU, m/s^2.
    pub accel_bias_mps2: Vector3<f64>,
    /// Gyro bias random walk, rad/s per sqrt(s).
    pub gyro_bias_walk_radps_per_sqrt_s: f64,
    /// Accelerometer bias random walk, m/s^2 per sqrt(s).
    pub accel_bias_walk_mps2_per_sqrt_s: f64,
    /// Where the IMU sits, from the centre of mass, body FLU, m.
    pub lever_arm_m: Vector3<f64>,
}

impl ImuSpec {
    /// A perfect IMU at the centre of mass, sampling at 250 Hz.
    pub fn ideal() -> Self {
        Self {
            steps_per_sample: 4,
            gyro_noise_radps_per_sqrt_hz: 0.0,
            accel_noise_mps2_per_sqrt_hz: 0.0,
            gyro_bias_radps: Vector3::zeros(),
            accel_bias_mps2: Vector3::zeros(),
            gyro_bias_walk_radps_per_sqrt_s: 0.0,
            accel_bias_walk_mps2_per_sqrt_s: 0.0,
            lever_arm_m: Vector3::zeros(),
        }
    }

    /// Its sample rate, Hz.
    pub fn rate_hz(&self) -> f64 {
        1.0 / (self.steps_per_sample as f64 * crate::PHYSICS_STEP_S)
    }

    /// What the lander is told of it: PX4's default noise figures
    /// ([`landing::estimator::ImuConfig::default`]) or the IMU's own where
    /// larger, its bias walks, the initial biases' uncertainty at least
    /// their size, where it sits.
    pub fn lander_config(&self) -> landing::estimator::ImuConfig {
        let mut c = landing::estimator::ImuConfig::default();
        for (told, actual) in [
            (
                &mut c.gyro_noise_radps_per_sqrt_hz,
                self.gyro_noise_radps_per_sqrt_hz,
            ),
            (
                &mut c.accel_noise_mps2_per_sqrt_hz,
                self.accel_noise_mps2_per_sqrt_hz,
            ),
            (
                &mut c.gyro_bias_walk_radps_per_sqrt_s,
                self.gyro_bias_walk_radps_per_sqrt_s,
            ),
            (
                &mut c.accel_bias_walk_mps2_per_sqrt_s,
                self.accel_bias_walk_mps2_per_sqrt_s,
            ),
            (
                &mut c.initial_gyro_bias_sigma_radps,
                self.gyro_bias_radps.amax(),
            ),
            (
                &mut c.initial_accel_bias_sigma_mps2,
                self.accel_bias_mps2.amax(),
            ),
        ] {
            *told = told.max(actual);
        }
        c.lever_arm_m = self.lever_arm_m;
        c
    }
}

/// The IMU in flight: its biases now, the sample it is integrating and the
/// samples since the last tick. Its noise has its own random stream, so an
/// IMU leaves the rest of a flight's draws as they were.
#[derive(Debug, Clone)]
pub struct Imu {
    spec: ImuSpec,
    rng: Rng,
    gyro_bias: Vector3<f64>,
    accel_bias: Vector3<f64>,
    /// The true integrals of the sample under way.
    current: ImuSample,
    steps: usize,
    /// The finished samples since the last delivery.
    finished: ImuSample,
}

impl Imu {
    /// An IMU with its noise drawn from `seed`.
    pub fn new(spec: ImuSpec, seed: u64) -> Self {
        Self {
            rng: Rng::new(seed ^ 0x1a2b_3c4d_5e6f_7788),
            gyro_bias: spec.gyro_bias_radps,
            accel_bias: spec.accel_bias_mps2,
            current: ImuSample::default(),
            steps: 0,
            finished: ImuSample::default(),
            spec,
        }
    }

    /// Integrates one physics step of `h_s` from `before` to `after`
    /// (whatever moved the vehicle: rotors, wind or the pad).
    pub fn step(&mut self, before: &State, after: &State, h_s: f64, gravity_mps2: f64) {
        let (w0, w1) = (
            before.fixed_rows::<3>(RATE).into_owned(),
            after.fixed_rows::<3>(RATE).into_owned(),
        );
        let w = (w0 + w1) * 0.5;
        let alpha = (w1 - w0) / h_s;
        let q = quat::boxplus(
            &before.fixed_rows::<4>(QUAT).into_owned(),
            &(w * (0.5 * h_s)),
        );
        let accel = (after.fixed_rows::<3>(VEL) - before.fixed_rows::<3>(VEL)) / h_s;
        let at_centre =
            quat::rotation_matrix(&q).transpose() * (accel + Vector3::z() * gravity_mps2);
        let r = self.spec.lever_arm_m;
        let force = at_centre + alpha.cross(&r) + w.cross(&w.cross(&r));
        self.current
            .accumulate(&ImuSample::constant(&w, &force, h_s));
        self.steps += 1;
        if self.steps == self.spec.steps_per_sample {
            self.finish();
        }
    }

    /// Adds noise and bias to the sample under way and files it.
    fn finish(&mut self) {
        let s = &self.spec;
        let t = self.current.interval_s;
        let mut noisy = self.current;
        let root = t.sqrt();
        for i in 0..3 {
            noisy.delta_angle_rad[i] +=
                self.gyro_bias[i] * t + s.gyro_noise_radps_per_sqrt_hz * root * self.rng.normal();
            noisy.delta_velocity_mps[i] +=
                self.accel_bias[i] * t + s.accel_noise_mps2_per_sqrt_hz * root * self.rng.normal();
            self.gyro_bias[i] += s.gyro_bias_walk_radps_per_sqrt_s * root * self.rng.normal();
            self.accel_bias[i] += s.accel_bias_walk_mps2_per_sqrt_s * root * self.rng.normal();
        }
        // The sensor's range: 2000 deg/s, 16 g.
        let clip = |v: &mut Vector3<f64>, max: f64| v.apply(|x| *x = x.clamp(-max, max));
        clip(&mut noisy.delta_angle_rad, GYRO_RANGE_RADPS * t);
        clip(&mut noisy.delta_velocity_mps, ACCEL_RANGE_MPS2 * t);
        self.finished.accumulate(&noisy);
        self.current = ImuSample::default();
        self.steps = 0;
    }

    /// The samples finished since the last call, summed (none if none).
    pub fn deliver(&mut self) -> Option<ImuSample> {
        let out = (self.finished.interval_s > 0.0).then_some(self.finished);
        self.finished = ImuSample::default();
        out
    }

    /// Its biases now: accelerometer (m/s^2) and gyro (rad/s).
    pub fn biases(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.accel_bias, self.gyro_bias)
    }
}

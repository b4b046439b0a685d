//! An autopilot's inner loop, as a simulated vehicle flies it: a body-rate
//! PID, a mixer that saturates the way PX4's does (roll and pitch before
//! yaw, never more collective thrust to make room at the bottom), and the
//! motors' thrust curve (`THR_MDL_FAC`). What a lander that sends body
//! rates and a collective thrust (PX4 offboard, MAVROS, a Betaflight-style
//! flight controller) really drives.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};
use nalgebra::{Vector3, Vector4};

use crate::{Input, ModelError, Quadrotor};

/// Thrust of a motor commanded `command` in [0, 1], as a fraction of its
/// largest: `(1 - k) u + k u^2` (PX4's thrust model, `k` = `THR_MDL_FAC`).
pub fn thrust_curve(command: f64, model_factor: f64) -> f64 {
    let u = command.clamp(0.0, 1.0);
    (1.0 - model_factor) * u + model_factor * u * u
}

/// The command in [0, 1] that gives a thrust fraction `fraction` (the
/// inverse of [`thrust_curve`], clamped; NaN maps to 0).
pub fn thrust_curve_inverse(fraction: f64, model_factor: f64) -> f64 {
    let y = fraction.clamp(0.0, 1.0);
    if y.is_nan() || y <= 0.0 {
        return 0.0;
    }
    let k = model_factor;
    if k < 1e-9 {
        return y;
    }
    // Positive root of k u^2 + (1 - k) u - y = 0, in the cancellation-free form.
    let b = 1.0 - k;
    (2.0 * y / (b + (b * b + 4.0 * k * y).sqrt())).clamp(0.0, 1.0)
}

/// Gains of the body-rate loop, per body axis (FLU), in angular
/// acceleration so that they mean the same on any airframe: the loop
/// commands `J (Kp e + Ki int(e) - Kd dw/dt)`, `e` the rate error. Without
/// motor lag and integrator the rates follow their setpoint with time
/// constant `1 / Kp`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RateLoopConfig {
    /// Proportional gain, rad/s^2 per rad/s. Default (25, 25, 10): about
    /// PX4's defaults (`MC_ROLLRATE_P` 0.15) on an X500-class vehicle.
    pub p_gain_per_s: Vector3<f64>,
    /// Integral gain, rad/s^2 per rad. Default `0.05 Kp^2` per axis.
    pub i_gain_per_s2: Vector3<f64>,
    /// Derivative gain on the measured rate, rad/s^2 per rad/s^2 (no
    /// unit). Default (0.5, 0.5, 0).
    pub d_gain: Vector3<f64>,
    /// Integrator clamp, rad/s^2. Default 50 (roll, pitch), 10 (yaw).
    pub integrator_limit_radps2: Vector3<f64>,
    /// Cut-off of the derivative's low-pass, Hz. Default 30 (PX4's
    /// `IMU_DGYRO_CUTOFF`).
    pub derivative_cutoff_hz: f64,
    /// The thrust model the mixer inverts, PX4's `THR_MDL_FAC` in [0, 1]
    /// (the motors' own is [`crate::QuadParams::thrust_model_factor`]; the
    /// two differ on a vehicle whose parameter is not tuned). Default 0.
    pub thrust_model_factor: f64,
}

impl Default for RateLoopConfig {
    fn default() -> Self {
        let kp = Vector3::new(25.0, 25.0, 10.0);
        Self {
            p_gain_per_s: kp,
            i_gain_per_s2: kp.component_mul(&kp) * 0.05,
            d_gain: Vector3::new(0.5, 0.5, 0.0),
            integrator_limit_radps2: Vector3::new(50.0, 50.0, 10.0),
            derivative_cutoff_hz: 30.0,
            thrust_model_factor: 0.0,
        }
    }
}

impl RateLoopConfig {
    /// Roll and pitch rates following with time constant `tau_s` (yaw 2.5
    /// times slower), integral `0.05 Kp^2`, no derivative.
    pub fn with_time_constant(tau_s: f64) -> Self {
        let kp = Vector3::new(1.0, 1.0, 0.4) / tau_s;
        Self {
            p_gain_per_s: kp,
            i_gain_per_s2: kp.component_mul(&kp) * 0.05,
            d_gain: Vector3::zeros(),
            ..Self::default()
        }
    }

    /// The roll/pitch time constant `1 / Kp`, s (the slower of the two).
    pub fn time_constant_s(&self) -> f64 {
        1.0 / self.p_gain_per_s[0].min(self.p_gain_per_s[1])
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), ModelError> {
        let gains = [
            self.p_gain_per_s,
            self.i_gain_per_s2,
            self.d_gain,
            self.integrator_limit_radps2,
        ];
        if let Some(&g) = gains
            .iter()
            .flat_map(|v| v.iter())
            .find(|g| !(g.is_finite() && **g >= 0.0))
        {
            return Err(ModelError::NonPositive {
                name: "rate-loop gains and integrator limits (must be finite and >= 0)",
                value: g,
            });
        }
        if let Some(&p) = self.p_gain_per_s.iter().find(|p| **p <= 0.0) {
            return Err(ModelError::NonPositive {
                name: "p_gain_per_s",
                value: p,
            });
        }
        if !(self.derivative_cutoff_hz.is_finite() && self.derivative_cutoff_hz > 0.0) {
            return Err(ModelError::NonPositive {
                name: "derivative_cutoff_hz",
                value: self.derivative_cutoff_hz,
            });
        }
        crate::params::in_unit_interval("thrust_model_factor", self.thrust_model_factor)?;
        Ok(())
    }
}

/// What the autopilot is sent: a body-rate setpoint and a collective thrust.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RateSetpoint {
    /// Body rates, FLU, rad/s.
    pub body_rate_flu_radps: Vector3<f64>,
    /// Collective thrust as a fraction of the vehicle's largest, [0, 1]
    /// (PX4's normalised thrust).
    pub thrust: f64,
}

/// The rate loop, mixer and motor curve of an autopilot on a known
/// vehicle: [`Autopilot::rotor_thrusts_n`] turns a setpoint and the measured
/// rates into what the motors produce (before their lag).
#[derive(Debug, Clone)]
pub struct Autopilot {
    vehicle: Quadrotor,
    config: RateLoopConfig,
    integral_radps2: Vector3<f64>,
    last_rate_radps: Option<Vector3<f64>>,
    derivative_radps2: Vector3<f64>,
    /// The last mix had to cut roll, pitch or yaw: the integrator holds.
    saturated: bool,
    /// On the ground (or a pad): the integrator holds, as PX4's does while
    /// its land detector says landed or maybe landed.
    landed: bool,
}

impl Autopilot {
    /// The loop on `vehicle` (its inertia turns the gains into torques, its
    /// rotors mix them, its thrust curve is what the motors do).
    pub fn new(vehicle: Quadrotor, config: RateLoopConfig) -> Result<Self, ModelError> {
        config.validate()?;
        Ok(Self {
            vehicle,
            config,
            integral_radps2: Vector3::zeros(),
            last_rate_radps: None,
            derivative_radps2: Vector3::zeros(),
            saturated: false,
            landed: false,
        })
    }

    /// The gains.
    pub fn config(&self) -> &RateLoopConfig {
        &self.config
    }

    /// Whether the vehicle stands on the ground or a pad: while it does, the
    /// integrator holds (PX4's rate controller updates its integral only
    /// when not landed), and rates the ground keeps from following their
    /// setpoint do not wind it up into a torque that flips the vehicle as
    /// it lifts off.
    pub fn set_landed(&mut self, landed: bool) {
        self.landed = landed;
    }

    /// Clears the integrator and the derivative's memory (motors stopped).
    pub fn reset(&mut self) {
        self.integral_radps2 = Vector3::zeros();
        self.last_rate_radps = None;
        self.derivative_radps2 = Vector3::zeros();
        self.saturated = false;
    }

    /// One step of `dt_s`: the rotor thrusts the motors are commanded to
    /// for `setpoint` at measured body rate `rate_radps` (FLU), N.
    /// Non-finite input commands idle.
    pub fn rotor_thrusts_n(
        &mut self,
        setpoint: &RateSetpoint,
        rate_radps: &Vector3<f64>,
        dt_s: f64,
    ) -> Vector4<f64> {
        let finite = setpoint.thrust.is_finite()
            && setpoint.body_rate_flu_radps.iter().all(|x| x.is_finite())
            && rate_radps.iter().all(|x| x.is_finite())
            && dt_s.is_finite()
            && dt_s > 0.0;
        if !finite {
            return Vector4::zeros();
        }
        let torque = self.rate_pid(setpoint, rate_radps, dt_s);
        let collective =
            4.0 * self.vehicle.params().rotor_thrust_max_n * setpoint.thrust.clamp(0.0, 1.0);
        let mixed = self.mix(collective, &torque);
        let p = self.vehicle.params();
        let max = p.rotor_thrust_max_n;
        // The mixer's thrusts through its thrust model to motor commands,
        // and those through the motors' own curve.
        mixed.map(|t| {
            let u = thrust_curve_inverse(t / max, self.config.thrust_model_factor);
            max * thrust_curve(u, p.thrust_model_factor)
        })
    }

    /// The PID's torque, N m.
    fn rate_pid(&mut self, sp: &RateSetpoint, rate: &Vector3<f64>, dt_s: f64) -> Vector3<f64> {
        let c = &self.config;
        let error = sp.body_rate_flu_radps - rate;
        if let Some(last) = self.last_rate_radps {
            let raw = (rate - last) / dt_s;
            let blend = 1.0 - (-2.0 * core::f64::consts::PI * c.derivative_cutoff_hz * dt_s).exp();
            self.derivative_radps2 += (raw - self.derivative_radps2) * blend;
        }
        self.last_rate_radps = Some(*rate);
        if !(self.saturated || self.landed) {
            let lim = c.integrator_limit_radps2;
            self.integral_radps2 = (self.integral_radps2
                + c.i_gain_per_s2.component_mul(&error) * dt_s)
                .zip_map(&lim, |i, l| i.clamp(-l, l));
        }
        let alpha = c.p_gain_per_s.component_mul(&error) + self.integral_radps2
            - c.d_gain.component_mul(&self.derivative_radps2);
        self.vehicle.params().inertia_kgm2 * alpha
    }

    /// Rotor thrusts for a collective thrust and torque, inside the rotor
    /// limits: roll and pitch with the collective first, the collective
    /// lowered (never raised) to fit them and then roll and pitch cut; yaw
    /// last, in the room left and [`YAW_HEADROOM`] over the top, which the
    /// collective is lowered for.
    fn mix(&mut self, collective_n: f64, torque_nm: &Vector3<f64>) -> Vector4<f64> {
        let alloc = self.vehicle.allocation();
        let (lo, hi) = alloc.rotor_thrust_limits_n();
        let share = |w: Input| alloc.thrusts(&w);
        let up = share(Input::new(1.0, 0.0, 0.0, 0.0));
        let roll_pitch = share(Input::new(0.0, torque_nm[0], torque_nm[1], 0.0));
        let yaw = share(Input::new(0.0, 0.0, 0.0, torque_nm[2]));
        let mut t = share(Input::new(collective_n, 0.0, 0.0, 0.0)) + roll_pitch;
        desaturate(&mut t, &up, lo, hi, true);
        let before = t;
        desaturate(&mut t, &roll_pitch, lo, hi, false);
        let cut_roll_pitch = (t - before).norm() > 1e-12;
        t += yaw;
        let before = t;
        // Yaw may push the top rotors this far over their limit before it
        // is cut; the collective then comes down to make that room.
        desaturate(&mut t, &yaw, lo, hi + YAW_HEADROOM * (hi - lo), false);
        desaturate(&mut t, &up, lo, hi, true);
        self.saturated = cut_roll_pitch || (t - before).norm() > 1e-9 * hi;
        t.map(|x| x.clamp(lo, hi))
    }
}

/// Share of the rotors' range by which yaw may exceed the top before it is
/// cut, the collective lowered instead (PX4's mixer leaves 15 %): without
/// it a vehicle at full thrust has no yaw at all.
const YAW_HEADROOM: f64 = 0.15;

/// Moves `t` along `v` to bring it inside `[lo, hi]` as far as one
/// direction can (twice, the second half way, so that saturation at both
/// ends splits the difference); with `lower_only` only a negative gain.
fn desaturate(t: &mut Vector4<f64>, v: &Vector4<f64>, lo: f64, hi: f64, lower_only: bool) {
    let k = desaturation_gain(t, v, lo, hi);
    if lower_only && k > 0.0 {
        return;
    }
    *t += v * k;
    let k = 0.5 * desaturation_gain(t, v, lo, hi);
    if lower_only && k > 0.0 {
        return;
    }
    *t += v * k;
}

/// The gain `k` with which `t + k v` brings its worst overshoots at each
/// end back to the limits: the sum of the most negative and the most
/// positive gain any saturated entry asks for.
fn desaturation_gain(t: &Vector4<f64>, v: &Vector4<f64>, lo: f64, hi: f64) -> f64 {
    let (mut k_min, mut k_max) = (0.0f64, 0.0f64);
    for i in 0..4 {
        if v[i].abs() < 1e-12 {
            continue;
        }
        let k = if t[i] < lo {
            (lo - t[i]) / v[i]
        } else if t[i] > hi {
            (hi - t[i]) / v[i]
        } else {
            continue;
        };
        k_min = k_min.min(k);
        k_max = k_max.max(k);
    }
    k_min + k_max
}

//! The simulated vehicle drawn apart from the lander's model of it: what a
//! user's vehicle is, next to what its parameters say.

use nalgebra::Vector3;
use quad_model::QuadParams;
use quad_model::autopilot::RateLoopConfig;

use super::Rng;

/// How far a drawn vehicle may differ from its nominal parameters (each
/// drawn uniformly). Plain data; [`VehicleMismatch::none`] and
/// [`VehicleMismatch::typical`] are the two documented sets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleMismatch {
    /// Mass off by up to this fraction either way (payload, battery).
    pub mass_fraction: f64,
    /// Each principal inertia off by up to this fraction either way.
    pub inertia_fraction: f64,
    /// The motors' true thrust curve, `THR_MDL_FAC` drawn in this range,
    /// while the autopilot's mixer inverts the nominal one.
    pub thrust_model_factor: (f64, f64),
    /// The motors' true time constant, s.
    pub motor_time_constant_s: (f64, f64),
    /// Centre of mass off the geometric centre horizontally, up to this
    /// far per axis, m (a battery strapped off-centre).
    pub com_offset_m: f64,
    /// The rate loop's gains scaled by a factor in this range (a tune the
    /// lander's [`landing::config::RateLoopModel`] does not know): the
    /// proportional and derivative gains by it, the integral by its square.
    pub rate_gain_scale: (f64, f64),
}

impl VehicleMismatch {
    /// The vehicle is its parameters.
    pub fn none() -> Self {
        Self {
            mass_fraction: 0.0,
            inertia_fraction: 0.0,
            thrust_model_factor: (f64::NAN, f64::NAN),
            motor_time_constant_s: (f64::NAN, f64::NAN),
            com_offset_m: 0.0,
            rate_gain_scale: (1.0, 1.0),
        }
    }

    /// What a vehicle built to its parameters but not measured is: mass
    /// +-15 %, inertia +-30 %, motors with a thrust curve of 0 to 0.4 behind
    /// a mixer that takes them as linear (PX4's default `THR_MDL_FAC` of 0)
    /// and a time constant of 15 to 50 ms, the centre of mass up to 2 cm
    /// off, rate gains 0.7 to 1.4 times the nominal tune.
    pub fn typical() -> Self {
        Self {
            mass_fraction: 0.15,
            inertia_fraction: 0.3,
            thrust_model_factor: (0.0, 0.4),
            motor_time_constant_s: (0.015, 0.05),
            com_offset_m: 0.02,
            rate_gain_scale: (0.7, 1.4),
        }
    }

    /// Draws the true vehicle from `nominal`. A NaN range keeps the
    /// nominal value; every draw is taken either way, so that the stream
    /// after it does not depend on the ranges.
    pub fn draw(&self, nominal: &QuadParams, r: &mut Rng) -> QuadParams {
        let mut v = nominal.clone();
        let spread = |r: &mut Rng, f: f64| 1.0 + f * r.range(-1.0, 1.0);
        v.mass_kg *= spread(r, self.mass_fraction);
        for i in 0..3 {
            v.inertia_kgm2[(i, i)] *= spread(r, self.inertia_fraction);
        }
        let within = |r: &mut Rng, (lo, hi): (f64, f64), nominal: f64| {
            let x = r.range(0.0, 1.0);
            if lo.is_nan() || hi.is_nan() {
                nominal
            } else {
                lo + (hi.max(lo) - lo) * x
            }
        };
        v.thrust_model_factor = within(r, self.thrust_model_factor, v.thrust_model_factor);
        v.motor_time_constant_s = within(r, self.motor_time_constant_s, v.motor_time_constant_s);
        let offset = Vector3::new(
            self.com_offset_m * r.range(-1.0, 1.0),
            self.com_offset_m * r.range(-1.0, 1.0),
            0.0,
        );
        for rotor in &mut v.rotors {
            rotor.position_m -= offset;
        }
        v
    }

    /// The rate loop with its gains drawn apart from `nominal`.
    pub fn draw_rate_loop(&self, nominal: &RateLoopConfig, r: &mut Rng) -> RateLoopConfig {
        let (lo, hi) = self.rate_gain_scale;
        let s = lo + (hi.max(lo) - lo) * r.range(0.0, 1.0);
        RateLoopConfig {
            p_gain_per_s: nominal.p_gain_per_s * s,
            i_gain_per_s2: nominal.i_gain_per_s2 * (s * s),
            d_gain: nominal.d_gain * s,
            ..*nominal
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_stay_in_their_ranges_and_none_draws_the_nominal() {
        let nominal = QuadParams::x500();
        let m = VehicleMismatch::typical();
        let mut r = Rng::new(3);
        for _ in 0..200 {
            let v = m.draw(&nominal, &mut r);
            assert!((v.mass_kg / nominal.mass_kg - 1.0).abs() <= 0.15);
            for i in 0..3 {
                assert!((v.inertia_kgm2[(i, i)] / nominal.inertia_kgm2[(i, i)] - 1.0).abs() <= 0.3);
            }
            assert!((0.0..=0.4).contains(&v.thrust_model_factor));
            assert!((0.015..=0.05).contains(&v.motor_time_constant_s));
            // One offset moves every rotor alike.
            let d = v.rotors[0].position_m - nominal.rotors[0].position_m;
            assert!(d.x.abs() <= 0.02 && d.y.abs() <= 0.02 && d.z == 0.0);
            for k in 1..4 {
                assert_eq!(v.rotors[k].position_m - nominal.rotors[k].position_m, d);
            }
            v.validate().unwrap();
        }
        let mut r = Rng::new(3);
        assert_eq!(VehicleMismatch::none().draw(&nominal, &mut r), nominal);
        let loop_ = RateLoopConfig::default();
        assert_eq!(
            VehicleMismatch::none().draw_rate_loop(&loop_, &mut r),
            loop_
        );
    }
}

//! A ship's deck under way in a seaway: forward speed along a heading,
//! heave, pitch and roll as sums of sinusoids drawn from a wave spectrum,
//! and the pad at a lever arm from the ship's centre of motion, so that
//! pitch and roll move it up and down and sideways too.

use nalgebra::Vector3;
use quad_model::quat;

use crate::Rng;
use crate::platform::{PlatformState, ramp_arc};

/// Sinusoids per degree of freedom.
pub const DECK_WAVES: usize = 12;

/// One sinusoid `amplitude sin(frequency t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wave {
    /// Amplitude (m for heave, rad for pitch and roll).
    pub amplitude: f64,
    /// Angular frequency, rad/s.
    pub frequency_radps: f64,
    /// Phase, rad.
    pub phase_rad: f64,
}

/// One degree of freedom of the deck's motion: a sum of [`DECK_WAVES`] sinusoids.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WaveSum {
    /// The sinusoids.
    pub waves: [Wave; DECK_WAVES],
}

impl WaveSum {
    /// A sum drawn from a Bretschneider (two-parameter Pierson-Moskowitz)
    /// spectrum peaking at `peak_period_s`, scaled to the significant
    /// amplitude `significant` (twice the standard deviation: a significant
    /// wave height of `2 significant`), random phases, and frequencies
    /// jittered within equal bins from 0.6 to 2.5 times the peak's (so
    /// that the sum does not repeat).
    pub fn draw(significant: f64, peak_period_s: f64, rng: &mut Rng) -> Self {
        let wp = core::f64::consts::TAU / peak_period_s;
        let (lo, hi) = (0.6 * wp, 2.5 * wp);
        let bin = (hi - lo) / DECK_WAVES as f64;
        let mut waves = [Wave::default(); DECK_WAVES];
        for (i, w) in waves.iter_mut().enumerate() {
            let f = lo + bin * (i as f64 + rng.range(0.0, 1.0));
            let x = wp / f;
            // S(w) ~ w_p^4 / w^5 exp(-5/4 (w_p / w)^4); its scale is set below.
            let density = x.powi(4) / f * (-1.25 * x.powi(4)).exp();
            *w = Wave {
                amplitude: (2.0 * density * bin).sqrt(),
                frequency_radps: f,
                phase_rad: rng.range(0.0, core::f64::consts::TAU),
            };
        }
        // Variance sum(a^2 / 2) = (significant / 2)^2.
        let variance: f64 = waves.iter().map(|w| 0.5 * w.amplitude * w.amplitude).sum();
        let scale = if variance > 0.0 {
            0.5 * significant / variance.sqrt()
        } else {
            0.0
        };
        for w in &mut waves {
            w.amplitude *= scale;
        }
        Self { waves }
    }

    /// Its significant amplitude: twice its standard deviation.
    pub fn significant(&self) -> f64 {
        2.0 * self
            .waves
            .iter()
            .map(|w| 0.5 * w.amplitude * w.amplitude)
            .sum::<f64>()
            .sqrt()
    }

    /// Value, rate and second derivative at `t_s`.
    pub fn eval(&self, t_s: f64) -> (f64, f64, f64) {
        self.waves.iter().fold((0.0, 0.0, 0.0), |(x, dx, ddx), w| {
            let (s, c) = (w.frequency_radps * t_s + w.phase_rad).sin_cos();
            let (a, f) = (w.amplitude, w.frequency_radps);
            (x + a * s, dx + a * f * c, ddx - a * f * f * s)
        })
    }
}

/// A sea state for a small vessel: significant heave (a significant wave
/// height's worth of vertical motion), pitch and roll amplitudes, and the
/// spectrum's peak period of each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaState {
    /// Significant heave, m (twice the heave's standard deviation).
    pub significant_heave_m: f64,
    /// Peak period of the heave, s.
    pub heave_period_s: f64,
    /// Significant pitch amplitude, rad.
    pub significant_pitch_rad: f64,
    /// Peak period of the pitch, s.
    pub pitch_period_s: f64,
    /// Significant roll amplitude, rad.
    pub significant_roll_rad: f64,
    /// Peak period of the roll, s.
    pub roll_period_s: f64,
}

/// The deck of a ship under way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeckMotion {
    /// Forward speed, m/s (ramped up from rest like the ground motions).
    pub speed_mps: f64,
    /// Heading of the ship's bow from east, counter-clockwise, rad.
    pub heading_rad: f64,
    /// The pad centre from the ship's centre of motion, ship frame (x
    /// forward, y left, z up), m.
    pub pad_lever_m: Vector3<f64>,
    /// Heave of the centre of motion, m.
    pub heave: WaveSum,
    /// Pitch (about the ship's y axis; positive bow down), rad.
    pub pitch: WaveSum,
    /// Roll (about the ship's x axis; positive starboard down), rad.
    pub roll: WaveSum,
}

impl DeckMotion {
    /// A deck drawn for `sea`.
    pub fn draw(
        sea: &SeaState,
        speed_mps: f64,
        heading_rad: f64,
        pad_lever_m: Vector3<f64>,
        rng: &mut Rng,
    ) -> Self {
        Self {
            speed_mps,
            heading_rad,
            pad_lever_m,
            heave: WaveSum::draw(sea.significant_heave_m, sea.heave_period_s, rng),
            pitch: WaveSum::draw(sea.significant_pitch_rad, sea.pitch_period_s, rng),
            roll: WaveSum::draw(sea.significant_roll_rad, sea.roll_period_s, rng),
        }
    }

    /// The pad's state at `t_s`, the centre of motion's mean position at
    /// rest being `start_m`.
    pub fn state(&self, start_m: &Vector3<f64>, t_s: f64) -> PlatformState {
        let (s, v, a) = ramp_arc(self.speed_mps, t_s);
        let (z, dz, ddz) = self.heave.eval(t_s);
        let (th, dth, ddth) = self.pitch.eval(t_s);
        let (ph, dph, ddph) = self.roll.eval(t_s);
        let psi = self.heading_rad;
        let bow = Vector3::new(psi.cos(), psi.sin(), 0.0);
        let centre = start_m + bow * s + Vector3::z() * z;
        let centre_v = bow * v + Vector3::z() * dz;
        let centre_a = bow * a + Vector3::z() * ddz;
        let attitude = quat::from_euler(ph, th, psi);
        // Z-Y-X Euler angles at a constant heading: w = Rz (theta' y + Ry(theta) x phi').
        let rz = quat::rotation_matrix(&quat::from_euler(0.0, 0.0, psi));
        let roll_axis = Vector3::new(th.cos(), 0.0, -th.sin());
        let w_local = Vector3::y() * dth + roll_axis * dph;
        let dw_local =
            Vector3::y() * ddth + roll_axis * ddph + (Vector3::y() * dth).cross(&roll_axis) * dph;
        let (w, alpha) = (rz * w_local, rz * dw_local);
        let r = quat::rotation_matrix(&attitude) * self.pad_lever_m;
        PlatformState {
            position_m: centre + r,
            velocity_mps: centre_v + w.cross(&r),
            acceleration_mps2: centre_a + alpha.cross(&r) + w.cross(&w.cross(&r)),
            heading_rad: psi,
            attitude,
            angular_velocity_radps: w,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A drawn sum has the significant amplitude asked for: its standard
    /// deviation over a long record is half of it.
    #[test]
    fn a_wave_sum_has_its_significant_amplitude() {
        let sum = WaveSum::draw(0.5, 8.0, &mut Rng::new(5));
        let n = 200_000;
        let var: f64 = (0..n)
            .map(|k| sum.eval(k as f64 * 0.05).0.powi(2))
            .sum::<f64>()
            / n as f64;
        assert!((var.sqrt() - 0.25).abs() < 0.02, "sigma {}", var.sqrt());
    }
}

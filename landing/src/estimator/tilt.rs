//! The deck's tilt, predicted from its attitude and angular velocity as its
//! ship's navigation system reports them: the east and north components of
//! the deck's normal, each a level (the ship's list and trim) plus
//! oscillators ([`DeckPredictor`]), predicted ahead in closed form.
//!
//! A ship's pitch and roll are as narrow-band as its heave, so the same
//! bank of oscillators follows them; their components of the normal are
//! the tilt's sines about north and east, and they add, where Euler angles
//! would depend on the heading.

use aukf::FilterError;
use nalgebra::{Vector3, Vector4};
use quad_model::quat;

use super::{DeckPredictor, DeckPredictorConfig};
use crate::LanderError;

/// The deck's predicted tilt: its normal's two horizontal components, each
/// a [`DeckPredictor`] in radians (its "height" a component of the unit
/// normal, its "rate" that component's rate).
#[derive(Debug, Clone)]
pub struct DeckTilt {
    east: DeckPredictor,
    north: DeckPredictor,
    /// The last attitude sample, normalised: the frame its angular
    /// velocity is given in. None until the first.
    attitude: Option<Vector4<f64>>,
}

impl DeckTilt {
    /// A level deck, its motion unknown.
    pub fn new(config: &DeckPredictorConfig) -> Result<Self, LanderError> {
        let c = config.tilt_config();
        Ok(Self {
            east: DeckPredictor::new(&c, 0.0)?,
            north: DeckPredictor::new(&c, 0.0)?,
            attitude: None,
        })
    }

    /// Whether an attitude sample has arrived: before it the prediction is
    /// of a level deck and means nothing.
    pub fn seen(&self) -> bool {
        self.attitude.is_some()
    }

    /// Moves the estimate `dt_s` on (the process noise is built for
    /// [`DeckPredictorConfig::nominal_dt_s`]).
    pub fn predict(&mut self, dt_s: f64) -> Result<(), LanderError> {
        Ok(self.step(dt_s)?)
    }

    /// Moves both components `dt_s` on.
    pub(crate) fn step(&mut self, dt_s: f64) -> Result<(), FilterError> {
        self.east.step(dt_s)?;
        self.north.step(dt_s)
    }

    /// Corrects with the deck's attitude (Hamilton `[w, x, y, z]`, deck FLU
    /// to ENU) taken `age_s` ago; whether the gates took both components.
    pub fn update_attitude_at(
        &mut self,
        attitude: &Vector4<f64>,
        age_s: f64,
    ) -> Result<bool, LanderError> {
        self.correct_attitude_at(attitude, age_s)
            .map_err(|_| LanderError::BadMeasurement("platform attitude"))
    }

    /// Corrects with the deck's angular velocity (deck FLU, rad/s) taken
    /// `age_s` ago, turned to ENU by the last attitude; before any attitude
    /// it is not used (false).
    pub fn update_rates_at(
        &mut self,
        rates_radps: &Vector3<f64>,
        age_s: f64,
    ) -> Result<bool, LanderError> {
        self.correct_rates_at(rates_radps, age_s)
            .map_err(|_| LanderError::BadMeasurement("platform rates"))
    }

    pub(crate) fn correct_attitude_at(
        &mut self,
        attitude: &Vector4<f64>,
        age_s: f64,
    ) -> Result<bool, FilterError> {
        let q = quat::normalized(attitude).ok_or(FilterError::NonFinite("platform attitude"))?;
        let n = quat::rotation_matrix(&q) * Vector3::z();
        let east = self.east.correct_at(false, n.x, age_s)?;
        let north = self.north.correct_at(false, n.y, age_s)?;
        self.attitude = Some(q);
        Ok(east && north)
    }

    pub(crate) fn correct_rates_at(
        &mut self,
        rates_radps: &Vector3<f64>,
        age_s: f64,
    ) -> Result<bool, FilterError> {
        let Some(q) = self.attitude else {
            return Ok(false);
        };
        // d n / dt = R (w x z) for the normal n = R z.
        let w = rates_radps;
        let dn = quat::rotation_matrix(&q) * Vector3::new(w.y, -w.x, 0.0);
        let east = self.east.correct_at(true, dn.x, age_s)?;
        let north = self.north.correct_at(true, dn.y, age_s)?;
        Ok(east && north)
    }

    /// The tilt `ahead_s` from now, rad: the angle between the predicted
    /// normal and the vertical.
    pub fn ahead_rad(&self, ahead_s: f64) -> f64 {
        let (e, n) = (self.east.ahead(ahead_s), self.north.ahead(ahead_s));
        e.height_m.hypot(n.height_m).min(1.0).asin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::TAU;

    /// A ship's roll and pitch (rad) and their rates at `t_s`: two
    /// components each, about a 1-degree trim.
    fn motion(t_s: f64) -> ([f64; 2], [f64; 2]) {
        let (roll_a, roll_w) = (0.08, TAU / 7.0);
        let (pitch_a, pitch_w) = (0.04, TAU / 5.0);
        let (swell_a, swell_w) = (0.02, TAU / 11.0);
        let roll = roll_a * (roll_w * t_s).sin() + swell_a * (swell_w * t_s + 1.0).sin();
        let pitch = 0.017 + pitch_a * (pitch_w * t_s + 0.5).sin();
        let roll_rate = roll_a * roll_w * (roll_w * t_s).cos()
            + swell_a * swell_w * (swell_w * t_s + 1.0).cos();
        let pitch_rate = pitch_a * pitch_w * (pitch_w * t_s + 0.5).cos();
        ([roll, pitch], [roll_rate, pitch_rate])
    }

    /// The deck's attitude at `t_s`, heading north-east.
    fn attitude(t_s: f64) -> Vector4<f64> {
        let ([roll, pitch], _) = motion(t_s);
        quat::from_euler(roll, pitch, 0.8)
    }

    /// Its angular velocity, deck frame (Z-Y-X Euler rates at a constant heading).
    fn rates(t_s: f64) -> Vector3<f64> {
        let ([roll, _], [droll, dpitch]) = motion(t_s);
        let (sr, cr) = roll.sin_cos();
        Vector3::new(droll, dpitch * cr, -dpitch * sr)
    }

    /// The true tilt at `t_s`, rad.
    fn tilt(t_s: f64) -> f64 {
        let n = quat::rotation_matrix(&attitude(t_s)) * Vector3::z();
        n.z.clamp(-1.0, 1.0).acos()
    }

    /// Fed 60 s of attitude (and rates) at 50 Hz, then the RMS error of
    /// the tilt predicted `ahead_s` on, over the next 30 s.
    fn rms_error(with_rates: bool, ahead_s: f64) -> f64 {
        let c = DeckPredictorConfig::default();
        let mut t = DeckTilt::new(&c).unwrap();
        let dt = 0.02;
        let (mut sum, mut n) = (0.0, 0);
        for k in 0..4500 {
            let time = k as f64 * dt;
            t.step(dt).unwrap();
            t.correct_attitude_at(&attitude(time), 0.0).unwrap();
            if with_rates {
                t.correct_rates_at(&rates(time), 0.0).unwrap();
            }
            if time > 60.0 {
                sum += (t.ahead_rad(ahead_s) - tilt(time + ahead_s)).powi(2);
                n += 1;
            }
        }
        (sum / n as f64).sqrt()
    }

    /// The tilt of a rolling, pitching deck a second ahead: well within its
    /// spread about its mean (what predicting the mean would miss by), and
    /// closer still with the rates, which show the motion's phase at once.
    #[test]
    fn a_rolling_pitching_deck_s_tilt_is_predicted() {
        let tilts: Vec<f64> = (0..1500).map(|k| tilt(60.0 + k as f64 * 0.02)).collect();
        let mean = tilts.iter().sum::<f64>() / 1500.0;
        let spread = (tilts.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / 1500.0).sqrt();
        let (alone, with_rates) = (rms_error(false, 1.0), rms_error(true, 1.0));
        eprintln!("1 s ahead: {alone} rad, with rates {with_rates}; spread {spread}");
        assert!(alone < 0.6 * spread, "{alone} against {spread}");
        assert!(with_rates < 0.6 * alone, "{with_rates} against {alone}");
    }

    /// Rates before any attitude are not used; an attitude that is not a
    /// rotation is refused and changes nothing.
    #[test]
    fn rates_wait_for_an_attitude_and_bad_ones_are_refused() {
        let mut t = DeckTilt::new(&DeckPredictorConfig::default()).unwrap();
        assert!(
            !t.update_rates_at(&Vector3::new(0.1, 0.0, 0.0), 0.0)
                .unwrap()
        );
        assert!(!t.seen());
        assert_eq!(t.ahead_rad(1.0), 0.0);
        let e = t.update_attitude_at(&Vector4::zeros(), 0.0);
        assert_eq!(e, Err(LanderError::BadMeasurement("platform attitude")));
        assert!(!t.seen());
        let q = quat::from_euler(0.05, 0.0, 0.0);
        assert!(t.update_attitude_at(&q, 0.0).unwrap());
        assert!(t.seen() && t.ahead_rad(0.0) > 0.0);
    }
}

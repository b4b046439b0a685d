//! The vertical profile of a take-off, go-around, hold or approach: height
//! over the platform in time, braked first when it starts on a sink.

use mjt::Quintic;

/// A vehicle sinking onto the pad when it starts to climb (a go-around
/// low in the descent) first brakes to rest at a constant deceleration,
/// then climbs from rest to the tracking height on a quintic. The brake is
/// constant, not a quintic's, which starts at zero acceleration and would
/// let the reference's thrust fall back to hover while the vehicle sinks
/// on; without a brake only the feedback, weighed against the input
/// weight, would stop the sink.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Climb {
    /// When it started, s.
    start_s: f64,
    /// From the starting sink to rest, if it started sinking.
    brake: Option<Brake>,
    /// Up (or down) to the tracking height; `None` only for values no
    /// validated configuration and accepted estimate produce (the
    /// references then aim at the tracking point).
    rise: Option<Quintic>,
    /// The disturbances from before the contact of the descent it leaves,
    /// held while the vehicle may still be on the pad (see
    /// `Lander::hold_pad_free_disturbances`).
    pub(super) pad_free: Option<super::mode::PadFree>,
}

impl Climb {
    /// From `from_m` above the pad, climbing at `from_mps` (negative:
    /// sinking), at `start_s`: a brake at `brake_mps2` when sinking, then
    /// to rest at `to_m` in `duration_s`.
    pub(super) fn new(
        start_s: f64,
        [from_m, from_mps]: [f64; 2],
        to_m: f64,
        duration_s: f64,
        brake_mps2: f64,
    ) -> Self {
        let brake = (from_mps < 0.0 && brake_mps2 > 0.0).then_some(Brake {
            from_m,
            from_mps,
            brake_mps2,
        });
        let rest_m = brake.map_or(from_m, |b| b.at(b.duration_s())[0]);
        let rise_mps = if brake.is_some() {
            0.0
        } else {
            from_mps.max(0.0)
        };
        Self {
            start_s,
            brake,
            rise: Quintic::new([rest_m, rise_mps, 0.0], [to_m, 0.0, 0.0], duration_s).ok(),
            pad_free: None,
        }
    }

    /// Height over the pad (m), climb rate (m/s) and vertical acceleration
    /// (m/s^2) at `t_s`; at the end height once over.
    pub(super) fn at(&self, t_s: f64) -> Option<[f64; 3]> {
        let mut t = t_s - self.start_s;
        if let Some(b) = self.brake {
            if t < b.duration_s() {
                return Some(b.at(t));
            }
            t -= b.duration_s();
        }
        let [h, v, a, ..] = self.rise?.eval(t);
        Some([h, v, a])
    }

    /// When it started, s.
    pub(super) fn start_s(&self) -> f64 {
        self.start_s
    }

    /// How long it lasts, brake included, s (zero without a profile).
    pub(super) fn duration_s(&self) -> f64 {
        self.brake.map_or(0.0, |b| b.duration_s()) + self.rise.map_or(0.0, |r| r.duration_s())
    }
}

/// Constant deceleration from a sink to rest.
#[derive(Debug, Clone, Copy)]
struct Brake {
    from_m: f64,
    /// Negative.
    from_mps: f64,
    /// Positive.
    brake_mps2: f64,
}

impl Brake {
    fn duration_s(&self) -> f64 {
        -self.from_mps / self.brake_mps2
    }

    /// Height, rate and acceleration `t_s` into the brake.
    fn at(&self, t_s: f64) -> [f64; 3] {
        let t = t_s.clamp(0.0, self.duration_s());
        [
            self.from_m + t * (self.from_mps + 0.5 * self.brake_mps2 * t),
            self.from_mps + self.brake_mps2 * t,
            self.brake_mps2,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_sinking_start_brakes_to_rest_at_the_brake_deceleration_then_climbs() {
        // Sinking at 0.9 m/s, 0.3 m up, braking at 6 m/s^2: stops in
        // 0.15 s, 0.0675 m lower (v^2 / 2a), then climbs to 1 m.
        let c = Climb::new(10.0, [0.3, -0.9], 1.0, 1.5, 6.0);
        let t_b = 0.15;
        let [h, v, a] = c.at(10.0).unwrap();
        assert_relative_eq!(
            [h, v, a].as_slice(),
            [0.3, -0.9, 6.0].as_slice(),
            epsilon = 1e-12
        );
        let [h, v, _] = c.at(10.0 + t_b - 1e-9).unwrap();
        assert_relative_eq!(h, 0.3 - 0.0675, epsilon = 1e-9);
        assert_relative_eq!(v, 0.0, epsilon = 1e-8);
        // Then the rise, from rest.
        let [h, v, a] = c.at(10.0 + t_b).unwrap();
        assert_relative_eq!(
            [h, v, a].as_slice(),
            [0.3 - 0.0675, 0.0, 0.0].as_slice(),
            epsilon = 1e-12
        );
        // Never lower than where the brake ends; at the top at the end.
        for i in 0..=200 {
            let [h, ..] = c.at(10.0 + i as f64 * 0.01).unwrap();
            assert!(h >= 0.3 - 0.0675 - 1e-12);
        }
        assert_relative_eq!(c.duration_s(), t_b + 1.5, epsilon = 1e-12);
        assert_relative_eq!(c.at(20.0).unwrap()[0], 1.0, epsilon = 1e-12);
    }

    #[test]
    fn a_rising_or_resting_start_climbs_without_a_brake() {
        let c = Climb::new(0.0, [0.4, 0.3], 1.0, 2.0, 6.0);
        assert_relative_eq!(c.duration_s(), 2.0);
        let [h, v, _] = c.at(0.0).unwrap();
        assert_relative_eq!([h, v].as_slice(), [0.4, 0.3].as_slice(), epsilon = 1e-12);
        assert!(Climb::new(0.0, [0.4, 0.0], 1.0, 0.0, 6.0).at(1.0).is_none());
    }
}

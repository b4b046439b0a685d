//! Faults a scenario can inject beyond sensor imperfections: a discrete
//! gust, a rotor losing thrust, the platform braking or accelerating hard
//! during the descent.

use nalgebra::Vector3;

use super::{PlatformState, PlatformTrack};

/// A discrete gust: wind that rises and falls as `1 - cos` over its duration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GustEvent {
    /// Start, s.
    pub at_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Peak wind added, ENU, m/s.
    pub peak_mps: Vector3<f64>,
}

impl GustEvent {
    /// The wind it adds at `t_s`, m/s.
    pub fn wind_mps(&self, t_s: f64) -> Vector3<f64> {
        let x = (t_s - self.at_s) / self.duration_s;
        if !(0.0..=1.0).contains(&x) {
            return Vector3::zeros();
        }
        self.peak_mps * (0.5 * (1.0 - (std::f64::consts::TAU * x).cos()))
    }
}

/// One rotor losing part of its thrust from a moment on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorFault {
    /// When, s.
    pub at_s: f64,
    /// Which rotor (quad-model's order), 0 to 3.
    pub rotor: usize,
    /// Its thrust efficiency from then on, in [0, 1] (0.8: lost 20 %).
    pub efficiency: f64,
}

/// The platform changing speed along its path, starting a while after the
/// lander begins its descent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformEvent {
    /// Delay from the start of the (first) descent, s.
    pub after_descent_s: f64,
    /// Rate of speed change along the path, m/s^2: negative brakes (to a
    /// stop), positive accelerates (to at most twice the speed).
    pub accel_mps2: f64,
}

/// A track whose clock runs at a changing rate after an event: the platform
/// keeps its path but brakes or accelerates along it (`tau' = 1 + k (t -
/// t_e)` clamped to [0, 2], `k = a / v` at the event).
#[derive(Debug, Clone)]
pub(crate) struct WarpedTrack {
    track: PlatformTrack,
    /// `(t_e, k, t_clamp, rate after the clamp)` once the event started.
    warp: Option<(f64, f64, f64, f64)>,
}

impl WarpedTrack {
    pub(crate) fn new(track: PlatformTrack) -> Self {
        Self { track, warp: None }
    }

    /// Starts changing speed at `t_e` with `accel_mps2` (once; later calls are ignored).
    pub(crate) fn start(&mut self, t_e: f64, accel_mps2: f64) {
        if self.warp.is_some() {
            return;
        }
        let v = self.track.state(t_e).velocity_mps.norm();
        if v < 1e-3 || accel_mps2 == 0.0 {
            return;
        }
        let k = accel_mps2 / v;
        let target = if k < 0.0 { 0.0 } else { 2.0 };
        self.warp = Some((t_e, k, t_e + (target - 1.0) / k, target));
    }

    pub(crate) fn state(&self, t_s: f64) -> PlatformState {
        let Some((t_e, k, t_c, rate_after)) = self.warp else {
            return self.track.state(t_s);
        };
        if t_s <= t_e {
            return self.track.state(t_s);
        }
        // Warped time, its rate and its acceleration.
        let (tau, rate, accel) = if t_s <= t_c {
            let d = t_s - t_e;
            (t_e + d + 0.5 * k * d * d, 1.0 + k * d, k)
        } else {
            let d = t_c - t_e;
            (
                t_e + d + 0.5 * k * d * d + rate_after * (t_s - t_c),
                rate_after,
                0.0,
            )
        };
        let s = self.track.state(tau);
        PlatformState {
            velocity_mps: s.velocity_mps * rate,
            acceleration_mps2: s.acceleration_mps2 * (rate * rate) + s.velocity_mps * accel,
            angular_velocity_radps: s.angular_velocity_radps * rate,
            ..s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlatformMotion;

    /// Braking at 2 m/s^2 on a 1 m/s line stops the platform in 0.5 s,
    /// 0.25 m further on, with velocity the derivative of position.
    #[test]
    fn braking_stops_the_platform() {
        let line = PlatformMotion::Line {
            speed_mps: 1.0,
            heading_rad: 0.0,
        };
        let mut w = WarpedTrack::new(PlatformTrack::new(line, Vector3::zeros(), 20.0));
        w.start(5.0, -2.0);
        let before = w.state(5.0);
        let after = w.state(6.0);
        assert!((after.position_m.x - before.position_m.x - 0.25).abs() < 1e-9);
        assert!(after.velocity_mps.norm() < 1e-12);
        let h = 1e-5;
        let v_fd = (w.state(5.2 + h).position_m - w.state(5.2 - h).position_m) / (2.0 * h);
        assert!((v_fd - w.state(5.2).velocity_mps).norm() < 1e-6);
        assert!((w.state(5.2).acceleration_mps2.x + 2.0).abs() < 1e-9);
    }
}

//! The library of platform motions.

use nalgebra::{Vector3, Vector4};
use quad_model::quat;

use crate::deck::DeckMotion;

/// The platform's true state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformState {
    /// Pad centre (its surface), ENU, m.
    pub position_m: Vector3<f64>,
    /// Velocity, ENU, m/s.
    pub velocity_mps: Vector3<f64>,
    /// Acceleration, ENU, m/s^2.
    pub acceleration_mps2: Vector3<f64>,
    /// Heading of the pad's x axis from east, counter-clockwise, rad.
    pub heading_rad: f64,
    /// Attitude of the pad (its x axis forward, z its normal) to ENU,
    /// Hamilton `[w, x, y, z]`: the heading alone for a ground platform.
    pub attitude: Vector4<f64>,
    /// Angular velocity of the pad, ENU, rad/s.
    pub angular_velocity_radps: Vector3<f64>,
}

impl Default for PlatformState {
    fn default() -> Self {
        Self::level(
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            0.0,
            0.0,
        )
    }
}

impl PlatformState {
    /// A level platform at `position_m` with this velocity, acceleration,
    /// heading and heading rate.
    pub fn level(
        position_m: Vector3<f64>,
        velocity_mps: Vector3<f64>,
        acceleration_mps2: Vector3<f64>,
        heading_rad: f64,
        heading_rate_radps: f64,
    ) -> Self {
        Self {
            position_m,
            velocity_mps,
            acceleration_mps2,
            heading_rad,
            attitude: quat::from_euler(0.0, 0.0, heading_rad),
            angular_velocity_radps: Vector3::z() * heading_rate_radps,
        }
    }

    /// The pad's normal (its z axis), ENU.
    pub fn normal(&self) -> Vector3<f64> {
        quat::body_z(&self.attitude)
    }

    /// The velocity of the pad's surface at `point_m` (ENU), m/s: the
    /// centre's plus the rotation's.
    pub fn velocity_at(&self, point_m: &Vector3<f64>) -> Vector3<f64> {
        self.velocity_mps
            + self
                .angular_velocity_radps
                .cross(&(point_m - self.position_m))
    }
}

/// How the platform moves, from its start position. Speeds ramp up
/// smoothly over [`RAMP_S`] from rest, as a vehicle's would.
#[derive(Debug, Clone, Copy, PartialEq)]
// The deck's wave sums make it large; a scenario is Copy plain data and
// copied a few times per trial, never per step.
#[allow(clippy::large_enum_variant)]
pub enum PlatformMotion {
    /// Parked.
    Stationary,
    /// A straight line at `speed_mps` along `heading_rad` (from east, CCW).
    Line {
        /// Cruise speed, m/s.
        speed_mps: f64,
        /// Direction, rad.
        heading_rad: f64,
    },
    /// A circle of `radius_m`, counter-clockwise, at `speed_mps`.
    Circle {
        /// Radius, m.
        radius_m: f64,
        /// Speed along the circle, m/s.
        speed_mps: f64,
    },
    /// A figure eight (lemniscate of Gerono) `size_m` across, one lap every `period_s`.
    FigureEight {
        /// Width of the eight, m.
        size_m: f64,
        /// Lap time, s.
        period_s: f64,
    },
    /// The paper's TurtleBot-like motion: straight runs at `speed_mps`
    /// joined by smooth turns of alternating sign, piecewise smooth.
    Turtle {
        /// Cruise speed, m/s (the paper's robot: up to 0.26).
        speed_mps: f64,
        /// Length of each straight run, s.
        straight_s: f64,
        /// Duration of each turn, s.
        turn_s: f64,
        /// Heading change of each turn, rad.
        turn_rad: f64,
    },
    /// A ship's deck under way in a seaway ([`DeckMotion`]): the pad heaves,
    /// pitches and rolls.
    Deck(DeckMotion),
}

/// Time over which a motion's speed ramps from rest to cruise, s.
pub const RAMP_S: f64 = 2.0;

impl PlatformMotion {
    /// The paper-like TurtleBot motion at `speed_mps`: 3 s straight, 2 s
    /// turns of 45 degrees.
    pub fn turtle(speed_mps: f64) -> Self {
        PlatformMotion::Turtle {
            speed_mps,
            straight_s: 3.0,
            turn_s: 2.0,
            turn_rad: 45f64.to_radians(),
        }
    }

    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            PlatformMotion::Stationary => "stationary",
            PlatformMotion::Line { .. } => "line",
            PlatformMotion::Circle { .. } => "circle",
            PlatformMotion::FigureEight { .. } => "figure-eight",
            PlatformMotion::Turtle { .. } => "turtle",
            PlatformMotion::Deck(_) => "deck",
        }
    }

    /// The state at `t_s` (>= 0) of a platform that started at `start_m` at rest.
    pub fn state(&self, start_m: &Vector3<f64>, t_s: f64) -> PlatformState {
        let t = t_s.max(0.0);
        // Arc length s(t), speed and its rate along the path, through the ramp.
        let along = |cruise: f64| ramp_arc(cruise, t);
        let (offset, vel, acc, heading) = match *self {
            PlatformMotion::Stationary => {
                (Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), 0.0)
            }
            PlatformMotion::Deck(deck) => return deck.state(start_m, t),
            PlatformMotion::Line {
                speed_mps,
                heading_rad,
            } => {
                let (s, v, a) = along(speed_mps);
                let d = Vector3::new(heading_rad.cos(), heading_rad.sin(), 0.0);
                (d * s, d * v, d * a, heading_rad)
            }
            PlatformMotion::Circle {
                radius_m,
                speed_mps,
            } => {
                let (s, v, a) = along(speed_mps);
                let th = s / radius_m;
                let (sn, cs) = th.sin_cos();
                // Starts heading east, centre to the north.
                let offset = Vector3::new(radius_m * sn, radius_m * (1.0 - cs), 0.0);
                let tangent = Vector3::new(cs, sn, 0.0);
                let normal = Vector3::new(-sn, cs, 0.0);
                (
                    offset,
                    tangent * v,
                    tangent * a + normal * (v * v / radius_m),
                    th,
                )
            }
            PlatformMotion::FigureEight { size_m, period_s } => {
                // Phase through the ramp: w * (arc of a unit-speed ramp).
                let w = core::f64::consts::TAU / period_s;
                let (ph, dph, ddph) = ramp_arc(w, t);
                let a = 0.5 * size_m;
                let (s, c) = ph.sin_cos();
                let (s2, c2) = (2.0 * ph).sin_cos();
                let p = Vector3::new(a * s, 0.5 * a * s2, 0.0);
                let dp = Vector3::new(a * c, a * c2, 0.0);
                let ddp = Vector3::new(-a * s, -2.0 * a * s2, 0.0);
                let v = dp * dph;
                (p, v, ddp * dph * dph + dp * ddph, v.y.atan2(v.x))
            }
            PlatformMotion::Turtle {
                speed_mps,
                straight_s,
                turn_s,
                turn_rad,
            } => return turtle((*start_m, 0.0), t, speed_mps, straight_s, turn_s, turn_rad),
        };
        // The heading turns with the velocity: (v x a)_z / |v|^2.
        let speed2 = vel.xy().norm_squared();
        let heading_rate = if speed2 > 1e-12 {
            (vel.x * acc.y - vel.y * acc.x) / speed2
        } else {
            0.0
        };
        PlatformState::level(start_m + offset, vel, acc, heading, heading_rate)
    }
}

/// A motion with its start, evaluated fast: the turtle motion's position
/// integral is tabulated at construction up to a time span.
#[derive(Debug, Clone)]
pub struct PlatformTrack {
    motion: PlatformMotion,
    start_m: Vector3<f64>,
    knots_m: Vec<Vector3<f64>>,
}

impl PlatformTrack {
    /// Tabulates `motion` from `start_m` over `[0, span_s]`, at most a day
    /// (beyond it, evaluation is slower but exact).
    pub fn new(motion: PlatformMotion, start_m: Vector3<f64>, span_s: f64) -> Self {
        let mut knots_m = Vec::new();
        if let PlatformMotion::Turtle { .. } = motion {
            let span = if span_s.is_finite() {
                span_s.clamp(0.0, super::MAX_FLIGHT_S)
            } else {
                0.0
            };
            let n = (span / PANEL_S).ceil() as usize + 1;
            let mut p = start_m;
            knots_m.push(p);
            for k in 1..n {
                p = motion
                    .state_from(p, (k - 1) as f64 * PANEL_S, k as f64 * PANEL_S)
                    .position_m;
                knots_m.push(p);
            }
        }
        Self {
            motion,
            start_m,
            knots_m,
        }
    }

    /// The motion.
    pub fn motion(&self) -> &PlatformMotion {
        &self.motion
    }

    /// The state at `t_s`.
    pub fn state(&self, t_s: f64) -> PlatformState {
        let t = t_s.max(0.0);
        let k = ((t / PANEL_S).floor() as usize).min(self.knots_m.len().saturating_sub(1));
        match self.knots_m.get(k) {
            Some(p) => self.motion.state_from(*p, k as f64 * PANEL_S, t),
            None => self.motion.state(&self.start_m, t),
        }
    }
}

impl PlatformMotion {
    /// The turtle state at `t`, integrating from a known position at `from_s`
    /// (other motions are closed-form and ignore it).
    fn state_from(&self, from_m: Vector3<f64>, from_s: f64, t: f64) -> PlatformState {
        match *self {
            PlatformMotion::Turtle {
                speed_mps,
                straight_s,
                turn_s,
                turn_rad,
            } => turtle((from_m, from_s), t, speed_mps, straight_s, turn_s, turn_rad),
            _ => self.state(&from_m, t),
        }
    }
}

/// Arc length, speed and acceleration of a smooth ramp to `cruise`:
/// speed `cruise * r(t / RAMP_S)` with the smoothstep `r(x) = 3x^2 - 2x^3`.
pub(crate) fn ramp_arc(cruise: f64, t: f64) -> (f64, f64, f64) {
    if t >= RAMP_S {
        let s_ramp = 0.5 * cruise * RAMP_S; // integral of the smoothstep is 1/2
        return (s_ramp + cruise * (t - RAMP_S), cruise, 0.0);
    }
    let x = t / RAMP_S;
    let s = cruise * RAMP_S * (x.powi(3) - 0.5 * x.powi(4));
    let v = cruise * (3.0 * x * x - 2.0 * x.powi(3));
    let a = cruise * (6.0 * x - 6.0 * x * x) / RAMP_S;
    (s, v, a)
}

/// Heading of the turtle motion: straight runs and smoothstep turns of
/// alternating sign, and its rate.
fn turtle_heading(t: f64, straight_s: f64, turn_s: f64, turn_rad: f64) -> (f64, f64) {
    let cycle = straight_s + turn_s;
    let k = (t / cycle).floor();
    let within = t - k * cycle;
    // Turns alternate left and right: after an even number of turns the
    // heading is back at 0, after an odd number it is +turn_rad.
    let kk = k as i64;
    let base = if kk % 2 == 0 { 0.0 } else { turn_rad };
    let sign = if kk % 2 == 0 { 1.0 } else { -1.0 };
    if within <= straight_s {
        return (base, 0.0);
    }
    let x = (within - straight_s) / turn_s;
    let r = 3.0 * x * x - 2.0 * x.powi(3);
    let dr = (6.0 * x - 6.0 * x * x) / turn_s;
    (base + sign * turn_rad * r, sign * turn_rad * dr)
}

/// Quadrature panel of the turtle motion, s.
const PANEL_S: f64 = 0.25;

/// The turtle motion, integrated by Gauss-Legendre quadrature piece by piece
/// (position is the integral of speed times heading direction).
fn turtle(
    (from_m, from_s): (Vector3<f64>, f64),
    t: f64,
    cruise: f64,
    straight_s: f64,
    turn_s: f64,
    turn_rad: f64,
) -> PlatformState {
    let heading = |tau: f64| turtle_heading(tau, straight_s, turn_s, turn_rad);
    let velocity = |tau: f64| {
        let (_, v, _) = ramp_arc(cruise, tau);
        let (h, _) = heading(tau);
        Vector3::new(h.cos(), h.sin(), 0.0) * v
    };
    // 5-point Gauss-Legendre on 0.25 s panels: exact to ~1e-12 m for these
    // smooth pieces, and cheap enough to call per simulator step.
    const NODES: [f64; 5] = [
        -0.906_179_845_938_664,
        -0.538_469_310_105_683,
        0.0,
        0.538_469_310_105_683,
        0.906_179_845_938_664,
    ];
    const WEIGHTS: [f64; 5] = [
        0.236_926_885_056_189,
        0.478_628_670_499_366,
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
    ];
    let mut p = from_m;
    let mut a0 = from_s;
    while a0 < t {
        let b0 = (a0 + PANEL_S).min(t);
        let (mid, half) = (0.5 * (a0 + b0), 0.5 * (b0 - a0));
        for (x, w) in NODES.iter().zip(WEIGHTS.iter()) {
            p += velocity(mid + half * x) * (w * half);
        }
        a0 = b0;
    }
    let (_, v, dv) = ramp_arc(cruise, t);
    let (h, dh) = heading(t);
    let dir = Vector3::new(h.cos(), h.sin(), 0.0);
    let normal = Vector3::new(-h.sin(), h.cos(), 0.0);
    PlatformState::level(p, dir * v, dir * dv + normal * (v * dh), h, dh)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ship under way at 3 m/s in a moderate sea, the pad off its
    /// centre of motion on every axis.
    fn a_deck() -> DeckMotion {
        let sea = crate::SeaState {
            significant_heave_m: 0.4,
            heave_period_s: 7.0,
            significant_pitch_rad: 4f64.to_radians(),
            pitch_period_s: 6.0,
            significant_roll_rad: 6f64.to_radians(),
            roll_period_s: 8.0,
        };
        let lever = Vector3::new(-4.0, 0.5, 1.0);
        DeckMotion::draw(&sea, 3.0, 0.7, lever, &mut crate::Rng::new(3))
    }

    /// Velocity and acceleration are the derivatives of position, the
    /// angular velocity that of the attitude (central differences).
    #[test]
    fn derivatives_are_consistent() {
        let start = Vector3::new(4.0, 6.0, 0.1);
        for motion in [
            PlatformMotion::Line {
                speed_mps: 1.5,
                heading_rad: 0.3,
            },
            PlatformMotion::Circle {
                radius_m: 2.0,
                speed_mps: 1.0,
            },
            PlatformMotion::FigureEight {
                size_m: 4.0,
                period_s: 20.0,
            },
            PlatformMotion::turtle(0.26),
            PlatformMotion::Deck(a_deck()),
        ] {
            for t in [0.7, 1.9, 3.3, 4.1, 7.7, 12.2] {
                let h = 1e-4;
                let (a, b, c) = (
                    motion.state(&start, t - h),
                    motion.state(&start, t),
                    motion.state(&start, t + h),
                );
                let v_fd = (c.position_m - a.position_m) / (2.0 * h);
                let a_fd = (c.velocity_mps - a.velocity_mps) / (2.0 * h);
                assert!(
                    (v_fd - b.velocity_mps).norm() < 1e-6,
                    "{} v at {t}",
                    motion.name()
                );
                assert!(
                    (a_fd - b.acceleration_mps2).norm() < 1e-5,
                    "{} a at {t}",
                    motion.name()
                );
                // The attitude turns at the angular velocity.
                let body = quat::boxminus(&c.attitude, &a.attitude) / (2.0 * h);
                let w = quat::rotation_matrix(&b.attitude) * body;
                assert!(
                    (w - b.angular_velocity_radps).norm() < 1e-6,
                    "{} rate at {t}",
                    motion.name()
                );
                // The tabulated track agrees with direct evaluation.
                let track = PlatformTrack::new(motion, start, 10.0);
                assert!((track.state(t).position_m - b.position_m).norm() < 1e-9);
            }
        }
    }
}

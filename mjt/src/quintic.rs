//! The quintic minimum-jerk solution, per axis and in three dimensions.

use nalgebra::Vector3;
#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};

use crate::MjtError;
use crate::poly::Poly;

/// Position, velocity and acceleration at one end of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BoundaryState {
    /// Position, m.
    pub position_m: Vector3<f64>,
    /// Velocity, m/s.
    pub velocity_mps: Vector3<f64>,
    /// Acceleration, m/s^2.
    pub acceleration_mps2: Vector3<f64>,
}

impl BoundaryState {
    /// A state with zero acceleration.
    pub fn new(position_m: Vector3<f64>, velocity_mps: Vector3<f64>) -> Self {
        Self {
            position_m,
            velocity_mps,
            acceleration_mps2: Vector3::zeros(),
        }
    }

    fn check(&self, what: &'static str) -> Result<(), MjtError> {
        // x * 0 is 0 for finite x and NaN for NaN or an infinity, so the sum
        // of these is 0 exactly when all nine values are finite (never
        // overflowing): branch-free, where an iterator chain here was not
        // inlined and cost a third of planning.
        let zero = (self.position_m * 0.0).sum()
            + (self.velocity_mps * 0.0).sum()
            + (self.acceleration_mps2 * 0.0).sum();
        if zero == 0.0 {
            Ok(())
        } else {
            Err(MjtError::NonFinite(what))
        }
    }
}

/// One axis: `p(t) = c0 + c1 t + ... + c5 t^5` on `[0, T]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quintic {
    c: [f64; 6],
    duration_s: f64,
}

impl Quintic {
    /// The minimum-jerk polynomial joining `(p0, v0, a0)` to `(pt, vt, at)` in `T`.
    ///
    /// The Euler-Lagrange equation of `min ∫ jerk^2` is `p^(6) = 0`, so the
    /// optimum is the quintic meeting the six boundary conditions (closed
    /// form below, from solving the 3 x 3 system for c3..c5).
    pub fn new(start: [f64; 3], end: [f64; 3], duration_s: f64) -> Result<Self, MjtError> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(MjtError::InvalidDuration(duration_s));
        }
        if start.iter().chain(end.iter()).any(|x| !x.is_finite()) {
            return Err(MjtError::NonFinite("boundary values"));
        }
        Ok(Self::solve(start, end, duration_s))
    }

    fn solve([p0, v0, a0]: [f64; 3], [pt, vt, at]: [f64; 3], t: f64) -> Self {
        let (t2, t3) = (t * t, t * t * t);
        let dp = pt - p0;
        let c3 = (20.0 * dp - (8.0 * vt + 12.0 * v0) * t - (3.0 * a0 - at) * t2) / (2.0 * t3);
        let c4 = (-30.0 * dp + (14.0 * vt + 16.0 * v0) * t + (3.0 * a0 - 2.0 * at) * t2)
            / (2.0 * t3 * t);
        let c5 = (12.0 * dp - 6.0 * (vt + v0) * t + (at - a0) * t2) / (2.0 * t3 * t2);
        Self {
            c: [p0, v0, 0.5 * a0, c3, c4, c5],
            duration_s: t,
        }
    }

    /// Duration T, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Coefficients `c0..c5`, lowest order first (t in seconds from the start).
    pub fn coefficients(&self) -> &[f64; 6] {
        &self.c
    }

    /// The position polynomial.
    pub fn poly(&self) -> Poly {
        Poly::new(&self.c)
    }

    /// `[p, v, a, jerk, snap]` at `t`, with `t` clamped to `[0, T]`.
    pub fn eval(&self, t: f64) -> [f64; 5] {
        let t = t.clamp(0.0, self.duration_s);
        let c = &self.c;
        let p = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
        let v = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
        let a = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        let j = 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5]);
        let s = 24.0 * c[4] + t * 120.0 * c[5];
        [p, v, a, j, s]
    }

    /// Acceleration and jerk at `t` (clamped to `[0, T]`): what the
    /// feasibility tests sample, without the other three derivatives.
    pub(crate) fn acceleration_jerk(&self, t: f64) -> (f64, f64) {
        let t = t.clamp(0.0, self.duration_s);
        let c = &self.c;
        let a = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        let j = 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5]);
        (a, j)
    }

    /// Exact `(min, max)` of the acceleration over `[0, T]`: at the ends or
    /// where the (quadratic) jerk vanishes.
    pub fn acceleration_range(&self) -> (f64, f64) {
        let c = &self.c;
        let (a, b, q) = (60.0 * c[5], 24.0 * c[4], 6.0 * c[3]);
        let accel = |t: f64| 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        let mut lo = accel(0.0).min(accel(self.duration_s));
        let mut hi = accel(0.0).max(accel(self.duration_s));
        let mut visit = |t: f64| {
            if t > 0.0 && t < self.duration_s {
                let v = accel(t);
                lo = lo.min(v);
                hi = hi.max(v);
            }
        };
        if a != 0.0 {
            let disc = b * b - 4.0 * a * q;
            if disc >= 0.0 {
                let r = -0.5 * (b + b.signum() * disc.sqrt());
                visit(r / a);
                if r != 0.0 {
                    visit(q / r);
                }
            }
        } else if b != 0.0 {
            visit(-q / b);
        }
        (lo, hi)
    }

    /// Exact `(min, max)` of the jerk over `[0, T]`: at the ends or where the
    /// (linear) snap vanishes.
    pub fn jerk_range(&self) -> (f64, f64) {
        let c = &self.c;
        let jerk = |t: f64| 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5]);
        let (j0, j1) = (jerk(0.0), jerk(self.duration_s));
        let (mut lo, mut hi) = (j0.min(j1), j0.max(j1));
        if c[5] != 0.0 {
            let t = -24.0 * c[4] / (120.0 * c[5]);
            if t > 0.0 && t < self.duration_s {
                lo = lo.min(jerk(t));
                hi = hi.max(jerk(t));
            }
        }
        (lo, hi)
    }

    /// `∫_0^T jerk(t)^2 dt`, in closed form.
    pub fn jerk_squared_integral(&self) -> f64 {
        // jerk = j0 + j1 t + j2 t^2.
        let (j0, j1, j2) = (6.0 * self.c[3], 24.0 * self.c[4], 60.0 * self.c[5]);
        let t = self.duration_s;
        let (t2, t3) = (t * t, t * t * t);
        j0 * j0 * t
            + j0 * j1 * t2
            + (j1 * j1 + 2.0 * j0 * j2) * t3 / 3.0
            + j1 * j2 * t2 * t2 / 2.0
            + j2 * j2 * t3 * t2 / 5.0
    }
}

/// Position and its derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Position, m.
    pub position_m: Vector3<f64>,
    /// Velocity, m/s.
    pub velocity_mps: Vector3<f64>,
    /// Acceleration, m/s^2.
    pub acceleration_mps2: Vector3<f64>,
    /// Jerk, m/s^3.
    pub jerk_mps3: Vector3<f64>,
    /// Snap, m/s^4.
    pub snap_mps4: Vector3<f64>,
}

/// A three-axis minimum-jerk trajectory of duration T (time from its start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trajectory {
    axes: [Quintic; 3],
}

impl Trajectory {
    /// The minimum-jerk trajectory from `start` to `end` in `duration_s`.
    pub fn new(
        start: &BoundaryState,
        end: &BoundaryState,
        duration_s: f64,
    ) -> Result<Self, MjtError> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(MjtError::InvalidDuration(duration_s));
        }
        start.check("start state")?;
        end.check("end state")?;
        let axis = |i: usize| {
            Quintic::solve(
                [
                    start.position_m[i],
                    start.velocity_mps[i],
                    start.acceleration_mps2[i],
                ],
                [
                    end.position_m[i],
                    end.velocity_mps[i],
                    end.acceleration_mps2[i],
                ],
                duration_s,
            )
        };
        Ok(Self {
            axes: [axis(0), axis(1), axis(2)],
        })
    }

    /// Duration T, s.
    pub fn duration_s(&self) -> f64 {
        self.axes[0].duration_s
    }

    /// The per-axis quintics.
    pub fn axes(&self) -> &[Quintic; 3] {
        &self.axes
    }

    /// The trajectory at `t` seconds from its start, clamped to `[0, T]`.
    pub fn sample(&self, t: f64) -> Sample {
        let mut s = Sample::default();
        for (i, axis) in self.axes.iter().enumerate() {
            let [p, v, a, j, sn] = axis.eval(t);
            s.position_m[i] = p;
            s.velocity_mps[i] = v;
            s.acceleration_mps2[i] = a;
            s.jerk_mps3[i] = j;
            s.snap_mps4[i] = sn;
        }
        s
    }

    /// The paper's cost `1/2 ∫_0^T ||jerk||^2 dt` (unit weights).
    pub fn jerk_cost(&self) -> f64 {
        0.5 * self
            .axes
            .iter()
            .map(Quintic::jerk_squared_integral)
            .sum::<f64>()
    }

    /// The weighted cost `1/2 ∫_0^T ||jerk||_W^2 dt` with diagonal weights `W`.
    pub fn weighted_jerk_cost(&self, weights: &Vector3<f64>) -> f64 {
        0.5 * self
            .axes
            .iter()
            .zip(weights.iter())
            .map(|(a, w)| w * a.jerk_squared_integral())
            .sum::<f64>()
    }

    /// Per-axis position polynomials.
    pub(crate) fn position_polys(&self) -> [Poly; 3] {
        [
            self.axes[0].poly(),
            self.axes[1].poly(),
            self.axes[2].poly(),
        ]
    }
}

//! Clearance above a moving deck.

use crate::poly::Poly;
use crate::{MjtError, Trajectory};
#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};

/// Relative tolerance for "the trajectory ends on the deck": a touchdown
/// residual this small next to the start clearance is rounding, not a miss.
const TOUCHDOWN_TOL: f64 = 1e-9;

/// The deck's predicted height over the trajectory's time (s from its
/// start), as a polynomial of degree up to 3, and the height of the
/// vehicle's reference point above its skids.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeckProfile {
    height: Poly,
    gear_height_m: f64,
}

/// Whether the vehicle stays above the deck until touchdown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Whether the skids stay strictly above the deck on `[0, T)`.
    pub positive: bool,
    /// How far below the deck the skids get, m (0 when positive, or when
    /// they only touch it early).
    pub penetration_m: f64,
    /// Where the worst point is, s from the trajectory's start (T when positive).
    pub time_s: f64,
}

impl DeckProfile {
    /// Deck height `z0 + v t + a t^2 / 2 + j t^3 / 6` (m, m/s, m/s^2, m/s^3),
    /// and the vehicle's reference-point height above its skids (m).
    pub fn new(
        z0_m: f64,
        vz_mps: f64,
        az_mps2: f64,
        jz_mps3: f64,
        gear_height_m: f64,
    ) -> Result<Self, MjtError> {
        if ![z0_m, vz_mps, az_mps2, jz_mps3, gear_height_m]
            .iter()
            .all(|x| x.is_finite())
        {
            return Err(MjtError::NonFinite("deck profile"));
        }
        Ok(Self {
            height: Poly::new(&[z0_m, vz_mps, 0.5 * az_mps2, jz_mps3 / 6.0]),
            gear_height_m,
        })
    }

    /// Deck height at `t` s from the trajectory's start, m.
    pub fn height_m(&self, t: f64) -> f64 {
        self.height.eval(t)
    }

    /// Exact clearance test of a trajectory ending on (or above) the deck.
    ///
    /// A soft landing matches the deck's position, velocity and acceleration
    /// at T, so the clearance `c(t)` has a root of multiplicity up to three
    /// at T. The roots at T are divided out, `c = (t - T)^k r(t)`, and the
    /// sign of `(-1)^k r` is then decided on all of `[0, T]`: Bernstein bounds
    /// first, exact extrema where they are inconclusive.
    pub fn clearance(&self, traj: &Trajectory) -> Clearance {
        let t_end = traj.duration_s();
        // c(t) = p_z(t) - deck(t) - gear, degree 5, on a plain array: this is
        // the fast path of every landing check.
        let mut c = *traj.axes()[2].coefficients();
        for (ci, hi) in c.iter_mut().zip(self.height.coeffs()) {
            *ci -= hi;
        }
        c[0] -= self.gear_height_m;
        let tol = TOUCHDOWN_TOL * (1.0 + c[0].abs());
        let mut r = c;
        let mut len = 6;
        let mut sign = 1.0;
        for _ in 0..3 {
            let rem = deflate(&mut r[..len], t_end);
            if rem.abs() > tol || len == 1 {
                // No root here: rebuild the last quotient that did divide exactly.
                r = c_deflated(&c, 6 - len, t_end);
                break;
            }
            len -= 1;
            sign = -sign;
        }
        let r = Poly::new(&r[..len]).scale(sign);
        if r.bernstein_bounds(t_end).0 > 0.0 {
            return Clearance {
                positive: true,
                penetration_m: 0.0,
                time_s: t_end,
            };
        }
        let ((r_min, t_min), _) = r.extrema(0.0, t_end);
        if r_min > 0.0 {
            return Clearance {
                positive: true,
                penetration_m: 0.0,
                time_s: t_end,
            };
        }
        // Below (or on) the deck somewhere before T: report the deepest point.
        let ((c_min, t_c), _) = Poly::new(&c).extrema(0.0, t_end);
        let (penetration_m, time_s) = if c_min < 0.0 {
            (-c_min, t_c)
        } else {
            (0.0, t_min)
        };
        Clearance {
            positive: false,
            penetration_m,
            time_s,
        }
    }
}

/// `c` with `k` roots at `root` divided out.
fn c_deflated(c: &[f64; 6], k: usize, root: f64) -> [f64; 6] {
    let mut r = *c;
    for i in 0..k {
        deflate(&mut r[..6 - i], root);
    }
    r
}

/// Synthetic division by `(t - root)` in place: `p[..n-1]` becomes the
/// quotient (`p[n-1]` is cleared); returns the remainder `p(root)`.
fn deflate(p: &mut [f64], root: f64) -> f64 {
    let n = p.len() - 1;
    let mut acc = p[n];
    p[n] = 0.0;
    for i in (0..n).rev() {
        let ci = p[i];
        p[i] = acc;
        acc = ci + root * acc;
    }
    acc
}

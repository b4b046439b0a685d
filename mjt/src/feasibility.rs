//! Feasibility of a trajectory against vehicle limits, decided exactly.
//!
//! All the quantities involved are polynomials in time or ratios of them:
//! with `a_g = a - g` (g = (0, 0, -g)), required collective thrust is
//! `m ||a_g||`, tilt is the angle of `a_g` from vertical, and the roll/pitch
//! rate is `|d/dt (a_g / ||a_g||)|`, whose square is the ratio of
//! polynomials `(||j||^2 ||a_g||^2 - (a_g . j)^2) / ||a_g||^4` (Mueller, Hehn
//! and D'Andrea, T-RO 2015, bound it by `||j|| / ||a_g||`; that bound is
//! reported too, but the verdict uses the exact rate). Each test first tries
//! bounds from the per-axis ranges of acceleration and jerk (closed form,
//! cheap, conservative) and falls back to exact extrema from polynomial
//! roots only where those are inconclusive.

use nalgebra::Vector3;
#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::{ComplexField, RealField};

use crate::poly::{MAX_DEGREE, Poly, SplitStack};
use crate::{DeckProfile, MjtError, Trajectory};

/// The paper's controller constants for its torque bound
/// `||tau|| <= ||J|| (w_bar^2 + k0 + k1 alpha_a + k2 alpha_j)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TorqueModel {
    /// Spectral norm of the inertia, kg m^2.
    pub inertia_norm_kgm2: f64,
    /// kappa_0, rad/s^2.
    pub kappa0: f64,
    /// kappa_1, rad/s^2 per m/s^2 of acceleration bound.
    pub kappa1: f64,
    /// kappa_2, rad/s^2 per m/s^3 of jerk bound.
    pub kappa2: f64,
}

/// Vehicle limits a trajectory is checked against. Plain data; validated by
/// [`VehicleLimits::validate`] (every check calls it).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct VehicleLimits {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Magnitude of gravity, m/s^2.
    pub gravity_mps2: f64,
    /// Smallest collective thrust, N.
    pub thrust_min_n: f64,
    /// Largest collective thrust, N.
    pub thrust_max_n: f64,
    /// Largest tilt of the thrust axis from vertical, rad, in (0, pi/2).
    pub tilt_max_rad: f64,
    /// Largest roll/pitch rate `sqrt(w_x^2 + w_y^2)`, rad/s (yaw rate is free).
    pub body_rate_max_radps: f64,
    /// Torque box half-widths, N m (only checked with a [`TorqueModel`]).
    pub torque_max_nm: Vector3<f64>,
    /// The paper's torque bound; `None` skips the torque test.
    pub torque_model: Option<TorqueModel>,
}

impl VehicleLimits {
    /// Checks that every limit is a number and leaves something feasible.
    pub fn validate(&self) -> Result<(), MjtError> {
        let bad = |name, reason| Err(MjtError::InvalidLimit { name, reason });
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return bad("mass_kg", "must be positive and finite");
        }
        if !(self.gravity_mps2.is_finite() && self.gravity_mps2 > 0.0) {
            return bad("gravity_mps2", "must be positive and finite");
        }
        if !(self.thrust_min_n.is_finite() && self.thrust_max_n.is_finite())
            || self.thrust_min_n < 0.0
            || self.thrust_min_n >= self.thrust_max_n
        {
            return bad(
                "thrust_min_n/thrust_max_n",
                "need 0 <= min < max, both finite",
            );
        }
        if !(self.tilt_max_rad > 0.0 && self.tilt_max_rad < core::f64::consts::FRAC_PI_2) {
            return bad("tilt_max_rad", "must lie in (0, pi/2)");
        }
        if !(self.body_rate_max_radps.is_finite() && self.body_rate_max_radps > 0.0) {
            return bad("body_rate_max_radps", "must be positive and finite");
        }
        if let Some(m) = &self.torque_model {
            if !self.torque_max_nm.iter().all(|t| t.is_finite() && *t > 0.0) {
                return bad("torque_max_nm", "must be positive and finite");
            }
            let k = [m.inertia_norm_kgm2, m.kappa0, m.kappa1, m.kappa2];
            if !k.iter().all(|x| x.is_finite() && *x >= 0.0) || m.inertia_norm_kgm2 <= 0.0 {
                return bad(
                    "torque_model",
                    "needs a positive inertia norm and kappas >= 0",
                );
            }
        }
        Ok(())
    }
}

/// Which limit a verdict is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Limit {
    /// Collective thrust below the minimum (the trajectory falls faster than idle thrust allows).
    ThrustMin,
    /// Collective thrust above the maximum.
    ThrustMax,
    /// Thrust axis tilted beyond the limit (or pointing down).
    Tilt,
    /// Roll/pitch rate above the limit.
    BodyRate,
    /// Torque about body axis 0 (x), 1 (y) or 2 (z) above the box.
    Torque(usize),
    /// The vehicle meets or passes below the deck before touchdown.
    DeckClearance,
}

/// A limit that the trajectory certainly violates.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Violation {
    /// Which limit.
    pub limit: Limit,
    /// How far past the limit, in the limit's unit (N, rad, rad/s, N m, m).
    pub excess: f64,
    /// Where in time (s from the trajectory's start) the excess occurs.
    pub time_s: f64,
}

/// The verdict of a check.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Verdict {
    /// Every checked limit holds over the whole of `[0, T]`.
    Feasible,
    /// A limit is violated; the first one found, by how much and where.
    Infeasible(Violation),
    /// Every exact test passed, but the paper's torque bound (a sufficient
    /// condition only, built from controller constants) exceeds the torque
    /// box: the trajectory may or may not fit.
    Indeterminate {
        /// Which limit could not be decided.
        limit: Limit,
        /// The bound that exceeded the limit.
        bound: f64,
        /// The limit.
        limit_value: f64,
    },
}

impl Verdict {
    /// Whether the trajectory is proven feasible.
    pub fn is_feasible(&self) -> bool {
        matches!(self, Verdict::Feasible)
    }
}

/// Margins to the limits, in the limits' units; negative means violated.
///
/// From [`check`] they are guaranteed: the true margin is at least the
/// reported one (bounds are used where they settle the question). From
/// [`check_exact`] they are exact (the torque margin is that of the paper's
/// bound, the only figure available for it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Smallest required thrust minus the thrust minimum, N.
    pub thrust_low_n: f64,
    /// Thrust maximum minus the largest required thrust, N.
    pub thrust_high_n: f64,
    /// Tilt limit minus the largest tilt, rad.
    pub tilt_rad: f64,
    /// Body-rate limit minus the largest roll/pitch rate, rad/s.
    pub body_rate_radps: f64,
    /// Torque box minus the paper's torque bound per axis, N m (with a [`TorqueModel`]).
    pub torque_nm: Option<Vector3<f64>>,
    /// The paper's `gamma = min(gamma_f, gamma_tau)`, N or N m.
    pub gamma: f64,
}

/// A verdict and the margins behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feasibility {
    /// Feasible, infeasible (which limit, how much, when) or indeterminate.
    pub verdict: Verdict,
    /// Margins to every limit.
    pub margins: Margins,
}

/// Exact extrema of the quantities the limits constrain, with their times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extrema {
    /// Per-axis `(min, max)` acceleration, m/s^2.
    pub acceleration_mps2: [(f64, f64); 3],
    /// Per-axis `(min, max)` jerk, m/s^3.
    pub jerk_mps3: [(f64, f64); 3],
    /// Smallest required mass-normalised thrust `||a - g||`, m/s^2, and when.
    pub thrust_accel_min: (f64, f64),
    /// Largest required mass-normalised thrust, m/s^2, and when.
    pub thrust_accel_max: (f64, f64),
    /// Largest tilt of the thrust axis, rad, and when.
    pub tilt_max_rad: (f64, f64),
    /// Largest roll/pitch rate `|d/dt (a_g / ||a_g||)|` the trajectory
    /// demands, rad/s, and when (exact).
    pub body_rate_max_radps: (f64, f64),
    /// Largest Mueller-Hehn-D'Andrea bound `||jerk|| / ||a - g||`, rad/s, and when.
    pub body_rate_bound_radps: (f64, f64),
}

/// Time polynomials shared by all tests.
struct Polys {
    t_end: f64,
    /// `||a_g||^2`.
    thrust2: Poly,
    /// Vertical component of `a_g`.
    az: Poly,
    /// `||jerk||^2`.
    jerk2: Poly,
    /// `||j||^2 ||a_g||^2 - (a_g . j)^2`: the squared roll/pitch rate times `||a_g||^4`.
    rate2_num: Poly,
    accel: [Poly; 3],
    jerk: [Poly; 3],
}

/// The three axes' accelerations as polynomials.
fn accelerations(traj: &Trajectory) -> [Poly; 3] {
    derivatives(&derivatives(&traj.position_polys()))
}

/// Derivatives of three polynomials, built in place (`array::map` copies
/// each 144-byte polynomial through a temporary).
fn derivatives(p: &[Poly; 3]) -> [Poly; 3] {
    [p[0].derivative(), p[1].derivative(), p[2].derivative()]
}

/// `||jerk||^2`.
fn jerk_squared(jerk: &[Poly; 3]) -> Poly {
    jerk[0]
        .mul(&jerk[0])
        .add(&jerk[1].mul(&jerk[1]))
        .add(&jerk[2].mul(&jerk[2]))
}

/// `||j||^2 ||a_g||^2 - (a_g . j)^2`, with `a_g . j = (||a_g||^2)' / 2`.
fn rate_numerator(jerk: &[Poly; 3], thrust2: &Poly) -> Poly {
    let dot = thrust2.derivative().scale(0.5);
    jerk_squared(jerk)
        .mul(thrust2)
        .add(&dot.mul(&dot).scale(-1.0))
}

impl Polys {
    fn new(traj: &Trajectory, g: f64) -> Self {
        let pos = traj.position_polys();
        let accel = derivatives(&derivatives(&pos));
        let jerk = derivatives(&accel);
        let az = accel[2].add(&Poly::constant(g));
        let thrust2 = accel[0]
            .mul(&accel[0])
            .add(&accel[1].mul(&accel[1]))
            .add(&az.mul(&az));
        let jerk2 = jerk_squared(&jerk);
        let rate2_num = rate_numerator(&jerk, &thrust2);
        Self {
            t_end: traj.duration_s(),
            thrust2,
            az,
            jerk2,
            rate2_num,
            accel,
            jerk,
        }
    }

    fn tilt_at(&self, t: f64) -> f64 {
        let h = (self.accel[0].eval(t).powi(2) + self.accel[1].eval(t).powi(2)).sqrt();
        h.atan2(self.az.eval(t))
    }

    /// Exact largest tilt: `d/dt cos(tilt) = 0` where `j_z ||a_g||^2 - a_gz (a_g . j) = 0`.
    fn tilt_max(&self) -> (f64, f64) {
        let half_d = self.thrust2.derivative().scale(0.5);
        let p = self.jerk[2]
            .mul(&self.thrust2)
            .add(&self.az.mul(&half_d).scale(-1.0));
        self.max_over_critical(&p, |t| self.tilt_at(t))
    }

    /// `||jerk|| / ||a_g||` at `t`, infinite where `a_g` vanishes.
    fn rate_bound_at(&self, t: f64) -> f64 {
        let n2 = self.thrust2.eval(t);
        if n2 <= 0.0 {
            f64::INFINITY
        } else {
            (self.jerk2.eval(t) / n2).sqrt()
        }
    }

    /// Exact `|d/dt (a_g / ||a_g||)|` at `t`: the roll/pitch rate the trajectory demands.
    fn rate_at(&self, t: f64) -> f64 {
        let n2 = self.thrust2.eval(t);
        if n2 <= 0.0 {
            f64::INFINITY
        } else {
            (self.rate2_num.eval(t).max(0.0) / (n2 * n2)).sqrt()
        }
    }

    /// Exact largest roll/pitch rate: critical points of `K / N2^2` where
    /// `K' N2 - 2 K N2' = 0` (degree 15).
    fn rate_max(&self) -> (f64, f64) {
        let k = &self.rate2_num;
        let p = k
            .derivative()
            .mul(&self.thrust2)
            .add(&k.mul(&self.thrust2.derivative()).scale(-2.0));
        self.max_over_critical(&p, |t| self.rate_at(t))
    }

    /// Exact largest `||jerk|| / ||a_g||`: critical points of `J2 / N2` where
    /// `J2' N2 - J2 N2' = 0`.
    fn rate_bound_max(&self) -> (f64, f64) {
        let p = self
            .jerk2
            .derivative()
            .mul(&self.thrust2)
            .add(&self.jerk2.mul(&self.thrust2.derivative()).scale(-1.0));
        self.max_over_critical(&p, |t| self.rate_bound_at(t))
    }

    fn max_over_critical(&self, p: &Poly, f: impl Fn(f64) -> f64) -> (f64, f64) {
        let mut roots = [0.0; MAX_DEGREE];
        let n = p.roots_in(0.0, self.t_end, &mut roots);
        self.max_over(&roots[..n], f)
    }

    fn max_over(&self, interior: &[f64], f: impl Fn(f64) -> f64) -> (f64, f64) {
        let mut best = (f(0.0), 0.0);
        for &t in interior.iter().chain([self.t_end].iter()) {
            let v = f(t);
            if v > best.0 {
                best = (v, t);
            }
        }
        best
    }
}

/// Exact extrema of acceleration, jerk, thrust, tilt and the body-rate bound.
pub fn extrema(traj: &Trajectory, gravity_mps2: f64) -> Extrema {
    let p = Polys::new(traj, gravity_mps2);
    let range = |q: &Poly| {
        let ((lo, _), (hi, _)) = q.extrema(0.0, p.t_end);
        (lo, hi)
    };
    let ((n_lo, t_lo), (n_hi, t_hi)) = p.thrust2.extrema(0.0, p.t_end);
    let rate_bound = p.rate_bound_max();
    Extrema {
        acceleration_mps2: [range(&p.accel[0]), range(&p.accel[1]), range(&p.accel[2])],
        jerk_mps3: [range(&p.jerk[0]), range(&p.jerk[1]), range(&p.jerk[2])],
        thrust_accel_min: (n_lo.max(0.0).sqrt(), t_lo),
        thrust_accel_max: (n_hi.max(0.0).sqrt(), t_hi),
        tilt_max_rad: p.tilt_max(),
        body_rate_max_radps: p.rate_max(),
        body_rate_bound_radps: rate_bound,
    }
}

/// Fast verdict with guaranteed margins: per-axis box bounds first, exact
/// extrema only where they are inconclusive. Never `Feasible` for a
/// trajectory that violates a checked limit.
pub fn check(
    traj: &Trajectory,
    limits: &VehicleLimits,
    deck: Option<&DeckProfile>,
) -> Result<Feasibility, MjtError> {
    run(traj, limits, deck, false)
}

/// Like [`check`], but every margin is computed from exact extrema.
pub fn check_exact(
    traj: &Trajectory,
    limits: &VehicleLimits,
    deck: Option<&DeckProfile>,
) -> Result<Feasibility, MjtError> {
    run(traj, limits, deck, true)
}

fn lazy<'a>(full: &'a mut Option<Polys>, traj: &Trajectory, g: f64) -> &'a Polys {
    full.get_or_insert_with(|| Polys::new(traj, g))
}

/// Per-axis ranges of acceleration and jerk, in closed form (their
/// derivatives are quadratic and linear), and the cheap bounds they give.
struct Boxes {
    accel: [(f64, f64); 3],
    jerk: [(f64, f64); 3],
}

impl Boxes {
    fn new(traj: &Trajectory) -> Self {
        let axes = traj.axes();
        Self {
            accel: [0, 1, 2].map(|i| axes[i].acceleration_range()),
            jerk: [0, 1, 2].map(|i| axes[i].jerk_range()),
        }
    }

    fn abs_max((lo, hi): (f64, f64)) -> f64 {
        lo.abs().max(hi.abs())
    }

    /// Largest absolute value over the three axes (the paper's alpha).
    fn inf_norm(r: &[(f64, f64); 3]) -> f64 {
        r.iter().map(|&x| Self::abs_max(x)).fold(0.0, f64::max)
    }
}

/// Conservative bounds from the per-axis boxes: thrust range, tilt,
/// roll/pitch rate, and the paper's torque bound with them.
struct BoxBounds {
    n_lo: f64,
    n_hi: f64,
    tilt: f64,
    rate: f64,
    alpha: Option<f64>,
}

impl BoxBounds {
    fn new(boxes: &Boxes, lim: &VehicleLimits) -> Self {
        let g = lim.gravity_mps2;
        // ||a_g||^2 <= sum of per-axis maxima squared; ||a_g|| >= a_gz.
        let (az_lo, az_hi) = (boxes.accel[2].0 + g, boxes.accel[2].1 + g);
        let horiz2_hi =
            Boxes::abs_max(boxes.accel[0]).powi(2) + Boxes::abs_max(boxes.accel[1]).powi(2);
        let n_hi = (horiz2_hi + az_lo.abs().max(az_hi.abs()).powi(2)).sqrt();
        let n_lo = az_lo.max(0.0);
        // tan(tilt) <= max |a_horizontal| / min a_gz.
        let tilt = if az_lo > 0.0 {
            horiz2_hi.sqrt().atan2(az_lo)
        } else {
            f64::INFINITY
        };
        // Roll/pitch rate = |j_perp| / ||a_g||, with j_perp the jerk normal to
        // the thrust axis: |j_perp| <= |j_horizontal| + |j_z| sin(tilt), and
        // sin(tilt) <= max |a_horizontal| / min ||a_g||. Much tighter than the
        // Mueller-Hehn-D'Andrea ||j|| / ||a_g|| for near-vertical descents,
        // whose jerk is mostly along the thrust.
        let jh_hi =
            (Boxes::abs_max(boxes.jerk[0]).powi(2) + Boxes::abs_max(boxes.jerk[1]).powi(2)).sqrt();
        let rate = if n_lo > 0.0 {
            let sin_tilt = (horiz2_hi.sqrt() / n_lo).min(1.0);
            (jh_hi + Boxes::abs_max(boxes.jerk[2]) * sin_tilt) / n_lo
        } else {
            f64::INFINITY
        };
        // The paper's kappa_0 + kappa_1 alpha_a + kappa_2 alpha_j, with exact alphas.
        let alpha = lim.torque_model.map(|tm| {
            tm.kappa0
                + tm.kappa1 * Boxes::inf_norm(&boxes.accel)
                + tm.kappa2 * Boxes::inf_norm(&boxes.jerk)
        });
        Self {
            n_lo,
            n_hi,
            tilt,
            rate,
            alpha,
        }
    }

    fn torque_bound(&self, lim: &VehicleLimits, rate: f64) -> Option<f64> {
        Some(lim.torque_model?.inertia_norm_kgm2 * (rate * rate + self.alpha?))
    }

    /// Whether the boxes alone prove every limit.
    fn proves(&self, lim: &VehicleLimits) -> bool {
        let m = lim.mass_kg;
        m * self.n_lo >= lim.thrust_min_n
            && m * self.n_hi <= lim.thrust_max_n
            && self.tilt <= lim.tilt_max_rad
            && self.rate <= lim.body_rate_max_radps
            && self
                .torque_bound(lim, self.rate)
                .is_none_or(|b| b <= lim.torque_max_nm.min())
    }
}

/// Number of sample points of the cheap violation search. It pays only for
/// infeasible candidates and is spent on every undecided one: on the
/// duration-search benchmark 5 was fastest (9: +4 %, 17: +14 %, 3: +10 %).
const WITNESS_SAMPLES: usize = 5;

/// A limit violated at one of a few sample times: a certain "infeasible"
/// without root finding (a sampled violation is a real one).
fn sampled_violation(traj: &Trajectory, lim: &VehicleLimits) -> bool {
    let t_end = traj.duration_s();
    // Compared squared and through cosines: no acos, sqrt or division per
    // sample (tilt > max  <=>  a_gz < |a_g| cos(max), as acos decreases).
    let cos_tilt_max = lim.tilt_max_rad.cos();
    let f_min = (lim.thrust_min_n / lim.mass_kg).powi(2);
    let f_max = (lim.thrust_max_n / lim.mass_kg).powi(2);
    let w_max = lim.body_rate_max_radps.powi(2);
    (0..WITNESS_SAMPLES).any(|k| {
        let t = t_end * k as f64 / (WITNESS_SAMPLES - 1) as f64;
        let mut ag = Vector3::new(0.0, 0.0, lim.gravity_mps2);
        let mut jerk = Vector3::zeros();
        for (i, axis) in traj.axes().iter().enumerate() {
            let (a, j) = axis.acceleration_jerk(t);
            ag[i] += a;
            jerk[i] = j;
        }
        let n2 = ag.norm_squared();
        if n2 < f_min || n2 > f_max {
            return true;
        }
        let tilted = ag[2] < n2.sqrt() * cos_tilt_max;
        // |j - b3 (j . b3)|^2 / |a_g|^2 with b3 = a_g / |a_g|.
        let jd = jerk.dot(&ag);
        let rate2 = (jerk.norm_squared() - jd * jd / n2) / n2;
        tilted || rate2 > w_max
    })
}

/// Whether the trajectory is proven feasible, as cheaply as possible: box
/// bounds, then a sampled witness of violation, then the exact check.
pub(crate) fn proven_feasible(
    traj: &Trajectory,
    lim: &VehicleLimits,
    deck: Option<&DeckProfile>,
) -> Result<bool, MjtError> {
    lim.validate()?;
    let clear = || deck.is_none_or(|d| d.clearance(traj).positive);
    let bb = BoxBounds::new(&Boxes::new(traj), lim);
    if bb.proves(lim) {
        return Ok(clear());
    }
    if sampled_violation(traj, lim) {
        return Ok(false);
    }
    match decided_by_subdivision(traj, lim, &bb) {
        Some(false) => return Ok(false),
        Some(true) => return Ok(clear()),
        None => {}
    }
    Ok(run(traj, lim, deck, false)?.verdict.is_feasible())
}

/// Thrust, tilt and rate limits as polynomial sign conditions `q(t) <= 0`,
/// decided by Bernstein subdivision (see [`Poly::nonpositive_on`]). The
/// paper's torque bound `||J|| (w^2 + alpha) <= tau_max` is a rate limit too:
/// `w^2 <= tau_max / ||J|| - alpha`.
fn decided_by_subdivision(traj: &Trajectory, lim: &VehicleLimits, bb: &BoxBounds) -> Option<bool> {
    let m = lim.mass_kg;
    // Only what the open conditions need is built: the degree-14 rate
    // numerator costs more than all the rest and is rarely needed.
    let t_end = traj.duration_s();
    let accel = accelerations(traj);
    let az = accel[2].add(&Poly::constant(lim.gravity_mps2));
    let thrust2 = accel[0]
        .mul(&accel[0])
        .add(&accel[1].mul(&accel[1]))
        .add(&az.mul(&az));
    let mut w2 = lim.body_rate_max_radps.powi(2);
    if let (Some(tm), Some(alpha)) = (lim.torque_model, bb.alpha) {
        let torque_w2 = lim.torque_max_nm.min() / tm.inertia_norm_kgm2 - alpha;
        if torque_w2 < 0.0 {
            // Even at zero rate the bound exceeds the box: never proven.
            return Some(false);
        }
        w2 = w2.min(torque_w2);
    }
    let mut decided = Some(true);
    let mut stack = SplitStack::new();
    let mut test = |q: Poly| match q.nonpositive_on_in(t_end, &mut stack) {
        Some(false) => false,
        None => {
            decided = None;
            true
        }
        Some(true) => true,
    };
    // Only the conditions the boxes left open are tested.
    // ||a_g||^2 <= (f_max / m)^2 and >= (f_min / m)^2.
    if m * bb.n_hi > lim.thrust_max_n
        && !test(thrust2.add(&Poly::constant(-(lim.thrust_max_n / m).powi(2))))
    {
        return Some(false);
    }
    if m * bb.n_lo < lim.thrust_min_n
        && !test(Poly::constant((lim.thrust_min_n / m).powi(2)).add(&thrust2.scale(-1.0)))
    {
        return Some(false);
    }
    // Thrust axis up, and a_gz^2 >= cos^2(tilt_max) ||a_g||^2.
    if bb.tilt > lim.tilt_max_rad {
        let cos2 = lim.tilt_max_rad.cos().powi(2);
        if !test(az.scale(-1.0)) || !test(thrust2.scale(cos2).add(&az.mul(&az).scale(-1.0))) {
            return Some(false);
        }
    }
    // Roll/pitch rate^2 ||a_g||^4 = K <= w^2 ||a_g||^4.
    if bb.rate * bb.rate > w2 {
        let jerk = derivatives(&accel);
        let rate2_num = rate_numerator(&jerk, &thrust2);
        if !test(rate2_num.add(&thrust2.mul(&thrust2).scale(-w2))) {
            return Some(false);
        }
    }
    decided
}

fn run(
    traj: &Trajectory,
    lim: &VehicleLimits,
    deck: Option<&DeckProfile>,
    exact: bool,
) -> Result<Feasibility, MjtError> {
    lim.validate()?;
    let t_end = traj.duration_s();
    let g = lim.gravity_mps2;
    let m = lim.mass_kg;
    let bb = BoxBounds::new(&Boxes::new(traj), lim);
    // The polynomials of degree 6 to 15 are built only if a box bound fails.
    let mut full: Option<Polys> = None;
    let mut first: Option<Violation> = None;
    let mut note = |v: Violation| {
        first.get_or_insert(v);
    };

    // Thrust: m ||a_g|| within [f_min, f_max].
    let (mut n_lo, mut n_hi) = (bb.n_lo, bb.n_hi);
    if exact || m * n_lo < lim.thrust_min_n || m * n_hi > lim.thrust_max_n {
        let p = lazy(&mut full, traj, g);
        let ((lo2, t_lo), (hi2, t_hi)) = p.thrust2.extrema(0.0, t_end);
        (n_lo, n_hi) = (lo2.max(0.0).sqrt(), hi2.max(0.0).sqrt());
        if m * n_lo < lim.thrust_min_n {
            note(Violation {
                limit: Limit::ThrustMin,
                excess: lim.thrust_min_n - m * n_lo,
                time_s: t_lo,
            });
        }
        if m * n_hi > lim.thrust_max_n {
            note(Violation {
                limit: Limit::ThrustMax,
                excess: m * n_hi - lim.thrust_max_n,
                time_s: t_hi,
            });
        }
    }

    // Tilt.
    let tilt = if exact || bb.tilt > lim.tilt_max_rad {
        let (tilt, t) = lazy(&mut full, traj, g).tilt_max();
        if tilt > lim.tilt_max_rad {
            note(Violation {
                limit: Limit::Tilt,
                excess: tilt - lim.tilt_max_rad,
                time_s: t,
            });
        }
        tilt
    } else {
        bb.tilt
    };

    // Roll/pitch rate: the exact maximum decides where the box does not.
    let w_max = lim.body_rate_max_radps;
    let mut rate = bb.rate;
    let mut rate_exact = false;
    if exact || bb.rate > w_max {
        let (r, t) = lazy(&mut full, traj, g).rate_max();
        (rate, rate_exact) = (r, true);
        if r > w_max {
            note(Violation {
                limit: Limit::BodyRate,
                excess: r - w_max,
                time_s: t,
            });
        }
    }

    // Torque: the paper's bound with exact alpha_a, alpha_j, per axis against
    // the box; a box-bounded rate that breaks it is first made exact.
    let mut undecided = None;
    let torque_margin = bb.torque_bound(lim, rate).map(|mut bound| {
        if bound > lim.torque_max_nm.min() && !rate_exact {
            rate = lazy(&mut full, traj, g).rate_max().0;
            bound = bb.torque_bound(lim, rate).unwrap_or(bound);
        }
        let margin = lim.torque_max_nm.map(|t| t - bound);
        if let Some(axis) = (0..3).find(|&i| margin[i] < 0.0) {
            undecided = Some((Limit::Torque(axis), bound, lim.torque_max_nm[axis]));
        }
        margin
    });

    if let Some(d) = deck {
        let c = d.clearance(traj);
        if !c.positive {
            note(Violation {
                limit: Limit::DeckClearance,
                excess: c.penetration_m,
                time_s: c.time_s,
            });
        }
    }

    let thrust_low_n = m * n_lo - lim.thrust_min_n;
    let thrust_high_n = lim.thrust_max_n - m * n_hi;
    let gamma_tau = torque_margin.map_or(f64::INFINITY, |t| t.min());
    let margins = Margins {
        thrust_low_n,
        thrust_high_n,
        tilt_rad: lim.tilt_max_rad - tilt,
        body_rate_radps: w_max - rate,
        torque_nm: torque_margin,
        gamma: thrust_low_n.min(thrust_high_n).min(gamma_tau),
    };
    let verdict = match (first, undecided) {
        (Some(v), _) => Verdict::Infeasible(v),
        (None, Some((limit, bound, limit_value))) => Verdict::Indeterminate {
            limit,
            bound,
            limit_value,
        },
        (None, None) => Verdict::Feasible,
    };
    Ok(Feasibility { verdict, margins })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BoundaryState;

    /// The search's shortcut must give the same answer as the full check.
    #[test]
    fn proven_feasible_agrees_with_check() {
        let lim = VehicleLimits {
            mass_kg: 2.3,
            gravity_mps2: 9.8,
            thrust_min_n: 8.0,
            thrust_max_n: 40.0,
            tilt_max_rad: 0.5,
            body_rate_max_radps: 2.0,
            torque_max_nm: Vector3::new(1.0, 1.0, 0.2),
            torque_model: Some(TorqueModel {
                inertia_norm_kgm2: 0.06,
                kappa0: 0.5,
                kappa1: 0.2,
                kappa2: 0.1,
            }),
        };
        let mut agree = [0usize; 2];
        for i in 0..20 {
            for k in 1..=20 {
                let a = i as f64 * 0.37;
                let s = BoundaryState::new(
                    Vector3::new(a.cos(), a.sin(), 1.0 + 0.1 * i as f64),
                    Vector3::new(0.3 * a.sin(), -0.2, 0.1),
                );
                let e =
                    BoundaryState::new(Vector3::new(0.5, 0.0, 0.1), Vector3::new(0.3, 0.0, 0.0));
                let traj = Trajectory::new(&s, &e, 0.2 * k as f64).unwrap();
                let full = check(&traj, &lim, None).unwrap().verdict.is_feasible();
                assert_eq!(
                    proven_feasible(&traj, &lim, None).unwrap(),
                    full,
                    "i {i} k {k}"
                );
                agree[full as usize] += 1;
            }
        }
        // Both answers occur, so the comparison means something; and the
        // subdivision test agrees with the exact one wherever it decides.
        for i in 0..40 {
            let s = BoundaryState::new(
                Vector3::new(0.1 * i as f64, 0.0, 1.5),
                Vector3::new(-0.5, 0.2, 0.0),
            );
            let e = BoundaryState::new(Vector3::zeros(), Vector3::zeros());
            let traj = Trajectory::new(&s, &e, 0.4 + 0.05 * i as f64).unwrap();
            let mut no_torque = lim;
            no_torque.torque_model = None;
            let full = check_exact(&traj, &no_torque, None)
                .unwrap()
                .verdict
                .is_feasible();
            let bb = BoxBounds::new(&Boxes::new(&traj), &no_torque);
            if let Some(d) = decided_by_subdivision(&traj, &no_torque, &bb) {
                assert_eq!(d, full, "i {i}");
            }
        }
        assert!(agree[0] > 20 && agree[1] > 20, "{agree:?}");
    }
}

//! Small dense polynomials on an interval: evaluation, products, exact real
//! roots, exact extrema, and cheap Bernstein range bounds.
//!
//! Everything the feasibility checks need is a polynomial of degree at most
//! 15 in time (products of the quintic's derivatives), so a polynomial is a
//! fixed array and nothing here allocates.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)] // Float methods without std: nalgebra's traits, on libm.
use nalgebra::ComplexField;

/// Largest degree held: the exact roll/pitch-rate test needs degree 15.
pub const MAX_DEGREE: usize = 16;
const CAP: usize = MAX_DEGREE + 1;

/// Iteration cap of the bracketed root search. Illinois steps converge
/// superlinearly (a handful of steps); each fallback bisection halves the
/// bracket, so 100 steps reach ulp resolution from any bracket of up to ~1e3 s.
const ROOT_ITERATIONS: usize = 100;

/// `c[0] + c[1] t + ... + c[deg] t^deg`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly {
    c: [f64; CAP],
    deg: usize,
}

impl Poly {
    /// The polynomial with these coefficients, lowest order first (at most 13).
    pub fn new(coeffs: &[f64]) -> Self {
        let mut c = [0.0; CAP];
        let n = coeffs.len().clamp(1, CAP);
        c[..n].copy_from_slice(&coeffs[..n]);
        Self { c, deg: n - 1 }
    }

    /// The constant polynomial.
    pub fn constant(v: f64) -> Self {
        Self::new(&[v])
    }

    /// Degree bound (leading coefficients may be zero).
    pub fn degree(&self) -> usize {
        self.deg
    }

    /// Coefficients, lowest order first.
    pub fn coeffs(&self) -> &[f64] {
        &self.c[..=self.deg]
    }

    /// Value at `t` (Horner).
    pub fn eval(&self, t: f64) -> f64 {
        self.c[..=self.deg]
            .iter()
            .rev()
            .fold(0.0, |acc, &c| acc * t + c)
    }

    // The operations below build their result in the returned value itself
    // (no local coefficient array moved into it at the end): each copy of a
    // 144-byte polynomial was a `memcpy` call, and the feasibility search
    // makes thousands of these.

    /// The derivative.
    pub fn derivative(&self) -> Self {
        let mut out = Self::zero(self.deg.saturating_sub(1));
        for i in 1..=self.deg {
            out.c[i - 1] = self.c[i] * i as f64;
        }
        out
    }

    /// Sum.
    pub fn add(&self, o: &Self) -> Self {
        let mut out = *self;
        out.deg = self.deg.max(o.deg);
        for i in 0..=o.deg {
            out.c[i] += o.c[i];
        }
        out
    }

    /// `self * k`.
    pub fn scale(&self, k: f64) -> Self {
        let mut out = *self;
        out.c[..=self.deg].iter_mut().for_each(|x| *x *= k);
        out
    }

    /// Product; the degrees must add up to at most [`MAX_DEGREE`]
    /// (higher terms are dropped, which no caller in this crate reaches).
    pub fn mul(&self, o: &Self) -> Self {
        let mut out = Self::zero((self.deg + o.deg).min(MAX_DEGREE));
        for i in 0..=self.deg {
            for j in 0..=o.deg.min(MAX_DEGREE - i) {
                out.c[i + j] += self.c[i] * o.c[j];
            }
        }
        out
    }

    /// All coefficients zero, degree bound `deg`.
    fn zero(deg: usize) -> Self {
        Self { c: [0.0; CAP], deg }
    }

    /// Real roots in `[lo, hi]`, ascending, written into `out`; returns how many.
    ///
    /// Exact to a few ulps: the roots of `p'` split `[lo, hi]` into intervals
    /// on which `p` is monotone, found recursively down to degree 1, and each
    /// sign change is then bracketed and bisected. Roots of even multiplicity
    /// (touching zero without crossing) are found only where `p` vanishes at a
    /// critical point exactly; extrema, not roots, settle those cases.
    pub fn roots_in(&self, lo: f64, hi: f64, out: &mut [f64; MAX_DEGREE]) -> usize {
        let deg = self.effective_degree();
        match deg {
            0 => 0,
            1 => {
                let r = -self.c[0] / self.c[1];
                if (lo..=hi).contains(&r) {
                    out[0] = r;
                    1
                } else {
                    0
                }
            }
            2 => {
                // Closed form, in the cancellation-free arrangement.
                let (a, b, c) = (self.c[2], self.c[1], self.c[0]);
                let disc = b * b - 4.0 * a * c;
                if disc < 0.0 {
                    return 0;
                }
                let q = -0.5 * (b + b.signum() * disc.sqrt());
                let (r1, r2) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
                let (r1, r2) = (r1.min(r2), r1.max(r2));
                let mut n = 0;
                for r in [r1, r2] {
                    if (lo..=hi).contains(&r) {
                        push_unique(out, &mut n, r);
                    }
                }
                n
            }
            _ => {
                let mut crit = [0.0; MAX_DEGREE];
                let nc = self.derivative().roots_in(lo, hi, &mut crit);
                let mut n = 0;
                let mut a = lo;
                let mut fa = self.eval(a);
                for k in 0..=nc {
                    let b = if k < nc { crit[k] } else { hi };
                    let fb = self.eval(b);
                    if fa == 0.0 {
                        push_unique(out, &mut n, a);
                    } else if fa * fb < 0.0 {
                        push_unique(out, &mut n, self.bisect(a, b, fa));
                    }
                    a = b;
                    fa = fb;
                }
                if fa == 0.0 {
                    push_unique(out, &mut n, hi);
                }
                n
            }
        }
    }

    fn effective_degree(&self) -> usize {
        let scale = self.c[..=self.deg]
            .iter()
            .fold(0.0f64, |m, c| m.max(c.abs()));
        let mut d = self.deg;
        // Coefficients 1e-14 below the largest are rounding residue of the
        // products that built them, not a higher degree.
        while d > 0 && self.c[d].abs() <= 1e-14 * scale {
            d -= 1;
        }
        d
    }

    /// Root of `p` in `[a, b]` where `p(a)` and `p(b)` have opposite signs:
    /// Illinois (modified regula falsi), safeguarded by bisection.
    fn bisect(&self, mut a: f64, mut b: f64, mut fa: f64) -> f64 {
        let mut fb = self.eval(b);
        let mut side = 0i8;
        let mut prev = f64::NAN;
        for k in 0..ROOT_ITERATIONS {
            let mut c = (fa * b - fb * a) / (fa - fb);
            // Every fourth step bisects, so the bracket shrinks whatever the shape.
            if !(c > a && c < b) || k % 4 == 3 {
                c = 0.5 * (a + b);
            }
            let fc = self.eval(c);
            if fc == 0.0 || (c - prev).abs() <= 1e-15 * (1.0 + c.abs()) {
                return c;
            }
            prev = c;
            if fc * fb > 0.0 {
                b = c;
                fb = fc;
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                a = c;
                fa = fc;
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
            if b - a <= 1e-15 * (1.0 + a.abs().max(b.abs())) {
                break;
            }
        }
        0.5 * (a + b)
    }

    /// Exact minimum and maximum over `[lo, hi]` with where they occur:
    /// `((min, t_min), (max, t_max))`.
    pub fn extrema(&self, lo: f64, hi: f64) -> ((f64, f64), (f64, f64)) {
        let mut crit = [0.0; MAX_DEGREE];
        let n = self.derivative().roots_in(lo, hi, &mut crit);
        let (mut min, mut max) = ((self.eval(lo), lo), (self.eval(lo), lo));
        for &t in crit[..n].iter().chain(core::iter::once(&hi)) {
            let v = self.eval(t);
            if v < min.0 {
                min = (v, t);
            }
            if v > max.0 {
                max = (v, t);
            }
        }
        (min, max)
    }

    /// Bounds `(lower, upper)` on the polynomial over `[0, t_end]` from its
    /// Bernstein coefficients: guaranteed to enclose the range, exact at the
    /// ends, and tight when the polynomial is nearly monotone — the cheap
    /// test that settles most feasibility questions without root finding.
    pub fn bernstein_bounds(&self, t_end: f64) -> (f64, f64) {
        let mut b = [0.0; CAP];
        self.bernstein_coefficients(t_end, &mut b);
        b[..=self.deg]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            })
    }
}

/// Deepest subdivision of [`Poly::nonpositive_on`]: intervals of T / 2^12.
const MAX_SPLIT_DEPTH: usize = 12;

/// The pieces of a Bernstein subdivision, depth first.
pub(crate) struct SplitStack {
    pieces: [[f64; CAP]; MAX_SPLIT_DEPTH + 2],
    depths: [usize; MAX_SPLIT_DEPTH + 2],
}

impl SplitStack {
    pub(crate) fn new() -> Self {
        Self {
            pieces: [[0.0; CAP]; MAX_SPLIT_DEPTH + 2],
            depths: [0; MAX_SPLIT_DEPTH + 2],
        }
    }
}

impl Poly {
    /// Decides `p(t) <= 0` for all `t` in `[0, t_end]` by Bernstein
    /// subdivision: `Some(true)` proven, `Some(false)` a point with `p > 0`
    /// exists, `None` undecided after splitting to `t_end / 4096` (the
    /// polynomial grazes zero; use [`Poly::extrema`]).
    ///
    /// Much cheaper than root isolation for high degrees: each piece costs
    /// one de Casteljau split, and most pieces are settled at once.
    pub fn nonpositive_on(&self, t_end: f64) -> Option<bool> {
        self.nonpositive_on_in(t_end, &mut SplitStack::new())
    }

    /// [`Poly::nonpositive_on`] with a caller's stack: tests in a row share
    /// one (zeroing its 2 KB for every test was a tenth of the duration
    /// search). Entries are written before they are read, so what an
    /// earlier test left in it does not matter.
    pub(crate) fn nonpositive_on_in(&self, t_end: f64, stack: &mut SplitStack) -> Option<bool> {
        let n = self.deg;
        // A depth-first stack of pieces, split in place: a piece's right half
        // overwrites it and its left half goes above it, so no piece's
        // coefficients are ever copied whole.
        let SplitStack { pieces, depths } = stack;
        depths[0] = 0;
        self.bernstein_coefficients(t_end, &mut pieces[0]);
        let mut top = 1;
        let mut undecided = false;
        while top > 0 {
            let i = top - 1;
            let (below, above) = pieces.split_at_mut(i + 1);
            let b = &mut below[i][..=n];
            if b.iter().all(|&x| x <= 0.0) {
                top = i;
                continue;
            }
            // End coefficients are values of p: a positive one is a witness.
            if b[0] > 0.0 || b[n] > 0.0 {
                return Some(false);
            }
            if depths[i] == MAX_SPLIT_DEPTH {
                undecided = true;
                top = i;
                continue;
            }
            // De Casteljau at u = 1/2 leaves left[k] = b^k_0 and, in place,
            // b[k] = b^(n-k)_k: the two halves' Bernstein coefficients.
            let left = &mut above[0];
            for k in 0..=n {
                left[k] = b[0];
                for j in 0..n - k {
                    b[j] = 0.5 * (b[j] + b[j + 1]);
                }
            }
            depths[i] += 1;
            depths[i + 1] = depths[i];
            top = i + 2;
        }
        if undecided { None } else { Some(true) }
    }

    /// Bernstein coefficients on `[0, t_end]` (see [`Poly::bernstein_bounds`]).
    fn bernstein_coefficients(&self, t_end: f64, out: &mut [f64; CAP]) {
        // b_i = sum_{j <= i} C(i, j) / C(n, j) a_j, a_j = c_j t_end^j: the
        // binomials come from tables, so the O(n^2) loop has no division.
        let n = self.deg;
        let mut a = [0.0; CAP];
        let mut tp = 1.0;
        for j in 0..=n {
            a[j] = self.c[j] * tp * INV_BINOMIAL[n][j];
            tp *= t_end;
        }
        for i in 0..=n {
            out[i] = (0..=i).map(|j| BINOMIAL[i][j] * a[j]).sum();
        }
    }
}

/// `C(n, k)` for `n, k <= MAX_DEGREE`, exact in f64 (at most C(16, 8) = 12870).
const BINOMIAL: [[f64; CAP]; CAP] = binomials();

/// `1 / C(n, k)`, correctly rounded.
const INV_BINOMIAL: [[f64; CAP]; CAP] = inverse_binomials();

const fn binomials() -> [[f64; CAP]; CAP] {
    let mut t = [[0.0; CAP]; CAP];
    let mut n = 0;
    while n < CAP {
        t[n][0] = 1.0;
        let mut k = 1;
        while k <= n {
            t[n][k] = t[n - 1][k - 1] + if k < n { t[n - 1][k] } else { 0.0 };
            k += 1;
        }
        n += 1;
    }
    t
}

const fn inverse_binomials() -> [[f64; CAP]; CAP] {
    let b = binomials();
    let mut t = [[0.0; CAP]; CAP];
    let mut n = 0;
    while n < CAP {
        let mut k = 0;
        while k <= n {
            t[n][k] = 1.0 / b[n][k];
            k += 1;
        }
        n += 1;
    }
    t
}

fn push_unique(out: &mut [f64; MAX_DEGREE], n: &mut usize, r: f64) {
    if *n < MAX_DEGREE && (*n == 0 || out[*n - 1] != r) {
        out[*n] = r;
        *n += 1;
    }
}

//! A structure-exploiting QP solver for the optimal-control QP: Mehrotra
//! predictor-corrector interior point, each Newton system solved by a
//! Riccati recursion (the approach of HPIPM), warm-started from the
//! previous tick's shifted multipliers.
//!
//! Per stage the inequalities are grouped: input box (upper, lower),
//! general input rows `C u` (upper, lower) and soft state rows
//! (`S x - s <= hi`, `-S x - s <= -lo`, `-s <= 0`). The barrier terms of the
//! input rows enter the input Hessian; those of the soft rows enter the
//! state Hessian after the slack `s` is eliminated row by row (its block is
//! diagonal), so the recursion sees a plain LQ problem.

use std::time::Instant;

use nalgebra::{SMatrix, SVector};

use crate::{OcpQp, SolverSettings};

/// Bounds at or beyond this are absent: the row takes no part.
const UNBOUNDED: f64 = 1e15;
/// Least fraction of the step to the boundary taken (keeps iterates
/// interior); one less the barrier parameter where that is larger (the
/// rule of IPOPT). Close to one on purpose: warm-started, the active rows
/// sit near the boundary and block the Newton step at almost exactly its
/// full length, so every iteration leaves `1 - STEP_FRACTION` of the
/// residual behind. At the textbook 0.995 the tracking scenario needs 3
/// iterations a tick, at 0.9999 2 (as acados does); the corrector keeps the
/// iterates centred.
const STEP_FRACTION: f64 = 0.9999;
/// Fraction to the boundary of a step blocked short of [`FULL_STEP`] once
/// the iteration has stalled ([`STALL_ITERATIONS`]): rows that take turns
/// to block, each left within `1 - STEP_FRACTION` of its bound with a
/// multiplier not yet settled, swing back on the next direction and can
/// cycle with the residuals converged. The textbook 0.99 leaves them
/// centred enough to settle. A solve that makes progress never uses it.
const SHORT_STEP_FRACTION: f64 = 0.99;
/// Iterations without a new best merit after which the iteration counts
/// as stalled (see [`SHORT_STEP_FRACTION`]).
const STALL_ITERATIONS: u32 = 3;
/// Floor on warm-started slacks and multipliers: an iterate on the
/// boundary cannot move, one this far inside can.
const WARM_FLOOR: f64 = 1e-4;
/// A step at least this close to full leaves the next predictor nothing to
/// decide.
const FULL_STEP: f64 = 0.99;
/// An iterate within this factor of the tolerance is kept as a
/// reduced-accuracy answer when the iteration cannot finish: near the
/// solution the barrier weights grow as 1/mu, and the Newton steps lose the
/// accuracy the last digits need.
const INACCURATE_FACTOR: f64 = 1e3;
/// Bound on a barrier weight `lam / t` in the Newton matrix: each row's
/// equation `G dz + dt = -r` gains `-dlam / MAX_BARRIER_WEIGHT` (the static
/// regularisation of Clarabel's KKT system, here in the Riccati's condensed
/// form), so its weight enters as `sigma / (1 + sigma / MAX_BARRIER_WEIGHT)`.
/// A row that ends a full step almost on its bound reaches 1e21; added to a
/// stage's input Hessian (1e2..1e5) that loses every digit of the other
/// directions, and the cost-to-go turns indefinite. The residuals stay
/// exact, so the solution does not move; rows this stiff converge as an
/// inexact Newton method.
const MAX_BARRIER_WEIGHT: f64 = 1e14;
/// Regularisation ladder for a Riccati factor that is not positive definite.
const REGULARISATION: [f64; 4] = [0.0, 1e-10, 1e-8, 1e-6];

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RiccatiStatus {
    Solved,
    /// Stopped (iteration cap, deadline or numerical breakdown near the
    /// solution) with an iterate within `INACCURATE_FACTOR` of tolerance.
    Inaccurate,
    MaxIterations,
    Deadline,
    /// A Riccati factor stayed indefinite after regularisation, or NaN appeared.
    Failed,
}

/// The complementarity a Newton step aims at, row by row: the centring
/// target, but never below a fraction of the termination criterion, which
/// is `lam t <= tolerance max(1, lam)`. A row with a large multiplier then
/// stops at the slack the criterion asks for instead of one `lam` times
/// smaller, whose barrier weight `lam / t` would grow as `lam^2` and ruin
/// the Riccati factor (seen on cold solves from far-off states).
#[derive(Debug, Clone, Copy)]
struct Centring {
    mu: f64,
    floor: f64,
}

impl Centring {
    /// The affine (predictor) step: no centring.
    const AFFINE: Self = Self {
        mu: 0.0,
        floor: 0.0,
    };

    fn row(&self, lam: f64) -> f64 {
        self.mu.max(self.floor * lam.max(1.0))
    }
}

/// One group of inequality rows `G z + t = h`, `t >= 0`, with duals `lam`.
#[derive(Debug, Clone, Copy)]
struct Rows<const M: usize> {
    h: SVector<f64, M>,
    on: SVector<f64, M>,
    t: SVector<f64, M>,
    lam: SVector<f64, M>,
    /// `G z + t - h`, then the step's `dt`, `dlam`.
    rp: SVector<f64, M>,
    dt: SVector<f64, M>,
    dlam: SVector<f64, M>,
    /// Affine-step products for the corrector.
    aff: SVector<f64, M>,
}

impl<const M: usize> Rows<M> {
    fn new() -> Self {
        let z = SVector::zeros();
        Self {
            h: z,
            on: z,
            t: SVector::repeat(1.0),
            lam: SVector::repeat(1.0),
            rp: z,
            dt: z,
            dlam: z,
            aff: z,
        }
    }

    fn set_bounds(&mut self, h: &SVector<f64, M>) {
        for i in 0..M {
            let on = h[i].is_finite() && h[i].abs() < UNBOUNDED;
            self.on[i] = if on { 1.0 } else { 0.0 };
            self.h[i] = if on { h[i] } else { 0.0 };
        }
    }

    /// Residual `G z + t - h` for the row values `gz = G z`.
    fn residual(&mut self, gz: &SVector<f64, M>) {
        self.rp = (gz + self.t - self.h).component_mul(&self.on);
    }

    /// Barrier weights `lam / t` (0 on absent rows), regularised
    /// ([`MAX_BARRIER_WEIGHT`]).
    fn sigma(&self) -> SVector<f64, M> {
        SVector::from_fn(|i, _| self.regularised(i) * self.lam[i] / self.t[i] * self.on[i])
    }

    /// `t / (t + lam / MAX_BARRIER_WEIGHT)`: the factor by which row `i`'s
    /// barrier weight and linear term are regularised; one but for rows
    /// pressed onto their bounds.
    fn regularised(&self, i: usize) -> f64 {
        self.t[i] / (self.t[i] + self.lam[i] / MAX_BARRIER_WEIGHT)
    }

    /// `(lam rp - rc) / t` with `rc = lam t + corr - target`.
    fn linear(&self, corr: bool, target: Centring) -> SVector<f64, M> {
        SVector::from_fn(|i, _| {
            if self.on[i] == 0.0 {
                return 0.0;
            }
            let rc = self.lam[i] * self.t[i] + if corr { self.aff[i] } else { 0.0 }
                - target.row(self.lam[i]);
            self.regularised(i) * (self.lam[i] * self.rp[i] - rc) / self.t[i]
        })
    }

    /// Recovers `dt` and `dlam` from `G dz`: the linearised
    /// complementarity exactly, and `dt = -rp - G dz` up to the
    /// regularisation's `dlam / MAX_BARRIER_WEIGHT`.
    fn recover(&mut self, gdz: &SVector<f64, M>, corr: bool, target: Centring) {
        for i in 0..M {
            if self.on[i] == 0.0 {
                self.dt[i] = 0.0;
                self.dlam[i] = 0.0;
                continue;
            }
            let dt = -self.rp[i] - gdz[i];
            let rc = self.lam[i] * self.t[i] + if corr { self.aff[i] } else { 0.0 }
                - target.row(self.lam[i]);
            self.dlam[i] = self.regularised(i) * (-rc - self.lam[i] * dt) / self.t[i];
            self.dt[i] = dt + self.dlam[i] / MAX_BARRIER_WEIGHT;
        }
    }

    /// Largest step to the boundary (unbounded when nothing blocks).
    fn max_step(&self) -> f64 {
        let mut a = f64::INFINITY;
        for i in 0..M {
            if self.on[i] != 0.0 {
                if self.dt[i] < 0.0 {
                    a = a.min(-self.t[i] / self.dt[i]);
                }
                if self.dlam[i] < 0.0 {
                    a = a.min(-self.lam[i] / self.dlam[i]);
                }
            }
        }
        a
    }

    fn gap_after(&self, a: f64) -> f64 {
        ((self.t + self.dt * a).component_mul(&(self.lam + self.dlam * a))).dot(&self.on)
    }

    fn gap(&self) -> f64 {
        self.t.component_mul(&self.lam).dot(&self.on)
    }

    fn count(&self) -> f64 {
        self.on.sum()
    }

    fn step(&mut self, a: f64) {
        self.t += self.dt * a;
        self.lam += self.dlam * a;
    }

    /// The corrector's second-order term, for an affine step of length `a`.
    fn store_affine(&mut self, a: f64) {
        self.aff = self.dt.component_mul(&self.dlam) * (a * a);
    }

    /// Warm start: slacks from the current residual of `G z`, multipliers
    /// kept (shifted by the caller), both floored. Cold: both at least
    /// `cold_start`.
    fn warm(&mut self, gz: &SVector<f64, M>, cold: bool, cold_start: f64) {
        for i in 0..M {
            if self.on[i] == 0.0 {
                self.t[i] = 1.0;
                self.lam[i] = 0.0;
                continue;
            }
            self.t[i] = (self.h[i] - gz[i]).max(if cold { cold_start } else { WARM_FLOOR });
            self.lam[i] = if cold {
                cold_start
            } else {
                self.lam[i].max(WARM_FLOOR)
            };
        }
    }
}

/// What the iteration asks of every row group, whatever its size.
trait RowGroup {
    fn max_step(&self) -> f64;
    fn gap_after(&self, a: f64) -> f64;
    fn gap(&self) -> f64;
    fn max_complementarity(&self, negligible: f64) -> f64;
    fn count(&self) -> f64;
    fn step(&mut self, a: f64);
    fn store_affine(&mut self, a: f64);
}

impl<const M: usize> RowGroup for Rows<M> {
    fn max_step(&self) -> f64 {
        Rows::max_step(self)
    }
    fn gap_after(&self, a: f64) -> f64 {
        Rows::gap_after(self, a)
    }
    fn gap(&self) -> f64 {
        Rows::gap(self)
    }
    fn max_complementarity(&self, negligible: f64) -> f64 {
        (0..M)
            .filter(|&i| self.on[i] != 0.0 && self.lam[i] > negligible)
            .map(|i| self.lam[i] * self.t[i] / self.lam[i].max(1.0))
            .fold(0.0, f64::max)
    }
    fn count(&self) -> f64 {
        Rows::count(self)
    }
    fn step(&mut self, a: f64) {
        Rows::step(self, a)
    }
    fn store_affine(&mut self, a: f64) {
        Rows::store_affine(self, a)
    }
}

/// Stage-wise rows and factors.
#[derive(Debug, Clone)]
struct Stage<const NE: usize, const NU: usize, const NC: usize, const NS: usize> {
    ub: Rows<NU>,
    lb: Rows<NU>,
    uc: Rows<NC>,
    lc: Rows<NC>,
    sh: Rows<NS>,
    sl: Rows<NS>,
    sp: Rows<NS>,
    p: SMatrix<f64, NE, NE>,
    pv: SVector<f64, NE>,
    /// `A'` and `B'`, transposed once a solve, so that every product with
    /// a transpose is a sum of scaled columns (vectorised) rather than a
    /// dot product per entry.
    at: SMatrix<f64, NE, NE>,
    bt: SMatrix<f64, NU, NE>,
    k: SMatrix<f64, NU, NE>,
    kff: SVector<f64, NU>,
    /// Lower Cholesky factor of `R + B' P B` (+ barrier).
    re: SMatrix<f64, NU, NU>,
    /// `B' P A`.
    gux: SMatrix<f64, NU, NE>,
    qx: SMatrix<f64, NE, NE>,
    gx: SVector<f64, NE>,
    ru: SMatrix<f64, NU, NU>,
    gu: SVector<f64, NU>,
    /// Soft-row elimination: per row `d`, cross, and the slack's linear term.
    sd: SVector<f64, NS>,
    sc: SVector<f64, NS>,
    sb: SVector<f64, NS>,
}

impl<const NE: usize, const NU: usize, const NC: usize, const NS: usize> Stage<NE, NU, NC, NS> {
    fn take_multipliers(&mut self, next: &Self) {
        self.ub.lam = next.ub.lam;
        self.lb.lam = next.lb.lam;
        self.uc.lam = next.uc.lam;
        self.lc.lam = next.lc.lam;
        self.sh.lam = next.sh.lam;
        self.sl.lam = next.sl.lam;
        self.sp.lam = next.sp.lam;
    }

    /// One step of the Riccati recursion from `P = P_{k+1}` into this
    /// stage: the Cholesky factor `L` of `R + B' P B`, the gain
    /// `K = -(R + B' P B)^-1 B' P A` and, with `cost_to_go`,
    /// `P_k = Q_k + A' P A - W' W` with `W = L^-1 B' P A` (its lower
    /// triangle, then mirrored). False when the factor stays indefinite
    /// after regularisation.
    fn riccati_step(
        &mut self,
        a_cols: &SparseCols<NE>,
        a: &SMatrix<f64, NE, NE>,
        b: &SMatrix<f64, NE, NU>,
        p: &SMatrix<f64, NE, NE>,
        cost_to_go: bool,
    ) -> bool {
        let pb = p * b;
        let mut re = self.ru + self.bt * pb;
        re = (re + re.transpose()) * 0.5;
        let Some(chol) = REGULARISATION.iter().find_map(|&eps| {
            let mut m = re;
            for i in 0..NU {
                m[(i, i)] += eps * (1.0 + m[(i, i)].abs());
            }
            m.cholesky()
        }) else {
            return false;
        };
        let pa = a_cols.x_a(p, a);
        self.bt.mul_to(&pa, &mut self.gux);
        // K = -L'^-1 W with W = L^-1 B' P A, and (B' P A)' K = -W' W: the
        // subtracted term is formed as a Gram matrix, so that it stays
        // positive semidefinite in rounding when barrier weights are large.
        self.re = chol.l();
        let mut w = self.gux;
        self.re.solve_lower_triangular_mut(&mut w);
        self.k.copy_from(&w);
        self.re.tr_solve_lower_triangular_mut(&mut self.k);
        self.k.neg_mut();
        if cost_to_go {
            self.at.mul_to(&pa, &mut self.p);
            self.p += self.qx;
            sub_xt_x_lower(&mut self.p, &w);
            mirror_lower(&mut self.p);
        }
        true
    }

    fn groups(&self) -> [&dyn RowGroup; 7] {
        [
            &self.ub, &self.lb, &self.uc, &self.lc, &self.sh, &self.sl, &self.sp,
        ]
    }

    fn groups_mut(&mut self) -> [&mut dyn RowGroup; 7] {
        [
            &mut self.ub,
            &mut self.lb,
            &mut self.uc,
            &mut self.lc,
            &mut self.sh,
            &mut self.sl,
            &mut self.sp,
        ]
    }

    fn new() -> Self {
        Self {
            ub: Rows::new(),
            lb: Rows::new(),
            uc: Rows::new(),
            lc: Rows::new(),
            sh: Rows::new(),
            sl: Rows::new(),
            sp: Rows::new(),
            p: SMatrix::zeros(),
            pv: SVector::zeros(),
            at: SMatrix::zeros(),
            bt: SMatrix::zeros(),
            k: SMatrix::zeros(),
            kff: SVector::zeros(),
            re: SMatrix::identity(),
            gux: SMatrix::zeros(),
            qx: SMatrix::zeros(),
            gx: SVector::zeros(),
            ru: SMatrix::zeros(),
            gu: SVector::zeros(),
            sd: SVector::zeros(),
            sc: SVector::zeros(),
            sb: SVector::zeros(),
        }
    }
}

/// The nonzero rows of each column of a square matrix pattern, so that
/// `P A` skips the structural zeros of `A` (a quadrotor's has six zero
/// 3 x 3 blocks of sixteen) while each term stays a column operation the
/// compiler vectorises. Products that would need an indexed dot product
/// per entry (`A' v`, `A' P A`, `B' P A`) are cheaper dense: counted with
/// callgrind, the gathers cost more instructions than the zeros they skip.
#[derive(Debug, Clone)]
struct SparseCols<const N: usize> {
    rows: [[usize; N]; N],
    len: [usize; N],
}

impl<const N: usize> SparseCols<N> {
    fn new(pattern: &SMatrix<f64, N, N>) -> Self {
        let mut rows = [[0; N]; N];
        let mut len = [0; N];
        for j in 0..N {
            for i in 0..N {
                if pattern[(i, j)] != 0.0 {
                    rows[j][len[j]] = i;
                    len[j] += 1;
                }
            }
        }
        Self { rows, len }
    }

    fn nz(&self, j: usize) -> &[usize] {
        &self.rows[j][..self.len[j]]
    }

    /// `X A`: column `j` is the sum of `A[k, j] X[:, k]` over its nonzero `k`.
    fn x_a<const R: usize>(
        &self,
        x: &SMatrix<f64, R, N>,
        a: &SMatrix<f64, N, N>,
    ) -> SMatrix<f64, R, N> {
        let mut out = SMatrix::<f64, R, N>::zeros();
        for j in 0..N {
            let mut col = out.column_mut(j);
            for &k in self.nz(j) {
                col.axpy(a[(k, j)], &x.column(k), 1.0);
            }
        }
        out
    }
}

/// `M -= X' X` on the lower triangle.
fn sub_xt_x_lower<const R: usize, const N: usize>(
    m: &mut SMatrix<f64, N, N>,
    x: &SMatrix<f64, R, N>,
) {
    for j in 0..N {
        for i in j..N {
            m[(i, j)] -= x.column(i).dot(&x.column(j));
        }
    }
}

/// Copies the lower triangle onto the upper.
fn mirror_lower<const N: usize>(m: &mut SMatrix<f64, N, N>) {
    for j in 0..N {
        for i in j + 1..N {
            m[(j, i)] = m[(i, j)];
        }
    }
}

/// Outcome of a Riccati solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RiccatiOutcome {
    pub status: RiccatiStatus,
    pub iterations: u32,
    pub solve_time_s: f64,
}

pub(crate) struct RiccatiQp<const NE: usize, const NU: usize, const NC: usize, const NS: usize> {
    n: usize,
    max_iterations: u32,
    primal_tolerance: f64,
    dual_tolerance: f64,
    complementarity_tolerance: f64,
    stages: Vec<Stage<NE, NU, NC, NS>>,
    x: Vec<SVector<f64, NE>>,
    u: Vec<SVector<f64, NU>>,
    s: Vec<SVector<f64, NS>>,
    pi: Vec<SVector<f64, NE>>,
    dx: Vec<SVector<f64, NE>>,
    du: Vec<SVector<f64, NU>>,
    ds: Vec<SVector<f64, NS>>,
    dpi: Vec<SVector<f64, NE>>,
    rdyn: Vec<SVector<f64, NE>>,
    rx: Vec<SVector<f64, NE>>,
    ru: Vec<SVector<f64, NU>>,
    rs: Vec<SVector<f64, NS>>,
    /// The best iterate's inputs and its merit (KKT error over target).
    u_best: Vec<SVector<f64, NU>>,
    merit_best: f64,
    warm: bool,
    /// Where `A_k` can be nonzero (the model's declared pattern).
    a_cols: SparseCols<NE>,
}

impl<const NE: usize, const NU: usize, const NC: usize, const NS: usize> RiccatiQp<NE, NU, NC, NS> {
    /// A solver for horizon `n`; `a_pattern` is nonzero where `A_k` may be
    /// (the controller refuses linearisations outside it).
    pub(crate) fn new(
        n: usize,
        settings: &SolverSettings,
        a_pattern: &SMatrix<f64, NE, NE>,
    ) -> Self {
        Self {
            a_cols: SparseCols::new(a_pattern),
            n,
            max_iterations: settings.max_iterations,
            primal_tolerance: settings.primal_tolerance,
            dual_tolerance: settings.dual_tolerance,
            complementarity_tolerance: settings.complementarity_tolerance,
            stages: vec![Stage::new(); n + 1],
            x: vec![SVector::zeros(); n + 1],
            u: vec![SVector::zeros(); n],
            s: vec![SVector::zeros(); n + 1],
            pi: vec![SVector::zeros(); n],
            dx: vec![SVector::zeros(); n + 1],
            du: vec![SVector::zeros(); n],
            ds: vec![SVector::zeros(); n + 1],
            dpi: vec![SVector::zeros(); n],
            rdyn: vec![SVector::zeros(); n],
            rx: vec![SVector::zeros(); n + 1],
            ru: vec![SVector::zeros(); n],
            rs: vec![SVector::zeros(); n + 1],
            u_best: vec![SVector::zeros(); n],
            merit_best: f64::INFINITY,
            warm: false,
        }
    }

    /// Forgets the multipliers: the next solve starts cold.
    pub(crate) fn reset(&mut self) {
        self.warm = false;
    }

    /// Shifts the multipliers one stage, for the next tick's warm start.
    pub(crate) fn shift(&mut self) {
        if self.n < 2 {
            return;
        }
        // Only the multipliers carry over (slacks are recomputed from the
        // new data): moving whole stages, factors included, costs more.
        for k in 0..self.n {
            let (head, tail) = self.stages.split_at_mut(k + 1);
            head[k].take_multipliers(&tail[0]);
        }
        self.pi.rotate_left(1);
    }

    /// Solves `ocp` within `time_limit_s`; writes the input steps into `du_out`.
    pub(crate) fn solve(
        &mut self,
        ocp: &OcpQp<NE, NU, NC, NS>,
        du_out: &mut [SVector<f64, NU>],
        time_limit_s: f64,
    ) -> RiccatiOutcome {
        let started = Instant::now();
        // The horizon solved now: at most the one allocated for.
        self.n = ocp.n.min(self.stages.len() - 1);
        let n = self.n;
        self.start(ocp);
        let mut status = RiccatiStatus::MaxIterations;
        let mut it = 0;
        let mut last_step: f64 = 0.0;
        let mut since_best = 0;
        self.merit_best = f64::INFINITY;
        while it < self.max_iterations {
            let (primal, dual, mu) = self.residuals(ocp);
            if !(primal.is_finite() && dual.is_finite() && mu.is_finite()) {
                status = RiccatiStatus::Failed;
                break;
            }
            // The worst of the three criteria, each over its tolerance.
            let merit = (primal / self.primal_tolerance)
                .max(dual / self.dual_tolerance)
                .max(self.max_complementarity() / self.complementarity_tolerance);
            if merit <= 1.0 {
                status = RiccatiStatus::Solved;
                break;
            }
            if merit < self.merit_best {
                self.merit_best = merit;
                self.u_best.copy_from_slice(&self.u);
                since_best = 0;
            } else {
                since_best += 1;
            }
            if started.elapsed().as_secs_f64() > time_limit_s {
                status = RiccatiStatus::Deadline;
                break;
            }
            if !self.factor(ocp) {
                status = RiccatiStatus::Failed;
                break;
            }
            let a = self.newton_step(ocp, mu, last_step, since_best >= STALL_ITERATIONS);
            self.take(a);
            last_step = a;
            it += 1;
        }
        if status != RiccatiStatus::Solved && self.merit_best <= INACCURATE_FACTOR {
            status = RiccatiStatus::Inaccurate;
            self.u.copy_from_slice(&self.u_best);
        }
        du_out[..n].copy_from_slice(&self.u[..n]);
        self.warm = matches!(status, RiccatiStatus::Solved | RiccatiStatus::Inaccurate);
        RiccatiOutcome {
            status,
            iterations: it,
            solve_time_s: started.elapsed().as_secs_f64(),
        }
    }

    /// The starting point: bounds and transposes of this QP, a primal
    /// start on the dynamics with `u = 0`, slacks and multipliers (warm:
    /// the shifted ones), and costates that make the state stationarity
    /// hold.
    fn start(&mut self, ocp: &OcpQp<NE, NU, NC, NS>) {
        let n = self.n;
        // Bounds, then a primal start on the dynamics with u = 0.
        for k in 0..n {
            let st = &mut self.stages[k];
            ocp.a[k].transpose_to(&mut st.at);
            ocp.b[k].transpose_to(&mut st.bt);
            st.ub.set_bounds(&ocp.du_hi[k]);
            st.lb.set_bounds(&-ocp.du_lo[k]);
            st.uc.set_bounds(&ocp.cu_hi[k]);
            st.lc.set_bounds(&-ocp.cu_lo[k]);
        }
        // Stage N has no input and stage 0 no soft rows: after a shift they
        // hold a neighbour's rows, which must take no part.
        let none = |st: &mut Stage<NE, NU, NC, NS>, inputs: bool| {
            if inputs {
                st.ub.set_bounds(&SVector::repeat(f64::INFINITY));
                st.lb.set_bounds(&SVector::repeat(f64::INFINITY));
                st.uc.set_bounds(&SVector::repeat(f64::INFINITY));
                st.lc.set_bounds(&SVector::repeat(f64::INFINITY));
            } else {
                st.sh.set_bounds(&SVector::repeat(f64::INFINITY));
                st.sl.set_bounds(&SVector::repeat(f64::INFINITY));
                st.sp.set_bounds(&SVector::repeat(f64::INFINITY));
            }
        };
        none(&mut self.stages[n], true);
        none(&mut self.stages[0], false);
        for k in 1..=n {
            let st = &mut self.stages[k];
            st.sh.set_bounds(&ocp.s_hi[k]);
            st.sl.set_bounds(&-ocp.s_lo[k]);
            st.sp.set_bounds(&SVector::zeros());
        }
        self.x[0] = ocp.dx0;
        for k in 0..n {
            self.u[k] = SVector::zeros();
            self.x[k + 1] = ocp.a[k] * self.x[k] + ocp.c[k];
        }
        let cold = !self.warm;
        // Scale of the problem's gradients: a cold start puts complementarity
        // on the same scale (with unit slacks and multipliers, a problem
        // whose gradients are 1e4 crawls: the first steps are blocked at a
        // few percent).
        let scale = 1.0 + gradient_scale(ocp);
        let cold_start = scale.sqrt().min(1e4);
        for k in 0..=n {
            // Slack start: just above what the state needs.
            let v = ocp.s[k] * self.x[k];
            self.s[k] = if k == 0 {
                SVector::zeros()
            } else {
                SVector::from_fn(|i, _| {
                    (v[i] - ocp.s_hi[k][i]).max(ocp.s_lo[k][i] - v[i]).max(0.0) + 1.0
                })
            };
        }
        for k in 0..=n {
            let (gu, gcu) = if k < n {
                (self.u[k], ocp.cu * self.u[k])
            } else {
                (SVector::zeros(), SVector::zeros())
            };
            let v = ocp.s[k] * self.x[k];
            let s = self.s[k];
            let st = &mut self.stages[k];
            if k < n {
                st.ub.warm(&gu, cold, cold_start);
                st.lb.warm(&-gu, cold, cold_start);
                st.uc.warm(&gcu, cold, cold_start);
                st.lc.warm(&-gcu, cold, cold_start);
            }
            if k > 0 {
                st.sh.warm(&(v - s), cold, cold_start);
                st.sl.warm(&(-v - s), cold, cold_start);
                st.sp.warm(&-s, cold, cold_start);
            }
        }
        // Costates that make the state stationarity hold at the start: only
        // the input stationarity and the bounds are then left to the
        // iteration (with shifted costates from the last tick instead, the
        // first residual is ~100 times larger).
        for k in (1..=n).rev() {
            let st = &self.stages[k];
            let mut g = ocp.w[k] * self.x[k] * 2.0
                + ocp.wq[k] * 2.0
                + ocp.s[k].tr_mul(&(st.sh.lam - st.sl.lam));
            if k < n {
                g += st.at * self.pi[k];
            }
            self.pi[k - 1] = g;
        }
    }

    /// One predictor-corrector step on the current factorisation; returns
    /// the step length taken. `last_step` is the previous one's; `stalled`,
    /// whether the merit has stopped improving.
    fn newton_step(
        &mut self,
        ocp: &OcpQp<NE, NU, NC, NS>,
        mu: f64,
        last_step: f64,
        stalled: bool,
    ) -> f64 {
        let floor = 0.1 * self.complementarity_tolerance;
        let target = if last_step >= FULL_STEP {
            // After a nearly full step the affine step is full too and its
            // centring (mu_aff / mu)^3 vanishes: the predictor would only
            // confirm a target at the floor. No second-order term.
            let target = Centring { mu: 0.0, floor };
            self.store_affine(0.0);
            self.direction(ocp, true, target);
            target
        } else {
            // Predictor.
            self.direction(ocp, false, Centring::AFFINE);
            let a_aff = self.max_step().min(1.0);
            let mu_aff = self.gap_after(a_aff) / self.rows();
            let sigma = (mu_aff / mu).clamp(0.0, 1.0).powi(3);
            // Second-order correction for the affine step that can actually
            // be taken: the full one overshoots when the affine step is
            // blocked early, and a pair's product then grows instead of
            // shrinking (seen as a stall with max lam t ~ 1).
            self.store_affine(a_aff);
            // Corrector, on the same factorisation. Never centre below a
            // tenth of each row's criterion (`Centring`): complementarity
            // driven further only collapses slacks, and the multipliers
            // recovered through 1 / t lose the accuracy the KKT test needs.
            let target = Centring {
                mu: sigma * mu,
                floor,
            };
            self.direction(ocp, true, target);
            target
        };
        // Fraction to the boundary, 1 - (the centring target) once that is
        // closer to one: near the solution the step keeps only that much of
        // the residual. A stalled iteration's short steps are cut at the
        // textbook fraction ([`SHORT_STEP_FRACTION`]).
        let to_boundary = self.max_step();
        let fraction = if stalled && to_boundary < FULL_STEP {
            SHORT_STEP_FRACTION
        } else {
            STEP_FRACTION.max(1.0 - target.row(0.0))
        };
        (fraction * to_boundary).min(1.0)
    }

    /// Largest single row's complementarity, `lam_i t_i / max(1, lam_i)`:
    /// the slack of a row whose multiplier is at least one, the product
    /// below; none for a row whose multiplier is within the dual tolerance
    /// (it moves the solution no more than the dual residual may). The mean
    /// can be small while an active row is still far from converged.
    fn max_complementarity(&self) -> f64 {
        let negligible = self.dual_tolerance;
        self.fold(0.0, |g| g.max_complementarity(negligible), f64::max)
    }

    fn rows(&self) -> f64 {
        self.fold(0.0, |g| g.count(), |a, b| a + b).max(1.0)
    }

    /// Folds `f` over every row group of every stage.
    fn fold(
        &self,
        init: f64,
        f: impl Fn(&dyn RowGroup) -> f64,
        op: impl Fn(f64, f64) -> f64,
    ) -> f64 {
        let mut acc = init;
        for st in &self.stages[..=self.n] {
            for g in st.groups() {
                acc = op(acc, f(g));
            }
        }
        acc
    }

    /// KKT residuals; returns `(max primal, max dual, mu)`: the dynamics
    /// and row residuals, the Lagrangian's gradient, the mean complementarity.
    fn residuals(&mut self, ocp: &OcpQp<NE, NU, NC, NS>) -> (f64, f64, f64) {
        let n = self.n;
        let (rho1, rho2) = ocp.slack_penalty;
        let (mut primal, mut dual): (f64, f64) = (0.0, 0.0);
        for k in 0..n {
            self.rdyn[k] = ocp.a[k] * self.x[k] + ocp.b[k] * self.u[k] + ocp.c[k] - self.x[k + 1];
            primal = primal.max(self.rdyn[k].amax());
        }
        for k in 0..=n {
            let st = &mut self.stages[k];
            if k < n {
                let u = self.u[k];
                let cu = ocp.cu * u;
                st.ub.residual(&u);
                st.lb.residual(&-u);
                st.uc.residual(&cu);
                st.lc.residual(&-cu);
                let lam_u = st.ub.lam - st.lb.lam + ocp.cu.tr_mul(&(st.uc.lam - st.lc.lam));
                self.ru[k] = ocp.r * u * 2.0 + ocp.rq[k] * 2.0 + lam_u + st.bt * self.pi[k];
                dual = dual.max(self.ru[k].amax());
                primal = primal
                    .max(st.ub.rp.amax())
                    .max(st.lb.rp.amax())
                    .max(st.uc.rp.amax())
                    .max(st.lc.rp.amax());
            }
            if k > 0 {
                let v = ocp.s[k] * self.x[k];
                let s = self.s[k];
                st.sh.residual(&(v - s));
                st.sl.residual(&(-v - s));
                st.sp.residual(&-s);
                let mut rx = ocp.w[k] * self.x[k] * 2.0
                    + ocp.wq[k] * 2.0
                    + ocp.s[k].tr_mul(&(st.sh.lam - st.sl.lam))
                    - self.pi[k - 1];
                if k < n {
                    rx += st.at * self.pi[k];
                }
                self.rx[k] = rx;
                self.rs[k] =
                    s * (2.0 * rho2) + SVector::repeat(rho1) - st.sh.lam - st.sl.lam - st.sp.lam;
                dual = dual.max(rx.amax());
                primal = primal
                    .max(st.sh.rp.amax())
                    .max(st.sl.rp.amax())
                    .max(st.sp.rp.amax());
                if NS > 0 {
                    dual = dual.max(self.rs[k].amax());
                }
            }
        }
        let gap = self.fold(0.0, |g| g.gap(), |a, b| a + b);
        (primal, dual, gap / self.rows())
    }

    /// Barrier-modified Hessians and the Riccati factorisation.
    fn factor(&mut self, ocp: &OcpQp<NE, NU, NC, NS>) -> bool {
        let n = self.n;
        let (_, rho2) = ocp.slack_penalty;
        for k in 0..=n {
            let st = &mut self.stages[k];
            if k < n {
                let su = st.ub.sigma() + st.lb.sigma();
                let sc = st.uc.sigma() + st.lc.sigma();
                st.ru = ocp.r * 2.0
                    + SMatrix::from_diagonal(&su)
                    + ocp.cu.transpose() * SMatrix::from_diagonal(&sc) * ocp.cu;
            }
            if k > 0 {
                let (s1, s2, s3) = (st.sh.sigma(), st.sl.sigma(), st.sp.sigma());
                st.sd = s1 + s2 + s3 + SVector::repeat(2.0 * rho2);
                st.sc = s2 - s1;
                let diag = SVector::<f64, NS>::from_fn(|i, _| {
                    s1[i] + s2[i] - st.sc[i] * st.sc[i] / st.sd[i]
                });
                st.qx = ocp.w[k] * 2.0
                    + ocp.s[k].transpose() * SMatrix::from_diagonal(&diag) * ocp.s[k];
            }
        }
        self.stages[n].p = self.stages[n].qx;
        for k in (0..n).rev() {
            let (head, tail) = self.stages.split_at_mut(k + 1);
            if !head[k].riccati_step(&self.a_cols, &ocp.a[k], &ocp.b[k], &tail[0].p, k > 0) {
                return false;
            }
        }
        // P_0 is never used: the gain K_0 and P_1 carry every step.
        self.stages[0]
            .k
            .iter()
            .chain(self.stages[1.min(n)].p.iter())
            .all(|v| v.is_finite())
    }

    /// Newton direction for the current factorisation: predictor
    /// (`corr = false`, `Centring::AFFINE`) or corrector.
    fn direction(&mut self, ocp: &OcpQp<NE, NU, NC, NS>, corr: bool, target: Centring) {
        let n = self.n;
        // Linear terms of the step problem.
        for k in 0..=n {
            let st = &mut self.stages[k];
            if k < n {
                let a_u = st.ub.linear(corr, target) - st.lb.linear(corr, target)
                    + ocp.cu.transpose()
                        * (st.uc.linear(corr, target) - st.lc.linear(corr, target));
                st.gu = self.ru[k] + a_u;
            }
            if k > 0 {
                let (a1, a2, a3) = (
                    st.sh.linear(corr, target),
                    st.sl.linear(corr, target),
                    st.sp.linear(corr, target),
                );
                let bv = a1 - a2;
                st.sb = self.rs[k] - a1 - a2 - a3;
                let red =
                    SVector::<f64, NS>::from_fn(|i, _| bv[i] - st.sc[i] * st.sb[i] / st.sd[i]);
                st.gx = self.rx[k] + ocp.s[k].tr_mul(&red);
            }
        }
        // The predictor's step only sets the centring: no costates.
        self.lq_pass(ocp, corr);
        for k in 1..=n {
            let st = &self.stages[k];
            let dv = ocp.s[k] * self.dx[k];
            self.ds[k] = SVector::from_fn(|i, _| -(st.sc[i] * dv[i] + st.sb[i]) / st.sd[i]);
        }
        // No iterative refinement: measured, it changed neither the
        // iterations nor the accuracy against Clarabel and IPOPT, at a
        // sixth of the QP's time.
        self.recover_rows(ocp, corr, target);
    }

    /// Inequality steps `dt`, `dlam` from the primal step.
    fn recover_rows(&mut self, ocp: &OcpQp<NE, NU, NC, NS>, corr: bool, target: Centring) {
        let n = self.n;
        for k in 0..=n {
            let st = &mut self.stages[k];
            if k < n {
                let du = self.du[k];
                let cdu = ocp.cu * du;
                st.ub.recover(&du, corr, target);
                st.lb.recover(&-du, corr, target);
                st.uc.recover(&cdu, corr, target);
                st.lc.recover(&-cdu, corr, target);
            }
            if k > 0 {
                let dv = ocp.s[k] * self.dx[k];
                let ds = self.ds[k];
                st.sh.recover(&(dv - ds), corr, target);
                st.sl.recover(&(-dv - ds), corr, target);
                st.sp.recover(&-ds, corr, target);
            }
        }
    }

    /// Riccati backward pass for the affine terms (from `gu`, `gx` and the
    /// dynamics residual), then the forward pass into `dx`, `du` and, with
    /// `costates`, `dpi`.
    fn lq_pass(&mut self, ocp: &OcpQp<NE, NU, NC, NS>, costates: bool) {
        let n = self.n;
        let mut pv = self.stages[n].gx;
        self.stages[n].pv = pv;
        for k in (0..n).rev() {
            let h = self.stages[k + 1].p * self.rdyn[k] + pv;
            let st = &mut self.stages[k];
            let mut y = st.gu + st.bt * h;
            st.re.solve_lower_triangular_mut(&mut y);
            st.re.tr_solve_lower_triangular_mut(&mut y);
            st.kff = -y;
            let gx = if k == 0 { SVector::zeros() } else { st.gx };
            pv = gx + st.at * h + st.gux.tr_mul(&st.kff);
            st.pv = pv;
        }
        self.dx[0] = SVector::zeros();
        for k in 0..n {
            let st = &self.stages[k];
            self.du[k] = st.k * self.dx[k] + st.kff;
            self.dx[k + 1] = ocp.a[k] * self.dx[k] + ocp.b[k] * self.du[k] + self.rdyn[k];
            if costates {
                self.dpi[k] = self.stages[k + 1].p * self.dx[k + 1] + self.stages[k + 1].pv;
            }
        }
    }

    fn max_step(&self) -> f64 {
        self.fold(f64::INFINITY, |g| g.max_step(), f64::min)
    }

    fn gap_after(&self, a: f64) -> f64 {
        self.fold(0.0, |g| g.gap_after(a), |x, y| x + y)
    }

    fn store_affine(&mut self, a: f64) {
        self.stages[..=self.n]
            .iter_mut()
            .for_each(|st| st.groups_mut().into_iter().for_each(|g| g.store_affine(a)));
    }

    fn take(&mut self, a: f64) {
        let n = self.n;
        for k in 0..=n {
            self.x[k] += self.dx[k] * a;
            self.s[k] += self.ds[k] * a;
            if k < n {
                self.u[k] += self.du[k] * a;
                self.pi[k] += self.dpi[k] * a;
            }
            self.stages[k]
                .groups_mut()
                .into_iter()
                .for_each(|g| g.step(a));
        }
    }
}

/// Largest magnitude among the QP's linear terms and defects.
fn gradient_scale<const NE: usize, const NU: usize, const NC: usize, const NS: usize>(
    ocp: &OcpQp<NE, NU, NC, NS>,
) -> f64 {
    let mut g: f64 = ocp.dx0.amax();
    for k in 0..ocp.n {
        g = g.max(2.0 * ocp.rq[k].amax()).max(ocp.c[k].amax());
    }
    for k in 1..=ocp.n {
        g = g.max(2.0 * ocp.wq[k].amax());
    }
    g
}

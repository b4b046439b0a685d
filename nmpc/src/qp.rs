//! The condensed QP in Clarabel's form, built once and updated in place.
//!
//! One mechanism serves all three condensing modes: the horizon is cut into
//! blocks of M stages; inside a block the states are eliminated, the state
//! at each block's start stays a variable, and continuity between blocks is
//! an equality. M = 1 is sparse multiple shooting, M = N full condensing.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultInfo, DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{SMatrix, SVector};

use crate::{NmpcError, OcpQp, SolverSettings};

/// Bounds at or beyond this magnitude are absent. Their rows stay in the
/// pattern (it is fixed) but become `0 z + s = 1`, which no variable feels;
/// a huge finite bound instead wrecks Clarabel's equilibration.
const UNBOUNDED: f64 = 1e15;

/// A row's coefficient scale and right-hand side for a bound.
fn row_of(bound: f64) -> (f64, f64) {
    if bound.abs() >= UNBOUNDED || !bound.is_finite() {
        (0.0, 1.0)
    } else {
        (1.0, bound)
    }
}

#[derive(Debug, Clone)]
struct Block {
    start: usize,
    len: usize,
    /// Offset of the block's variables.
    var: usize,
    /// 0 for the first block (its start state is fixed), NE otherwise.
    nx: usize,
    /// Local stages (0..=len) with soft constraints, and their slacks' offset.
    soft_from: usize,
    soft_to: usize,
    slack: usize,
    /// Offset of the block's inequality rows.
    row: usize,
}

trait Sink {
    fn put(&mut self, row: usize, col: usize, v: f64);
}

/// Records which emitted entries are structurally nonzero: the pattern run
/// uses positive pseudo-random data on the declared sparsity, so a zero
/// there is a structural zero (no cancellation among positive terms).
struct Pattern(Vec<Option<(usize, usize)>>);

impl Sink for Pattern {
    fn put(&mut self, row: usize, col: usize, v: f64) {
        self.0.push((v != 0.0).then_some((row, col)));
    }
}

/// Not in the pattern.
const DROPPED: usize = usize::MAX;

struct Values<'a> {
    perm: &'a [usize],
    vals: &'a mut [f64],
    k: usize,
    /// Largest magnitude emitted where the pattern has no entry: nonzero
    /// means the model broke its declared sparsity.
    dropped: f64,
}

impl Sink for Values<'_> {
    fn put(&mut self, _row: usize, _col: usize, v: f64) {
        match self.perm[self.k] {
            DROPPED => self.dropped = self.dropped.max(v.abs()),
            i => self.vals[i] = v,
        }
        self.k += 1;
    }
}

/// Outcome of one QP solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct QpOutcome {
    pub status: SolverStatus,
    /// Whether the data respected the sparsity fixed at construction.
    pub structure_ok: bool,
    pub iterations: u32,
    pub solve_time_s: f64,
}

pub(crate) struct ClarabelQp<const NE: usize, const NU: usize, const NC: usize, const NS: usize> {
    asm: Assembly<NE, NU>,
    solver: DefaultSolver<f64>,
    /// The clock the termination callback reads, and the deadline on it.
    epoch: Instant,
    deadline_ns: Arc<AtomicU64>,
}

/// The QP's layout and data, without the solver.
struct Assembly<const NE: usize, const NU: usize> {
    blocks: Vec<Block>,
    n_var: usize,
    p_perm: Vec<usize>,
    a_perm: Vec<usize>,
    p_vals: Vec<f64>,
    a_vals: Vec<f64>,
    q: Vec<f64>,
    bvec: Vec<f64>,
    scratch: Scratch<NE, NU>,
}

/// Per-block condensing workspace, sized for the longest block.
struct Scratch<const NE: usize, const NU: usize> {
    h: Vec<f64>,
    g: Vec<f64>,
    p: Vec<SMatrix<f64, NE, NE>>,
    pv: Vec<SVector<f64, NE>>,
    gamma: Vec<SVector<f64, NE>>,
    phi: SMatrix<f64, NE, NE>,
    gam: Vec<SMatrix<f64, NE, NU>>,
}

impl<const NE: usize, const NU: usize, const NC: usize, const NS: usize>
    ClarabelQp<NE, NU, NC, NS>
{
    /// `pattern` carries positive pseudo-random data on the structural
    /// sparsity; `nominal` the data at a nominal point, from which Clarabel
    /// computes its (fixed) equilibration.
    pub(crate) fn new(
        pattern: &OcpQp<NE, NU, NC, NS>,
        nominal: &OcpQp<NE, NU, NC, NS>,
        block_len: usize,
        settings: &SolverSettings,
    ) -> Result<Self, NmpcError> {
        let n = nominal.n;
        let mut blocks = Vec::new();
        let (mut var, mut start) = (0, 0);
        while start < n {
            let len = block_len.min(n - start);
            let b = blocks.len();
            let last = start + len == n;
            let nx = if b == 0 { 0 } else { NE };
            let soft_from = if b == 0 { 1 } else { 0 };
            let soft_to = if last { len } else { len - 1 };
            let n_soft = if NS == 0 || soft_to < soft_from {
                0
            } else {
                soft_to - soft_from + 1
            };
            let slack = var + nx + len * NU;
            blocks.push(Block {
                start,
                len,
                var,
                nx,
                soft_from,
                soft_to: if n_soft == 0 { 0 } else { soft_to },
                slack,
                row: 0,
            });
            var = slack + n_soft * NS;
            start += len;
        }
        let n_var = var;
        let n_eq = (blocks.len() - 1) * NE;
        let mut row = n_eq;
        for blk in &mut blocks {
            blk.row = row;
            row += blk.len * 2 * (NU + NC) + Assembly::<NE, NU>::soft_stages::<NS>(blk) * 3 * NS;
        }
        let n_rows = row;
        let longest = blocks.iter().map(|b| b.len).max().unwrap_or(1);
        let nl = NE + longest * NU;
        let scratch = Scratch {
            h: vec![0.0; nl * nl],
            g: vec![0.0; nl],
            p: vec![SMatrix::zeros(); longest + 1],
            pv: vec![SVector::zeros(); longest + 1],
            gamma: vec![SVector::zeros(); longest + 1],
            phi: SMatrix::zeros(),
            gam: vec![SMatrix::zeros(); longest],
        };
        let mut asm = Assembly {
            blocks,
            n_var,
            p_perm: Vec::new(),
            a_perm: Vec::new(),
            p_vals: Vec::new(),
            a_vals: Vec::new(),
            q: vec![0.0; n_var],
            bvec: vec![0.0; n_rows],
            scratch,
        };
        // Structure from one assembly in pattern mode, then the CSC order.
        let (mut pp, mut pa) = (Pattern(Vec::new()), Pattern(Vec::new()));
        asm.assemble(pattern, &mut pp, &mut pa, true);
        let (p_csc, p_perm) = csc(n_var, &pp.0);
        let (a_csc, a_perm) = csc(n_var, &pa.0);
        asm.p_vals = vec![0.0; p_csc.1.len()];
        asm.a_vals = vec![0.0; a_csc.1.len()];
        asm.p_perm = p_perm;
        asm.a_perm = a_perm;
        asm.fill(nominal);
        let p_csc = CscMatrix::new(n_var, n_var, p_csc.0, p_csc.1, asm.p_vals.clone());
        let a_csc = CscMatrix::new(n_rows, n_var, a_csc.0, a_csc.1, asm.a_vals.clone());
        let mut cones = Vec::new();
        if n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_eq));
        }
        cones.push(SupportedConeT::NonnegativeConeT(n_rows - n_eq));
        let s = DefaultSettings {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            max_iter: settings.max_iterations,
            time_limit: f64::INFINITY,
            tol_gap_abs: settings.complementarity_tolerance,
            tol_gap_rel: settings.complementarity_tolerance,
            tol_feas: settings.primal_tolerance,
            iterative_refinement_enable: settings.iterative_refinement,
            max_threads: 1,
            ..DefaultSettings::default()
        };
        let solver = DefaultSolver::new(&p_csc, &asm.q, &a_csc, &asm.bvec, &cones, s)
            .map_err(|e| NmpcError::Solver(e.to_string()))?;
        // The deadline is ours, not Clarabel's: 0.11.1 reports, and limits,
        // the sum of every timer it ever started, which grows from solve to
        // solve. A termination callback reads our clock instead.
        let mut solver = solver;
        let epoch = Instant::now();
        let deadline_ns = Arc::new(AtomicU64::new(u64::MAX));
        let seen = Arc::clone(&deadline_ns);
        solver.set_termination_callback(move |_info: &DefaultInfo<f64>| {
            epoch.elapsed().as_nanos() as u64 > seen.load(Ordering::Relaxed)
        });
        Ok(Self {
            asm,
            solver,
            epoch,
            deadline_ns,
        })
    }

    /// Number of QP variables.
    pub(crate) fn variables(&self) -> usize {
        self.asm.n_var
    }

    /// Condenses `ocp`, updates the solver's data, solves within
    /// `time_limit_s`, and writes the input steps into `du`.
    pub(crate) fn solve(
        &mut self,
        ocp: &OcpQp<NE, NU, NC, NS>,
        du: &mut [SVector<f64, NU>],
        time_limit_s: f64,
    ) -> Result<QpOutcome, NmpcError> {
        let asm = &mut self.asm;
        let dropped = asm.fill(ocp);
        let upd = |e: clarabel::solver::DataUpdateError| NmpcError::Solver(e.to_string());
        self.solver.update_P(&asm.p_vals).map_err(upd)?;
        self.solver.update_A(&asm.a_vals).map_err(upd)?;
        self.solver.update_q(&asm.q).map_err(upd)?;
        self.solver.update_b(&asm.bvec).map_err(upd)?;
        let started = Instant::now();
        let now_ns = self.epoch.elapsed().as_nanos() as u64;
        let limit_ns = (time_limit_s * 1e9).min(u64::MAX as f64 / 2.0) as u64;
        self.deadline_ns
            .store(now_ns.saturating_add(limit_ns), Ordering::Relaxed);
        self.solver.solve();
        let solve_time_s = started.elapsed().as_secs_f64();
        let sol = &self.solver.solution;
        for blk in &asm.blocks {
            for i in 0..blk.len {
                let o = blk.var + blk.nx + i * NU;
                du[blk.start + i] = SVector::from_fn(|r, _| sol.x[o + r]);
            }
        }
        Ok(QpOutcome {
            status: sol.status,
            structure_ok: dropped == 0.0,
            iterations: sol.iterations,
            solve_time_s,
        })
    }
}

impl<const NE: usize, const NU: usize> Assembly<NE, NU> {
    fn soft_stages<const NS: usize>(b: &Block) -> usize {
        if NS == 0 || b.soft_to < b.soft_from {
            0
        } else {
            b.soft_to - b.soft_from + 1
        }
    }

    /// Writes the values of `ocp`; returns the largest value that fell
    /// outside the pattern (0 when the structure held).
    fn fill<const NC: usize, const NS: usize>(&mut self, ocp: &OcpQp<NE, NU, NC, NS>) -> f64 {
        let (mut p_vals, mut a_vals) = (
            std::mem::take(&mut self.p_vals),
            std::mem::take(&mut self.a_vals),
        );
        let (p_perm, a_perm) = (
            std::mem::take(&mut self.p_perm),
            std::mem::take(&mut self.a_perm),
        );
        let dropped = {
            let mut ps = Values {
                perm: &p_perm,
                vals: &mut p_vals,
                k: 0,
                dropped: 0.0,
            };
            let mut as_ = Values {
                perm: &a_perm,
                vals: &mut a_vals,
                k: 0,
                dropped: 0.0,
            };
            self.assemble(ocp, &mut ps, &mut as_, false);
            ps.dropped.max(as_.dropped)
        };
        (self.p_vals, self.a_vals, self.p_perm, self.a_perm) = (p_vals, a_vals, p_perm, a_perm);
        dropped
    }

    /// Emits P (upper triangle) and A in a fixed order, and fills q and b.
    fn assemble<const NC: usize, const NS: usize>(
        &mut self,
        ocp: &OcpQp<NE, NU, NC, NS>,
        ps: &mut impl Sink,
        as_: &mut impl Sink,
        structural: bool,
    ) {
        // In the pattern run every row is on, whatever its bound.
        let row_of = |bound: f64| {
            if structural {
                (1.0, 0.0)
            } else {
                row_of(bound)
            }
        };
        let nb = self.blocks.len();
        for bi in 0..nb {
            let blk = self.blocks[bi].clone();
            let last = bi + 1 == nb;
            self.condense_block(ocp, &blk, last);
            let sc = &self.scratch;
            let nl = blk.nx + blk.len * NU;
            // Cost.
            for c in 0..nl {
                for r in 0..=c {
                    ps.put(blk.var + r, blk.var + c, 2.0 * sc.h[r * nl + c]);
                }
                self.q[blk.var + c] = 2.0 * sc.g[c];
            }
            let (rho1, rho2) = ocp.slack_penalty;
            for s in 0..Self::soft_stages::<NS>(&blk) * NS {
                ps.put(blk.slack + s, blk.slack + s, 2.0 * rho2);
                self.q[blk.slack + s] = rho1;
            }
            // Continuity with the next block: x_next - Phi x_s - sum Gamma_i u_i = gamma_m.
            if !last {
                let row0 = bi * NE;
                let next = self.blocks[bi + 1].var;
                for r in 0..NE {
                    for c in 0..blk.nx {
                        as_.put(row0 + r, blk.var + c, -sc.phi[(r, c)]);
                    }
                    for i in 0..blk.len {
                        for c in 0..NU {
                            as_.put(row0 + r, blk.var + blk.nx + i * NU + c, -sc.gam[i][(r, c)]);
                        }
                    }
                    as_.put(row0 + r, next + r, 1.0);
                    self.bvec[row0 + r] = sc.gamma[blk.len][r];
                }
            }
            // Inputs: box and general constraints, upper then lower.
            let mut r = blk.row;
            for i in 0..blk.len {
                let k = blk.start + i;
                let col = blk.var + blk.nx + i * NU;
                for (sign, bound) in [(1.0, &ocp.du_hi[k]), (-1.0, &ocp.du_lo[k])] {
                    for c in 0..NU {
                        let (on, rhs) = row_of(sign * bound[c]);
                        as_.put(r, col + c, on * sign);
                        self.bvec[r] = rhs;
                        r += 1;
                    }
                }
                for (sign, bound) in [(1.0, &ocp.cu_hi[k]), (-1.0, &ocp.cu_lo[k])] {
                    for i in 0..NC {
                        let (on, rhs) = row_of(sign * bound[i]);
                        for c in 0..NU {
                            as_.put(r, col + c, on * sign * ocp.cu[(i, c)]);
                        }
                        self.bvec[r] = rhs;
                        r += 1;
                    }
                }
            }
            // Soft state rows: S dx_j - s <= hi, -S dx_j - s <= -lo, -s <= 0.
            for (n_soft, j) in (blk.soft_from..=blk.soft_to)
                .take(Self::soft_stages::<NS>(&blk))
                .enumerate()
            {
                let k = blk.start + j;
                let s_mat = &ocp.s[k];
                let offset = s_mat * self.scratch.gamma[j];
                // Coefficients of dx_j on the block's variables, backwards from S.
                let slack0 = blk.slack + n_soft * NS;
                for (sign, bound) in [(1.0, &ocp.s_hi[k]), (-1.0, &ocp.s_lo[k])] {
                    let mut t = *s_mat;
                    let on: [(f64, f64); NS] =
                        core::array::from_fn(|i| row_of(sign * (bound[i] - offset[i])));
                    for i in (0..j).rev() {
                        let coef = t * ocp.b[blk.start + i];
                        for (q, &(scale, _)) in on.iter().enumerate() {
                            for c in 0..NU {
                                as_.put(
                                    r + q,
                                    blk.var + blk.nx + i * NU + c,
                                    scale * sign * coef[(q, c)],
                                );
                            }
                        }
                        t *= ocp.a[blk.start + i];
                    }
                    for (q, &(scale, rhs)) in on.iter().enumerate() {
                        for c in 0..blk.nx {
                            as_.put(r + q, blk.var + c, scale * sign * t[(q, c)]);
                        }
                        as_.put(r + q, slack0 + q, -scale);
                        self.bvec[r + q] = rhs;
                    }
                    r += NS;
                }
                for q in 0..NS {
                    as_.put(r + q, slack0 + q, -1.0);
                    self.bvec[r + q] = 0.0;
                }
                r += NS;
            }
        }
    }

    /// Condensed Hessian `h`, gradient `g`, continuity map (`phi`, `gam`) and
    /// affine state offsets `gamma` of one block (see the module docs).
    fn condense_block<const NC: usize, const NS: usize>(
        &mut self,
        ocp: &OcpQp<NE, NU, NC, NS>,
        blk: &Block,
        last: bool,
    ) {
        let m = blk.len;
        let s0 = blk.start;
        let sc = &mut self.scratch;
        let a = |i: usize| &ocp.a[s0 + i];
        let b = |i: usize| &ocp.b[s0 + i];
        // State weights on local stages 0..=m: the start state's own cost
        // belongs here unless it is the fixed dx_0; the end state's only in
        // the last block (elsewhere it is the next block's start).
        let w = |j: usize| -> (SMatrix<f64, NE, NE>, SVector<f64, NE>) {
            let has = (j == 0 && blk.nx > 0) || (j > 0 && j < m) || (j == m && last);
            if has {
                (ocp.w[s0 + j], ocp.wq[s0 + j])
            } else {
                (SMatrix::zeros(), SVector::zeros())
            }
        };
        // Forward: affine parts of the states.
        sc.gamma[0] = if blk.nx == 0 {
            ocp.dx0
        } else {
            SVector::zeros()
        };
        for j in 0..m {
            sc.gamma[j + 1] = a(j) * sc.gamma[j] + ocp.c[s0 + j];
        }
        // Backward: P_i = W_{i+1} + A_{i+1}' P_{i+1} A_{i+1}, p_i likewise.
        let (wm, wqm) = w(m);
        sc.p[m - 1] = wm;
        sc.pv[m - 1] = wm * sc.gamma[m] + wqm;
        for i in (0..m - 1).rev() {
            let (wi, wqi) = w(i + 1);
            let ai = a(i + 1);
            sc.p[i] = wi + ai.transpose() * sc.p[i + 1] * ai;
            sc.pv[i] = wi * sc.gamma[i + 1] + wqi + ai.transpose() * sc.pv[i + 1];
        }
        let nl = blk.nx + m * NU;
        let ux = |i: usize| blk.nx + i * NU;
        sc.h[..nl * nl].iter_mut().for_each(|v| *v = 0.0);
        let put = |h: &mut [f64],
                   r0: usize,
                   c0: usize,
                   blockm: &dyn Fn(usize, usize) -> f64,
                   rows: usize,
                   cols: usize| {
            for r in 0..rows {
                for c in 0..cols {
                    let v = blockm(r, c);
                    h[(r0 + r) * nl + c0 + c] = v;
                    h[(c0 + c) * nl + r0 + r] = v;
                }
            }
        };
        for i in 0..m {
            // Diagonal and below-diagonal input blocks.
            let hii = b(i).transpose() * sc.p[i] * b(i) + ocp.r;
            put(&mut sc.h, ux(i), ux(i), &|r, c| hii[(r, c)], NU, NU);
            let mut gmat = *b(i);
            for l in i + 1..m {
                gmat = a(l) * gmat;
                let hli = b(l).transpose() * (sc.p[l] * gmat);
                put(&mut sc.h, ux(l), ux(i), &|r, c| hli[(r, c)], NU, NU);
            }
            let gi = b(i).transpose() * sc.pv[i] + ocp.rq[s0 + i];
            for r in 0..NU {
                sc.g[ux(i) + r] = gi[r];
            }
        }
        if blk.nx > 0 {
            let (w0, wq0) = w(0);
            let hxx = w0 + a(0).transpose() * sc.p[0] * a(0);
            put(&mut sc.h, 0, 0, &|r, c| hxx[(r, c)], NE, NE);
            let mut phi = SMatrix::<f64, NE, NE>::identity();
            for i in 0..m {
                phi = a(i) * phi;
                let hux = b(i).transpose() * sc.p[i] * phi;
                put(&mut sc.h, ux(i), 0, &|r, c| hux[(r, c)], NU, NE);
            }
            let gx = wq0 + a(0).transpose() * sc.pv[0];
            for r in 0..NE {
                sc.g[r] = gx[r];
            }
        }
        // Continuity map: x_end = phi x_s + sum_i gam_i u_i + gamma_m.
        let mut t = SMatrix::<f64, NE, NE>::identity();
        for i in (0..m).rev() {
            sc.gam[i] = t * b(i);
            t *= a(i);
        }
        sc.phi = t;
    }
}

/// CSC structure of the entries `(row, col)` and, for each entry in emission
/// order, its position in the CSC value array.
#[allow(clippy::type_complexity)]
fn csc(n: usize, entries: &[Option<(usize, usize)>]) -> ((Vec<usize>, Vec<usize>), Vec<usize>) {
    let mut order: Vec<usize> = (0..entries.len())
        .filter(|&i| entries[i].is_some())
        .collect();
    order.sort_by_key(|&i| entries[i].map(|(r, c)| (c, r)));
    let mut colptr = vec![0; n + 1];
    let mut rowval = Vec::with_capacity(order.len());
    let mut perm = vec![DROPPED; entries.len()];
    for (pos, &i) in order.iter().enumerate() {
        let (r, c) = entries[i].expect("filtered");
        colptr[c + 1] += 1;
        rowval.push(r);
        perm[i] = pos;
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    ((colptr, rowval), perm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// A random-ish OCP with loose bounds: the QP's minimiser must be the
    /// unconstrained one, found here from the cost function alone.
    fn ocp(n: usize) -> OcpQp<3, 2, 0, 0> {
        let mut o = OcpQp::<3, 2, 0, 0>::new(n);
        let f = |k: usize, i: usize| ((k * 7 + i * 13) as f64 * 0.37).sin();
        for k in 0..n {
            o.a[k] =
                SMatrix::<f64, 3, 3>::from_fn(
                    |r, c| if r == c { 1.0 } else { 0.1 * f(k, r * 3 + c) },
                );
            o.b[k] = SMatrix::<f64, 3, 2>::from_fn(|r, c| 0.2 * f(k + 1, r * 2 + c));
            o.c[k] = SVector::<f64, 3>::from_fn(|r, _| 0.05 * f(k + 2, r));
            o.rq[k] = SVector::<f64, 2>::from_fn(|r, _| 0.1 * f(k + 3, r));
            o.du_lo[k] = SVector::repeat(-1e3);
            o.du_hi[k] = SVector::repeat(1e3);
        }
        for k in 0..=n {
            o.w[k] = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::<f64, 3>::new(1.0, 2.0, 0.5))
                * (1.0 + 0.1 * k as f64);
            o.wq[k] = SVector::<f64, 3>::from_fn(|r, _| 0.3 * f(k + 4, r));
        }
        o.r = SMatrix::<f64, 2, 2>::new(0.5, 0.1, 0.1, 0.3);
        o.dx0 = SVector::<f64, 3>::new(0.3, -0.2, 0.1);
        o
    }

    #[test]
    fn every_block_length_finds_the_unconstrained_minimiser() {
        let n = 6;
        let o = ocp(n);
        let nv = 2 * n;
        let cost = |z: &DMatrix<f64>| {
            let du: Vec<SVector<f64, 2>> = (0..n)
                .map(|k| SVector::<f64, 2>::new(z[2 * k], z[2 * k + 1]))
                .collect();
            let mut dx = vec![SVector::<f64, 3>::zeros(); n + 1];
            o.rollout(&du, &mut dx);
            o.cost(&dx, &du)
        };
        let e = |i: usize| DMatrix::from_fn(nv, 1, |r, _| if r == i { 1.0 } else { 0.0 });
        let zero = DMatrix::zeros(nv, 1);
        let j0 = cost(&zero);
        let h = DMatrix::from_fn(nv, nv, |i, j| {
            cost(&(e(i) + e(j))) - cost(&e(i)) - cost(&e(j)) + j0
        });
        let g = DMatrix::from_fn(nv, 1, |i, _| 0.5 * (cost(&e(i)) - cost(&(-e(i)))));
        let z = h.clone().lu().solve(&(-g)).unwrap();
        for m in 1..=n {
            let mut qp = ClarabelQp::new(
                &o,
                &o,
                m,
                &SolverSettings {
                    primal_tolerance: 1e-10,
                    complementarity_tolerance: 1e-10,
                    ..SolverSettings::default()
                },
            )
            .unwrap();
            let mut du = vec![SVector::<f64, 2>::zeros(); n];
            let out = qp.solve(&o, &mut du, f64::INFINITY).unwrap();
            assert_eq!(out.status, SolverStatus::Solved, "block length {m}");
            for k in 0..n {
                for r in 0..2 {
                    assert!(
                        (du[k][r] - z[2 * k + r]).abs() < 1e-6,
                        "m {m} k {k}: {} vs {}",
                        du[k][r],
                        z[2 * k + r]
                    );
                }
            }
        }
    }
}

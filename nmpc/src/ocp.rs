//! The optimal-control QP of one SQP iteration, stage by stage.
//!
//! In error coordinates around the linearisation trajectory `(x̄, ū)`:
//! minimise `sum_{k=1..N} (dx' W_k dx + 2 w_k' dx) + sum_{k<N} (du' R du + 2 r_k' du)`
//! subject to `dx_{k+1} = A_k dx_k + B_k du_k + c_k`, `dx_0` given, input
//! bounds on `du_k` and soft bounds on `S_k dx_k`.

use nalgebra::{SMatrix, SVector};

/// Stage data, allocated once for a horizon and overwritten each iteration.
#[derive(Debug, Clone)]
pub struct OcpQp<const NE: usize, const NU: usize, const NC: usize, const NS: usize> {
    /// Horizon N.
    pub n: usize,
    /// `A_k`, `k < N`.
    pub a: Vec<SMatrix<f64, NE, NE>>,
    /// `B_k`, `k < N`.
    pub b: Vec<SMatrix<f64, NE, NU>>,
    /// Defects `c_k = f(x̄_k, ū_k) ⊟ x̄_{k+1}`, `k < N`.
    pub c: Vec<SVector<f64, NE>>,
    /// State Hessians `W_k`, `k <= N` (index 0 unused: `dx_0` is fixed).
    pub w: Vec<SMatrix<f64, NE, NE>>,
    /// State gradients `w_k`, `k <= N`.
    pub wq: Vec<SVector<f64, NE>>,
    /// Input Hessian R (the same at every stage).
    pub r: SMatrix<f64, NU, NU>,
    /// Input gradients `r_k`, `k < N`.
    pub rq: Vec<SVector<f64, NU>>,
    /// Box on `du_k`: lower, upper.
    pub du_lo: Vec<SVector<f64, NU>>,
    /// See `du_lo`.
    pub du_hi: Vec<SVector<f64, NU>>,
    /// General input constraint matrix C.
    pub cu: SMatrix<f64, NC, NU>,
    /// Bounds on `C du_k`.
    pub cu_lo: Vec<SVector<f64, NC>>,
    /// See `cu_lo`.
    pub cu_hi: Vec<SVector<f64, NC>>,
    /// Soft-constraint rows `S_k` on `dx_k`, `k <= N` (index 0 unused).
    pub s: Vec<SMatrix<f64, NS, NE>>,
    /// Soft bounds on `S_k dx_k`.
    pub s_lo: Vec<SVector<f64, NS>>,
    /// See `s_lo`.
    pub s_hi: Vec<SVector<f64, NS>>,
    /// Slack penalties: linear, quadratic.
    pub slack_penalty: (f64, f64),
    /// The initial error `dx_0`.
    pub dx0: SVector<f64, NE>,
}

impl<const NE: usize, const NU: usize, const NC: usize, const NS: usize> OcpQp<NE, NU, NC, NS> {
    /// Zeroed data for a horizon of `n` stages.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            a: vec![SMatrix::zeros(); n],
            b: vec![SMatrix::zeros(); n],
            c: vec![SVector::zeros(); n],
            w: vec![SMatrix::zeros(); n + 1],
            wq: vec![SVector::zeros(); n + 1],
            r: SMatrix::identity(),
            rq: vec![SVector::zeros(); n],
            du_lo: vec![SVector::repeat(-1.0); n],
            du_hi: vec![SVector::repeat(1.0); n],
            cu: SMatrix::zeros(),
            cu_lo: vec![SVector::repeat(-1.0); n],
            cu_hi: vec![SVector::repeat(1.0); n],
            s: vec![SMatrix::zeros(); n + 1],
            s_lo: vec![SVector::repeat(-1.0); n + 1],
            s_hi: vec![SVector::repeat(1.0); n + 1],
            slack_penalty: (0.0, 1.0),
            dx0: SVector::zeros(),
        }
    }

    /// Objective value of a trajectory `(dx, du)` (without the slacks).
    pub fn cost(&self, dx: &[SVector<f64, NE>], du: &[SVector<f64, NU>]) -> f64 {
        let mut j = 0.0;
        for k in 1..=self.n {
            j += dx[k].dot(&(self.w[k] * dx[k])) + 2.0 * self.wq[k].dot(&dx[k]);
        }
        for k in 0..self.n {
            j += du[k].dot(&(self.r * du[k])) + 2.0 * self.rq[k].dot(&du[k]);
        }
        j
    }

    /// States of the linear dynamics from `dx_0` under the inputs `du`.
    pub fn rollout(&self, du: &[SVector<f64, NU>], dx: &mut [SVector<f64, NE>]) {
        dx[0] = self.dx0;
        for k in 0..self.n {
            dx[k + 1] = self.a[k] * dx[k] + self.b[k] * du[k] + self.c[k];
        }
    }
}

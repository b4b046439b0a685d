//! The controller: SQP real-time iteration around the shifted previous plan.

use std::time::Instant;

use nalgebra::{SMatrix, SVector};

use crate::qp::ClarabelQp;
use crate::{DiscreteModel, NmpcConfig, NmpcError, OcpQp, SqpMode};

/// References over the horizon: `N + 1` states and `N` inputs.
#[derive(Debug, Clone, Copy)]
pub struct Reference<'a, const NX: usize, const NU: usize> {
    /// State references `r_0 ... r_N` (the "prescient" platform prediction).
    pub states: &'a [SVector<f64, NX>],
    /// Input references (e.g. hover), `N` of them.
    pub inputs: &'a [SVector<f64, NU>],
}

/// Why a tick fell back instead of using a fresh solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fallback {
    /// The QP solver reported infeasibility, a numerical error or no progress.
    SolverFailed,
    /// The QP hit its time or iteration limit.
    Limit,
    /// The model or the QP produced a non-finite number.
    NonFinite,
}

/// The state of a tick's result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickStatus {
    /// Every QP of the tick solved to tolerance.
    Solved,
    /// The last QP solved to reduced accuracy (Clarabel's "almost solved").
    SolvedInaccurate,
    /// The SQP iteration stopped at the tick deadline with a usable iterate.
    Deadline,
    /// No fresh solution: the shifted previous plan is applied (or, on the
    /// first tick, the fallback input).
    Fallback(Fallback),
}

/// What one tick returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput<const NU: usize> {
    /// The input to apply now (never NaN).
    pub input: SVector<f64, NU>,
    /// How the tick ended.
    pub status: TickStatus,
    /// SQP iterations (QPs) this tick ran.
    pub sqp_iterations: usize,
    /// Interior-point iterations over those QPs.
    pub qp_iterations: u32,
    /// Time in the QP solver, s.
    pub qp_time_s: f64,
    /// Time of the whole tick (shift, linearise, condense, solve), s.
    pub tick_time_s: f64,
}

/// A nonlinear MPC on a [`DiscreteModel`], solving one (or more) QPs per
/// tick with Clarabel. Built once; a tick reuses every buffer.
pub struct Nmpc<
    M,
    const NX: usize,
    const NE: usize,
    const NU: usize,
    const NC: usize,
    const NS: usize,
> {
    model: M,
    config: NmpcConfig<NE, NU, NC, NS>,
    ocp: OcpQp<NE, NU, NC, NS>,
    qp: ClarabelQp<NE, NU, NC, NS>,
    xs: Vec<SVector<f64, NX>>,
    us: Vec<SVector<f64, NU>>,
    xs_backup: Vec<SVector<f64, NX>>,
    us_backup: Vec<SVector<f64, NU>>,
    dx: Vec<SVector<f64, NE>>,
    du: Vec<SVector<f64, NU>>,
    soft_lo: Vec<SVector<f64, NS>>,
    soft_hi: Vec<SVector<f64, NS>>,
    fallback_input: SVector<f64, NU>,
    first_tick_sqp: SqpMode,
    initialized: bool,
}

impl<M, const NX: usize, const NE: usize, const NU: usize, const NC: usize, const NS: usize>
    Nmpc<M, NX, NE, NU, NC, NS>
where
    M: DiscreteModel<NX, NE, NU>,
{
    /// Validates the configuration and builds the QP solver once.
    /// `fallback_input` (e.g. hover thrust) is applied when a tick fails
    /// before any plan exists.
    pub fn new(
        model: M,
        config: NmpcConfig<NE, NU, NC, NS>,
        fallback_input: SVector<f64, NU>,
    ) -> Result<Self, NmpcError> {
        config.validate()?;
        if fallback_input.iter().any(|v| !v.is_finite()) {
            return Err(NmpcError::NonFinite("fallback input"));
        }
        let n = config.horizon;
        let mut ocp = OcpQp::new(n);
        ocp.r = config.input_weight;
        ocp.cu = config.input_constraint.matrix;
        ocp.slack_penalty = (
            config.soft_constraint.linear_penalty,
            config.soft_constraint.quadratic_penalty,
        );
        for k in 0..=n {
            ocp.w[k] = if k == n {
                config.terminal_weight
            } else {
                config.state_weight
            };
        }
        let qp = ClarabelQp::new(&ocp, config.block_length(), &config.solver)?;
        Ok(Self {
            model,
            config,
            ocp,
            qp,
            xs: vec![SVector::zeros(); n + 1],
            us: vec![fallback_input; n],
            xs_backup: vec![SVector::zeros(); n + 1],
            us_backup: vec![fallback_input; n],
            dx: vec![SVector::zeros(); n + 1],
            du: vec![SVector::zeros(); n],
            soft_lo: vec![SVector::repeat(f64::NEG_INFINITY); n + 1],
            soft_hi: vec![SVector::repeat(f64::INFINITY); n + 1],
            fallback_input,
            first_tick_sqp: SqpMode::Converge {
                max_iterations: 10,
                tol: 1e-6,
            },
            initialized: false,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &NmpcConfig<NE, NU, NC, NS> {
        &self.config
    }

    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Number of QP variables (depends on the condensing mode).
    pub fn qp_variables(&self) -> usize {
        self.qp.variables()
    }

    /// SQP iterations on the first tick, when there is no plan to warm from.
    /// Default: converge, at most 10 iterations, to `max |du| < 1e-6`.
    pub fn set_first_tick_sqp(&mut self, mode: SqpMode) {
        self.first_tick_sqp = mode;
    }

    /// Sets the soft-constraint bounds on `S e_k` at stage `k` (1..=N) for
    /// the coming ticks (e.g. the deck's predicted height under the vehicle).
    pub fn set_soft_bounds(
        &mut self,
        k: usize,
        lower: SVector<f64, NS>,
        upper: SVector<f64, NS>,
    ) -> Result<(), NmpcError> {
        if k == 0 || k > self.config.horizon {
            return Err(NmpcError::InvalidConstraint(
                "soft bounds apply to stages 1..=N",
            ));
        }
        if lower.iter().chain(upper.iter()).any(|v| v.is_nan())
            || lower.iter().zip(upper.iter()).any(|(l, u)| l > u)
        {
            return Err(NmpcError::InvalidConstraint(
                "soft bounds need lower <= upper, no NaN",
            ));
        }
        self.soft_lo[k] = lower;
        self.soft_hi[k] = upper;
        Ok(())
    }

    /// The predicted states of the current plan, `x_0 ... x_N`.
    pub fn predicted_states(&self) -> &[SVector<f64, NX>] {
        &self.xs
    }

    /// The planned inputs, `u_0 ... u_{N-1}`.
    pub fn predicted_inputs(&self) -> &[SVector<f64, NU>] {
        &self.us
    }

    /// The QP data of the last iteration (for inspection and tests).
    pub fn last_qp(&self) -> &OcpQp<NE, NU, NC, NS> {
        &self.ocp
    }

    /// Forgets the plan: the next tick starts cold.
    pub fn reset(&mut self) {
        self.initialized = false;
    }

    /// One control tick from the measured (estimated) state `x0`.
    ///
    /// Shifts the previous plan, then runs SQP iterations (one in real-time
    /// mode), each linearising along the plan, condensing and solving one
    /// QP. Bad input is an error and changes nothing; a solver failure or a
    /// non-finite intermediate is not an error: the shifted previous plan
    /// (or the fallback input) is applied and the status says so.
    pub fn tick(
        &mut self,
        x0: &SVector<f64, NX>,
        reference: &Reference<'_, NX, NU>,
    ) -> Result<TickOutput<NU>, NmpcError> {
        let started = Instant::now();
        let n = self.config.horizon;
        if x0.iter().any(|v| !v.is_finite()) {
            return Err(NmpcError::NonFinite("initial state"));
        }
        check_len("state reference", reference.states.len(), n + 1)?;
        check_len("input reference", reference.inputs.len(), n)?;
        if reference
            .states
            .iter()
            .flat_map(|x| x.iter())
            .chain(reference.inputs.iter().flat_map(|u| u.iter()))
            .any(|v| !v.is_finite())
        {
            return Err(NmpcError::NonFinite("reference"));
        }
        let mode = if self.initialized {
            self.shift();
            self.config.sqp
        } else {
            self.cold_start(x0, reference);
            self.first_tick_sqp
        };
        self.xs_backup.copy_from_slice(&self.xs);
        self.us_backup.copy_from_slice(&self.us);
        let (max_iter, tol) = match mode {
            SqpMode::RealTime => (1, 0.0),
            SqpMode::Converge {
                max_iterations,
                tol,
            } => (max_iterations, tol),
        };
        let mut out = TickOutput {
            input: self.us[0],
            status: TickStatus::Solved,
            sqp_iterations: 0,
            qp_iterations: 0,
            qp_time_s: 0.0,
            tick_time_s: 0.0,
        };
        let deadline = self.config.solver.time_limit_s;
        for _ in 0..max_iter {
            if out.sqp_iterations > 0 && started.elapsed().as_secs_f64() > deadline {
                out.status = TickStatus::Deadline;
                break;
            }
            match self.iterate(x0, reference) {
                Ok((outcome, step)) => {
                    out.sqp_iterations += 1;
                    out.qp_iterations += outcome.iterations;
                    out.qp_time_s += outcome.solve_time_s;
                    if outcome.status == clarabel::solver::SolverStatus::AlmostSolved {
                        out.status = TickStatus::SolvedInaccurate;
                    }
                    if step < tol {
                        break;
                    }
                }
                Err(reason) => {
                    self.xs.copy_from_slice(&self.xs_backup);
                    self.us.copy_from_slice(&self.us_backup);
                    out.status = TickStatus::Fallback(reason);
                    break;
                }
            }
        }
        self.initialized = true;
        out.input = if self.us[0].iter().all(|v| v.is_finite()) {
            self.us[0]
        } else {
            self.fallback_input
        };
        out.tick_time_s = started.elapsed().as_secs_f64();
        Ok(out)
    }

    fn cold_start(&mut self, x0: &SVector<f64, NX>, reference: &Reference<'_, NX, NU>) {
        self.us.copy_from_slice(reference.inputs);
        self.xs[0] = *x0;
        for k in 0..self.config.horizon {
            self.xs[k + 1] = self.model.step(&self.xs[k], &self.us[k]);
        }
        // A rollout that blows up is no plan: the reference is a better start.
        if self
            .xs
            .iter()
            .flat_map(|x| x.iter())
            .any(|v| !v.is_finite())
        {
            self.xs.copy_from_slice(reference.states);
            self.xs[0] = *x0;
        }
    }

    fn shift(&mut self) {
        let n = self.config.horizon;
        self.xs.rotate_left(1);
        self.us.rotate_left(1);
        // The last input is held (after the rotation it holds the old first one).
        if n >= 2 {
            self.us[n - 1] = self.us[n - 2];
        }
        self.xs[n] = self.model.step(&self.xs[n - 1], &self.us[n - 1]);
        if self.xs[n].iter().any(|v| !v.is_finite()) {
            self.xs[n] = self.xs[n - 1];
        }
    }

    /// One SQP iteration; returns the QP outcome and `max |du|`.
    fn iterate(
        &mut self,
        x0: &SVector<f64, NX>,
        reference: &Reference<'_, NX, NU>,
    ) -> Result<(crate::qp::QpOutcome, f64), crate::Fallback> {
        self.linearize(x0, reference);
        if !self.ocp_is_finite() {
            return Err(crate::Fallback::NonFinite);
        }
        let outcome = self
            .qp
            .solve(&self.ocp, &mut self.du)
            .map_err(|_| crate::Fallback::SolverFailed)?;
        use clarabel::solver::SolverStatus as S;
        match outcome.status {
            S::Solved | S::AlmostSolved => {}
            S::MaxIterations | S::MaxTime => return Err(crate::Fallback::Limit),
            _ => return Err(crate::Fallback::SolverFailed),
        }
        if self
            .du
            .iter()
            .flat_map(|d| d.iter())
            .any(|v| !v.is_finite())
        {
            return Err(crate::Fallback::NonFinite);
        }
        self.ocp.rollout(&self.du, &mut self.dx);
        let mut step: f64 = 0.0;
        for k in 0..=self.config.horizon {
            self.xs[k] = self.model.boxplus(&self.xs[k], &self.dx[k]);
            if k < self.config.horizon {
                self.us[k] += self.du[k];
                step = step.max(self.du[k].amax());
            }
        }
        if self
            .xs
            .iter()
            .flat_map(|x| x.iter())
            .any(|v| !v.is_finite())
        {
            return Err(crate::Fallback::NonFinite);
        }
        Ok((outcome, step))
    }

    fn linearize(&mut self, x0: &SVector<f64, NX>, reference: &Reference<'_, NX, NU>) {
        let n = self.config.horizon;
        let cfg = &self.config;
        let ocp = &mut self.ocp;
        ocp.dx0 = self.model.boxminus(x0, &self.xs[0]);
        for k in 0..n {
            let (next, a, b) = self.model.linearize(&self.xs[k], &self.us[k]);
            ocp.a[k] = a;
            ocp.b[k] = b;
            ocp.c[k] = self.model.boxminus(&next, &self.xs[k + 1]);
            ocp.rq[k] = cfg.input_weight * (self.us[k] - reference.inputs[k]);
            ocp.du_lo[k] = cfg.input_min - self.us[k];
            ocp.du_hi[k] = cfg.input_max - self.us[k];
            let cu = cfg.input_constraint.matrix * self.us[k];
            ocp.cu_lo[k] = cfg.input_constraint.lower - cu;
            ocp.cu_hi[k] = cfg.input_constraint.upper - cu;
        }
        for k in 1..=n {
            let e = self.model.boxminus(&self.xs[k], &reference.states[k]);
            let j = self.model.error_jacobian(&self.xs[k], &reference.states[k]);
            let q: &SMatrix<f64, NE, NE> = if k == n {
                &cfg.terminal_weight
            } else {
                &cfg.state_weight
            };
            let jq = j.transpose() * q;
            ocp.w[k] = jq * j;
            ocp.wq[k] = jq * e;
            let s = cfg.soft_constraint.matrix;
            ocp.s[k] = s * j;
            let se = s * e;
            ocp.s_lo[k] = self.soft_lo[k] - se;
            ocp.s_hi[k] = self.soft_hi[k] - se;
        }
    }

    fn ocp_is_finite(&self) -> bool {
        let o = &self.ocp;
        let m = |v: &[f64]| v.iter().all(|x| x.is_finite());
        m(o.dx0.as_slice())
            && o.a.iter().all(|a| m(a.as_slice()))
            && o.b.iter().all(|b| m(b.as_slice()))
            && o.c.iter().all(|c| m(c.as_slice()))
            && o.wq.iter().all(|w| m(w.as_slice()))
            && o.w.iter().all(|w| m(w.as_slice()))
    }
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), NmpcError> {
    if got == expected {
        Ok(())
    } else {
        Err(NmpcError::WrongLength {
            what,
            got,
            expected,
        })
    }
}

/// The body-rate setpoint the paper sends to PX4 from a torque command:
/// `w_d = w + J^-1 (tau - w x J w) Ts` (rad/s, body frame).
pub fn desired_body_rate(
    inertia: &SMatrix<f64, 3, 3>,
    inertia_inv: &SMatrix<f64, 3, 3>,
    rate: &SVector<f64, 3>,
    torque: &SVector<f64, 3>,
    ts_s: f64,
) -> SVector<f64, 3> {
    rate + inertia_inv * (torque - rate.cross(&(inertia * rate))) * ts_s
}

//! The controller: SQP real-time iteration around the shifted previous plan.

use std::time::Instant;

use nalgebra::{SMatrix, SVector};

use crate::Backend;
use crate::qp::ClarabelQp;
use crate::riccati::{RiccatiQp, RiccatiStatus};

/// The QP solver behind a controller.
enum QpSolver<const NE: usize, const NU: usize, const NC: usize, const NS: usize> {
    Clarabel(Box<ClarabelQp<NE, NU, NC, NS>>),
    Riccati(Box<RiccatiQp<NE, NU, NC, NS>>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum QpStatus {
    Solved,
    Inaccurate,
    Limit,
    Failed,
    StructureChanged,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct QpResult {
    status: QpStatus,
    iterations: u32,
    solve_time_s: f64,
}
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Fallback {
    /// The QP solver reported infeasibility, a numerical error or no progress.
    SolverFailed,
    /// The QP hit its time or iteration limit.
    Limit,
    /// The model or the QP produced a non-finite number.
    NonFinite,
    /// The linearisation had a nonzero where the model's declared Jacobian
    /// sparsity (fixed in the QP at construction) has none.
    StructureChanged,
}

/// The state of a tick's result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
    qp: QpSolver<NE, NU, NC, NS>,
    xs: Vec<SVector<f64, NX>>,
    us: Vec<SVector<f64, NU>>,
    xs_backup: Vec<SVector<f64, NX>>,
    us_backup: Vec<SVector<f64, NU>>,
    dx: Vec<SVector<f64, NE>>,
    du: Vec<SVector<f64, NU>>,
    soft_lo: Vec<SVector<f64, NS>>,
    soft_hi: Vec<SVector<f64, NS>>,
    fallback_input: SVector<f64, NU>,
    /// The infinite-horizon LQR gain at the nominal point: the fallback's
    /// feedback, `u = u_ref + K (x ⊟ r)`.
    lqr_gain: SMatrix<f64, NU, NE>,
    /// The horizon the ticks solve now (at most N; see [`crate::LoadShedding`]).
    horizon: usize,
    /// Measured tick time per stage, s: a fast-rising, slowly decaying average.
    stage_time_s: f64,
    initialized: bool,
}

impl<M, const NX: usize, const NE: usize, const NU: usize, const NC: usize, const NS: usize>
    Nmpc<M, NX, NE, NU, NC, NS>
where
    M: DiscreteModel<NX, NE, NU>,
{
    /// Validates the configuration and builds the QP solver once.
    ///
    /// The QP's sparsity comes from the model's declared Jacobian pattern
    /// and the weights; its scaling (Clarabel's equilibration, fixed for the
    /// solver's life) from the linearisation at `(nominal_state,
    /// nominal_input)`, e.g. hover. `nominal_input` is also the fallback
    /// applied when a tick fails before any plan exists.
    pub fn new(
        model: M,
        config: NmpcConfig<NE, NU, NC, NS>,
        nominal_state: SVector<f64, NX>,
        nominal_input: SVector<f64, NU>,
    ) -> Result<Self, NmpcError> {
        config.validate()?;
        if M::ERROR_JACOBIAN_BLOCK.is_some_and(|(first, len)| len == 0 || first + len > NE) {
            return Err(NmpcError::InvalidSetting(
                "the model's error Jacobian block must be non-empty and lie within the error state",
            ));
        }
        if nominal_input
            .iter()
            .chain(nominal_state.iter())
            .any(|v| !v.is_finite())
        {
            return Err(NmpcError::NonFinite("nominal state or input"));
        }
        let n = config.horizon;
        let mut ocp = OcpQp::new(n);
        ocp.r = config.input_weight;
        ocp.cu = config.input_constraint.matrix;
        ocp.slack_penalty = (
            config.soft_constraint.linear_penalty,
            config.soft_constraint.quadratic_penalty,
        );
        let xs = vec![nominal_state; n + 1];
        let us = vec![nominal_input; n];
        nominal_linearization(&model, &config, &mut ocp, &xs, &us);
        if !ocp_finite(&ocp) {
            return Err(NmpcError::NonFinite("linearisation at the nominal point"));
        }
        let pattern = pattern_ocp(&model, &config);
        let qp = match config.backend {
            Backend::Clarabel => QpSolver::Clarabel(Box::new(ClarabelQp::new(
                &pattern,
                &ocp,
                config.block_length(),
                &config.solver,
            )?)),
            Backend::Riccati => {
                QpSolver::Riccati(Box::new(RiccatiQp::new(n, &config.solver, &pattern.a[0])))
            }
        };
        let fallback_input = nominal_input;
        let lqr_gain = lqr_gain(&model, &config, &nominal_state, &nominal_input);
        Ok(Self {
            model,
            config,
            ocp,
            qp,
            xs_backup: xs.clone(),
            us_backup: us.clone(),
            xs,
            us,
            dx: vec![SVector::zeros(); n + 1],
            du: vec![SVector::zeros(); n],
            soft_lo: vec![SVector::repeat(f64::NEG_INFINITY); n + 1],
            soft_hi: vec![SVector::repeat(f64::INFINITY); n + 1],
            fallback_input,
            lqr_gain,
            horizon: n,
            stage_time_s: 0.0,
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

    /// The model, to update its parameters between ticks (an estimated
    /// disturbance, a payload's mass). Its Jacobian sparsity must stay
    /// within the pattern declared at construction; a tick that finds
    /// otherwise falls back ([`Fallback::StructureChanged`]).
    pub fn model_mut(&mut self) -> &mut M {
        &mut self.model
    }

    /// Number of QP variables (for Clarabel, depends on the condensing mode).
    pub fn qp_variables(&self) -> usize {
        match &self.qp {
            QpSolver::Clarabel(q) => q.variables(),
            QpSolver::Riccati(_) => self.config.horizon * (NE + NU + NS),
        }
    }

    /// Whether a plan exists to warm the next tick from ([`Nmpc::warm_up`]
    /// or a tick made one; [`Nmpc::reset`] forgets it).
    pub fn is_warm(&self) -> bool {
        self.initialized
    }

    /// The horizon the ticks solve now: N, or less while ticks run late
    /// ([`crate::LoadShedding`]).
    pub fn active_horizon(&self) -> usize {
        self.horizon
    }

    /// The fallback's feedback gain: the infinite-horizon LQR of the model
    /// linearised at the nominal point with the stage weights (zero if its
    /// Riccati iteration did not converge).
    pub fn lqr_gain(&self) -> &SMatrix<f64, NU, NE> {
        &self.lqr_gain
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
        if let QpSolver::Riccati(r) = &mut self.qp {
            r.reset();
        }
    }

    /// One control tick from the measured (estimated) state `x0`.
    ///
    /// Shifts the previous plan, then runs SQP iterations (one in real-time
    /// mode), each linearising along the plan, condensing and solving one
    /// QP. Bad input is an error and changes nothing; a solver failure or a
    /// non-finite intermediate is not an error: the shifted previous plan
    /// (or the fallback input) is applied and the status says so.
    ///
    /// ```
    /// use nalgebra::{SMatrix, Vector1, Vector2};
    /// use nmpc::{Backend, Condensing, DiscreteModel, InputConstraint, Nmpc, NmpcConfig,
    ///            Reference, SoftConstraint, SolverSettings, SqpSettings, LoadShedding, TickStatus};
    ///
    /// struct DoubleIntegrator;
    /// impl DiscreteModel<2, 2, 1> for DoubleIntegrator {
    ///     fn step(&self, x: &Vector2<f64>, u: &Vector1<f64>) -> Vector2<f64> {
    ///         Vector2::new(x[0] + 0.1 * x[1], x[1] + 0.1 * u[0])
    ///     }
    ///     fn linearize(&self, x: &Vector2<f64>, u: &Vector1<f64>)
    ///         -> (Vector2<f64>, SMatrix<f64, 2, 2>, SMatrix<f64, 2, 1>) {
    ///         (self.step(x, u), SMatrix::<f64, 2, 2>::new(1.0, 0.1, 0.0, 1.0),
    ///          SMatrix::<f64, 2, 1>::new(0.0, 0.1))
    ///     }
    /// }
    /// let config = NmpcConfig {
    ///     horizon: 10,
    ///     state_weight: SMatrix::identity(),
    ///     input_weight: SMatrix::identity() * 0.1,
    ///     terminal_weight: SMatrix::identity() * 10.0,
    ///     input_min: Vector1::new(-1.0),
    ///     input_max: Vector1::new(1.0),
    ///     input_constraint: InputConstraint::<0, 1>::none(),
    ///     soft_constraint: SoftConstraint::<0, 2>::none(),
    ///     backend: Backend::default(),
    ///     condensing: Condensing::default(),
    ///     sqp: SqpSettings { tick_time_limit_s: 1.0, ..SqpSettings::default() },
    ///     shedding: LoadShedding::default(),
    ///     solver: SolverSettings { time_limit_s: 1.0, ..SolverSettings::default() },
    /// };
    /// let mut mpc = Nmpc::new(DoubleIntegrator, config, Vector2::zeros(), Vector1::zeros())?;
    /// let (states, inputs) = (vec![Vector2::zeros(); 11], vec![Vector1::zeros(); 10]);
    /// let reference = Reference { states: &states, inputs: &inputs };
    /// // Closed loop from 2 m out: each tick's first input is applied.
    /// let mut x = Vector2::new(2.0, 0.0);
    /// for _ in 0..100 {
    ///     let out = mpc.tick(&x, &reference)?;
    ///     assert!(matches!(out.status, TickStatus::Solved | TickStatus::SolvedInaccurate));
    ///     x = DoubleIntegrator.step(&x, &out.input);
    /// }
    /// assert!(x.norm() < 0.05);
    /// # Ok::<(), nmpc::NmpcError>(())
    /// ```
    pub fn tick(
        &mut self,
        x0: &SVector<f64, NX>,
        reference: &Reference<'_, NX, NU>,
    ) -> Result<TickOutput<NU>, NmpcError> {
        let started = Instant::now();
        self.check(x0, reference)?;
        let warm = self.initialized;
        let mode = if warm {
            self.shift();
            self.config.sqp.warm
        } else {
            self.cold_start(x0, reference);
            self.config.sqp.cold
        };
        let limits = (
            self.config.sqp.tick_time_limit_s,
            self.config.solver.time_limit_s,
        );
        let mut out = self.run_sqp(x0, reference, mode, started, limits);
        self.finish(x0, reference, &mut out);
        out.tick_time_s = started.elapsed().as_secs_f64();
        if warm {
            self.shed(out.tick_time_s);
        }
        Ok(out)
    }

    /// The cold solve, without a time limit: forgets the plan, then runs
    /// [`crate::SqpSettings::cold`] from `x0`, so that the next [`Nmpc::tick`]
    /// starts warm. Call it before flight and whenever the previous plan is
    /// of no use (a new task, a jump in the reference); a tick without a
    /// plan runs the same iterations, but within the tick's time limit.
    /// Errors as [`Nmpc::tick`].
    pub fn warm_up(
        &mut self,
        x0: &SVector<f64, NX>,
        reference: &Reference<'_, NX, NU>,
    ) -> Result<TickOutput<NU>, NmpcError> {
        let started = Instant::now();
        self.check(x0, reference)?;
        self.reset();
        self.cold_start(x0, reference);
        let cold = self.config.sqp.cold;
        let mut out = self.run_sqp(x0, reference, cold, started, (f64::INFINITY, f64::INFINITY));
        self.finish(x0, reference, &mut out);
        out.tick_time_s = started.elapsed().as_secs_f64();
        Ok(out)
    }

    fn check(
        &self,
        x0: &SVector<f64, NX>,
        reference: &Reference<'_, NX, NU>,
    ) -> Result<(), NmpcError> {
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
        Ok(())
    }

    /// SQP iterations from the current plan: none starts past `tick_limit_s`
    /// after `started`, and each QP gets what is left (at most `qp_limit_s`).
    fn run_sqp(
        &mut self,
        x0: &SVector<f64, NX>,
        reference: &Reference<'_, NX, NU>,
        mode: SqpMode,
        started: Instant,
        (tick_limit_s, qp_limit_s): (f64, f64),
    ) -> TickOutput<NU> {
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
        for _ in 0..max_iter {
            let left_s = tick_limit_s - started.elapsed().as_secs_f64();
            if out.sqp_iterations > 0 && left_s <= 0.0 {
                out.status = TickStatus::Deadline;
                break;
            }
            match self.iterate(x0, reference, qp_limit_s.min(left_s.max(0.0))) {
                Ok((outcome, step)) => {
                    out.sqp_iterations += 1;
                    out.qp_iterations += outcome.iterations;
                    out.qp_time_s += outcome.solve_time_s;
                    if outcome.status == QpStatus::Inaccurate {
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
        out
    }

    /// The input to apply: the plan's first, or on a fallback the LQR about
    /// the reference (the shifted plan degrades with every tick it is not
    /// renewed; the LQR does not). A cold tick that fails leaves no plan.
    fn finish(
        &mut self,
        x0: &SVector<f64, NX>,
        reference: &Reference<'_, NX, NU>,
        out: &mut TickOutput<NU>,
    ) {
        let failed = matches!(out.status, TickStatus::Fallback(_));
        if failed && !self.initialized {
            self.reset();
        } else {
            self.initialized = true;
        }
        out.input = if !failed && self.us[0].iter().all(|v| v.is_finite()) {
            self.us[0]
        } else {
            self.lqr_input(x0, reference)
        };
    }

    /// `u_ref + K (x0 ⊟ r_0)` within the input box; the nominal input if
    /// that is not finite.
    fn lqr_input(
        &self,
        x0: &SVector<f64, NX>,
        reference: &Reference<'_, NX, NU>,
    ) -> SVector<f64, NU> {
        let e = self.model.boxminus(x0, &reference.states[0]);
        let u = reference.inputs[0] + self.lqr_gain * e;
        if u.iter().all(|v| v.is_finite()) {
            u.zip_zip_map(
                &self.config.input_min,
                &self.config.input_max,
                |v, lo, hi| v.clamp(lo, hi),
            )
        } else {
            self.fallback_input
        }
    }

    /// Sheds or restores horizon by the time a warm tick took.
    fn shed(&mut self, tick_time_s: f64) {
        let sh = self.config.shedding;
        if !sh.enabled || matches!(self.qp, QpSolver::Clarabel(_)) {
            return;
        }
        let per_stage = tick_time_s / self.horizon as f64;
        // One slow tick is evidence of a slow computer; one fast tick is not
        // evidence of a fast one.
        self.stage_time_s = if per_stage > self.stage_time_s {
            per_stage
        } else {
            0.9 * self.stage_time_s + 0.1 * per_stage
        };
        let limit = self
            .config
            .sqp
            .tick_time_limit_s
            .min(self.config.solver.time_limit_s);
        let (n, n_max) = (self.horizon, self.config.horizon);
        let floor = sh.min_horizon.min(n_max);
        if tick_time_s > sh.shed_fraction * limit && n > floor {
            self.horizon = (n / 2).max(floor);
        } else if n < n_max {
            let longer = (2 * n).min(n_max);
            if self.stage_time_s * longer as f64 <= sh.restore_fraction * limit {
                self.extend_plan(n, longer);
                self.horizon = longer;
            }
        }
    }

    /// The plan past stage `from`, up to `to`: the last input held.
    fn extend_plan(&mut self, from: usize, to: usize) {
        for k in from..to {
            self.us[k] = self.us[from - 1];
            self.xs[k + 1] = self.model.step(&self.xs[k], &self.us[k]);
            if self.xs[k + 1].iter().any(|v| !v.is_finite()) {
                self.xs[k + 1] = self.xs[k];
            }
        }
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
        let n = self.horizon;
        if let QpSolver::Riccati(r) = &mut self.qp {
            r.shift();
        }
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
        qp_limit_s: f64,
    ) -> Result<(QpResult, f64), crate::Fallback> {
        self.linearize(x0, reference);
        if !self.ocp_is_finite() {
            return Err(crate::Fallback::NonFinite);
        }
        let outcome = match &mut self.qp {
            QpSolver::Clarabel(q) => {
                let o = q
                    .solve(&self.ocp, &mut self.du, qp_limit_s)
                    .map_err(|_| crate::Fallback::SolverFailed)?;
                use clarabel::solver::SolverStatus as S;
                let status = match o.status {
                    _ if !o.structure_ok => QpStatus::StructureChanged,
                    S::Solved => QpStatus::Solved,
                    S::AlmostSolved => QpStatus::Inaccurate,
                    S::MaxIterations | S::MaxTime | S::CallbackTerminated => QpStatus::Limit,
                    _ => QpStatus::Failed,
                };
                QpResult {
                    status,
                    iterations: o.iterations,
                    solve_time_s: o.solve_time_s,
                }
            }
            QpSolver::Riccati(r) => {
                let o = r.solve(&self.ocp, &mut self.du, qp_limit_s);
                let status = match o.status {
                    RiccatiStatus::Solved => QpStatus::Solved,
                    RiccatiStatus::Inaccurate => QpStatus::Inaccurate,
                    RiccatiStatus::MaxIterations | RiccatiStatus::Deadline => QpStatus::Limit,
                    RiccatiStatus::Failed => QpStatus::Failed,
                };
                QpResult {
                    status,
                    iterations: o.iterations,
                    solve_time_s: o.solve_time_s,
                }
            }
        };
        match outcome.status {
            QpStatus::Solved | QpStatus::Inaccurate => {}
            QpStatus::Limit => return Err(crate::Fallback::Limit),
            QpStatus::Failed => return Err(crate::Fallback::SolverFailed),
            QpStatus::StructureChanged => return Err(crate::Fallback::StructureChanged),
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
        let n = self.ocp.n;
        for k in 0..=n {
            self.xs[k] = self.model.boxplus(&self.xs[k], &self.dx[k]);
            if k < n {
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
        self.ocp.dx0 = self.model.boxminus(x0, &self.xs[0]);
        self.ocp.n = self.horizon;
        linearize_into(
            &self.model,
            &self.config,
            &mut self.ocp,
            &self.xs,
            &self.us,
            reference,
            &self.soft_lo,
            &self.soft_hi,
        );
    }

    fn ocp_is_finite(&self) -> bool {
        ocp_finite(&self.ocp)
    }
}

/// Linearises along `(xs, us)` against `reference` into the stage data.
#[allow(clippy::too_many_arguments)]
fn linearize_into<
    M,
    const NX: usize,
    const NE: usize,
    const NU: usize,
    const NC: usize,
    const NS: usize,
>(
    model: &M,
    cfg: &NmpcConfig<NE, NU, NC, NS>,
    ocp: &mut OcpQp<NE, NU, NC, NS>,
    xs: &[SVector<f64, NX>],
    us: &[SVector<f64, NU>],
    reference: &Reference<'_, NX, NU>,
    soft_lo: &[SVector<f64, NS>],
    soft_hi: &[SVector<f64, NS>],
) where
    M: DiscreteModel<NX, NE, NU>,
{
    let n = ocp.n;
    for k in 0..n {
        let (next, a, b) = model.linearize(&xs[k], &us[k]);
        ocp.a[k] = a;
        ocp.b[k] = b;
        ocp.c[k] = model.boxminus(&next, &xs[k + 1]);
        ocp.rq[k] = cfg.input_weight * (us[k] - reference.inputs[k]);
        ocp.du_lo[k] = cfg.input_min - us[k];
        ocp.du_hi[k] = cfg.input_max - us[k];
        let cu = cfg.input_constraint.matrix * us[k];
        ocp.cu_lo[k] = cfg.input_constraint.lower - cu;
        ocp.cu_hi[k] = cfg.input_constraint.upper - cu;
    }
    for k in 1..=n {
        let e = model.boxminus(&xs[k], &reference.states[k]);
        let q: &SMatrix<f64, NE, NE> = if k == n {
            &cfg.terminal_weight
        } else {
            &cfg.state_weight
        };
        let s = cfg.soft_constraint.matrix;
        match M::ERROR_JACOBIAN_BLOCK {
            None => {
                ocp.w[k] = *q;
                ocp.wq[k] = q * e;
                ocp.s[k] = s;
            }
            Some(block) => {
                let j = model.error_jacobian(&xs[k], &reference.states[k], &e);
                block_error_terms(&j, block, q, &e, &s, ocp, k);
            }
        }
        let se = s * e;
        ocp.s_lo[k] = soft_lo[k] - se;
        ocp.s_hi[k] = soft_hi[k] - se;
    }
}

/// `W_k = J' Q J`, `w_k = J' Q e` and `S_k = S J` for a `J` that is the
/// identity outside the square `block = (first, len)`: `O(NE len^2)` work
/// instead of the dense products' `O(NE^3)`, and no allocation.
fn block_error_terms<const NE: usize, const NU: usize, const NC: usize, const NS: usize>(
    j: &SMatrix<f64, NE, NE>,
    (first, len): (usize, usize),
    q: &SMatrix<f64, NE, NE>,
    e: &SVector<f64, NE>,
    s: &SMatrix<f64, NS, NE>,
    ocp: &mut OcpQp<NE, NU, NC, NS>,
    k: usize,
) {
    let block = first..first + len;
    // J' Q: only the block's rows change.
    let mut jq = *q;
    for r in block.clone() {
        for c in 0..NE {
            jq[(r, c)] = block.clone().map(|i| j[(i, r)] * q[(i, c)]).sum();
        }
    }
    // (J' Q) J and S J: only the block's columns change.
    let mut w = jq;
    let mut sj = *s;
    for c in block.clone() {
        for r in 0..NE {
            w[(r, c)] = block.clone().map(|i| jq[(r, i)] * j[(i, c)]).sum();
        }
        for r in 0..NS {
            sj[(r, c)] = block.clone().map(|i| s[(r, i)] * j[(i, c)]).sum();
        }
    }
    ocp.w[k] = (w + w.transpose()) * 0.5;
    ocp.wq[k] = jq * e;
    ocp.s[k] = sj;
}

/// The QP data at a nominal point: the plan sits on it and the reference too.
fn nominal_linearization<
    M,
    const NX: usize,
    const NE: usize,
    const NU: usize,
    const NC: usize,
    const NS: usize,
>(
    model: &M,
    cfg: &NmpcConfig<NE, NU, NC, NS>,
    ocp: &mut OcpQp<NE, NU, NC, NS>,
    xs: &[SVector<f64, NX>],
    us: &[SVector<f64, NU>],
) where
    M: DiscreteModel<NX, NE, NU>,
{
    let n = cfg.horizon;
    // Unit soft bounds: every row takes part in the equilibration.
    let soft_hi = vec![SVector::<f64, NS>::repeat(1.0); n + 1];
    let soft_lo = vec![SVector::<f64, NS>::repeat(-1.0); n + 1];
    let reference = Reference {
        states: xs,
        inputs: us,
    };
    linearize_into(model, cfg, ocp, xs, us, &reference, &soft_lo, &soft_hi);
}

/// The infinite-horizon discrete LQR gain at `(x, u)` with the stage
/// weights: `u - u_ref = K (x ⊟ r)`. The Riccati difference equation is
/// iterated from the terminal weight until it settles; zero if it does not
/// (a model the weights cannot stabilise), so the fallback then holds the
/// reference input.
fn lqr_gain<
    M,
    const NX: usize,
    const NE: usize,
    const NU: usize,
    const NC: usize,
    const NS: usize,
>(
    model: &M,
    cfg: &NmpcConfig<NE, NU, NC, NS>,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
) -> SMatrix<f64, NU, NE>
where
    M: DiscreteModel<NX, NE, NU>,
{
    const MAX_ITERATIONS: usize = 100_000;
    const SETTLED: f64 = 1e-11;
    let (_, a, b) = model.linearize(x, u);
    let (q, r) = (cfg.state_weight, cfg.input_weight);
    let mut p = cfg.terminal_weight;
    for _ in 0..MAX_ITERATIONS {
        let pb = p * b;
        let Some(chol) = (r + b.tr_mul(&pb)).cholesky() else {
            break;
        };
        let k = -chol.solve(&pb.tr_mul(&a));
        let next = q + a.tr_mul(&(p * a)) + (a.tr_mul(&pb)) * k;
        let next = (next + next.transpose()) * 0.5;
        if !next.iter().all(|v| v.is_finite()) {
            break;
        }
        let change = (next - p).amax();
        p = next;
        if change <= SETTLED * p.amax() {
            return k;
        }
    }
    SMatrix::zeros()
}

fn ocp_finite<const NE: usize, const NU: usize, const NC: usize, const NS: usize>(
    o: &OcpQp<NE, NU, NC, NS>,
) -> bool {
    let m = |v: &[f64]| v.iter().all(|x| x.is_finite());
    m(o.dx0.as_slice())
        && o.a.iter().all(|a| m(a.as_slice()))
        && o.b.iter().all(|b| m(b.as_slice()))
        && o.c.iter().all(|c| m(c.as_slice()))
        && o.wq.iter().all(|w| m(w.as_slice()))
        && o.w.iter().all(|w| m(w.as_slice()))
}

/// Positive pseudo-random data on the structural sparsity (see `qp::Pattern`).
fn pattern_ocp<
    M,
    const NX: usize,
    const NE: usize,
    const NU: usize,
    const NC: usize,
    const NS: usize,
>(
    model: &M,
    cfg: &NmpcConfig<NE, NU, NC, NS>,
) -> OcpQp<NE, NU, NC, NS>
where
    M: DiscreteModel<NX, NE, NU>,
{
    let n = cfg.horizon;
    // In (1, 2): positive, so no sum of products cancels, and distinct.
    let val = |k: usize, i: usize, j: usize| {
        1.0 + ((k * 7919 + i * 104_729 + j * 1_299_709) % 997) as f64 / 997.0
    };
    let (pa, pb) = model
        .jacobian_pattern()
        .unwrap_or((SMatrix::repeat(1.0), SMatrix::repeat(1.0)));
    let on = |v: f64| if v != 0.0 { 1.0 } else { 0.0 };
    let mut o = OcpQp::new(n);
    for k in 0..n {
        o.a[k] = SMatrix::from_fn(|i, j| on(pa[(i, j)]) * val(k, i, j));
        o.b[k] = SMatrix::from_fn(|i, j| on(pb[(i, j)]) * val(k, i + NE, j));
        o.c[k] = SVector::repeat(1.0);
        o.rq[k] = SVector::repeat(1.0);
    }
    // J' Q J can fill the block's rows and columns, S J the block's columns.
    let in_block = |i: usize| M::ERROR_JACOBIAN_BLOCK.is_some_and(|(f, l)| (f..f + l).contains(&i));
    for k in 0..=n {
        let q = if k == n {
            cfg.terminal_weight
        } else {
            cfg.state_weight
        };
        o.w[k] = SMatrix::from_fn(|i, j| {
            if in_block(i) || in_block(j) || q[(i, j)] != 0.0 || q[(j, i)] != 0.0 {
                val(k, i.min(j), i.max(j))
            } else {
                0.0
            }
        });
        o.wq[k] = SVector::repeat(1.0);
        let s = cfg.soft_constraint.matrix;
        o.s[k] = SMatrix::from_fn(|i, j| {
            let row_in_block =
                M::ERROR_JACOBIAN_BLOCK.is_some_and(|(f, l)| (f..f + l).any(|c| s[(i, c)] != 0.0));
            if s[(i, j)] != 0.0 || (in_block(j) && row_in_block) {
                val(k, i, j)
            } else {
                0.0
            }
        });
    }
    o.r = SMatrix::from_fn(|i, j| {
        if cfg.input_weight[(i, j)] != 0.0 {
            cfg.input_weight[(i, j)].abs() + 1.0
        } else {
            0.0
        }
    });
    o.cu = cfg.input_constraint.matrix.map(|v| v.abs());
    o.dx0 = SVector::repeat(1.0);
    o.slack_penalty = (1.0, 1.0);
    o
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

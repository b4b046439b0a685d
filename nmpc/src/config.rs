//! Controller configuration: plain data with documented defaults.

use nalgebra::{SMatrix, SVector};

use crate::NmpcError;

/// How the optimal-control QP is handed to the solver.
///
/// Only the Clarabel backend condenses. Measured on the paper's problem
/// (N = 80, 12 error states, 4 inputs, rotor limits, the tracking scenario
/// of the `nmpc/tick_n80` benchmark), median tick: none 5.0 ms, partial
/// M = 4 4.0 ms, full 10 ms. Blocks of four stages balance the KKT
/// system's size against the fill of its dense blocks: `Partial(4)` is the
/// default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum Condensing {
    /// Sparse multiple shooting: every state and input is a variable.
    None,
    /// States eliminated inside blocks of this many stages; the states at
    /// block boundaries stay variables (HPIPM's partial condensing).
    Partial(usize),
    /// All states eliminated: N x nu input variables, a dense Hessian.
    Full,
}

impl Default for Condensing {
    fn default() -> Self {
        Condensing::Partial(4)
    }
}

/// Which QP solver a tick uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum Backend {
    /// Interior point with Riccati recursion, warm-started (default): it
    /// works on the stage structure directly, so condensing does not apply.
    #[default]
    Riccati,
    /// Clarabel on the (partially) condensed QP: the reference solver.
    Clarabel,
}

/// How many SQP iterations a tick runs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum SqpMode {
    /// One QP per tick, warm from the shifted previous solution (real-time iteration).
    RealTime,
    /// Iterate until the largest input step is below `tol` or `max_iterations`
    /// QPs have run: for validation, and for the first tick.
    Converge {
        /// Iteration cap.
        max_iterations: usize,
        /// Stop when `max |du| < tol`.
        tol: f64,
    },
}

/// SQP iterations and the tick's time.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SqpSettings {
    /// Iterations of a tick warm from the previous plan. Default
    /// [`SqpMode::RealTime`].
    pub warm: SqpMode,
    /// Iterations of a cold solve: [`crate::Nmpc::warm_up`] (no time limit),
    /// or a tick without a plan (within the tick's limit). Default: converge,
    /// at most 20 iterations, to `max |du| < 1e-6`.
    pub cold: SqpMode,
    /// Wall-clock limit of a whole tick, s: no SQP iteration starts past it,
    /// and each QP gets what is left of it (at most
    /// [`SolverSettings::time_limit_s`]). Default 8 ms (a 100 Hz loop keeps
    /// 2 ms for everything else).
    pub tick_time_limit_s: f64,
}

impl SqpSettings {
    /// Iteration caps of at least one, positive tolerances, a positive
    /// tick time limit.
    pub fn validate(&self) -> Result<(), NmpcError> {
        for mode in [self.warm, self.cold] {
            if let SqpMode::Converge {
                max_iterations,
                tol,
            } = mode
                && (max_iterations == 0 || !(tol.is_finite() && tol > 0.0))
            {
                return Err(NmpcError::InvalidSetting(
                    "SQP convergence needs max_iterations >= 1 and tol > 0",
                ));
            }
        }
        if self.tick_time_limit_s.is_nan() || self.tick_time_limit_s <= 0.0 {
            return Err(NmpcError::InvalidSetting("tick time limit must be > 0"));
        }
        Ok(())
    }
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            warm: SqpMode::RealTime,
            cold: SqpMode::Converge {
                max_iterations: 20,
                tol: 1e-6,
            },
            tick_time_limit_s: 8e-3,
        }
    }
}

/// Shedding work when ticks run late (Riccati backend): the horizon is
/// halved while ticks take more than `shed_fraction` of the budget, down to
/// `min_horizon`, and doubled back (up to the configured N) once the time
/// measured per stage says the longer horizon takes less than
/// `restore_fraction` of it. A tick's time grows linearly with the horizon;
/// the budget is the smaller of [`SqpSettings::tick_time_limit_s`] and
/// [`SolverSettings::time_limit_s`] (one QP a tick in real-time iteration).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LoadShedding {
    /// Shed at all. Default true.
    pub enabled: bool,
    /// Shortest horizon, stages (capped at N). Default 20.
    pub min_horizon: usize,
    /// Tick time, as a fraction of the budget, above which the horizon is
    /// halved. Default 0.5.
    pub shed_fraction: f64,
    /// Predicted tick time at the doubled horizon, same fraction, below
    /// which it is restored. Default 0.3.
    pub restore_fraction: f64,
}

impl LoadShedding {
    /// A shortest horizon of at least one stage, and
    /// `0 < restore_fraction < shed_fraction <= 1`.
    pub fn validate(&self) -> Result<(), NmpcError> {
        if self.min_horizon == 0
            || !(self.restore_fraction > 0.0
                && self.restore_fraction < self.shed_fraction
                && self.shed_fraction <= 1.0)
        {
            return Err(NmpcError::InvalidSetting(
                "load shedding needs min_horizon >= 1 and 0 < restore_fraction < shed_fraction <= 1",
            ));
        }
        Ok(())
    }
}

impl Default for LoadShedding {
    fn default() -> Self {
        Self {
            enabled: true,
            min_horizon: 20,
            shed_fraction: 0.5,
            restore_fraction: 0.3,
        }
    }
}

/// QP solver settings.
///
/// The Riccati backend stops when all three residuals are within their
/// tolerances, in the problem's own units: the dynamics and every bound
/// violated by at most `primal_tolerance` (m, m/s, N, N m, ...), the
/// gradient of the Lagrangian at most `dual_tolerance` (cost units per unit
/// of each variable), and every row's complementarity at most
/// `complementarity_tolerance`: a row whose multiplier is at least one
/// (cost units per unit of the row: every row that binds in a problem whose
/// costs matter) lies within it of its bound, a row with a smaller
/// multiplier has a slack-multiplier product below it, and a row whose
/// multiplier is below `dual_tolerance` counts as inactive.
/// Clarabel takes `primal_tolerance` as its feasibility and
/// `complementarity_tolerance` as its absolute and relative gap tolerance
/// (its own, scaled criteria).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SolverSettings {
    /// Interior-point iteration cap. Default 50.
    pub max_iterations: u32,
    /// Largest violation of the dynamics or of a bound. Default 1e-9.
    pub primal_tolerance: f64,
    /// Largest entry of the Lagrangian's gradient. Default 1e-6.
    pub dual_tolerance: f64,
    /// Largest complementarity of any row: `slack * multiplier /
    /// max(1, multiplier)`. Default 1e-10.
    pub complementarity_tolerance: f64,
    /// Wall-clock limit for one QP, s; past it the tick falls back. Default 8 ms
    /// (a 100 Hz loop keeps 2 ms for everything else).
    pub time_limit_s: f64,
    /// Clarabel's iterative refinement: off by default, it costs a third of
    /// the solve time for accuracy these QPs do not need.
    pub iterative_refinement: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            primal_tolerance: 1e-9,
            dual_tolerance: 1e-6,
            complementarity_tolerance: 1e-10,
            time_limit_s: 8e-3,
            iterative_refinement: false,
        }
    }
}

impl SolverSettings {
    /// The tolerances positive and finite, at least one iteration, a
    /// positive time limit.
    pub fn validate(&self) -> Result<(), NmpcError> {
        let tol = |t: f64| t.is_finite() && t > 0.0;
        if self.max_iterations == 0
            || !tol(self.primal_tolerance)
            || !tol(self.dual_tolerance)
            || !tol(self.complementarity_tolerance)
            || self.time_limit_s.is_nan()
            || self.time_limit_s <= 0.0
        {
            return Err(NmpcError::InvalidSetting(
                "solver needs max_iterations >= 1, tolerances > 0, time limit > 0",
            ));
        }
        Ok(())
    }
}

/// `lower <= C u <= upper` at every stage (e.g. rotor thrusts `G^-1 u`).
/// `NC = 0` means none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputConstraint<const NC: usize, const NU: usize> {
    /// The matrix C.
    pub matrix: SMatrix<f64, NC, NU>,
    /// Lower bounds.
    pub lower: SVector<f64, NC>,
    /// Upper bounds.
    pub upper: SVector<f64, NC>,
}

impl<const NC: usize, const NU: usize> InputConstraint<NC, NU> {
    /// No constraint (for `NC = 0`), or all rows unbounded.
    pub fn none() -> Self {
        Self {
            matrix: SMatrix::zeros(),
            lower: SVector::repeat(f64::NEG_INFINITY),
            upper: SVector::repeat(f64::INFINITY),
        }
    }
}

/// Soft constraints `lower_k <= S e_k <= upper_k` on the state error
/// `e_k = x_k ⊟ r_k` at stages 1..=N, with one slack per row and stage
/// penalised by `linear s + quadratic s^2`, so the QP is always feasible.
/// Per-stage bounds are set on the controller (they move with the deck).
/// `NS = 0` means none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoftConstraint<const NS: usize, const NE: usize> {
    /// The selector S.
    pub matrix: SMatrix<f64, NS, NE>,
    /// Exact-penalty weight (per unit slack). Default-free: choose it above
    /// the constraint's multiplier so the constraint holds when it can.
    pub linear_penalty: f64,
    /// Quadratic weight, > 0 keeps the QP strictly convex in the slacks.
    pub quadratic_penalty: f64,
}

impl<const NS: usize, const NE: usize> SoftConstraint<NS, NE> {
    /// No soft constraint (for `NS = 0`).
    pub fn none() -> Self {
        Self {
            matrix: SMatrix::zeros(),
            linear_penalty: 0.0,
            quadratic_penalty: 1.0,
        }
    }
}

/// Everything a controller is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NmpcConfig<const NE: usize, const NU: usize, const NC: usize, const NS: usize> {
    /// Number of stages N.
    pub horizon: usize,
    /// Stage weight Q_e on the state error.
    pub state_weight: SMatrix<f64, NE, NE>,
    /// Stage weight Q_u on the input's deviation from its reference.
    pub input_weight: SMatrix<f64, NU, NU>,
    /// Terminal weight on the last state's error.
    pub terminal_weight: SMatrix<f64, NE, NE>,
    /// Input box, lower.
    pub input_min: SVector<f64, NU>,
    /// Input box, upper.
    pub input_max: SVector<f64, NU>,
    /// General linear input constraints.
    pub input_constraint: InputConstraint<NC, NU>,
    /// Soft state constraints.
    pub soft_constraint: SoftConstraint<NS, NE>,
    /// QP solver.
    pub backend: Backend,
    /// Condensing mode (Clarabel backend only).
    pub condensing: Condensing,
    /// SQP iterations and the tick's time limit.
    pub sqp: SqpSettings,
    /// Shorter horizons when ticks run late.
    pub shedding: LoadShedding,
    /// QP solver settings.
    pub solver: SolverSettings,
}

impl<const NE: usize, const NU: usize, const NC: usize, const NS: usize>
    NmpcConfig<NE, NU, NC, NS>
{
    /// Checks dimensions, weights, bounds and settings.
    pub fn validate(&self) -> Result<(), NmpcError> {
        if self.horizon == 0 {
            return Err(NmpcError::EmptyHorizon(0));
        }
        psd(&self.state_weight, "state weight Q_e")?;
        psd(&self.terminal_weight, "terminal weight")?;
        psd(&self.input_weight, "input weight Q_u")?;
        // Strict convexity in the inputs keeps every QP's solution unique.
        if self.input_weight.cholesky().is_none() {
            return Err(NmpcError::InvalidWeight(
                "input weight Q_u (positive definite)",
            ));
        }
        let box_ok = self
            .input_min
            .iter()
            .zip(self.input_max.iter())
            .all(|(lo, hi)| !lo.is_nan() && !hi.is_nan() && lo < hi);
        if !box_ok {
            return Err(NmpcError::InvalidConstraint(
                "input box needs input_min < input_max",
            ));
        }
        let c = &self.input_constraint;
        if c.matrix.iter().any(|v| !v.is_finite())
            || !c
                .lower
                .iter()
                .zip(c.upper.iter())
                .all(|(lo, hi)| !lo.is_nan() && !hi.is_nan() && lo < hi)
        {
            return Err(NmpcError::InvalidConstraint(
                "input constraint needs a finite matrix and lower < upper",
            ));
        }
        let s = &self.soft_constraint;
        if NS > 0
            && (s.matrix.iter().any(|v| !v.is_finite())
                || !(s.linear_penalty.is_finite() && s.linear_penalty >= 0.0)
                || !(s.quadratic_penalty.is_finite() && s.quadratic_penalty > 0.0))
        {
            return Err(NmpcError::InvalidConstraint(
                "soft constraint needs a finite matrix, linear penalty >= 0, quadratic penalty > 0",
            ));
        }
        match self.condensing {
            Condensing::Partial(m) if m == 0 || m > self.horizon => {
                return Err(NmpcError::InvalidSetting(
                    "partial condensing block length must lie in 1..=N",
                ));
            }
            _ => {}
        }
        self.sqp.validate()?;
        self.shedding.validate()?;
        self.solver.validate()?;
        Ok(())
    }

    /// Block length of the condensing mode.
    pub(crate) fn block_length(&self) -> usize {
        match self.condensing {
            Condensing::None => 1,
            Condensing::Partial(m) => m,
            Condensing::Full => self.horizon,
        }
    }
}

fn psd<const N: usize>(w: &SMatrix<f64, N, N>, what: &'static str) -> Result<(), NmpcError> {
    if w.iter().any(|v| !v.is_finite()) || (w - w.transpose()).abs().max() > 1e-9 * w.abs().max() {
        return Err(NmpcError::InvalidWeight(what));
    }
    // Semi-definite: positive definite once nudged by a relative 1e-10.
    let nudge = 1e-10 * w.abs().max().max(f64::MIN_POSITIVE);
    let mut j = *w;
    for i in 0..N {
        j[(i, i)] += nudge;
    }
    j.cholesky()
        .map(|_| ())
        .ok_or(NmpcError::InvalidWeight(what))
}

//! Real-time nonlinear MPC: SQP real-time iterations on a structure-exploiting
//! Riccati interior-point QP backend (the default), or on Clarabel with
//! condensing as the reference.
//!
//! The controller of *Fixed-Time Dynamic Landing of Quadrotors using Adaptive
//! Unscented Kalman Filtering and Nonlinear Model Predictive Control*
//! (section "Controller Design"), for any [`DiscreteModel`]: a state that may
//! live on a manifold (a quaternion attitude is penalised by a 3-dimensional
//! error), inputs with a box and general linear constraints (rotor thrusts
//! through `G^-1`), soft state constraints with slack penalties, and
//! per-stage references (the "prescient" platform prediction).
//!
//! Each [`Nmpc::tick`] is one SQP real-time iteration: shift the previous
//! plan, linearise along it, condense ([`Condensing`]: none, partial, full),
//! update the Clarabel solver's data in place and solve one QP; or iterate
//! to convergence ([`SqpMode::Converge`]). A failed, late or non-finite QP
//! never reaches the caller: the tick returns the shifted previous plan (or
//! the nominal input) and says so in its [`TickStatus`].
//!
//! # Example: a double integrator to the origin
//!
//! ```
//! use nalgebra::{SMatrix, SVector, Vector1, Vector2};
//! use nmpc::{DiscreteModel, InputConstraint, Nmpc, NmpcConfig, Reference,
//!            SoftConstraint, SolverSettings, SqpSettings, LoadShedding, Condensing, Backend};
//!
//! struct DoubleIntegrator;
//! impl DiscreteModel<2, 2, 1> for DoubleIntegrator {
//!     fn step(&self, x: &Vector2<f64>, u: &Vector1<f64>) -> Vector2<f64> {
//!         Vector2::new(x[0] + 0.1 * x[1], x[1] + 0.1 * u[0])
//!     }
//!     fn linearize(&self, x: &Vector2<f64>, u: &Vector1<f64>)
//!         -> (Vector2<f64>, SMatrix<f64, 2, 2>, SMatrix<f64, 2, 1>) {
//!         (self.step(x, u), SMatrix::<f64, 2, 2>::new(1.0, 0.1, 0.0, 1.0), SMatrix::<f64, 2, 1>::new(0.0, 0.1))
//!     }
//! }
//!
//! let config = NmpcConfig {
//!     horizon: 20,
//!     state_weight: SMatrix::identity(),
//!     input_weight: SMatrix::identity() * 0.1,
//!     terminal_weight: SMatrix::identity() * 10.0,
//!     input_min: Vector1::new(-1.0),
//!     input_max: Vector1::new(1.0),
//!     input_constraint: InputConstraint::<0, 1>::none(),
//!     soft_constraint: SoftConstraint::<0, 2>::none(),
//!     backend: Backend::default(),
//!     condensing: Condensing::default(),
//!     // Doc tests run unoptimised: more than the real-time 8 ms budget.
//!     sqp: SqpSettings { tick_time_limit_s: 1.0, ..SqpSettings::default() },
//!     shedding: LoadShedding::default(),
//!     solver: SolverSettings { time_limit_s: 1.0, ..SolverSettings::default() },
//! };
//! let mut mpc = Nmpc::new(DoubleIntegrator, config, Vector2::zeros(), Vector1::zeros())?;
//! let (states, inputs) = (vec![Vector2::zeros(); 21], vec![Vector1::zeros(); 20]);
//! let out = mpc.tick(&Vector2::new(5.0, 0.0), &Reference { states: &states, inputs: &inputs })?;
//! // Five metres out: full braking-side acceleration towards the origin.
//! assert!((out.input[0] + 1.0).abs() < 1e-6);
//! # Ok::<(), nmpc::NmpcError>(())
//! ```
//!
//! # Departures from the paper
//!
//! Listed, with the reasons, in `docs/departures.md` of the repository.
#![deny(missing_docs)]

mod config;
mod controller;
mod error;
mod model;
mod ocp;
mod qp;
mod riccati;

pub use config::{
    Backend, Condensing, InputConstraint, LoadShedding, NmpcConfig, SoftConstraint, SolverSettings,
    SqpMode, SqpSettings,
};
pub use controller::{Fallback, Nmpc, Reference, TickOutput, TickStatus};
pub use error::NmpcError;
pub use model::DiscreteModel;
pub use ocp::OcpQp;

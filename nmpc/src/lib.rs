//! Real-time nonlinear MPC on the Clarabel QP solver, with condensing.
#![deny(missing_docs)]

mod config;
mod controller;
mod error;
mod model;
mod ocp;
mod qp;

pub use config::{
    Condensing, InputConstraint, NmpcConfig, SoftConstraint, SolverSettings, SqpMode,
};
pub use controller::{Fallback, Nmpc, Reference, TickOutput, TickStatus, desired_body_rate};
pub use error::NmpcError;
pub use model::DiscreteModel;
pub use ocp::OcpQp;

//! The error type of this crate.

use thiserror::Error;

/// What can go wrong building or ticking a controller. A tick that fails
/// leaves the controller as it was.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum NmpcError {
    /// The horizon must have at least one stage.
    #[error("horizon must have at least one stage, got N = {0}")]
    EmptyHorizon(usize),
    /// A weight matrix is not symmetric positive semi-definite.
    #[error("{0} must be symmetric positive semi-definite")]
    InvalidWeight(&'static str),
    /// A bound or constraint is not a number, or leaves nothing feasible.
    #[error("invalid constraint: {0}")]
    InvalidConstraint(&'static str),
    /// A setting is out of its range.
    #[error("invalid setting: {0}")]
    InvalidSetting(&'static str),
    /// A state, reference or input contained NaN or infinity.
    #[error("{0} contains a non-finite value")]
    NonFinite(&'static str),
    /// A per-stage buffer has the wrong length.
    #[error("{what} has {got} entries, the horizon needs {expected}")]
    WrongLength {
        /// Which buffer.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length the horizon needs.
        expected: usize,
    },
    /// The QP solver could not be set up (a bug in the problem's assembly).
    #[error("QP solver setup failed: {0}")]
    Solver(String),
}

//! The error type of this crate.

use thiserror::Error;

/// What can go wrong in a filter step. After any error the filter's state
/// (mean, covariance, noise estimates) is exactly what it was before the call.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FilterError {
    /// A time step was zero, negative or not finite.
    #[error("time step must be positive and finite, got {0} s")]
    InvalidTimeStep(f64),
    /// An input, measurement or state contained NaN or infinity.
    #[error("{0} contains a non-finite value")]
    NonFinite(&'static str),
    /// A covariance is not symmetric positive definite and could not be repaired.
    #[error(
        "{0} is not positive definite, even after symmetrising and adding jitter up to the ladder's top"
    )]
    NotPositiveDefinite(&'static str),
    /// A configuration value is out of its range.
    #[error("invalid configuration: {0}")]
    InvalidConfig(&'static str),
    /// The EKF needs analytic Jacobians that the model does not provide.
    #[error("the model provides no {0} Jacobian, which the EKF needs")]
    MissingJacobian(&'static str),
    /// The model produced a non-finite value from finite input.
    #[error("the {0} model returned a non-finite value")]
    ModelDiverged(&'static str),
}

//! The error type of this crate.

use thiserror::Error;

/// What can go wrong when planning or checking a trajectory.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MjtError {
    /// A duration was zero, negative or not finite.
    #[error("duration must be positive and finite, got {0} s")]
    InvalidDuration(f64),
    /// A boundary value (position, velocity, acceleration) was NaN or infinite.
    #[error("{0} contains a non-finite value")]
    NonFinite(&'static str),
    /// A vehicle limit is not a number or leaves nothing feasible.
    #[error("vehicle limit {name} is invalid: {reason}")]
    InvalidLimit {
        /// Which limit.
        name: &'static str,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// The search range for the shortest duration is empty or not positive.
    #[error("duration search range [{min_s}, {max_s}] s is empty or not positive")]
    InvalidSearchRange {
        /// Lower end, s.
        min_s: f64,
        /// Upper end, s.
        max_s: f64,
    },
    /// No duration in the search range passes the check.
    #[error("no duration in [{min_s}, {max_s}] s gives a feasible trajectory")]
    NoFeasibleDuration {
        /// Lower end, s.
        min_s: f64,
        /// Upper end, s.
        max_s: f64,
    },
    /// Too little time is left before the prescribed touchdown to start a
    /// plan, and there is no earlier plan to hold.
    #[error(
        "only {remaining_s} s remain before touchdown (less than the {freeze_s} s freeze time) and there is no plan to hold"
    )]
    TooLate {
        /// Time left until the prescribed touchdown, s.
        remaining_s: f64,
        /// The planner's freeze time, s.
        freeze_s: f64,
    },
    /// The first plan of a descent was refused by the caller's acceptance test.
    #[error("the first plan was not accepted and there is no earlier plan to hold")]
    NoAcceptablePlan,
}

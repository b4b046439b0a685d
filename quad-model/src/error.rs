//! The error type of this crate.

use thiserror::Error;

/// What can go wrong when building a vehicle model or stepping it.
///
/// Every variant names the offending quantity and its unit so that the
/// message alone tells a user what to fix.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A parameter that must be a finite number was NaN or infinite.
    #[error("{name} must be finite, got {value}")]
    NonFinite {
        /// Which parameter.
        name: &'static str,
        /// The value that was given.
        value: f64,
    },
    /// A parameter that must be strictly positive was not.
    #[error("{name} must be positive, got {value}")]
    NonPositive {
        /// Which parameter.
        name: &'static str,
        /// The value that was given.
        value: f64,
    },
    /// A parameter lies outside its range.
    #[error("{name} must lie in [{min}, {max}], got {value}")]
    OutOfRange {
        /// Which parameter.
        name: &'static str,
        /// The value that was given.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// The inertia matrix is not symmetric positive definite.
    #[error("inertia must be a symmetric positive definite matrix in kg m^2: {reason}")]
    InvalidInertia {
        /// Why it was rejected.
        reason: &'static str,
    },
    /// The per-rotor thrust interval is empty or negative.
    #[error("rotor thrust limits must satisfy 0 <= T_min < T_max, got [{min_n}, {max_n}] N")]
    InvalidThrustLimits {
        /// Lower limit, N.
        min_n: f64,
        /// Upper limit, N.
        max_n: f64,
    },
    /// The rotor positions and spin directions cannot produce every wrench.
    #[error(
        "rotor geometry gives a singular allocation matrix (condition ratio {ratio:e}); \
         check rotor positions and spin directions"
    )]
    SingularAllocation {
        /// Smallest over largest singular value of G.
        ratio: f64,
    },
    /// Zero torque needs some rotor to pull downwards: the rotors cannot
    /// hover the vehicle level.
    #[error("rotor geometry cannot produce thrust without torque with every rotor pushing up")]
    UnbalancedGeometry,
    /// A time step was zero, negative or not finite.
    #[error("time step must be positive and finite, got {0} s")]
    InvalidTimeStep(f64),
    /// A state, input or disturbance handed to a step contained NaN or infinity.
    #[error("{0} contains a non-finite value")]
    NonFiniteInput(&'static str),
    /// The state's quaternion is not (close to) unit length.
    #[error("state quaternion has norm {0}; an attitude needs a unit quaternion")]
    DegenerateQuaternion(f64),
    /// A rotor thrust is negative, so no rotor speed produces it.
    #[error("rotor {index} thrust {thrust_n} N is negative: no rotor speed produces it")]
    NegativeThrust {
        /// Zero-based rotor index.
        index: usize,
        /// The thrust that was given, N.
        thrust_n: f64,
    },
}

//! Fixed-time minimum-jerk trajectories with exact feasibility checks.
//!
//! The planner of *Fixed-Time Dynamic Landing of Quadrotors using Adaptive
//! Unscented Kalman Filtering and Nonlinear Model Predictive Control*
//! (sections "Fixed-Time MJT Planning" and "Theoretical Analysis of MJT
//! Integration with NMPC"), on its own: no dependency on a vehicle model.
//!
//! - [`Quintic`] / [`Trajectory`]: the closed-form minimum-jerk quintic per
//!   axis for given start and end position, velocity, acceleration and
//!   duration; position to snap at any time; the jerk cost.
//! - [`extrema`], [`check`], [`check_exact`]: exact extrema (from polynomial
//!   roots, not sampling) of acceleration, jerk, required thrust
//!   `m ||a - g||`, tilt and the body-rate bound `||j|| / ||a - g||`, and a
//!   [`Verdict`] against [`VehicleLimits`] with the paper's margins gamma.
//! - [`DeckProfile`]: exact clearance above a moving deck before touchdown.
//! - [`FixedTimePlanner`]: replans every tick to the platform's predicted
//!   state at a fixed absolute touchdown time.
//! - [`shortest_feasible_duration`]: the smallest feasible T in a range.
//!
//! # Example: a 1.5 s descent onto a platform moving at 0.3 m/s
//!
//! ```
//! use mjt::{BoundaryState, DeckProfile, Trajectory, VehicleLimits, Verdict, check};
//! use nalgebra::Vector3;
//!
//! // Vehicle 1 m above the pad, moving with it; the pad drives along +x.
//! let pad_v = Vector3::new(0.3, 0.0, 0.0);
//! let start = BoundaryState::new(Vector3::new(0.0, 0.0, 1.1), pad_v);
//! let t_f = 1.5;
//! let end = BoundaryState::new(Vector3::new(0.3 * t_f, 0.0, 0.1), pad_v);
//! let traj = Trajectory::new(&start, &end, t_f)?;
//!
//! // The paper's vehicle: 2.3 kg, rotors 0.5 to 11.5 N each.
//! let limits = VehicleLimits {
//!     mass_kg: 2.3,
//!     gravity_mps2: 9.8,
//!     thrust_min_n: 2.0,
//!     thrust_max_n: 46.0,
//!     tilt_max_rad: 35f64.to_radians(),
//!     body_rate_max_radps: 3.0,
//!     torque_max_nm: Vector3::new(1.0, 1.0, 0.1),
//!     torque_model: None,
//! };
//! // The deck is 0.1 m high and level; the skids touch it at T.
//! let deck = DeckProfile::new(0.1, 0.0, 0.0, 0.0, 0.0)?;
//! let f = check(&traj, &limits, Some(&deck))?;
//! assert_eq!(f.verdict, Verdict::Feasible);
//! assert!(f.margins.gamma > 0.0);
//!
//! // The descent lands exactly on the moving pad, at the pad's speed.
//! let touchdown = traj.sample(t_f);
//! assert!((touchdown.position_m - end.position_m).norm() < 1e-12);
//! assert!((touchdown.velocity_mps - pad_v).norm() < 1e-12);
//! # Ok::<(), mjt::MjtError>(())
//! ```
//!
//! # Departures from the paper
//!
//! Listed, with the reasons, in `docs/departures.md` of the repository.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

mod deck;
mod error;
mod feasibility;
mod planner;
pub mod poly;
mod quintic;

pub use deck::{Clearance, DeckProfile};
pub use error::MjtError;
pub use feasibility::{
    Extrema, Feasibility, Limit, Margins, TorqueModel, VehicleLimits, Verdict, Violation, check,
    check_exact, extrema,
};
pub use planner::{
    FixedTimePlanner, Plan, PlannerConfig, PlatformPredictor, shortest_feasible_duration,
};
pub use quintic::{BoundaryState, Quintic, Sample, Trajectory};

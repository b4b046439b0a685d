//! Dynamic landing of a multirotor on a moving platform: the algorithm of
//! *Fixed-Time Dynamic Landing of Quadrotors using Adaptive Unscented Kalman
//! Filtering and Nonlinear Model Predictive Control*, behind one call per
//! tick.
//!
//! - [`Lander`]: the state machine a middleware calls once per tick with
//!   whatever measurements arrived ([`LanderInput`]); it answers with a
//!   [`Command`] (wrench, rotor thrusts, body-rate setpoint in FLU and FRD,
//!   normalised throttle, motors-off flag), the [`Phase`] and
//!   [`Telemetry`]. Operator commands: [`Lander::abort`],
//!   [`Lander::hold`], [`Lander::resume`], [`Lander::motors_off`],
//!   [`Lander::take_off`].
//! - [`LanderConfig`]: plain data, every threshold named with a documented
//!   default, and a public [`LanderConfig::validate`].
//!   [`LanderConfig::default`] is the paper's algorithm;
//!   [`LanderConfig::robust`] the one this crate recommends.
//! - [`estimator`]: the joint vehicle-platform filter on `aukf`.
//! - [`control`]: the quadrotor as the NMPC sees it.
//! - [`frames`]: the one place where ENU / FLU meets PX4's NED / FRD.
//!
//! The simulator is a crate of its own, `landing-sim`: a flight build of
//! this crate carries none of it. Where this crate departs from the paper,
//! and why: `docs/departures.md` in the repository.
//!
//! # Example: one tick
//!
//! ```
//! use landing::{Lander, LanderConfig, LanderInput};
//! use nalgebra::{Vector3, Vector4};
//!
//! let mut lander = Lander::new(LanderConfig::robust())?; // validates, allocates
//! let out = lander.tick(&LanderInput {
//!     time_s: 0.0,
//!     vehicle_position_m: Some(Vector3::new(2.0, 2.0, 2.0)), // ENU
//!     vehicle_attitude: Some(Vector4::new(1.0, 0.0, 0.0, 0.0)), // FLU -> ENU
//!     platform_position_m: Some(Vector3::new(4.0, 6.0, 0.1)),
//!     // [eph, epv], m, where the receiver reports them
//!     vehicle_position_accuracy_m: None,
//!     platform_position_accuracy_m: None,
//!     platform_velocity_mps: None,
//!     pad_in_camera_m: None,
//!     range_m: None,
//!     platform_attitude: None,
//!     platform_rates_radps: None,
//!     sample_times: Default::default(),
//!     imu: None,
//! })?; // allocates nothing
//! assert!(out.command.is_finite());
//! # Ok::<(), landing::LanderError>(())
//! ```
#![deny(missing_docs)]

pub mod config;
pub mod control;
mod error;
pub mod estimator;
pub mod frames;
mod io;
mod lander;
mod thrust;

pub use config::LanderConfig;
pub use error::LanderError;
pub use io::{
    AbortReason, Command, LanderInput, LanderOutput, MAX_PLATFORM_RATE_RADPS,
    MAX_POSITION_ACCURACY_M, Phase, PlatformSigma, Rejected, SampleTimes, SolverReport, Telemetry,
};
pub use lander::Lander;

// The names the crate's own modules use among themselves.
pub(crate) use control::{QuadNmpcModel, paper_nmpc_config, paper_state_weight, reference_state};
pub(crate) use estimator::{Estimator, EstimatorConfig, NoiseEstimates, PlatformEstimate};

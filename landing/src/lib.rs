//! Dynamic landing of a multirotor on a moving platform.
//!
//! This crate combines `quad-model`, `aukf`, `mjt` and `nmpc` into the
//! algorithm of *Fixed-Time Dynamic Landing of Quadrotors using Adaptive
//! Unscented Kalman Filtering and Nonlinear Model Predictive Control*
//! (section "Dynamic Landing Algorithm"):
//!
//! - [`Lander`]: the state machine a middleware calls once per tick with
//!   whatever measurements arrived ([`LanderInput`]); it answers with a
//!   [`Command`] (wrench, rotor thrusts, body-rate setpoint in FLU and FRD,
//!   normalised throttle, motors-off flag), the [`Phase`] and [`Telemetry`].
//! - [`LanderConfig`]: plain data, every threshold named with a documented
//!   default. [`LanderConfig::default`] is the paper's algorithm (its
//!   constant-velocity, 18-dimensional joint filter);
//!   [`LanderConfig::robust`] is the one this crate recommends (a
//!   constant-acceleration platform model, and estimated unmodelled
//!   linear and angular accelerations that the NMPC cancels).
//! - [`Estimator`]: the joint vehicle-platform filter on `aukf`, with an
//!   optional measurement delay it compensates
//!   ([`EstimatorConfig::measurement_delay_s`]).
//! - [`frames`]: the one place where ENU / FLU meets PX4's NED / FRD.
//! - The simulator is a crate of its own, `landing-sim`: a flight build
//!   of this crate carries none of it.
//! - The adapters that present the quadrotor to the controller
//!   ([`QuadNmpcModel`], [`paper_nmpc_config`]).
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
//!     platform_velocity_mps: None,
//! })?; // allocates nothing
//! assert!(out.command.is_finite());
//! # Ok::<(), landing::LanderError>(())
//! ```
//!
//! The crate `landing-sim` flies the lander in closed loop (plant, moving
//! platforms, noisy and late sensors, faults).
//!
//! # Departures from the paper
//!
//! (The crate README gives the measurements behind each.)
//!
//! - The paper leaves approach to "conventional navigation"; here the
//!   approach reference closes in on the tracking point at a bounded speed
//!   ([`ApproachConfig::approach_speed_mps`]) instead of a position step.
//! - The descent is replanned every tick from the previous plan's state at
//!   that instant (not from the noisy estimate), to the platform's newest
//!   prediction at the fixed touchdown time; the NMPC supplies the feedback.
//! - The descent ends with a small sink rate
//!   ([`DescentConfig::sink_rate_mps`]) so that contact happens at the
//!   prescribed time; motors stop on estimated contact or at that time.
//! - Every threshold the paper leaves unnamed (tracking height, dwell,
//!   touchdown tolerances, aborts) is a parameter with a documented default.
//! - The NMPC's body-rate weight is 4e2, not 4e3 ([`landing_state_weight`]),
//!   and the references carry the attitude and thrust of the reference
//!   acceleration (the paper's are level, at hover thrust).
//! - The estimator predicts with the wrench the rotors produce (the
//!   command through the vehicle's motor lag), not the command.
#![deny(missing_docs)]

mod adapters;
mod config;
mod error;
mod estimator;
pub mod frames;
mod io;
mod lander;
mod thrust;

pub use adapters::{
    QuadNmpcModel, paper_nmpc_config, paper_state_weight, reference_state, rotor_constraint,
};
pub use config::{
    AbortConfig, ApproachConfig, DescentConfig, LanderConfig, TouchdownConfig, landing_state_weight,
};
pub use error::LanderError;
pub use estimator::{
    AngularFaultDetection, Estimator, EstimatorConfig, JointModel, Layout, MAX_MEASUREMENT_DELAY_S,
    NoiseEstimates, PlatformEstimate, PlatformModel, PlatformPosition, PlatformVelocity,
    VehicleAttitude, VehiclePosition,
};
pub use io::{AbortReason, Command, LanderInput, LanderOutput, Phase, Telemetry};
pub use lander::Lander;
pub use thrust::ThrustMap;

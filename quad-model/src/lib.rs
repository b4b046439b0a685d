//! Quaternion quadrotor dynamics for control and estimation.
//!
//! The rigid-body model of *Fixed-Time Dynamic Landing of Quadrotors using
//! Adaptive Unscented Kalman Filtering and Nonlinear Model Predictive
//! Control* (section "Quadrotor Model"), in ENU / FLU frames with Hamilton
//! quaternions rotating body to inertial:
//!
//! - [`QuadParams`]: plain-data vehicle parameters, with the paper's vehicle
//!   ([`QuadParams::paper`]) and an X500-class one ([`QuadParams::x500`]);
//! - [`Allocation`]: the rotor allocation matrix G derived from rotor
//!   geometry (the paper's printed G is singular), wrench saturation by
//!   priority and the feasible wrench box;
//! - [`Quadrotor`]: continuous dynamics, an RK4 step that keeps the
//!   quaternion unit, and exact analytic Jacobians of both, also in the
//!   12-dimensional error-state form ([`boxplus`], [`boxminus`]);
//! - [`Plant`]: a simulation plant with rotor saturation, motor lag
//!   ([`MotorLag`]), drag, wind and rotor faults;
//! - the wrench of a weak rotor read from an angular disturbance
//!   ([`Quadrotor::rotor_loss`], [`WeakRotor`]), and the body-rate setpoint
//!   an autopilot's rate loop takes for a torque
//!   ([`Quadrotor::body_rate_setpoint`]);
//! - strapdown navigation from an IMU's integrals ([`ImuSample`],
//!   [`strapdown_step`]), exact for a constant body rate and specific force.
//!
//! # Example
//!
//! ```
//! use quad_model::{Plant, PlantConfig, QuadParams, Quadrotor};
//! use nalgebra::Vector3;
//!
//! let quad = Quadrotor::new(QuadParams::paper())?;
//! let hover = Quadrotor::hover_state(&Vector3::new(0.0, 0.0, 1.0));
//!
//! // Hover is an equilibrium of the 100 Hz discrete model...
//! let next = quad.step(&hover, &quad.hover_input(), 0.01)?;
//! assert!((next - hover).norm() < 1e-12);
//!
//! // ...and G maps hover thrust to equal rotor thrusts.
//! let thrusts = quad.allocation().thrusts(&quad.hover_input());
//! assert!((thrusts[0] - 2.3 * 9.8 / 4.0).abs() < 1e-12);
//!
//! // The plant flies rotor commands through motor lag and saturation.
//! let mut plant = Plant::new(quad.clone(), hover, PlantConfig::default())?;
//! plant.step(&thrusts, 0.01)?;
//! assert!((plant.state()[2] - 1.0).abs() < 1e-9);
//! # Ok::<(), quad_model::ModelError>(())
//! ```
//!
//! # Departures from the paper
//!
//! Listed, with the reasons, in `docs/departures.md` of the repository.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

mod allocation;
pub mod autopilot;
mod builder;
mod dynamics;
mod error;
mod motor;
mod params;
mod plant;
pub mod quat;
mod rotor_loss;
mod strapdown;

pub use allocation::{Allocation, Saturation, Wrench, WrenchBox};
pub use builder::{QuadParamsBuilder, ROTOR_MASS_FRACTION};
pub use dynamics::{
    Disturbance, INPUT_DIM, Input, InputJacobian, POS, QUAT, Quadrotor, RATE, STATE_DIM, State,
    StateJacobian, StepJacobians, TANGENT_DIM, Tangent, TangentInputJacobian, TangentJacobian,
    TangentStepJacobians, VEL, boxminus, boxplus, boxplus_pair, tangent_lift, tangent_projection,
};
pub use error::ModelError;
pub use motor::MotorLag;
pub use params::{QuadParams, Rotor, Spin, quad_x_rotors};
pub use plant::{Plant, PlantConfig};
pub use rotor_loss::{ROTOR_LOSS_DEAD_BAND_RADPS2, RotorLoss, WeakRotor};
pub use strapdown::{
    ImuSample, MAX_IMU_RATE_RADPS, MAX_IMU_SPECIFIC_FORCE_MPS2, specific_force_at_centre,
    strapdown_step,
};

//! Dynamic landing of a multirotor on a moving platform.
//!
//! This crate combines `quad-model`, `aukf`, `mjt` and `nmpc`. So far it
//! holds the adapters that present the quadrotor to the controller
//! ([`QuadNmpcModel`], [`paper_nmpc_config`]).
//!
//! ```
//! use landing::{QuadNmpcModel, paper_nmpc_config, reference_state};
//! use nalgebra::Vector3;
//! use nmpc::{Condensing, Nmpc, Reference};
//! use quad_model::{QuadParams, Quadrotor};
//!
//! let quad = Quadrotor::new(QuadParams::paper())?;
//! let mut config = paper_nmpc_config(&quad, 20, Condensing::None);
//! // Doc tests run unoptimised: give the QP more than the real-time 8 ms.
//! config.solver.time_limit_s = 1.0;
//! let hover = quad.hover_input();
//! let level = Quadrotor::hover_state(&Vector3::zeros());
//! let mut nmpc = Nmpc::new(QuadNmpcModel { quad: quad.clone(), dt_s: 0.01 }, config, level, hover)?;
//! let target = reference_state(&Vector3::zeros(), &Vector3::zeros());
//! let states = vec![target; 21];
//! let inputs = vec![hover; 20];
//! let x0 = Quadrotor::hover_state(&Vector3::new(0.5, 0.0, 0.0));
//! let out = nmpc.tick(&x0, &Reference { states: &states, inputs: &inputs })?;
//! // Half a metre east of the target: to accelerate west the thrust tilts
//! // towards -x, a negative torque about body y.
//! assert!(out.input[2] < 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod adapters;

pub use adapters::{
    QuadNmpcModel, paper_nmpc_config, paper_state_weight, reference_state, rotor_constraint,
};

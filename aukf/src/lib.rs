//! A generic adaptive unscented Kalman filter, with UKF and EKF baselines.
//!
//! The estimator of *Fixed-Time Dynamic Landing of Quadrotors using Adaptive
//! Unscented Kalman Filtering and Nonlinear Model Predictive Control*
//! (section "Adaptive Unscented Kalman Filter"), as a crate that knows
//! nothing about quadrotors:
//!
//! - [`ProcessModel`] and [`MeasurementModel`]: what you implement. States
//!   and measurements may live on manifolds through boxplus / boxminus hooks
//!   (default: plain addition), so a quaternion has a 3-dimensional error;
//!   sizes are compile-time.
//! - [`Filter`]: unscented ([`Method::Unscented`], scaled sigma points with
//!   weights that sum to one) or extended ([`Method::Extended`], with the
//!   models' analytic Jacobians). Predict and update are separate calls,
//!   with any time step; each [`Sensor`] is updated on its own, so a missed
//!   sample is a predict-only tick; a chi-square [`Gate`] rejects outliers
//!   and says so in the [`UpdateReport`].
//! - [`Adaptation`]: none, the paper's MAP estimator as printed
//!   ([`Adaptation::PaperMap`]), or the guarded fading-memory estimator
//!   ([`FadingMemory`], the default).
//! - [`Filter::lookahead_mean`] / [`Filter::lookahead`]: predictions over a
//!   horizon into the caller's buffer, for a predictive controller.
//!
//! Construction validates; predict and update allocate nothing (one pass
//! over the sigma points, which are never stored), and on any error leave
//! the filter exactly as it was.
//!
//! # Example: tracking a platform with a constant-velocity model
//!
//! ```
//! use aukf::{Adaptation, Filter, FilterConfig, Gate, MeasurementModel, Method,
//!            ProcessModel, Sensor, SigmaParams};
//! use nalgebra::{SMatrix, SVector, Vector2};
//!
//! /// 1-D position and velocity.
//! struct Cv;
//! impl ProcessModel<2, 2, 0> for Cv {
//!     fn propagate(&self, x: &Vector2<f64>, _u: &SVector<f64, 0>, dt: f64) -> Vector2<f64> {
//!         Vector2::new(x[0] + dt * x[1], x[1])
//!     }
//! }
//! /// Position only.
//! struct Pos;
//! impl MeasurementModel<2, 2, 1, 1> for Pos {
//!     fn measure(&self, x: &Vector2<f64>) -> SVector<f64, 1> {
//!         SVector::from([x[0]])
//!     }
//! }
//!
//! let config = FilterConfig {
//!     method: Method::Unscented(SigmaParams::default()),
//!     adaptation: Adaptation::None,
//!     process_noise: SMatrix::identity() * 1e-6,
//! };
//! let mut ukf = Filter::new(Cv, config, Vector2::zeros(), SMatrix::identity())?;
//! let mut gps = Sensor::new(Pos, SMatrix::identity() * 0.01, Gate::ChiSquare(0.999))?;
//! for k in 1..=200 {
//!     ukf.predict(&SVector::zeros(), 0.01)?;
//!     // The platform moves at 0.3 m/s; one sample in two is missed.
//!     if k % 2 == 0 {
//!         ukf.update(&mut gps, &SVector::from([0.3 * 0.01 * k as f64]))?;
//!     }
//! }
//! assert!((ukf.state()[1] - 0.3).abs() < 0.02);
//! # Ok::<(), aukf::FilterError>(())
//! ```
//!
//! # Departures from the paper
//!
//! Listed, with the reasons, in `docs/departures.md` of the repository.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

mod error;
mod filter;
mod model;
mod noise;
mod sensor;
mod sigma;

pub use error::FilterError;
pub use filter::{Filter, FilterConfig, Method, check_step};
pub use model::{MeasurementModel, ProcessModel};
pub use noise::{Adaptation, FadingMemory, Gate, chi_square_quantile, normal_quantile};
pub use sensor::{AGREEMENT, Sensor, UpdateReport};
pub use sigma::{JITTER_LADDER, SigmaParams, SigmaWeights, sqrt_covariance};

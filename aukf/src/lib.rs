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
//! - Sigma-point weights `w_i = 1 / (2 (n + lambda))`, which sum to one; the
//!   paper prints `1 / (2 (n + kappa))` (paper-notes, erratum 2).
//! - No `P - K (Pyy + eps I) K'` "regularisation" (it mixes sizes and
//!   subtracts); covariances are symmetrised and, where a Cholesky
//!   factorisation fails, repaired by a bounded jitter ladder
//!   ([`JITTER_LADDER`]) or refused with an error (erratum 4).
//! - Quaternions through boxplus / boxminus, not additive sigma points
//!   (erratum 5); the mean on a manifold is one Gauss-Newton step from the
//!   central point, and the spread about it is taken as the points' offsets
//!   from the central point minus that step (both exact for vector states;
//!   on a manifold they differ from an iterated mean at second order in the
//!   mean shift). Each point then costs one `⊟`, and each symmetric pair one
//!   [`ProcessModel::boxplus_pair`].
//! - Sigma points are redrawn from the predicted mean and covariance before
//!   an update, so that the update sees the process noise.
//! - The default noise estimator is the fading-memory one (erratum 8); the
//!   paper's is kept as [`Adaptation::PaperMap`].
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
pub use sensor::{Sensor, UpdateReport};
pub use sigma::{JITTER_LADDER, SigmaParams, SigmaWeights, sqrt_covariance};

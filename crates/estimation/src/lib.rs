//! Kalman state estimation for the lqg workspace: the steady-state design `dlqe`, the
//! filtering and predictive observers built on it, and a time-varying Kalman filter.
//!
//! - [`dlqe`] (MATLAB `dlqe`, paper eq. 15): the stabilizing solution $P$ of the filter
//!   Riccati equation and the gains of [`Dlqe`]: the filter gain $M = P C^T (C P C^T + R)^{-1}$
//!   that the paper prints as eq. (17) (MATLAB's `M`) and the predictor gain $L = A M$
//!   (python-control's `L`), under explicit names. [`Dlqe`] tabulates which tool calls
//!   what. [`dlqe_into`] designs into an earlier design's storage (no allocation up to
//!   order 8).
//! - [`FilteringObserver`]: paper eqs. (12)-(13),
//!   $\hat x(k) = \bar x(k) + M(y(k) - C \bar x(k))$, $\bar x(k+1) = F \hat x(k) + G u(k)$.
//! - [`PredictiveObserver`]: $\hat x(k+1) = F \hat x(k) + G u(k) + L(y(k) - C \hat x(k))$,
//!   one sample delayed.
//! - [`KalmanFilter`] on a [`KalmanModel`]: the covariance recursion in Joseph form,
//!   optionally with per-step matrices, with innovation, innovation covariance and NIS;
//!   it converges to [`dlqe`].
//! - [`Observer`]: the interface the three share (`correct(y)`, `estimate()`,
//!   `predict(u)`), allocation-free per step by construction: all buffers are sized when
//!   the observer is built, and matrices are stored as contiguous column-major vectors.
//! - [`EstimationError`]: why an input was refused, naming the argument.
//!
//! Matrices come in as faer views ([`faer::MatRef`]) and go out as owned [`faer::Mat`] or
//! views. Inputs are validated once, at construction; the per-step methods of
//! [`Observer`] cannot fail (they panic only on vectors of the wrong length, a
//! programming error). This crate never prints and never touches a random number
//! generator.
//!
//! ```
//! use faer::mat;
//! use lqg_estimation::{dlqe, FilteringObserver, Observer};
//!
//! // A position measured in noise, velocity unmeasured (h = 0.1).
//! let f = mat![[1.0, 0.1], [0.0, 1.0]];
//! let g = mat![[0.005], [0.1]];
//! let c = mat![[1.0, 0.0]];
//! let q = mat![[1e-2, 0.0], [0.0, 1e-2]];
//! let r = mat![[1e-1]];
//! let design = dlqe(f.as_ref(), None, c.as_ref(), q.as_ref(), r.as_ref(), None)?;
//! assert!(design.estimator_eigenvalues.iter().all(|e| e.norm() < 1.0));
//! // MATLAB's M and python-control's L = F M:
//! let l = &f * &design.filter_gain;
//! assert!((&l - &design.predictor_gain).norm_max() < 1e-15);
//!
//! // Track a constant-acceleration trajectory from a wrong initial estimate.
//! let mut obs = FilteringObserver::from_dlqe(f.as_ref(), g.as_ref(), c.as_ref(), &design,
//!                                            &[1.0, -1.0])?;
//! let mut x = [0.0, 0.0];
//! for _ in 0..400 {
//!     obs.correct(&[x[0]]);             // eq. (12) with y(k) = C x(k)
//!     let u = [1.0];
//!     x = [x[0] + 0.1 * x[1] + 0.005 * u[0], x[1] + 0.1 * u[0]];
//!     obs.predict(&u);                  // eq. (13)
//! }
//! let e = obs.prediction();
//! assert!((e[0] - x[0]).abs() < 1e-9 * x[0].abs() && (e[1] - x[1]).abs() < 1e-9 * x[1].abs());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]
#![allow(non_snake_case)]

mod check;
#[macro_use]
mod dense;
mod dlqe;
mod error;
mod filtering;
mod kalman;
mod observer;
mod predictive;

pub use dlqe::{Dlqe, dlqe, dlqe_into};
pub use error::EstimationError;
pub use filtering::FilteringObserver;
pub use kalman::{KalmanFilter, KalmanModel};
pub use observer::Observer;
pub use predictive::PredictiveObserver;

//! Controller design for the lqg workspace: the discrete LQR, its finite-horizon and
//! tracking forms, servo targets and the LQG controller of Rabbani & Khan, section IV.
//!
//! - [`dlqr`] → [`Dlqr`]: $u = -K x$ minimizing $\sum x^T Q x + u^T R u + 2 x^T N u$
//!   (MATLAB `dlqr`; the paper's eqs. 21-23); [`dlqr_into`] solves into an earlier
//!   result's storage (no allocation up to order 8).
//! - [`finite_horizon_lqr`] → [`FiniteHorizonLqr`]: the time-varying gains $L(k)$ of the
//!   backward Riccati recursion; [`finite_horizon_tracking`] →
//!   [`FiniteHorizonTracking`]: the exact law for a reference trajectory (eq. 20).
//! - [`servo_target`] → [`ServoTarget`], [`ServoMap`]: the equilibrium
//!   $(x_{ref}, u_{ref})$ with $[F - I, G; C_r, D_r][x; u] = [0; r]$.
//! - [`Lqg`]: an observer ([`lqg_estimation::Observer`]) composed with the servo law
//!   $u = u_{ref} - L(\hat x - x_{ref})$ (eq. 19 with the reference of eq. 20),
//!   allocation-free per step.
//!
//! Matrices come in as faer views ([`faer::MatRef`]) and go out as owned [`faer::Mat`].
//! Every design function validates its input and returns a [`ControlError`] naming the
//! argument at fault.
//!
//! ```
//! use faer::{mat, Mat};
//! use lqg_control::{dlqr, servo_target};
//!
//! // The paper's helicopter, eq. (7), discretized by ZOH at h = 0.4 (eq. 10).
//! let a = mat![[0.0, 1.0, 0.0, 0.0], [0.0, -0.415, 0.0, -0.0111],
//!              [0.0, 0.0, 0.0, 1.0], [9.81, -1.430, 0.0, -0.0198]];
//! let b = [0.0, 6.27, 0.0, 9.81];
//! let aug = Mat::from_fn(5, 5, |i, j| match (i, j) {
//!     (4, _) => 0.0,
//!     (_, 4) => 0.4 * b[i],
//!     _ => 0.4 * a[(i, j)],
//! });
//! let e = lqg_linalg::expm(aug.as_ref())?;
//! let (f, g) = (e.as_ref().submatrix(0, 0, 4, 4), e.as_ref().submatrix(0, 4, 4, 1));
//!
//! // Eq. (22) with the weights of eq. (21).
//! let lqr = dlqr(f, g, Mat::identity(4, 4).as_ref(), mat![[0.2]].as_ref(), None)?;
//! let expected = [1.364008, 0.215930, 0.134429, 0.233587];
//! for j in 0..4 {
//!     assert!((lqr.k[(0, j)] - expected[j]).abs() < 5e-7);
//! }
//!
//! // Hold the position (third state) at 100.
//! let target = servo_target(f, g, mat![[0.0, 0.0, 1.0, 0.0]].as_ref(), None, &[100.0])?;
//! assert!((target.x_ref[2] - 100.0).abs() < 1e-10 && target.u_ref[0].abs() < 1e-10);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]
#![allow(non_snake_case)]

mod check;
mod dlqr;
mod error;
mod finite_horizon;
mod lqg;
mod servo;

pub use dlqr::{Dlqr, dlqr, dlqr_into};
pub use error::ControlError;
pub use finite_horizon::{
    FiniteHorizonLqr, FiniteHorizonTracking, finite_horizon_lqr, finite_horizon_tracking,
};
pub use lqg::Lqg;
pub use servo::{SERVO_RESIDUAL_TOLERANCE, ServoMap, ServoTarget, servo_target};

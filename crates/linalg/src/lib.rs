//! Numerical kernels of the lqg workspace: the matrix exponential, the discrete algebraic
//! Riccati equation (DARE), the discrete Lyapunov (Stein) equation and the small helpers the
//! other crates share.
//!
//! - [`expm`]: $e^A$ by scaling and squaring with Padé approximants (Al-Mohy & Higham
//!   2009); [`expm_into`] writes it into a caller's matrix without allocating.
//! - [`dare`]: the stabilizing solution of
//!   $A^T X A - X - (A^T X B + S)(R + B^T X B)^{-1}(B^T X A + S^T) + Q = 0$, verified, with
//!   [`dare_condition`] for a condition estimate and a forward-error bound; [`dare_into`]
//!   solves into an earlier solution's storage, its buffers included (no allocation;
//!   tested up to order 400).
//! - [`stein`]: $X = A X A^T + Q$ for Schur-stable $A$.
//! - [`eigenvalues`], [`spectral_radius`], [`symmetrize`], [`is_positive_definite`],
//!   [`is_positive_semidefinite`].
//! - [`seq`]: faer's products and decompositions (SVD, symmetric eigensolver, LU,
//!   Cholesky) run sequentially, for the other lqg crates: faer's high-level methods read
//!   its global parallelism setting, which a library must not depend on.
//!
//! Matrices come in as faer views ([`faer::MatRef`]) and go out as owned [`faer::Mat`]
//! (or, for [`expm_into`], into a [`faer::MatMut`]; for [`dare_into`], into a
//! [`DareSolution`]'s storage).
//! Every routine validates its input and returns a [`LinalgError`] naming the argument at
//! fault; none panics on user data.
//!
//! ```
//! use faer::mat;
//! use lqg_linalg::{dare, DareParams};
//!
//! // Scalar DARE: x = a^2 x - (a b x)^2 / (r + b^2 x) + q with a = 2, b = q = r = 1
//! // is x^2 - 4x - 1 = 0, with the stabilizing root x = 2 + sqrt 5.
//! let one = mat![[1.0]];
//! let sol = dare(mat![[2.0]].as_ref(), one.as_ref(), one.as_ref(), one.as_ref(), None,
//!                &DareParams::default())?;
//! assert!((sol.x[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-14);
//! assert!(sol.closed_loop_eigenvalues[0].norm() < 1.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]
#![allow(non_snake_case)]

mod check;
mod dare;
mod dense;
mod eig;
mod error;
mod expm;
mod helpers;
mod qz;
pub mod seq;
mod small;
mod stein;

pub use dare::{
    DareCondition, DareInfo, DareMethod, DareParams, DareSolution, DareWorkspace, dare,
    dare_condition, dare_into,
};
pub use dense::end_faer_simd;
pub use eig::eigenvalues;
pub use error::{LinalgError, Obstruction};
pub use expm::{ExpmInfo, ExpmOutput, expm, expm_into, expm_with_info};
pub use helpers::{is_positive_definite, is_positive_semidefinite, spectral_radius, symmetrize};
pub use stein::{SteinSolution, stein};

/// The input checks every routine here runs (shapes, finite entries, symmetry), for the
/// other lqg crates to validate their own arguments the same way. Each returns the
/// [`LinalgError`] naming the argument; callers map it into their own error type.
pub mod validate {
    pub use crate::check::{finite, shape, square, symmetric};
}

/// Complex numbers as used for eigenvalues (faer's `c64`).
pub use faer::c64;

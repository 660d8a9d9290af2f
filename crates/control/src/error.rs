//! The error type of every routine in this crate.

use faer::c64;
use lqg_linalg::{LinalgError, Obstruction};

/// Why a design function or constructor of this crate refused its input.
///
/// Input errors name the argument as it appears in the routine's equation (`a`, `b`, `q`,
/// `r`, `n`, `qf`, `f`, `g`, `cr`, `dr`, `gain`, `x_ref`, `u_ref`); failures of the
/// Riccati solver that are not input errors come through [`ControlError::Linalg`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A matrix argument has the wrong shape (or is empty where a state is needed).
    #[error("{name}: expected {expected}, found {rows}x{cols}")]
    Dimension {
        /// The argument.
        name: &'static str,
        /// What the shape should have been, e.g. `4x4` or `4 rows (as a)`.
        expected: String,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
    },
    /// A slice argument has the wrong length.
    #[error("{name}: expected length {expected}, found {found}")]
    Length {
        /// The argument.
        name: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// An entry is NaN or infinite.
    #[error("{name}: entry ({row}, {col}) is {value}, not a finite number")]
    NonFinite {
        /// The argument.
        name: &'static str,
        /// Row of the first offending entry (0-based).
        row: usize,
        /// Column of the first offending entry (0-based).
        col: usize,
        /// The entry.
        value: f64,
    },
    /// A weight that must be symmetric is not.
    #[error(
        "{name}: not symmetric: entries ({row}, {col}) and ({col}, {row}) differ by {difference:e}"
    )]
    NotSymmetric {
        /// The argument.
        name: &'static str,
        /// Row of the worst pair (0-based).
        row: usize,
        /// Column of the worst pair (0-based).
        col: usize,
        /// Absolute difference of the pair.
        difference: f64,
    },
    /// A weight that must be positive definite is not (`r`, or `r + b's(k+1)b` in the
    /// finite-horizon recursion).
    #[error("{name}: not positive definite")]
    NotPositiveDefinite {
        /// The argument or the derived matrix.
        name: &'static str,
    },
    /// No feedback stabilizes `(a, b)`: a mode on or outside the unit circle is not
    /// reachable through `b` (the PBH diagnosis of [`lqg_linalg::dare`]).
    #[error(
        "(a, b) is not stabilizable: mode at eigenvalue {re} {sign} {im_abs}i (modulus {modulus}) is not reachable through b",
        re = eigenvalue.re, sign = if eigenvalue.im < 0.0 { '-' } else { '+' },
        im_abs = eigenvalue.im.abs(), modulus = eigenvalue.norm()
    )]
    NotStabilizable {
        /// The unreachable eigenvalue of `a`.
        eigenvalue: c64,
    },
    /// The servo equations $[F - I, G; C_r, D_r][x; u] = [0; r]$ have no exact solution
    /// for the requested reference (or, for a [`ServoMap`](crate::ServoMap), for some
    /// reference).
    #[error(
        "r: target not reachable: the best equilibrium leaves relative residual {residual:e} (tolerance {tolerance:e})"
    )]
    UnreachableTarget {
        /// Relative residual of the least-squares equilibrium,
        /// $\|M z - b\| / (\|M\|_F \|z\| + \|b\|)$.
        residual: f64,
        /// The largest relative residual accepted.
        tolerance: f64,
    },
    /// The Riccati solver failed for a reason other than an input error or an
    /// unstabilizable pair (e.g. a unit-circle mode unseen by `q`, or no convergence).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
}

/// Maps the solver's error to ours: the unreachable-mode diagnosis becomes
/// [`ControlError::NotStabilizable`], everything else stays [`ControlError::Linalg`].
pub(crate) fn from_dare(e: LinalgError) -> ControlError {
    match e {
        LinalgError::NoStabilizingSolution {
            eigenvalue,
            reason: Obstruction::Unreachable,
        } => ControlError::NotStabilizable { eigenvalue },
        other => ControlError::Linalg(other),
    }
}

//! The error type of every routine in this crate.

use faer::c64;

/// Why a linear-algebra routine refused its input or could not produce a verified answer.
///
/// Input errors name the argument (`a`, `b`, `q`, `r`, `s`) as it appears in the
/// routine's equation; solver errors carry what the solver reached.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinalgError {
    /// A matrix argument has the wrong shape.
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
    /// A matrix argument has no entries where the routine needs at least one.
    #[error("{name}: empty ({rows}x{cols}); the problem needs at least one state")]
    Empty {
        /// The argument.
        name: &'static str,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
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
    /// A matrix that must be symmetric is not.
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
    /// A matrix that must be positive definite is not.
    #[error("{name}: not positive definite (Cholesky pivot {pivot} is {value:e})")]
    NotPositiveDefinite {
        /// The argument or the derived matrix, e.g. `r` or `r + b'xb`.
        name: &'static str,
        /// Index of the first non-positive pivot (0-based).
        pivot: usize,
        /// Its value.
        value: f64,
    },
    /// A matrix that must be Schur stable (all eigenvalues inside the unit circle) is not.
    #[error(
        "{name}: not stable: eigenvalue {re} {sign} {im_abs}i has modulus {modulus}, not below 1",
        re = eigenvalue.re, sign = if eigenvalue.im < 0.0 { '-' } else { '+' },
        im_abs = eigenvalue.im.abs(), modulus = eigenvalue.norm()
    )]
    NotStable {
        /// The argument.
        name: &'static str,
        /// The eigenvalue of largest modulus.
        eigenvalue: c64,
    },
    /// A solver parameter is outside its range, e.g. a negative
    /// [`DareParams::stability_margin`](crate::DareParams::stability_margin), which would
    /// let the solver accept a closed loop that is not stable.
    #[error("params.{name}: {value} is not {expected}")]
    InvalidParameter {
        /// The field of the parameter struct.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The range it must lie in, in words.
        expected: &'static str,
    },
    /// The Riccati equation has no stabilizing solution, or (with
    /// [`Obstruction::Rounding`]) none whose gain can be verified stabilizing in `f64`.
    #[error(
        "no stabilizing solution: the mode at eigenvalue {re} {sign} {im_abs}i (modulus {modulus}) {reason}",
        re = eigenvalue.re, sign = if eigenvalue.im < 0.0 { '-' } else { '+' },
        im_abs = eigenvalue.im.abs(), modulus = eigenvalue.norm()
    )]
    NoStabilizingSolution {
        /// The eigenvalue (of `a`, or of the closed loop when no mode of `a` is to blame)
        /// on or outside the unit circle that cannot be moved inside it (for
        /// [`Obstruction::ClosedLoop`] and [`Obstruction::Rounding`]: of modulus at least
        /// `1 - stability_margin`).
        eigenvalue: c64,
        /// Why the mode cannot be moved inside the unit circle (displayed as words).
        reason: Obstruction,
    },
    /// An iterative method stopped before meeting its tolerance.
    #[error(
        "{method}: no convergence after {iterations} iterations (relative residual {residual:e})"
    )]
    NoConvergence {
        /// The method that stopped.
        method: &'static str,
        /// Iterations done.
        iterations: usize,
        /// Relative residual (or relative change) reached; NaN where none could be
        /// evaluated (a DARE iterate at which `r + b'xb` is indefinite).
        residual: f64,
    },
    /// A matrix the algorithm must invert is numerically singular.
    #[error("{name}: numerically singular (pivot ratio {pivot_ratio:e})")]
    Singular {
        /// The matrix, e.g. `i + g h` inside the doubling iteration.
        name: &'static str,
        /// Smallest over largest LU pivot modulus.
        pivot_ratio: f64,
    },
}

/// Why a mode keeps a Riccati equation from having a stabilizing solution: the `reason` of
/// [`LinalgError::NoStabilizingSolution`], found by the PBH tests of [`crate::dare`]'s
/// diagnosis. Its `Display` is the phrase that error message ends with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Obstruction {
    /// The mode, on or outside the unit circle, is not reachable through `b`: `(a, b)` is
    /// not stabilizable, and no feedback moves it. A judgment in floating point, made
    /// only after the solvers found no verified stabilizing solution: the PBH test's
    /// smallest singular value of $[A - \lambda I,\ B]$, with each block scaled to unit
    /// norm, is at most $10^{-8}$. A mode reached through an input some $10^8$ times
    /// weaker than the others' is called unreachable (on the mixed-mode sweep of
    /// `tests/dare_mixed_modes.rs`, where every problem is stabilizable in exact
    /// arithmetic, about 75 of 900 a seed; SciPy 1.17.1 returned an X within $10^{-6}$ on
    /// 3 of those 296, each of which fails this crate's verification).
    Unreachable,
    /// The mode lies on the unit circle and is not seen by the cost `q`: the symplectic
    /// pencil has an eigenvalue on the unit circle, and the closed loop keeps it there.
    UnobservedOnUnitCircle,
    /// Neither test blames a mode of `a`: the eigenvalue is the computed closed loop's, of
    /// modulus at least `1 - stability_margin` (with the default margin: on or outside the
    /// unit circle, a problem at the edge of stabilizability, beyond what the tests
    /// resolve in floating point; with a wide margin, a closed loop that is stable but
    /// slower than the margin asks).
    ClosedLoop,
    /// As [`ClosedLoop`](Self::ClosedLoop), but the eigenvalue is within the rounding
    /// error of forming the closed loop $A - BK$ in floating point, about
    /// $(m + 2)\,\varepsilon\,(\|A\|_F + \|B\|_F \|K\|_F)$, so that no closed loop of
    /// modulus below one can be told apart from it: the data are too badly scaled for a
    /// gain to be verified stabilizing in `f64` (scalar $a = 10^{20}$, $b = q = r = 1$:
    /// the closed loop is $10^{-20}$, the rounding of $a - bk$ about $10^5$). Scaling the
    /// state (a smaller $\|A\|$, with $B$, $Q$ and $S$ to match) is the remedy.
    Rounding,
}

impl std::fmt::Display for Obstruction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Unreachable => "is not reachable through b: (a, b) is not stabilizable",
            Self::UnobservedOnUnitCircle => "lies on the unit circle and is not seen by the cost q",
            Self::ClosedLoop => {
                "stays in the computed closed loop at modulus 1 - stability_margin or above"
            }
            Self::Rounding => {
                "stays in the computed closed loop, within the rounding error of forming \
                 a - b k: the data are too badly scaled to verify a stabilizing gain in f64 \
                 (scale the state)"
            }
        })
    }
}

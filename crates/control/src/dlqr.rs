//! The infinite-horizon discrete LQR: $u = -K x$ minimizing
//! $\sum_k x^T Q x + u^T R u + 2 x^T N u$ (MATLAB `dlqr`).

use crate::error::from_dare;
use crate::{ControlError, check};
use faer::{Mat, MatRef, c64};
use lqg_linalg::{DareInfo, DareParams, DareSolution, DareWorkspace, dare, dare_into};

/// The result of [`dlqr`], with MATLAB's names: `[K, S, e] = dlqr(A, B, Q, R, N)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Dlqr {
    /// The state-feedback gain $K = (R + B^T S B)^{-1}(B^T S A + N^T)$, `m x n`;
    /// $u(k) = -K x(k)$ is optimal. The paper calls it $L$ (eqs. 19, 22-23).
    pub k: Mat<f64>,
    /// $S = S^T \succeq 0$, the stabilizing solution of the DARE
    /// $A^T S A - S - (A^T S B + N)(R + B^T S B)^{-1}(B^T S A + N^T) + Q = 0$; the optimal
    /// cost from $x(0)$ is $x(0)^T S x(0)$.
    pub s: Mat<f64>,
    /// The closed-loop eigenvalues, of $A - B K$, sorted by decreasing modulus; all inside
    /// the unit circle.
    pub e: Vec<c64>,
    /// Relative residual of the DARE at `s` (see [`lqg_linalg::DareSolution::residual`]).
    pub residual: f64,
    /// What the Riccati solver did.
    pub info: DareInfo,
    /// The Riccati solver's buffers, for [`dlqr_into`] (compares equal whatever it holds).
    workspace: DareWorkspace,
}

impl Dlqr {
    /// The gain $K$ (MATLAB's `K`, the paper's $L$).
    pub fn gain(&self) -> MatRef<'_, f64> {
        self.k.as_ref()
    }

    /// The Riccati solution $S$ (MATLAB's `S`).
    pub fn riccati_solution(&self) -> MatRef<'_, f64> {
        self.s.as_ref()
    }

    /// The eigenvalues of $A - B K$ (MATLAB's `e`).
    pub fn closed_loop_eigenvalues(&self) -> &[c64] {
        &self.e
    }
}

/// Discrete-time linear-quadratic regulator: the gain $K$ of the state feedback
/// $u(k) = -K x(k)$ that minimizes
///
/// $$J = \sum_{k=0}^{\infty} x(k)^T Q x(k) + u(k)^T R u(k) + 2 x(k)^T N u(k)$$
///
/// subject to $x(k+1) = A x(k) + B u(k)$, with `a` `n x n`, `b` `n x m`, `q` `n x n`
/// symmetric, `r` `m x m` symmetric positive definite and the optional cross weight `n`
/// `n x m` (`None` is $N = 0$).
///
/// MATLAB / Octave: `[K, S, e] = dlqr(A, B, Q, R, N)`; python-control:
/// `K, S, E = dlqr(A, B, Q, R, N)`. The paper's eq. (22), `L = dlqr(F, G, Q1, Q2)`, is
/// `dlqr(f, g, q1, q2, None)?.k`.
///
/// # Errors
/// - [`ControlError::Dimension`]: `a` not square or empty, `b` without the rows of `a`
///   or without columns, `q`, `r` or `n` of the wrong shape;
/// - [`ControlError::NonFinite`]: a NaN or infinite entry;
/// - [`ControlError::NotSymmetric`]: `q` or `r`;
/// - [`ControlError::NotPositiveDefinite`]: for `r`;
/// - [`ControlError::NotStabilizable`]: a mode of `a` on or outside the unit circle that
///   `b` does not reach, named by its eigenvalue;
/// - [`ControlError::Linalg`]: any other failure of [`lqg_linalg::dare`] (a unit-circle
///   mode unseen by the cost, no convergence, `r + b'sb` not positive definite for an
///   indefinite weight).
///
/// `q` is not required to be positive semidefinite (neither does the solver); for the
/// usual LQR guarantees pass $[Q, N; N^T, R] \succeq 0$.
///
/// # Accuracy
/// Inherits [`lqg_linalg::dare`]'s verification: `s` symmetric, the DARE's relative
/// residual below `1e-9` (typically a few ulps), every closed-loop eigenvalue of modulus
/// below $1 - 10^{-12}$. On the paper's model `k` agrees with SciPy, python-control,
/// SLICOT and Octave to about `1e-15` relative.
///
/// # Algorithm
/// [`lqg_linalg::dare`] with the cross weight as its `s` (structure-preserving doubling
/// plus Newton-Hewer refinement); $K$ is the solver's gain and `e` its verified
/// closed-loop spectrum.
///
/// ```
/// use faer::mat;
/// use lqg_control::dlqr;
///
/// // Double integrator, h = 1: the optimal closed loop is stable and S solves the DARE.
/// let a = mat![[1.0, 1.0], [0.0, 1.0]];
/// let b = mat![[0.5], [1.0]];
/// let q = mat![[1.0, 0.0], [0.0, 0.0]];
/// let r = mat![[1.0]];
/// let lqr = dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None)?;
/// assert!(lqr.closed_loop_eigenvalues().iter().all(|e| e.norm() < 1.0));
/// assert!(lqr.residual < 1e-14);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dlqr(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
) -> Result<Dlqr, ControlError> {
    check_data(a, b, q, r, n)?;
    let sol = dare(a, b, q, r, n, &DareParams::default()).map_err(from_dare)?;
    Ok(Dlqr {
        k: sol.k,
        s: sol.x,
        e: sol.closed_loop_eigenvalues,
        residual: sol.residual,
        info: sol.info,
        workspace: DareWorkspace::default(),
    })
}

/// [`dlqr`] into the storage of an earlier result: the same gain, Riccati solution and
/// eigenvalues (the same bits), written into `out` through [`lqg_linalg::dare_into`],
/// whose matrices and eigenvalue vector are reused when their shapes fit.
///
/// For gain scheduling and other loops that must not allocate: with `out` from an earlier
/// call of the same shapes, the call makes no heap allocation up to order 160 (tested with
/// up to half as many inputs as states): the Riccati solver keeps its buffers in `out`,
/// allocation-free up to order 160 as [`lqg_linalg::dare_into`] is, and the check of `r`
/// ([`lqg_linalg::is_positive_definite`]) factors in a buffer kept per thread.
///
/// # Errors
/// Those of [`dlqr`]. On error `out` keeps its storage, but its eigenvalues may have been
/// overwritten: read `out` only after an `Ok`.
///
/// ```
/// use faer::mat;
/// use lqg_control::{dlqr, dlqr_into};
///
/// // Double integrator, h = 1: a schedule over the weight on the input.
/// let (a, b, q) = (mat![[1.0, 1.0], [0.0, 1.0]], mat![[0.5], [1.0]], mat![[1.0, 0.0], [0.0, 0.0]]);
/// let mut lqr = dlqr(a.as_ref(), b.as_ref(), q.as_ref(), mat![[1.0]].as_ref(), None)?;
/// for rho in [0.1, 1.0, 10.0] {
///     let r = mat![[rho]];
///     dlqr_into(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &mut lqr)?;
///     assert_eq!(lqr.k, dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None)?.k);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dlqr_into(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
    out: &mut Dlqr,
) -> Result<(), ControlError> {
    check_data(a, b, q, r, n)?;
    // The solver's view of `out`'s storage (empty faer matrices do not allocate).
    let mut sol = DareSolution {
        x: std::mem::replace(&mut out.s, Mat::new()),
        k: std::mem::replace(&mut out.k, Mat::new()),
        closed_loop_eigenvalues: std::mem::take(&mut out.e),
        residual: out.residual,
        info: out.info,
        workspace: std::mem::take(&mut out.workspace),
    };
    let result = dare_into(a, b, q, r, n, &DareParams::default(), &mut sol);
    out.s = sol.x;
    out.k = sol.k;
    out.e = sol.closed_loop_eigenvalues;
    out.workspace = sol.workspace;
    result.map_err(from_dare)?;
    out.residual = sol.residual;
    out.info = sol.info;
    Ok(())
}

/// The input checks of [`dlqr`]: the LQR data and the cross weight `n`.
fn check_data(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
) -> Result<(), ControlError> {
    let (states, inputs) = check::lqr_data(a, b, q, r)?;
    if let Some(n) = n {
        check::shape("n", n, states, inputs, || {
            format!("{states}x{inputs} (as b)")
        })?;
        check::finite("n", n)?;
    }
    Ok(())
}

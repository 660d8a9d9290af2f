//! The steady-state Kalman filter of a discrete model, MATLAB's `dlqe`: the stabilizing
//! solution $P$ of $P = A P A^T - (A P C^T + G N)(C P C^T + R)^{-1}(C P A^T + N^T G^T) + G Q G^T$
//! and the gains built on it.

use crate::dense::{backward_solve_t, cholesky, forward_solve};
use crate::{EstimationError, check};
use faer::{Mat, MatRef, c64};
use lqg_linalg::{DareParams, LinalgError, Obstruction, dare};

/// The steady-state Kalman filter returned by [`dlqe`].
///
/// For $x(k+1) = A x(k) + B u(k) + G w(k)$, $y(k) = C x(k) + v(k)$ with
/// $E[w w^T] = Q$, $E[v v^T] = R$, $E[w v^T] = N$, write
/// $S = C P C^T + R$ for the innovation covariance. The fields, and what other tools call
/// them:
///
/// | field | formula | MATLAB `dlqe` / `kalman` | python-control `dlqe` | Octave `dlqe` |
/// |---|---|---|---|---|
/// | [`filter_gain`](Self::filter_gain) | $M = P C^T S^{-1}$ | `M` (1st output) / `M` | not returned | `l` (1st output) |
/// | [`predictor_gain`](Self::predictor_gain) | $L = A M + G N S^{-1}$ | not returned / `L` | `L` (1st output) | not returned |
/// | [`a_priori_covariance`](Self::a_priori_covariance) | $P = E[\tilde x(k\|k-1) \tilde x(k\|k-1)^T]$ | `P` / `P` | `P` | `m` |
/// | [`a_posteriori_covariance`](Self::a_posteriori_covariance) | $Z = P - M C P$ | `Z` / `Z` | not returned | `p` |
/// | [`estimator_eigenvalues`](Self::estimator_eigenvalues) | $\operatorname{eig}(A - L C)$ | `E` / — | `E` | `e` |
///
/// The trap: MATLAB's `[M, P, Z, E] = dlqe(...)` and python-control's
/// `L, P, E = dlqe(...)` both return "the gain" first, but MATLAB's is the filter
/// (innovation) gain $M$ of the measurement update $\hat x(k) = \bar x(k) + M(y(k) - C \bar x(k))$
/// (paper eq. 12, whose gain eq. 17 prints), while python-control's is the predictor gain
/// $L = A M$ of $\hat x(k+1) = A \hat x(k) + B u(k) + L(y(k) - C \hat x(k))$.
#[derive(Clone, Debug)]
pub struct Dlqe {
    /// $M = P C^T (C P C^T + R)^{-1}$, `n x p`: the filter (innovation) gain of the
    /// measurement update, MATLAB's `M`, the $K$ of paper eqs. (12) and (17). Use it with
    /// [`FilteringObserver`](crate::FilteringObserver).
    pub filter_gain: Mat<f64>,
    /// $L = A M + G N (C P C^T + R)^{-1}$, `n x p` ($L = A M$ without `n`): the predictor
    /// gain, python-control's `L`, MATLAB `kalman`'s `L`. Use it with
    /// [`PredictiveObserver`](crate::PredictiveObserver).
    pub predictor_gain: Mat<f64>,
    /// $P$, `n x n`: the steady-state a priori error covariance
    /// $E[(x(k) - \bar x(k))(x(k) - \bar x(k))^T]$, the stabilizing solution of the filter
    /// Riccati equation. MATLAB's `P`.
    pub a_priori_covariance: Mat<f64>,
    /// $Z = P - M C P$ $(= (I - M C) P (I - M C)^T + M R M^T)$, `n x n`: the steady-state a
    /// posteriori error covariance $E[(x(k) - \hat x(k))(x(k) - \hat x(k))^T]$, symmetric.
    /// MATLAB's `Z`.
    pub a_posteriori_covariance: Mat<f64>,
    /// $S = C P C^T + R$, `p x p`: the steady-state innovation covariance.
    pub innovation_covariance: Mat<f64>,
    /// The eigenvalues of $A - L C$ (equal to MATLAB's $\operatorname{eig}(A - A M C)$ when
    /// `n` is absent), sorted by decreasing modulus; all inside the unit circle.
    pub estimator_eigenvalues: Vec<c64>,
    /// Relative residual of the filter Riccati equation as reported by
    /// [`lqg_linalg::dare`].
    pub riccati_residual: f64,
}

/// Designs the steady-state Kalman filter of a discrete model, MATLAB
/// `[M, P, Z, E] = dlqe(A, G, C, Q, R, N)` (paper eq. 15).
///
/// For $x(k+1) = A x(k) + B u(k) + G w(k)$, $y(k) = C x(k) + v(k)$, with white noises of
/// covariances $E[w w^T] = Q$, $E[v v^T] = R$, $E[w v^T] = N$, returns the stabilizing
/// solution $P$ of the filter Riccati equation
///
/// $$P = A P A^T - (A P C^T + G N)(C P C^T + R)^{-1}(C P A^T + N^T G^T) + G Q G^T$$
///
/// and the gains, covariances and eigenvalues of [`Dlqe`] (see its table for the names
/// MATLAB, python-control and Octave use). `a` is `n x n`, `g` `n x nw` (`None`: the
/// identity, `nw = n`), `c` `p x n`, `q` `nw x nw` symmetric positive semidefinite, `r`
/// `p x p` symmetric positive definite, `n` `nw x p` (`None`: zero). $B$ does not enter.
///
/// The paper's `dlqe(F, I4, C, 0.01 I4, 0.01 I2)` gives eq. (17):
/// $M \approx [0.6736, 0.0500; 0.3132, -0.0052; 0.0500, 0.8489; 0.8913, 1.3976]$.
///
/// # Errors
/// - [`EstimationError::Dimension`] for `a` not square or empty, `g` without the rows of
///   `a`, `c` without its columns, `q`, `r`, `n` not matching `g` and `c`;
/// - [`EstimationError::NonFinite`] for any NaN or infinite entry;
/// - [`EstimationError::NotSymmetric`] for `q` or `r`;
/// - [`EstimationError::NotPositiveSemidefinite`] for `q`;
/// - [`EstimationError::NotPositiveDefinite`] for `r`;
/// - [`EstimationError::NotDetectable`] for any mode of `a` on or outside the unit circle that
///   `c` does not observe;
/// - [`EstimationError::UnexcitedUnitCircleMode`] for any mode on the unit circle that the
///   process noise $G Q G^T$ (with `n`: $G (Q - N R^{-1} N^T) G^T$) does not reach;
/// - [`EstimationError::Linalg`] for any other failure of the Riccati solver.
///
/// # Accuracy
/// $P$ is verified by [`lqg_linalg::dare`]: symmetric, relative residual below `1e-9`
/// (typically a few ulps) and every eigenvalue of $A - L C$ of modulus below
/// $1 - 10^{-12}$. On the paper's model $M$ and $P$ agree with 50-digit references to a few
/// ulps (tests: `1e-12` relative against SciPy, SLICOT, Octave and mpmath).
///
/// # Algorithm
/// Duality: $P$ is the stabilizing solution of the control DARE with
/// $(A^T, C^T, G Q G^T, R, G N)$, solved by [`lqg_linalg::dare`] (structure-preserving
/// doubling, Newton refinement). Then $S = C P C^T + R$ is factored by Cholesky and
/// $M = P C^T S^{-1}$, $L = A M + G N S^{-1}$, $Z = P - M (C P)$ (symmetrized). The
/// eigenvalues are those the DARE solver verified for $(A - L C)^T$. A failure of the
/// solver's diagnosis is translated to the filtering vocabulary: a mode not reachable
/// through $C^T$ is a mode not observable through $C$.
///
/// ```
/// use faer::mat;
/// use lqg_estimation::dlqe;
///
/// // Random walk observed in noise: x(k+1) = x(k) + w, y = x + v, Q = 1, R = 1.
/// // P solves P^2 - P - 1 = 0: P = (1 + sqrt 5) / 2, M = P / (P + 1) = L.
/// let one = mat![[1.0]];
/// let k = dlqe(one.as_ref(), None, one.as_ref(), one.as_ref(), one.as_ref(), None)?;
/// let p = (1.0 + 5f64.sqrt()) / 2.0;
/// assert!((k.a_priori_covariance[(0, 0)] - p).abs() < 1e-14);
/// assert!((k.filter_gain[(0, 0)] - p / (p + 1.0)).abs() < 1e-14);
/// assert!((k.a_posteriori_covariance[(0, 0)] - p / (p + 1.0)).abs() < 1e-14);
/// assert!(k.estimator_eigenvalues[0].norm() < 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dlqe(
    a: MatRef<'_, f64>,
    g: Option<MatRef<'_, f64>>,
    c: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
) -> Result<Dlqe, EstimationError> {
    // Validation, in argument order.
    let nx = check::square("a", a)?;
    check::finite("a", a)?;
    let nw = match g {
        Some(g) => {
            let nw = check::rows("g", g, nx, "rows: the states of a")?;
            check::finite("g", g)?;
            nw
        }
        None => nx,
    };
    let p = check::columns("c", c, nx, "outputs x states of a")?;
    check::finite("c", c)?;
    check::covariance("q", q, nw, "the columns of g", check::positive_semidefinite)?;
    check::covariance("r", r, p, "the outputs of c", check::positive_definite)?;
    if let Some(n) = n {
        check::shape("n", n, nw, p, "columns of g x outputs of c")?;
        check::finite("n", n)?;
    }

    // Dual DARE data. The transposes are views (the DARE copies its inputs); an identity
    // g (the paper's eq. 15) gives G Q G' = Q exactly, without the two products.
    let at = a.transpose();
    let ct = c.transpose();
    // A q that symmetrizing would not change is passed as it is.
    let gqg = match g {
        Some(g) if !is_identity(g) => Some(g * q * g.transpose()),
        _ if !symmetrize_keeps(q) => Some(q.to_owned()),
        _ => None,
    };
    let gqg = match gqg {
        Some(mut m) => {
            lqg_linalg::symmetrize(m.as_mut())?;
            Some(m)
        }
        None => None,
    };
    let gn = n.map(|n| match g {
        Some(g) => g * n,
        None => n.to_owned(),
    });
    let sol = dare(
        at,
        ct,
        gqg.as_ref().map_or(q, |m| m.as_ref()),
        r,
        gn.as_ref().map(|m| m.as_ref()),
        &DareParams::default(),
    )
    .map_err(translate)?;

    // Gains from P.
    let pm = sol.x;
    let pct = &pm * c.transpose(); // n x p
    let mut s = c * &pct;
    s += r;
    lqg_linalg::symmetrize(s.as_mut())?;
    // One scratch vector: S column-major, its Cholesky factor, and a row of the divisions.
    let mut scratch = vec![0.0; 2 * p * p + p];
    let (sv, rest) = scratch.split_at_mut(p * p);
    let (l_chol, w) = rest.split_at_mut(p * p);
    for (k, x) in sv.iter_mut().enumerate() {
        *x = s[(k % p, k / p)];
    }
    if cholesky(l_chol, sv, p).is_err() {
        return Err(EstimationError::NotPositiveDefinite {
            name: "c p c' + r",
            min_eigenvalue: lqg_linalg::eigenvalues(s.as_ref()).map_or(f64::NAN, |e| {
                e.iter().map(|z| z.re).fold(f64::INFINITY, f64::min)
            }),
        });
    }
    // Right division X S^{-1} row by row: S x_i' = X_i' (S symmetric).
    let mut right_divide = |x: &Mat<f64>| -> Mat<f64> {
        let mut out = Mat::<f64>::zeros(x.nrows(), p);
        for i in 0..x.nrows() {
            for j in 0..p {
                w[j] = x[(i, j)];
            }
            forward_solve(l_chol, w, p);
            backward_solve_t(l_chol, w, p);
            for j in 0..p {
                out[(i, j)] = w[j];
            }
        }
        out
    };
    let filter_gain = right_divide(&pct);
    let mut predictor_gain = a * &filter_gain;
    if let Some(gn) = &gn {
        predictor_gain += right_divide(gn);
    }
    // Z = P - M (P C')', the difference formed in the product's storage.
    let mut z = &filter_gain * pct.transpose();
    for j in 0..nx {
        for i in 0..nx {
            z[(i, j)] = pm[(i, j)] - z[(i, j)];
        }
    }
    lqg_linalg::symmetrize(z.as_mut())?;

    Ok(Dlqe {
        filter_gain,
        predictor_gain,
        a_priori_covariance: pm,
        a_posteriori_covariance: z,
        innovation_covariance: s,
        estimator_eigenvalues: sol.closed_loop_eigenvalues,
        riccati_residual: sol.residual,
    })
}

/// Translates the control-side diagnosis of the dual DARE into filtering terms.
/// Whether `g` is the identity matrix, exactly.
fn is_identity(g: MatRef<'_, f64>) -> bool {
    g.nrows() == g.ncols()
        && (0..g.ncols())
            .all(|j| (0..g.nrows()).all(|i| g[(i, j)] == if i == j { 1.0 } else { 0.0 }))
}

/// Whether [`lqg_linalg::symmetrize`] leaves the square `a` as it is: every
/// $(a_{ij} + a_{ji}) / 2$ equals $a_{ij}$ and $a_{ji}$.
fn symmetrize_keeps(a: MatRef<'_, f64>) -> bool {
    (0..a.ncols()).all(|j| {
        (j + 1..a.nrows()).all(|i| {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            v.to_bits() == a[(i, j)].to_bits() && v.to_bits() == a[(j, i)].to_bits()
        })
    })
}

fn translate(e: LinalgError) -> EstimationError {
    match e {
        LinalgError::NoStabilizingSolution {
            eigenvalue,
            reason: Obstruction::Unreachable,
        } => EstimationError::NotDetectable { eigenvalue },
        LinalgError::NoStabilizingSolution {
            eigenvalue,
            reason: Obstruction::UnobservedOnUnitCircle,
        } => EstimationError::UnexcitedUnitCircleMode { eigenvalue },
        other => EstimationError::Linalg(other),
    }
}

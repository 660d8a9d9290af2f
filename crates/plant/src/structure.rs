//! Poles, stability, controllability and observability: the Kalman matrices
//! $[B, AB, \dots, A^{n-1}B]$ (MATLAB `ctrb`), $[C; CA; \dots; CA^{n-1}]$ (MATLAB `obsv`)
//! and the Popov–Belevitch–Hautus (PBH) rank tests
//! $\operatorname{rank}[A - \lambda I, B] = n$, $\operatorname{rank}[A - \lambda I; C] = n$.

use crate::{PlantError, StateSpace};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par, c64};
use lqg_linalg::{eigenvalues, seq};

/// Relative tolerance of the PBH tests: a mode $\lambda$ counts as unreachable when
/// $\sigma_{\min}([A - \lambda I, B]) \le 10^{-10} \|[A, B]\|_F$ (unobservable when
/// $\sigma_{\min}([A - \lambda I; C]) \le 10^{-10} \|[A; C]\|_F$).
///
/// The computed $\lambda$ is an eigenvalue of a matrix within about $u \|A\|$ of $A$
/// ($u = 2^{-53}$), so an exactly unreachable mode with eigenvalue condition number
/// $\kappa$ shows a singular value of about $\kappa u \|A\|$: the tolerance accepts
/// $\kappa$ up to about $10^5$. A mode that is reachable, but only with a relative singular
/// value below $10^{-10}$, is reported as unreachable: numerically it is.
pub const PBH_RELATIVE_TOLERANCE: f64 = 1e-10;

/// The poles of a model: the eigenvalues of $A$ (MATLAB `pole(sys)`, `eig(A)`), sorted by
/// decreasing modulus, then real part, then imaginary part, as [`lqg_linalg::eigenvalues`].
///
/// # Errors
///
/// [`PlantError::Linalg`] if the eigenvalue iteration does not converge (the model itself
/// is valid by construction).
///
/// # Accuracy
///
/// Backward stable: the poles are the exact eigenvalues of $A + E$ with
/// $\|E\| \approx u \|A\|$; a pole with condition number $\kappa$ is accurate to about
/// $\kappa u \|A\|$.
///
/// # Algorithm
///
/// [`lqg_linalg::eigenvalues`] (balancing, Hessenberg reduction, Francis double-shift QR).
///
/// # Example
///
/// ```
/// use faer::mat;
/// use lqg_plant::{poles, ContinuousStateSpace};
///
/// let sys = ContinuousStateSpace::new(
///     mat![[0.0, 1.0], [-2.0, -3.0]], mat![[0.0], [1.0]], mat![[1.0, 0.0]], None)?;
/// let p = poles(&sys)?; // s^2 + 3 s + 2 = (s + 1)(s + 2)
/// assert!((p[0].re + 2.0).abs() < 1e-14 && (p[1].re + 1.0).abs() < 1e-14);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn poles<S: StateSpace>(sys: &S) -> Result<Vec<c64>, PlantError> {
    Ok(eigenvalues(sys.a())?)
}

/// Whether a model is asymptotically stable: every pole has $\operatorname{Re}\lambda < 0$
/// (continuous) or $|\lambda| < 1$ (discrete) (MATLAB `isstable`).
///
/// # Errors
///
/// As [`poles`].
///
/// # Accuracy
///
/// A strict test on the computed poles: a pole within about $\kappa u \|A\|$ of the
/// stability boundary may be classified either way.
///
/// # Algorithm
///
/// [`poles`], then the strict test of [`TimeDomain::is_stable_eigenvalue`](crate::TimeDomain::is_stable_eigenvalue).
///
/// # Example
///
/// ```
/// use faer::mat;
/// use lqg_plant::{is_stable, DiscreteStateSpace};
///
/// let sys = DiscreteStateSpace::new(mat![[0.5, 1.0], [0.0, -0.9]], mat![[0.0], [1.0]],
///                                   mat![[1.0, 0.0]], None, 0.1)?;
/// assert!(is_stable(&sys)?);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn is_stable<S: StateSpace>(sys: &S) -> Result<bool, PlantError> {
    let domain = sys.domain();
    Ok(poles(sys)?
        .into_iter()
        .all(|lambda| domain.is_stable_eigenvalue(lambda)))
}

/// The controllability matrix $\mathcal{C} = [B, AB, A^2 B, \dots, A^{n-1} B]$,
/// `states x (states * inputs)` (MATLAB `ctrb(A, B)`).
///
/// # Accuracy
///
/// The powers are formed by repeated products, so the columns can differ in scale by
/// $\|A\|^{n-1}$: a rank decision on this matrix is unreliable beyond small, well-scaled
/// models. Use [`check_controllable`] (PBH) to decide controllability.
///
/// # Algorithm
///
/// $n - 1$ products $A \cdot (A^{k-1} B)$.
///
/// # Example
///
/// ```
/// use faer::mat;
/// use lqg_plant::{ctrb, ContinuousStateSpace};
///
/// let sys = ContinuousStateSpace::new(
///     mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]], mat![[1.0, 0.0]], None)?;
/// assert_eq!(ctrb(&sys), mat![[0.0, 1.0], [1.0, 0.0]]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn ctrb<S: StateSpace>(sys: &S) -> Mat<f64> {
    let (a, b) = (sys.a(), sys.b());
    let (n, m) = (sys.states(), sys.inputs());
    let mut out = Mat::zeros(n, n * m);
    out.submatrix_mut(0, 0, n, m).copy_from(b);
    // The shapes are those of a state space, so faer's product (sequential, as
    // `lqg_linalg::seq::matmul` runs it) is called directly, without a check to fail.
    let mut next = Mat::zeros(n, m);
    for k in 1..n {
        let prev = out.submatrix(0, (k - 1) * m, n, m);
        matmul(next.as_mut(), Accum::Replace, a, prev, 1.0, Par::Seq);
        out.submatrix_mut(0, k * m, n, m).copy_from(&next);
    }
    out
}

/// The observability matrix $\mathcal{O} = [C; CA; CA^2; \dots; CA^{n-1}]$,
/// `(states * outputs) x states` (MATLAB `obsv(A, C)`).
///
/// # Accuracy
///
/// As [`ctrb`]; use [`check_observable`] (PBH) to decide observability.
///
/// # Algorithm
///
/// $n - 1$ products $(C A^{k-1}) \cdot A$.
///
/// # Example
///
/// ```
/// use faer::mat;
/// use lqg_plant::{obsv, ContinuousStateSpace};
///
/// let sys = ContinuousStateSpace::new(
///     mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]], mat![[1.0, 0.0]], None)?;
/// assert_eq!(obsv(&sys), mat![[1.0, 0.0], [0.0, 1.0]]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn obsv<S: StateSpace>(sys: &S) -> Mat<f64> {
    let (a, c) = (sys.a(), sys.c());
    let (n, p) = (sys.states(), sys.outputs());
    let mut out = Mat::zeros(n * p, n);
    out.submatrix_mut(0, 0, p, n).copy_from(c);
    // As in `ctrb`.
    let mut next = Mat::zeros(p, n);
    for k in 1..n {
        let prev = out.submatrix((k - 1) * p, 0, p, n);
        matmul(next.as_mut(), Accum::Replace, prev, a, 1.0, Par::Seq);
        out.submatrix_mut(k * p, 0, p, n).copy_from(&next);
    }
    out
}

/// Which modes a PBH test examines.
#[derive(Clone, Copy)]
enum Modes {
    All,
    Unstable,
}

/// Returns the examined mode with the smallest relative singular value at or below the
/// tolerance, with that value.
///
/// `input` is `b` (test of `[a - λi, b]`) or, for the dual test, `c^T` with `a^T` (the
/// singular values of `[a^T - λi, c^T]` are those of `[a - λi; c]` for real `a`, `c`).
fn pbh_worst<S: StateSpace>(
    sys: &S,
    dual: bool,
    modes: Modes,
    name: &'static str,
) -> Result<Option<(c64, f64)>, PlantError> {
    let domain = sys.domain();
    let (a, input): (MatRef<'_, f64>, MatRef<'_, f64>) = if dual {
        (sys.a().transpose(), sys.c().transpose())
    } else {
        (sys.a(), sys.b())
    };
    let n = a.nrows();
    let k = input.ncols();
    let scale = (a.norm_l2().powi(2) + input.norm_l2().powi(2)).sqrt();
    let mut worst: Option<(c64, f64)> = None;
    for lambda in poles(sys)? {
        // Conjugate modes have the same singular values; test the upper one only.
        if lambda.im < 0.0 {
            continue;
        }
        if matches!(modes, Modes::Unstable) && domain.is_stable_eigenvalue(lambda) {
            continue;
        }
        let m = Mat::<c64>::from_fn(n, n + k, |i, j| {
            if j < n {
                let diag = if i == j { lambda } else { c64::new(0.0, 0.0) };
                c64::new(a[(i, j)], 0.0) - diag
            } else {
                c64::new(input[(i, j - n)], 0.0)
            }
        });
        let sv = seq::singular_values(m.as_ref()).map_err(|_| PlantError::Svd { name })?;
        let smin = sv.iter().copied().fold(f64::INFINITY, f64::min);
        let rel = if scale > 0.0 { smin / scale } else { 0.0 };
        if rel <= PBH_RELATIVE_TOLERANCE && worst.is_none_or(|(_, w)| rel < w) {
            worst = Some((lambda, rel));
        }
    }
    Ok(worst)
}

/// Checks that every mode is reachable from the input: $\operatorname{rank}[A - \lambda I,
/// B] = n$ for every eigenvalue $\lambda$ of $A$ (PBH test; MATLAB
/// `rank(ctrb(A, B)) == n`, done robustly). The same test in both time domains.
///
/// # Errors
///
/// - [`PlantError::NotControllable`] naming the eigenvalue of the unreachable mode (of
///   several, the one with the smallest relative singular value), e.g.
///   `not controllable: mode at eigenvalue -1 + 0i is not reachable from the input`.
/// - [`PlantError::Linalg`] / [`PlantError::Svd`] if an eigenvalue or singular value
///   iteration fails.
///
/// # Accuracy
///
/// A mode is unreachable when
/// $\sigma_{\min}([A - \lambda I, B]) \le$ [`PBH_RELATIVE_TOLERANCE`] $\cdot \|[A, B]\|_F$.
///
/// # Algorithm
///
/// [`poles`], then for each eigenvalue (one of each conjugate pair) the singular values of
/// the complex $n \times (n + m)$ matrix $[A - \lambda I, B]$ (faer's SVD). Hautus,
/// "Controllability and observability conditions of linear autonomous systems", Proc.
/// KNAW A 72, 1969. Cost $O(n^3 (n + m))$.
///
/// # Example
///
/// ```
/// use faer::mat;
/// use lqg_plant::{check_controllable, ContinuousStateSpace, PlantError};
///
/// // The second state is decoupled from the input.
/// let sys = ContinuousStateSpace::new(
///     mat![[-2.0, 0.0], [0.0, -1.0]], mat![[1.0], [0.0]], mat![[1.0, 1.0]], None)?;
/// let err = check_controllable(&sys).unwrap_err();
/// assert!(matches!(err, PlantError::NotControllable { eigenvalue, .. } if eigenvalue.re == -1.0));
/// assert_eq!(err.to_string(),
///            "not controllable: mode at eigenvalue -1 + 0i is not reachable from the input");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn check_controllable<S: StateSpace>(sys: &S) -> Result<(), PlantError> {
    match pbh_worst(sys, false, Modes::All, "[a - λi, b]")? {
        Some((eigenvalue, relative_singular_value)) => Err(PlantError::NotControllable {
            eigenvalue,
            relative_singular_value,
        }),
        None => Ok(()),
    }
}

/// Checks that every mode that is not strictly stable ($\operatorname{Re}\lambda \ge 0$ in
/// continuous time, $|\lambda| \ge 1$ in discrete time) is reachable from the input (PBH
/// test of stabilizability; the condition for a stabilizing LQR, MATLAB `lqr`/`dlqr`).
///
/// # Errors
///
/// - [`PlantError::NotStabilizable`] naming the eigenvalue, e.g.
///   `not stabilizable: mode at eigenvalue 1.2 + 0i is not reachable from the input`.
/// - [`PlantError::Linalg`] / [`PlantError::Svd`] as [`check_controllable`].
///
/// # Accuracy
///
/// As [`check_controllable`], restricted to the unstable modes; a mode within about
/// $\kappa u \|A\|$ of the stability boundary may be classified either way.
///
/// # Algorithm
///
/// As [`check_controllable`], skipping strictly stable eigenvalues.
///
/// # Example
///
/// ```
/// use faer::mat;
/// use lqg_plant::{check_stabilizable, DiscreteStateSpace};
///
/// let a = mat![[0.5, 0.0], [0.0, 1.2]];
/// let ok = DiscreteStateSpace::new(a.clone(), mat![[0.0], [1.0]], mat![[1.0, 1.0]], None, 1.0)?;
/// assert!(check_stabilizable(&ok).is_ok()); // only the stable 0.5 is unreachable
/// let bad = DiscreteStateSpace::new(a, mat![[1.0], [0.0]], mat![[1.0, 1.0]], None, 1.0)?;
/// assert_eq!(check_stabilizable(&bad).unwrap_err().to_string(),
///            "not stabilizable: mode at eigenvalue 1.2 + 0i is not reachable from the input");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn check_stabilizable<S: StateSpace>(sys: &S) -> Result<(), PlantError> {
    match pbh_worst(sys, false, Modes::Unstable, "[a - λi, b]")? {
        Some((eigenvalue, relative_singular_value)) => Err(PlantError::NotStabilizable {
            eigenvalue,
            relative_singular_value,
        }),
        None => Ok(()),
    }
}

/// Checks that every mode is seen by the output: $\operatorname{rank}[A - \lambda I; C] = n$
/// for every eigenvalue $\lambda$ of $A$ (PBH test; MATLAB `rank(obsv(A, C)) == n`, done
/// robustly). The same test in both time domains.
///
/// # Errors
///
/// - [`PlantError::NotObservable`] naming the eigenvalue, e.g.
///   `not observable: mode at eigenvalue -1 + 0i is not seen by the output`.
/// - [`PlantError::Linalg`] / [`PlantError::Svd`] as [`check_controllable`].
///
/// # Accuracy
///
/// A mode is unobservable when
/// $\sigma_{\min}([A - \lambda I; C]) \le$ [`PBH_RELATIVE_TOLERANCE`] $\cdot \|[A; C]\|_F$.
///
/// # Algorithm
///
/// The dual of [`check_controllable`]: the singular values of $[A^T - \lambda I, C^T]$.
///
/// # Example
///
/// ```
/// use faer::mat;
/// use lqg_plant::{check_observable, ContinuousStateSpace};
///
/// let sys = ContinuousStateSpace::new(
///     mat![[-2.0, 0.0], [0.0, -1.0]], mat![[1.0], [1.0]], mat![[1.0, 0.0]], None)?;
/// assert_eq!(check_observable(&sys).unwrap_err().to_string(),
///            "not observable: mode at eigenvalue -1 + 0i is not seen by the output");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn check_observable<S: StateSpace>(sys: &S) -> Result<(), PlantError> {
    match pbh_worst(sys, true, Modes::All, "[a - λi; c]")? {
        Some((eigenvalue, relative_singular_value)) => Err(PlantError::NotObservable {
            eigenvalue,
            relative_singular_value,
        }),
        None => Ok(()),
    }
}

/// Checks that every mode that is not strictly stable is seen by the output (PBH test of
/// detectability; the condition for a stabilizing Kalman filter, MATLAB `kalman`/`dlqe`).
///
/// # Errors
///
/// - [`PlantError::NotDetectable`] naming the eigenvalue, e.g.
///   `not detectable: mode at eigenvalue 1.2 + 0i is not seen by the output`.
/// - [`PlantError::Linalg`] / [`PlantError::Svd`] as [`check_controllable`].
///
/// # Accuracy
///
/// As [`check_observable`], restricted to the unstable modes.
///
/// # Algorithm
///
/// As [`check_observable`], skipping strictly stable eigenvalues.
///
/// # Example
///
/// ```
/// use faer::mat;
/// use lqg_plant::{check_detectable, ContinuousStateSpace};
///
/// // The unseen mode at -1 is stable: detectable, though not observable.
/// let sys = ContinuousStateSpace::new(
///     mat![[0.5, 0.0], [0.0, -1.0]], mat![[1.0], [1.0]], mat![[1.0, 0.0]], None)?;
/// assert!(check_detectable(&sys).is_ok());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn check_detectable<S: StateSpace>(sys: &S) -> Result<(), PlantError> {
    match pbh_worst(sys, true, Modes::Unstable, "[a - λi; c]")? {
        Some((eigenvalue, relative_singular_value)) => Err(PlantError::NotDetectable {
            eigenvalue,
            relative_singular_value,
        }),
        None => Ok(()),
    }
}

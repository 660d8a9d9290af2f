//! Small helpers the other crates share: symmetric part, definiteness tests, spectral radius.

use crate::{LinalgError, check, dense, eig};
use faer::{MatMut, MatRef};

/// Replaces the square matrix `a` by its symmetric part $(A + A^T)/2$.
///
/// Use it on products that are symmetric in exact arithmetic ($A^T X A$, covariance
/// updates) so that rounding does not accumulate an antisymmetric part.
///
/// # Errors
/// [`LinalgError::Dimension`] when `a` is not square.
///
/// ```
/// use faer::mat;
/// let mut a = mat![[1.0, 2.0], [4.0, 3.0]];
/// lqg_linalg::symmetrize(a.as_mut())?;
/// assert_eq!(a, mat![[1.0, 3.0], [3.0, 3.0]]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn symmetrize(mut a: MatMut<'_, f64>) -> Result<(), LinalgError> {
    if a.nrows() != a.ncols() {
        return Err(LinalgError::Dimension {
            name: "a",
            expected: "a square matrix".into(),
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    for j in 0..a.ncols() {
        for i in j + 1..a.nrows() {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = v;
            a[(j, i)] = v;
        }
    }
    Ok(())
}

/// Whether the symmetric matrix `a` is positive definite ($x^T A x > 0$ for $x \ne 0$).
///
/// False for a matrix that is not square, not finite or not symmetric (to within
/// `100 n eps max|a_ij|`), and for the empty matrix.
///
/// # Algorithm
/// Cholesky factorization; true when every pivot is positive.
///
/// # Allocation
/// None up to order 160 once the thread has checked a matrix of that order or larger:
/// the factor goes to the stack up to order 8 and to a buffer kept per thread (at most
/// 205 kB) up to order 160, as the Riccati solvers keep theirs, so that a design loop
/// (`dlqr_into`, `dlqe_into`) that checks its weights with it allocates nothing. Above
/// order 160, one vector a call.
///
/// ```
/// use faer::mat;
/// assert!(lqg_linalg::is_positive_definite(mat![[2.0, 1.0], [1.0, 2.0]].as_ref()));
/// assert!(!lqg_linalg::is_positive_definite(mat![[1.0, 2.0], [2.0, 1.0]].as_ref()));
/// ```
pub fn is_positive_definite(a: MatRef<'_, f64>) -> bool {
    let Ok(n) = check::square("a", a) else {
        return false;
    };
    if check::finite("a", a).is_err() || check::symmetric("a", a).is_err() {
        return false;
    }
    // The check runs on every covariance and weight a design routine takes.
    let definite = |l: &mut [f64]| {
        for (j, col) in l.chunks_exact_mut(n).enumerate() {
            for (i, x) in col.iter_mut().enumerate() {
                *x = a[(i, j)];
            }
        }
        dense::cholesky_in_place(l, n).is_ok()
    };
    const SMALL: usize = crate::small::MAX_ORDER;
    if n <= SMALL {
        return definite(&mut [0.0; SMALL * SMALL][..n * n]);
    }
    if n <= KEPT_UP_TO {
        // `try_with`: the buffer is gone while the thread's locals are destroyed;
        // `try_borrow_mut`: never held across a call that could come back here.
        let kept = FACTOR.try_with(|cell| {
            let mut buf = cell.try_borrow_mut().ok()?;
            if buf.len() < n * n {
                buf.resize(n * n, 0.0);
            }
            Some(definite(&mut buf[..n * n]))
        });
        if let Ok(Some(verdict)) = kept {
            return verdict;
        }
    }
    definite(&mut vec![0.0; n * n])
}

/// Orders up to which [`is_positive_definite`] factors in [`FACTOR`] (the order up to
/// which the DARE workspace is allocation-free).
const KEPT_UP_TO: usize = 160;

thread_local! {
    /// [`is_positive_definite`]'s factor above the fixed-size orders, grown to the largest
    /// order up to [`KEPT_UP_TO`] the thread has checked.
    static FACTOR: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Whether the symmetric matrix `a` is positive semidefinite: its smallest eigenvalue is
/// at least $-100\, n\, \varepsilon \max_i |\lambda_i|$ (zero up to rounding).
///
/// False for a matrix that is not square, not finite or not symmetric, and for the empty
/// matrix.
///
/// # Algorithm
/// Symmetric eigenvalues (faer's self-adjoint eigensolver, as
/// [`crate::seq::symmetric_eigenvalues`] runs it, with the same values).
///
/// # Allocation
/// As [`is_positive_definite`]: none up to order 160 once the thread has checked a matrix
/// of that order or larger (the eigenvalues and faer's scratch go to buffers kept per
/// thread), one set a call above.
///
/// ```
/// use faer::mat;
/// assert!(lqg_linalg::is_positive_semidefinite(mat![[1.0, 1.0], [1.0, 1.0]].as_ref()));
/// assert!(!lqg_linalg::is_positive_semidefinite(mat![[1.0, 2.0], [2.0, 1.0]].as_ref()));
/// ```
pub fn is_positive_semidefinite(a: MatRef<'_, f64>) -> bool {
    let Ok(n) = check::square("a", a) else {
        return false;
    };
    if check::finite("a", a).is_err() || check::symmetric("a", a).is_err() {
        return false;
    }
    let semidefinite = |eigs: &[f64]| {
        let top = eigs.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let tol = 100.0 * n as f64 * f64::EPSILON * top;
        eigs.iter().all(|&v| v >= -tol)
    };
    if n <= KEPT_UP_TO {
        // As in `is_positive_definite`.
        let kept = EIGENVALUES.try_with(|cell| {
            let mut kept = cell.try_borrow_mut().ok()?;
            Some(kept.eigenvalues(a).is_some_and(semidefinite))
        });
        if let Ok(Some(verdict)) = kept {
            return verdict;
        }
    }
    crate::seq::symmetric_eigenvalues(a).is_ok_and(|eigs| semidefinite(&eigs))
}

/// The buffers of [`is_positive_semidefinite`] on one thread: the eigenvalues and faer's
/// scratch, grown to the largest order up to [`KEPT_UP_TO`] the thread has checked.
struct KeptEigenvalues {
    values: Vec<f64>,
    scratch: dense::KeptScratch,
}

impl KeptEigenvalues {
    /// The eigenvalues of the symmetric `a` (lower triangle), nondecreasing, by faer's
    /// eigensolver as `seq::symmetric_eigenvalues` calls it; `None` when it fails.
    fn eigenvalues(&mut self, a: MatRef<'_, f64>) -> Option<&[f64]> {
        use faer::linalg::evd;
        let n = a.nrows();
        let no = evd::ComputeEigenvectors::No;
        let req = evd::self_adjoint_evd_scratch::<f64>(n, no, faer::Par::Seq, Default::default());
        let scratch = self.scratch.get(req);
        if self.values.len() < n {
            self.values.resize(n, 0.0);
        }
        let values = &mut self.values[..n];
        let done = evd::self_adjoint_evd(
            a,
            faer::ColMut::from_slice_mut(values).as_diagonal_mut(),
            None,
            faer::Par::Seq,
            faer::dyn_stack::MemStack::new(scratch),
            Default::default(),
        );
        dense::end_faer_simd();
        done.ok().map(|()| &*values)
    }
}

thread_local! {
    /// [`is_positive_semidefinite`]'s buffers.
    static EIGENVALUES: std::cell::RefCell<KeptEigenvalues> =
        const { std::cell::RefCell::new(KeptEigenvalues { values: Vec::new(), scratch: dense::KeptScratch::new() }) };
}

/// Spectral radius $\rho(A) = \max_i |\lambda_i(A)|$; below one means Schur stable.
///
/// # Errors
/// As [`eigenvalues`](crate::eigenvalues): `a` empty, not square or not finite, or the
/// eigenvalue iteration failing.
///
/// ```
/// use faer::mat;
/// let r = lqg_linalg::spectral_radius(mat![[0.0, -0.5], [0.5, 0.0]].as_ref())?;
/// assert!((r - 0.5).abs() < 1e-15);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn spectral_radius(a: MatRef<'_, f64>) -> Result<f64, LinalgError> {
    let eigs = eig::eigenvalues(a)?;
    Ok(eigs.first().map_or(0.0, |e| e.norm()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::{Mat, mat};

    /// The kept buffers give `seq::symmetric_eigenvalues`'s values bit for bit, also when
    /// they were made for a larger order (the scratch is reused, the values sliced).
    #[test]
    fn kept_eigenvalues_are_those_of_seq() {
        let mut kept = KeptEigenvalues {
            values: Vec::new(),
            scratch: dense::KeptScratch::new(),
        };
        for n in [1, 5, 9, 30, 100, 64, 3] {
            let b = Mat::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 3) as f64 * 0.37).sin());
            let s = &b + b.transpose();
            let want = crate::seq::symmetric_eigenvalues(s.as_ref()).unwrap();
            let got = kept.eigenvalues(s.as_ref()).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(got), bits(&want), "n = {n}");
        }
    }

    #[test]
    fn definiteness_edge_cases() {
        assert!(!is_positive_definite(Mat::<f64>::zeros(0, 0).as_ref()));
        assert!(!is_positive_definite(mat![[1.0, 0.0]].as_ref()));
        assert!(!is_positive_definite(mat![[f64::NAN]].as_ref()));
        assert!(!is_positive_definite(mat![[1.0, 0.5], [0.0, 1.0]].as_ref()));
        assert!(!is_positive_definite(mat![[0.0]].as_ref()));
        assert!(is_positive_semidefinite(mat![[0.0]].as_ref()));
        assert!(!is_positive_semidefinite(mat![[-1e-3]].as_ref()));
        // A rank-one Gram matrix v v' is semidefinite but not definite.
        let v = [1.0, -2.0, 0.5];
        let g = Mat::from_fn(3, 3, |i, j| v[i] * v[j]);
        assert!(is_positive_semidefinite(g.as_ref()));
        assert!(!is_positive_definite(g.as_ref()));
    }

    #[test]
    fn symmetrize_rejects_rectangular() {
        let mut a = Mat::<f64>::zeros(2, 3);
        assert!(matches!(
            symmetrize(a.as_mut()),
            Err(LinalgError::Dimension { name: "a", .. })
        ));
    }

    #[test]
    fn spectral_radius_of_jordan_block() {
        // Eigenvalue 0.9 twice; the radius is exact for a triangular matrix.
        let r = spectral_radius(mat![[0.9, 1.0], [0.0, 0.9]].as_ref()).unwrap();
        assert!((r - 0.9).abs() < 1e-15);
    }
}

//! faer's decompositions and products with their parallelism named: sequential, never
//! faer's global setting.
//!
//! faer's high-level methods (`MatRef::singular_values`, `svd`, `self_adjoint_eigen`,
//! `partial_piv_lu`, `llt`, their `solve`, and the `*` of two matrices) read the global
//! parallelism (`faer::get_global_parallelism`). A program that disables it
//! (`faer::disable_global_parallelism`) then panics inside them, and one that enables
//! faer's `rayon` feature runs them on its thread pool. The lqg crates call these instead,
//! which run faer's same kernels with `Par::Seq`: the bits of the high-level methods under
//! faer's default (sequential) setting, whatever the program sets.
//!
//! Unlike faer's methods they never panic on their arguments: a shape that does not fit
//! is a [`LinalgError::Dimension`] naming the argument, and a decomposition that fails is
//! an error too ([`LinalgError::NoConvergence`], [`LinalgError::NotPositiveDefinite`]).
//! Nor do they return NaNs for a NaN or infinite entry of a matrix they decompose or solve
//! for: that is a [`LinalgError::NonFinite`] naming it (`matmul` alone multiplies what
//! it is given).

use crate::{LinalgError, dense};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::{evd, svd};
use faer::traits::ComplexField;
use faer::{Accum, Mat, MatRef, Par};

/// The `method` of the errors of faer's SVD.
const METHOD_SVD: &str = "singular value decomposition (faer)";
/// The `method` of the errors of faer's symmetric eigensolver.
const METHOD_EVD: &str = "symmetric eigendecomposition (faer)";

/// faer's decompositions report no iteration count or residual when they fail.
fn no_convergence(method: &'static str) -> LinalgError {
    LinalgError::NoConvergence {
        method,
        iterations: 0,
        residual: f64::NAN,
    }
}

/// The order of the square, finite `a` (which may be empty), or the error naming it.
fn order(name: &'static str, a: MatRef<'_, f64>) -> Result<usize, LinalgError> {
    let n = a.nrows();
    crate::check::shape(name, a, n, n, || "a square matrix".into())?;
    crate::check::finite(name, a)?;
    Ok(n)
}

/// Checks that the finite `b` has `rows` rows, the order of the factored matrix.
fn rows_of(b: MatRef<'_, f64>, rows: usize) -> Result<(), LinalgError> {
    crate::check::shape("b", b, rows, b.ncols(), || {
        format!("{rows} rows (the order of the factored matrix)")
    })?;
    crate::check::finite("b", b)
}

/// The first entry of `a` (column-major order) that is NaN or infinite, as a
/// [`LinalgError::NonFinite`] named `a` with the entry's modulus: faer's SVD of such a
/// matrix returns NaNs or fails.
fn finite_entries<T: ComplexField<Real = f64>>(a: MatRef<'_, T>) -> Result<(), LinalgError> {
    use faer::traits::math_utils::{abs, is_finite};
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let x = &a[(i, j)];
            if !is_finite(x) {
                return Err(LinalgError::NonFinite {
                    name: "a",
                    row: i,
                    col: j,
                    value: abs(x),
                });
            }
        }
    }
    Ok(())
}

/// $A B$ (faer's `matmul`, sequential).
///
/// # Errors
/// [`LinalgError::Dimension`] when `b` does not have as many rows as `a` has columns.
pub fn matmul(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    let k = a.ncols();
    crate::check::shape("b", b, k, b.ncols(), || {
        format!("{k} rows (the columns of a)")
    })?;
    let mut out = Mat::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(out.as_mut(), Accum::Replace, a, b, 1.0, Par::Seq);
    dense::end_faer_simd();
    Ok(out)
}

/// The singular values of `a`, nonincreasing (as `MatRef::singular_values`).
///
/// # Errors
/// [`LinalgError::NonFinite`] for a NaN or infinite entry (its modulus);
/// [`LinalgError::NoConvergence`] when faer's SVD does not converge.
pub fn singular_values<T: ComplexField<Real = f64>>(
    a: MatRef<'_, T>,
) -> Result<Vec<f64>, LinalgError> {
    finite_entries(a)?;
    let (rows, cols) = a.shape();
    let mut s = faer::diag::Diag::<T>::zeros(rows.min(cols));
    let no = svd::ComputeSvdVectors::No;
    let mut buf = MemBuffer::new(svd::svd_scratch::<T>(
        rows,
        cols,
        no,
        no,
        Par::Seq,
        Default::default(),
    ));
    let done = svd::svd(
        a,
        s.as_mut(),
        None,
        None,
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    );
    dense::end_faer_simd();
    done.map_err(|_| no_convergence(METHOD_SVD))?;
    Ok(s.column_vector()
        .iter()
        .map(faer::traits::math_utils::real)
        .collect())
}

/// The singular value decomposition $A = U \Sigma V^T$ of a real matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct Svd {
    /// The singular values, nonincreasing (`min(rows, cols)` of them).
    pub s: Vec<f64>,
    /// The left singular vectors, `rows x rows` (the first `min(rows, cols)` columns
    /// for `s`).
    pub u: Mat<f64>,
    /// The right singular vectors, `cols x cols` (the first `min(rows, cols)` columns
    /// for `s`).
    pub v: Mat<f64>,
}

/// The full SVD of `a` (faer's `svd`, as `MatRef::svd`).
///
/// # Errors
/// [`LinalgError::NonFinite`] for a NaN or infinite entry;
/// [`LinalgError::NoConvergence`] when faer's SVD does not converge.
pub fn svd(a: MatRef<'_, f64>) -> Result<Svd, LinalgError> {
    crate::check::finite("a", a)?;
    let (rows, cols) = a.shape();
    let mut s = faer::diag::Diag::<f64>::zeros(rows.min(cols));
    let mut u = Mat::<f64>::zeros(rows, rows);
    let mut v = Mat::<f64>::zeros(cols, cols);
    let full = svd::ComputeSvdVectors::Full;
    let mut buf = MemBuffer::new(svd::svd_scratch::<f64>(
        rows,
        cols,
        full,
        full,
        Par::Seq,
        Default::default(),
    ));
    let done = svd::svd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    );
    dense::end_faer_simd();
    done.map_err(|_| no_convergence(METHOD_SVD))?;
    Ok(Svd {
        s: s.column_vector().iter().copied().collect(),
        u,
        v,
    })
}

/// The eigendecomposition $A = U \Lambda U^T$ of a symmetric real matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetricEigen {
    /// The eigenvalues, nondecreasing.
    pub values: Vec<f64>,
    /// The orthonormal eigenvectors, column `j` for `values[j]`.
    pub vectors: Mat<f64>,
}

/// The eigenvalues of the symmetric `a` (its lower triangle is read), nondecreasing, by
/// faer's self-adjoint eigensolver (as `MatRef::self_adjoint_eigenvalues(Side::Lower)`).
///
/// # Errors
/// [`LinalgError::Dimension`] when `a` is not square; [`LinalgError::NonFinite`] for a NaN
/// or infinite entry; [`LinalgError::NoConvergence`] when faer's eigensolver does not
/// converge.
pub fn symmetric_eigenvalues(a: MatRef<'_, f64>) -> Result<Vec<f64>, LinalgError> {
    symmetric_evd(a, false).map(|e| e.values)
}

/// The eigendecomposition of the symmetric `a` (its lower triangle is read), as
/// `MatRef::self_adjoint_eigen(Side::Lower)`.
///
/// # Errors
/// As [`symmetric_eigenvalues`].
pub fn symmetric_eigen(a: MatRef<'_, f64>) -> Result<SymmetricEigen, LinalgError> {
    symmetric_evd(a, true)
}

fn symmetric_evd(a: MatRef<'_, f64>, vectors: bool) -> Result<SymmetricEigen, LinalgError> {
    let n = order("a", a)?;
    let mut s = faer::diag::Diag::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(if vectors { n } else { 0 }, if vectors { n } else { 0 });
    let compute = if vectors {
        evd::ComputeEigenvectors::Yes
    } else {
        evd::ComputeEigenvectors::No
    };
    let mut buf = MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(
        n,
        compute,
        Par::Seq,
        Default::default(),
    ));
    let done = evd::self_adjoint_evd(
        a,
        s.as_mut(),
        vectors.then(|| u.as_mut()),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    );
    dense::end_faer_simd();
    done.map_err(|_| no_convergence(METHOD_EVD))?;
    Ok(SymmetricEigen {
        values: s.column_vector().iter().copied().collect(),
        vectors: u,
    })
}

/// LU factorization with partial pivoting of a square real matrix (faer's
/// `lu_in_place`, as `MatRef::partial_piv_lu`), for solving with it.
#[derive(Clone, Debug)]
pub struct Lu {
    lu: Mat<f64>,
    fwd: Vec<usize>,
    bwd: Vec<usize>,
}

impl Lu {
    /// Factors the square `a`. A singular `a` has a factorization too (with a zero
    /// pivot), whose solves are not finite: check the conditioning first.
    ///
    /// # Errors
    /// [`LinalgError::Dimension`] when `a` is not square; [`LinalgError::NonFinite`] for
    /// a NaN or infinite entry.
    pub fn new(a: MatRef<'_, f64>) -> Result<Self, LinalgError> {
        use faer::linalg::lu::partial_pivoting::factor;
        let n = order("a", a)?;
        let mut lu = a.to_owned();
        let (mut fwd, mut bwd) = (vec![0; n], vec![0; n]);
        let mut buf = MemBuffer::new(factor::lu_in_place_scratch::<usize, f64>(
            n,
            n,
            Par::Seq,
            Default::default(),
        ));
        factor::lu_in_place(
            lu.as_mut(),
            &mut fwd,
            &mut bwd,
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        );
        dense::end_faer_simd();
        Ok(Self { lu, fwd, bwd })
    }

    /// $A^{-1} B$.
    ///
    /// # Errors
    /// [`LinalgError::Dimension`] when `b` does not have the order of $A$ as its rows;
    /// [`LinalgError::NonFinite`] for a NaN or infinite entry of `b`.
    pub fn solve(&self, b: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
        use faer::linalg::lu::partial_pivoting::solve;
        let n = self.lu.nrows();
        rows_of(b, n)?;
        let mut x = b.to_owned();
        let mut buf = MemBuffer::new(solve::solve_in_place_scratch::<usize, f64>(
            n,
            x.ncols(),
            Par::Seq,
        ));
        solve::solve_in_place_with_conj(
            self.lu.as_ref(),
            self.lu.as_ref(),
            self.perm(),
            faer::Conj::No,
            x.as_mut(),
            Par::Seq,
            MemStack::new(&mut buf),
        );
        dense::end_faer_simd();
        Ok(x)
    }

    /// $B A^{-1}$ (as faer's `rsolve`: $A^T$ solved in place on the transposed view of
    /// a copy of $B$).
    ///
    /// # Errors
    /// [`LinalgError::Dimension`] when `b` does not have the order of $A$ as its columns;
    /// [`LinalgError::NonFinite`] for a NaN or infinite entry of `b`.
    pub fn rsolve(&self, b: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
        use faer::linalg::lu::partial_pivoting::solve;
        let n = self.lu.nrows();
        crate::check::shape("b", b, b.nrows(), n, || {
            format!("{n} columns (the order of the factored matrix)")
        })?;
        crate::check::finite("b", b)?;
        let mut x = b.to_owned();
        let mut buf = MemBuffer::new(solve::solve_transpose_in_place_scratch::<usize, f64>(
            n,
            x.nrows(),
            Par::Seq,
        ));
        solve::solve_transpose_in_place_with_conj(
            self.lu.as_ref(),
            self.lu.as_ref(),
            self.perm(),
            faer::Conj::No,
            x.as_mut().transpose_mut(),
            Par::Seq,
            MemStack::new(&mut buf),
        );
        dense::end_faer_simd();
        Ok(x)
    }

    fn perm(&self) -> faer::perm::PermRef<'_, usize> {
        faer::perm::PermRef::new_checked(&self.fwd, &self.bwd, self.lu.nrows())
    }
}

/// Cholesky factorization $A = L L^T$ of a symmetric positive definite real matrix
/// (faer's `cholesky_in_place`, as `MatRef::llt(Side::Lower)`), for solving with it.
#[derive(Clone, Debug)]
pub struct Cholesky {
    l: Mat<f64>,
}

impl Cholesky {
    /// Factors the symmetric `a` (its lower triangle is read).
    ///
    /// # Errors
    /// [`LinalgError::Dimension`] when `a` is not square; [`LinalgError::NonFinite`] for
    /// a NaN or infinite entry;
    /// [`LinalgError::NotPositiveDefinite`] when faer finds it not positive definite (the
    /// pivot and its value are those of the unblocked factorization, which the crate's
    /// own solvers run).
    pub fn new(a: MatRef<'_, f64>) -> Result<Self, LinalgError> {
        let n = order("a", a)?;
        let mut l = Mat::zeros(n, n);
        let mut scratch = MemBuffer::new(
            faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
                n,
                Par::Seq,
                Default::default(),
            ),
        );
        if dense::llt_factor(&mut l, a, &mut scratch) {
            return Ok(Self { l });
        }
        // Where it fails, and with what: faer does not say. The unblocked factorization of
        // a copy does, or else (a rounding apart) factors `a` itself.
        let mut copy = dense::to_vec(a);
        match dense::cholesky_in_place(&mut copy, n) {
            Err((pivot, value)) => Err(LinalgError::NotPositiveDefinite {
                name: "a",
                pivot,
                value,
            }),
            Ok(()) => Ok(Self {
                l: Mat::from_fn(n, n, |i, j| if i >= j { copy[i + j * n] } else { 0.0 }),
            }),
        }
    }

    /// $A^{-1} B$ (as `Llt::solve`: in place on a copy of $B$).
    ///
    /// # Errors
    /// [`LinalgError::Dimension`] when `b` does not have the order of $A$ as its rows;
    /// [`LinalgError::NonFinite`] for a NaN or infinite entry of `b`.
    pub fn solve(&self, b: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
        rows_of(b, self.l.nrows())?;
        let mut x = b.to_owned();
        faer::linalg::cholesky::llt::solve::solve_in_place_with_conj(
            self.l.as_ref(),
            faer::Conj::No,
            x.as_mut(),
            Par::Seq,
            MemStack::new(&mut []),
        );
        dense::end_faer_simd();
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;
    use faer::{Side, c64};

    fn sample(rows: usize, cols: usize, seed: f64) -> Mat<f64> {
        Mat::from_fn(rows, cols, |i, j| {
            (seed + 0.37 * i as f64 + 1.91 * j as f64 + 0.13 * (i * j) as f64).sin()
        })
    }

    fn spd(n: usize) -> Mat<f64> {
        let a = sample(n, n, 0.5);
        let mut s = &a * a.transpose();
        for i in 0..n {
            s[(i, i)] += 1.0;
        }
        s
    }

    /// The wrappers give the bits of faer's high-level methods (this test process keeps
    /// faer's default, sequential, global setting), over orders that take faer's small
    /// and blocked code paths.
    #[test]
    fn matches_the_high_level_methods_bit_for_bit() {
        for (rows, cols) in [(1, 1), (3, 3), (5, 2), (2, 7), (12, 12), (40, 40), (70, 33)] {
            let a = sample(rows, cols, 0.1);
            let b = sample(cols, 4, 0.7);
            assert_eq!(matmul(a.as_ref(), b.as_ref()).unwrap(), &a * &b);
            assert_eq!(
                singular_values(a.as_ref()).unwrap(),
                a.singular_values().unwrap()
            );
            let z = Mat::<c64>::from_fn(rows, cols, |i, j| {
                c64::new(a[(i, j)], 0.3 * a[(j % rows, i % cols)])
            });
            assert_eq!(
                singular_values(z.as_ref()).unwrap(),
                z.singular_values().unwrap()
            );
            let ours = svd(a.as_ref()).unwrap();
            let theirs = a.svd().unwrap();
            let s: Vec<f64> = theirs.S().column_vector().iter().copied().collect();
            assert_eq!(ours.s, s);
            assert_eq!(ours.u, theirs.U().to_owned());
            assert_eq!(ours.v, theirs.V().to_owned());
        }
        for n in [1, 4, 9, 30, 65] {
            let s = spd(n);
            let b = sample(n, 3, 0.2);
            let eig = symmetric_eigen(s.as_ref()).unwrap();
            let theirs = s.self_adjoint_eigen(Side::Lower).unwrap();
            let values: Vec<f64> = theirs.S().column_vector().iter().copied().collect();
            assert_eq!(eig.values, values);
            assert_eq!(eig.vectors, theirs.U().to_owned());
            assert_eq!(
                symmetric_eigenvalues(s.as_ref()).unwrap(),
                s.self_adjoint_eigenvalues(Side::Lower).unwrap()
            );
            let a = sample(n, n, 0.9);
            let lu = Lu::new(a.as_ref()).unwrap();
            let plu = a.partial_piv_lu();
            assert_eq!(lu.solve(b.as_ref()).unwrap(), plu.solve(&b));
            let bt = b.transpose().to_owned();
            assert_eq!(lu.rsolve(bt.as_ref()).unwrap(), plu.rsolve(&bt));
            let chol = Cholesky::new(s.as_ref()).unwrap();
            assert_eq!(
                chol.solve(b.as_ref()).unwrap(),
                s.llt(Side::Lower).unwrap().solve(&b)
            );
        }
    }

    /// Residuals: A X = B for the solvers, A V = V diag(s) and U' A V = diag(s) for the
    /// decompositions.
    #[test]
    fn decompositions_reconstruct_and_solvers_solve() {
        let n = 30;
        let a = sample(n, n, 0.9);
        let b = sample(n, 3, 0.2);
        let x = Lu::new(a.as_ref()).unwrap().solve(b.as_ref()).unwrap();
        // Backward stable: residuals of order n eps ||A|| ||X||.
        let r = &a * &x - &b;
        assert!(
            r.norm_max() < 1e-13 * a.norm_l2() * x.norm_max(),
            "{}",
            r.norm_max()
        );
        let y = Lu::new(a.as_ref()).unwrap().rsolve(b.transpose()).unwrap();
        let r = &y * &a - b.transpose();
        assert!(
            r.norm_max() < 1e-13 * a.norm_l2() * y.norm_max(),
            "{}",
            r.norm_max()
        );
        let s = spd(n);
        let x = Cholesky::new(s.as_ref())
            .unwrap()
            .solve(b.as_ref())
            .unwrap();
        assert!((&s * &x - &b).norm_max() < 1e-12 * s.norm_l2() * x.norm_max());
        let e = symmetric_eigen(s.as_ref()).unwrap();
        let d = Mat::from_fn(n, n, |i, j| if i == j { e.values[i] } else { 0.0 });
        let back = &e.vectors * &d * e.vectors.transpose();
        assert!((&back - &s).norm_max() < 1e-12 * s.norm_l2());
        assert!(e.values.windows(2).all(|w| w[0] <= w[1]));
        let m = sample(7, 4, 0.3);
        let f = svd(m.as_ref()).unwrap();
        let sigma = Mat::from_fn(7, 4, |i, j| if i == j { f.s[i] } else { 0.0 });
        let back = &f.u * &sigma * f.v.transpose();
        assert!((&back - &m).norm_max() < 1e-13 * f.s[0]);
        assert!(f.s.windows(2).all(|w| w[0] >= w[1]));
    }

    /// Shapes that do not fit are errors naming the argument, never panics (faer's
    /// methods assert); an indefinite matrix has no Cholesky factor, and the error gives
    /// the failing pivot: diag(1, 4, -2) fails at pivot 2 with value -2, exactly.
    /// Where faer's factorization fails and the unblocked one of the copy succeeds (a
    /// rounding apart: the last pivot of a singular Gram matrix, which faer's FMA kernels
    /// round below zero and the plain products above), `new` returns the unblocked factor.
    #[test]
    fn a_pivot_at_the_rounding_edge_takes_the_unblocked_factor() {
        let mut taken = 0;
        for n in 4..9 {
            for seed in 0..3 {
                // L L' with L's last diagonal entry 0: singular, so its last pivot is a
                // rounding error, shifted here by k ulps.
                let l = Mat::from_fn(n, n, |i, j| {
                    if i < j || (i, j) == (n - 1, n - 1) {
                        0.0
                    } else {
                        (0.3 + seed as f64 + 0.37 * i as f64 + 1.91 * j as f64).sin()
                    }
                });
                let gram = &l * l.transpose();
                for k in -4..=4 {
                    let mut a = gram.clone();
                    a[(n - 1, n - 1)] += k as f64 * f64::EPSILON * gram[(n - 1, n - 1)];
                    let mut faer_factor = Mat::zeros(n, n);
                    let mut scratch = MemBuffer::new(
                        faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
                            n,
                            Par::Seq,
                            Default::default(),
                        ),
                    );
                    let mut unblocked = dense::to_vec(a.as_ref());
                    if dense::llt_factor(&mut faer_factor, a.as_ref(), &mut scratch)
                        || dense::cholesky_in_place(&mut unblocked, n).is_err()
                    {
                        continue;
                    }
                    taken += 1;
                    let chol = Cholesky::new(a.as_ref()).unwrap();
                    let f = &chol.l;
                    assert_eq!(*f, Mat::from_fn(n, n, |i, j| unblocked[i + j * n]));
                    for j in 0..n {
                        assert!(f[(j, j)] > 0.0);
                    }
                    let err = (f * f.transpose() - &a).norm_max();
                    assert!(
                        err <= 8.0 * n as f64 * f64::EPSILON * a.norm_max(),
                        "{err:e}"
                    );
                }
            }
        }
        // faer's kernels round differently from the plain products only with FMA.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("fma") {
            assert!(taken > 0, "no matrix took the unblocked factor");
        }
        let _ = taken;
    }

    #[test]
    fn bad_arguments_are_typed_errors() {
        fn dim<T>(r: Result<T, LinalgError>) -> String {
            match r {
                Err(e @ LinalgError::Dimension { .. }) => e.to_string(),
                Err(e) => panic!("not a dimension error: {e}"),
                Ok(_) => panic!("accepted"),
            }
        }
        let (a, b) = (sample(3, 4, 0.1), sample(3, 2, 0.2));
        assert_eq!(
            dim(matmul(a.as_ref(), b.as_ref())),
            "b: expected 4 rows (the columns of a), found 3x2"
        );
        assert_eq!(
            dim(Lu::new(a.as_ref())),
            "a: expected a square matrix, found 3x4"
        );
        assert_eq!(
            dim(Cholesky::new(a.as_ref())),
            "a: expected a square matrix, found 3x4"
        );
        assert_eq!(
            dim(symmetric_eigen(a.as_ref())),
            "a: expected a square matrix, found 3x4"
        );
        assert_eq!(
            dim(symmetric_eigenvalues(a.as_ref())),
            "a: expected a square matrix, found 3x4"
        );
        let sq = sample(4, 4, 0.3);
        let lu = Lu::new(sq.as_ref()).unwrap();
        assert_eq!(
            dim(lu.solve(b.as_ref())),
            "b: expected 4 rows (the order of the factored matrix), found 3x2"
        );
        assert_eq!(
            dim(lu.rsolve(b.as_ref())),
            "b: expected 4 columns (the order of the factored matrix), found 3x2"
        );
        let chol = Cholesky::new(spd(4).as_ref()).unwrap();
        assert_eq!(
            dim(chol.solve(b.as_ref())),
            "b: expected 4 rows (the order of the factored matrix), found 3x2"
        );
        let mut indefinite = Mat::<f64>::zeros(3, 3);
        for (i, d) in [1.0, 4.0, -2.0].into_iter().enumerate() {
            indefinite[(i, i)] = d;
        }
        assert_eq!(
            Cholesky::new(indefinite.as_ref()).unwrap_err(),
            LinalgError::NotPositiveDefinite {
                name: "a",
                pivot: 2,
                value: -2.0
            }
        );
        let mut indefinite = spd(4);
        indefinite[(3, 3)] = -10.0;
        assert!(matches!(
            Cholesky::new(indefinite.as_ref()),
            Err(LinalgError::NotPositiveDefinite {
                name: "a",
                pivot: 3,
                ..
            })
        ));
        // A NaN or infinite entry is named, where faer returned NaNs (or, for the SVD, may
        // fail to converge).
        let nonfinite = |r: Result<(), LinalgError>| match r {
            Err(LinalgError::NonFinite { name, row, col, .. }) => (name, row, col),
            other => panic!("not a non-finite error: {other:?}"),
        };
        let mut bad = spd(4);
        bad[(2, 1)] = f64::NAN;
        let at = ("a", 2, 1);
        assert_eq!(nonfinite(Lu::new(bad.as_ref()).map(|_| ())), at);
        assert_eq!(nonfinite(Cholesky::new(bad.as_ref()).map(|_| ())), at);
        assert_eq!(nonfinite(symmetric_eigen(bad.as_ref()).map(|_| ())), at);
        assert_eq!(
            nonfinite(symmetric_eigenvalues(bad.as_ref()).map(|_| ())),
            at
        );
        assert_eq!(nonfinite(svd(bad.as_ref()).map(|_| ())), at);
        assert_eq!(nonfinite(singular_values(bad.as_ref()).map(|_| ())), at);
        let mut bad_c = Mat::from_fn(3, 2, |i, j| c64::new(i as f64, j as f64));
        bad_c[(1, 1)] = c64::new(0.0, f64::INFINITY);
        assert_eq!(
            nonfinite(singular_values(bad_c.as_ref()).map(|_| ())),
            ("a", 1, 1)
        );
        let mut bad_b = sample(4, 2, 0.2);
        bad_b[(3, 0)] = f64::NEG_INFINITY;
        assert_eq!(nonfinite(lu.solve(bad_b.as_ref()).map(|_| ())), ("b", 3, 0));
        assert_eq!(
            nonfinite(chol.solve(bad_b.as_ref()).map(|_| ())),
            ("b", 3, 0)
        );
        assert_eq!(
            nonfinite(lu.rsolve(bad_b.transpose()).map(|_| ())),
            ("b", 0, 3)
        );
        // Empty matrices are square: the decompositions of order 0 exist.
        let empty = Mat::<f64>::zeros(0, 0);
        assert!(Lu::new(empty.as_ref()).is_ok() && Cholesky::new(empty.as_ref()).is_ok());
        assert_eq!(
            symmetric_eigenvalues(empty.as_ref()).unwrap(),
            Vec::<f64>::new()
        );
    }
}

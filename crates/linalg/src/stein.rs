//! The discrete Lyapunov (Stein) equation $X = A X A^T + Q$ for Schur-stable $A$.

use crate::dense::{self, FAER_THRESHOLD, Op};
use crate::{LinalgError, check, eig};
use faer::linalg::matmul::triangular::{self as tri, BlockStructure};
use faer::{Accum, Mat, MatMut, MatRef, Par};

/// The solution of a Stein equation and what the solver did.
#[derive(Clone, Debug)]
pub struct SteinSolution {
    /// $X$ with $X = A X A^T + Q$.
    pub x: Mat<f64>,
    /// Doubling steps taken; the series $\sum_k A^k Q (A^T)^k$ is summed to $2^{\text{iterations}}$ terms.
    pub iterations: usize,
    /// Relative residual $\|A X A^T + Q - X\|_F / (\|A X A^T\|_F + \|Q\|_F + \|X\|_F)$.
    pub residual: f64,
}

/// Most doubling steps: $2^{64}$ terms of the series, enough for any spectral radius
/// that is below one in floating point.
const MAX_DOUBLINGS: usize = 64;

/// Solves the Stein (discrete Lyapunov) equation $X = A X A^T + Q$.
///
/// MATLAB: `dlyap(A, Q)`; SciPy: `solve_discrete_lyapunov(A, Q)`. `Q` need not be
/// symmetric; when it is, so is `X` (symmetrized on return).
///
/// # Errors
/// - [`LinalgError::Empty`], [`LinalgError::Dimension`]: `a` not square or `q` not the
///   shape of `a`;
/// - [`LinalgError::NonFinite`]: a NaN or infinite entry;
/// - [`LinalgError::NotStable`]: an eigenvalue of `a` on or outside the unit circle (the
///   equation then has no unique solution, or the series diverges);
/// - [`LinalgError::NoConvergence`]: the relative residual exceeds `1e-10` (when `a` is
///   stable only to within rounding, spectral radius about $1 - 10^{-15}$, or the solution
///   is beyond f64's range, as for a strongly non-normal `a`: the residual is then not
///   finite).
///
/// # Accuracy
/// The returned residual is below `1e-10`, and for well-conditioned problems near
/// $n\varepsilon$; the forward error is at most about the residual divided by
/// $\operatorname{sep}(A, A^T)$, so it grows like $1 / (1 - \rho(A)^2)$.
///
/// # Algorithm
/// Squared Smith doubling (Smith 1968, "Matrix equation XA + BX = C", SIAM J. Appl. Math.
/// 16): $X_0 = Q$, $T_0 = A$, $X_{k+1} = X_k + T_k X_k T_k^T$, $T_{k+1} = T_k^2$, until the
/// increment is below rounding; $O(n^3 \log_2(1/(1-\rho)))$ flops.
///
/// ```
/// use faer::mat;
/// use lqg_linalg::stein;
///
/// // Scalar: x = a^2 x + q  =>  x = q / (1 - a^2).
/// let sol = stein(mat![[0.5]].as_ref(), mat![[3.0]].as_ref())?;
/// assert!((sol.x[(0, 0)] - 4.0).abs() < 1e-15);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn stein(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<SteinSolution, LinalgError> {
    let n = check::square("a", a)?;
    check::shape("q", q, n, n, || format!("{n}x{n} (as a)"))?;
    check::finite("a", a)?;
    check::finite("q", q)?;
    let av = dense::to_vec(a);
    let mut work = eig::EigWork::default();
    let mut eigs = Vec::new();
    eig::eigenvalues_in_place(&mut eigs, &av, n, &mut work)?;
    if let Some(&top) = eigs.first()
        && top.norm() >= 1.0
    {
        return Err(LinalgError::NotStable {
            name: "a",
            eigenvalue: top,
        });
    }
    let qv = dense::to_vec(q);
    let mut x = qv.clone();
    let mut ws = SmithWork::default();
    let iterations = smith_in_place(&mut x, &av, Op::N, n, f64::EPSILON, &mut ws);
    let symmetric_q = check::symmetric("q", q).is_ok();
    if symmetric_q {
        dense::symmetrize_in_place(&mut x, n);
    }
    // An overflowed X has a NaN residual (`dense::norm_fro` of NaN entries is NaN; it was
    // 0 once, and X = [[inf, 5e199], ...] came back as a solution).
    let residual = residual(&x, &av, &qv, n, &mut ws);
    if !(residual <= 1e-10) {
        return Err(LinalgError::NoConvergence {
            method: "stein (Smith doubling)",
            iterations,
            residual,
        });
    }
    Ok(SteinSolution {
        x: dense::to_mat(&x, n, n),
        iterations,
        residual,
    })
}

/// Scratch for [`smith_in_place`]; reused across calls so iterative callers do not allocate.
#[derive(Debug, Default)]
pub(crate) struct SmithWork {
    t: Vec<f64>,
    t2: Vec<f64>,
    tx: Vec<f64>,
    inc: Vec<f64>,
}

impl SmithWork {
    /// Sizes the scratch for order `n` and loads $T = \mathrm{op}(A)$ into `t`.
    fn prepare(&mut self, a: &[f64], op: Op, n: usize) {
        let nn = n * n;
        self.t.resize(nn, 0.0);
        self.t2.resize(nn, 0.0);
        self.tx.resize(nn, 0.0);
        self.inc.resize(nn, 0.0);
        match op {
            Op::N => self.t.copy_from_slice(a),
            Op::T => {
                for j in 0..n {
                    for i in 0..n {
                        self.t[i + j * n] = a[j + i * n];
                    }
                }
            }
        }
    }
}

/// Overwrites `x` (holding $Q$ on entry) with the solution of $X = T X T^T + Q$ where
/// $T = \mathrm{op}(A)$; returns the number of doubling steps. Stops when an increment
/// is below `rel_tol` times the sum (machine epsilon for a full-accuracy solve; a Newton
/// correction needs only a few digits). The caller guarantees that `a` is Schur stable.
pub(crate) fn smith_in_place(
    x: &mut [f64],
    a: &[f64],
    op: Op,
    n: usize,
    rel_tol: f64,
    ws: &mut SmithWork,
) -> usize {
    ws.prepare(a, op, n);
    let mut iterations = 0;
    while iterations < MAX_DOUBLINGS {
        iterations += 1;
        dense::gemm(&mut ws.tx, false, 1.0, &ws.t, Op::N, x, Op::N, n, n, n);
        dense::gemm(
            &mut ws.inc,
            false,
            1.0,
            &ws.tx,
            Op::N,
            &ws.t,
            Op::T,
            n,
            n,
            n,
        );
        let inc_norm = dense::norm1(&ws.inc, n, n);
        for (xi, di) in x.iter_mut().zip(&ws.inc) {
            *xi += di;
        }
        if inc_norm <= rel_tol * dense::norm1(x, n, n) {
            break;
        }
        dense::gemm(&mut ws.t2, false, 1.0, &ws.t, Op::N, &ws.t, Op::N, n, n, n);
        std::mem::swap(&mut ws.t, &mut ws.t2);
        if ws.t.iter().all(|&v| v == 0.0) {
            break;
        }
    }
    iterations
}

/// `c = [c +] alpha op(a) op(b)` (`n x n`, inner dimension `k`) for a product known to be
/// symmetric, such as $T X T^T$ with symmetric $X$.
///
/// From [`FAER_THRESHOLD`] on only the lower triangle is computed (faer's triangular-output
/// product, about 0.6 of the time of the full product at order 256: 0.36 ms against 0.62 ms,
/// measured) and then mirrored, so `c` is exactly symmetric; when accumulating, `c` must be
/// symmetric on entry. Below the threshold the full product is formed and symmetrized.
pub(crate) fn gemm_symmetric(
    c: &mut [f64],
    accumulate: bool,
    alpha: f64,
    a: &[f64],
    op_a: Op,
    b: &[f64],
    op_b: Op,
    n: usize,
    k: usize,
) {
    if n < FAER_THRESHOLD {
        dense::gemm(c, accumulate, alpha, a, op_a, b, op_b, n, n, k);
        dense::symmetrize_in_place(c, n);
        return;
    }
    fn view(x: &[f64], op: Op, rows: usize, cols: usize) -> MatRef<'_, f64> {
        let (r, cc) = if op == Op::N {
            (rows, cols)
        } else {
            (cols, rows)
        };
        let v = MatRef::from_column_major_slice(x, r, cc);
        if op == Op::N { v } else { v.transpose() }
    }
    let beta = if accumulate {
        Accum::Add
    } else {
        Accum::Replace
    };
    tri::matmul(
        MatMut::from_column_major_slice_mut(c, n, n),
        BlockStructure::TriangularLower,
        beta,
        view(a, op_a, n, k),
        BlockStructure::Rectangular,
        view(b, op_b, k, n),
        BlockStructure::Rectangular,
        alpha,
        Par::Seq,
    );
    dense::end_faer_simd();
    mirror_lower(c, n);
}

/// Copies the strictly lower triangle of the square matrix `a` onto its upper triangle,
/// in 8 x 8 tiles: the writes of a tile touch 8 cache lines, where a whole column's
/// writes, one per column of `a`, conflict in the cache at power-of-two orders (order
/// 256: 37 us against 71 us column by column, minimum of 300 runs; order 400 and below
/// 128 about the same).
fn mirror_lower(a: &mut [f64], n: usize) {
    const TILE: usize = 8;
    for j0 in (0..n).step_by(TILE) {
        let j1 = (j0 + TILE).min(n);
        for i0 in (j0..n).step_by(TILE) {
            let i1 = (i0 + TILE).min(n);
            for j in j0..j1 {
                for i in i0.max(j + 1)..i1 {
                    a[j + i * n] = a[i + j * n];
                }
            }
        }
    }
}

/// [`smith_in_place`] for a symmetric right-hand side (every iterate is then symmetric),
/// used for Newton corrections, where only a bounded absolute accuracy is needed.
///
/// The products $T X T^T$ go through [`gemm_symmetric`]. The increment of doubling step
/// $k$ holds the terms $2^k \dots 2^{k+1}-1$ of the series $\sum_j T^j Q (T^T)^j$; once
/// the series is in its asymptotic regime (increment below `1e-2` of the sum, 1-norms) the
/// next increment is about the current one times its ratio $r$ to the sum, since the
/// terms decay like $\rho(T)^{2j}$ and the block length doubles. The iteration stops when
/// $r \le 10^{-6}$ (the rule of [`smith_in_place`] for a Newton correction), or when
/// $r \le 10^{-2}$ and that predicted tail is below `0.1 * abs_tol`. Returns the number
/// of doubling steps.
pub(crate) fn smith_symmetric_in_place(
    x: &mut [f64],
    a: &[f64],
    op: Op,
    n: usize,
    abs_tol: f64,
    ws: &mut SmithWork,
) -> usize {
    ws.prepare(a, op, n);
    let mut iterations = 0;
    while iterations < MAX_DOUBLINGS {
        iterations += 1;
        dense::gemm(&mut ws.tx, false, 1.0, &ws.t, Op::N, x, Op::N, n, n, n);
        gemm_symmetric(&mut ws.inc, false, 1.0, &ws.tx, Op::N, &ws.t, Op::T, n, n);
        let inc_norm = dense::norm1(&ws.inc, n, n);
        for (xi, di) in x.iter_mut().zip(&ws.inc) {
            *xi += di;
        }
        if !(inc_norm > 0.0) {
            break;
        }
        let ratio = inc_norm / dense::norm1(x, n, n);
        if ratio <= 1e-6 || (ratio <= 1e-2 && inc_norm * ratio <= 0.1 * abs_tol) {
            break;
        }
        dense::gemm(&mut ws.t2, false, 1.0, &ws.t, Op::N, &ws.t, Op::N, n, n, n);
        std::mem::swap(&mut ws.t, &mut ws.t2);
        if ws.t.iter().all(|&v| v == 0.0) {
            break;
        }
    }
    iterations
}

/// Relative residual of $X = A X A^T + Q$ (see [`SteinSolution::residual`]).
fn residual(x: &[f64], a: &[f64], q: &[f64], n: usize, ws: &mut SmithWork) -> f64 {
    let nn = n * n;
    ws.tx.resize(nn, 0.0);
    ws.inc.resize(nn, 0.0);
    dense::gemm(&mut ws.tx, false, 1.0, a, Op::N, x, Op::N, n, n, n);
    dense::gemm(&mut ws.inc, false, 1.0, &ws.tx, Op::N, a, Op::T, n, n, n);
    let axa = dense::norm_fro(&ws.inc);
    for i in 0..nn {
        ws.inc[i] += q[i] - x[i];
    }
    let scale = axa + dense::norm_fro(q) + dense::norm_fro(x);
    if scale == 0.0 {
        0.0
    } else {
        dense::norm_fro(&ws.inc) / scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    /// `NoConvergence` when the solution is beyond f64: `a` has eigenvalues 0.5 but an
    /// off-diagonal 1e200, so `X` has entries near 1e400 (with `q = I`,
    /// $x_{11} = 1 + 10^{400} \cdot 16/9 + \dots$); the series overflows and its residual
    /// is not finite.
    #[test]
    fn a_solution_beyond_f64_is_no_convergence() {
        let a = mat![[0.5, 1e200], [0.0, 0.5]];
        let q = mat![[1.0, 0.0], [0.0, 1.0]];
        match stein(a.as_ref(), q.as_ref()) {
            Err(LinalgError::NoConvergence {
                method,
                iterations,
                residual,
            }) => {
                assert!(method.starts_with("stein"), "{method}");
                assert!(iterations >= 1, "{iterations}");
                assert!(!residual.is_finite(), "{residual:e}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn scalar_closed_form() {
        // x = q / (1 - a^2); tolerance: a few ulps of x.
        for &(a, q) in &[(0.5, 3.0), (-0.9, 1.0), (0.999, 2.0), (0.0, 7.0)] {
            let s = stein(mat![[a]].as_ref(), mat![[q]].as_ref()).unwrap();
            let want = q / (1.0 - a * a);
            assert!((s.x[(0, 0)] - want).abs() <= 1e-13 * want.abs(), "a = {a}");
        }
    }

    #[test]
    fn diagonal_closed_form() {
        // x_ij = q_ij / (1 - a_i a_j) for diagonal a; tolerance 1e-13 relative.
        let d = [0.3, -0.7, 0.95];
        let a = Mat::from_fn(3, 3, |i, j| if i == j { d[i] } else { 0.0 });
        let q = Mat::from_fn(3, 3, |i, j| 1.0 + (i + j) as f64);
        let s = stein(a.as_ref(), q.as_ref()).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let want = q[(i, j)] / (1.0 - d[i] * d[j]);
                assert!((s.x[(i, j)] - want).abs() <= 1e-13 * want.abs());
            }
        }
        assert!(s.residual < 1e-15);
    }

    #[test]
    fn nonsymmetric_q_and_nonnormal_a() {
        // Residual check on a nonnormal stable matrix with a nonsymmetric right-hand side.
        let a = mat![[0.5, 2.0, 0.0], [0.0, -0.4, 3.0], [0.0, 0.0, 0.8]];
        let q = mat![[1.0, 2.0, 0.0], [-1.0, 0.5, 0.3], [0.2, 0.0, 1.0]];
        let s = stein(a.as_ref(), q.as_ref()).unwrap();
        assert!(s.residual < 1e-14, "residual {}", s.residual);
    }

    #[test]
    fn large_order_uses_faer_path() {
        let n = 40;
        let a = Mat::from_fn(n, n, |i, j| {
            0.9 / n as f64 * ((1 + 3 * i + 7 * j) as f64).sin()
        });
        let q = Mat::<f64>::identity(n, n);
        let s = stein(a.as_ref(), q.as_ref()).unwrap();
        assert!(s.residual < 1e-14, "residual {}", s.residual);
    }

    /// A dense nonsymmetric test matrix scaled to spectral radius below one.
    fn test_matrix(n: usize, seed: f64) -> Vec<f64> {
        (0..n * n)
            .map(|k| 0.8 / n as f64 * ((seed + 3.0 * k as f64).sin() + 0.3))
            .collect()
    }

    #[test]
    fn mirror_lower_copies_the_lower_triangle() {
        for n in [1, 7, 8, 9, 30, 64] {
            let mut a = test_matrix(n, 0.3);
            let orig = a.clone();
            mirror_lower(&mut a, n);
            for j in 0..n {
                for i in 0..n {
                    let want = if i >= j {
                        orig[i + j * n]
                    } else {
                        orig[j + i * n]
                    };
                    assert_eq!(a[i + j * n].to_bits(), want.to_bits(), "n={n} ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn symmetric_product_matches_full_product_on_both_paths() {
        // T X T' for symmetric X, against the full product; tolerance 1e-14 relative.
        for n in [5, 24, 40] {
            let t = test_matrix(n, 1.0);
            let mut x = test_matrix(n, 2.0);
            dense::symmetrize_in_place(&mut x, n);
            let mut tx = vec![0.0; n * n];
            dense::gemm(&mut tx, false, 1.0, &t, Op::N, &x, Op::N, n, n, n);
            let mut full = x.clone();
            dense::gemm(&mut full, true, 2.0, &tx, Op::N, &t, Op::T, n, n, n);
            let mut sym = x.clone();
            gemm_symmetric(&mut sym, true, 2.0, &tx, Op::N, &t, Op::T, n, n);
            let scale = dense::norm_fro(&full);
            for j in 0..n {
                for i in 0..n {
                    assert_eq!(sym[i + j * n], sym[j + i * n], "n={n}: not symmetric");
                    let d = (sym[i + j * n] - full[i + j * n]).abs();
                    assert!(d <= 1e-14 * scale, "n={n} ({i}, {j}): {d:e}");
                }
            }
        }
    }

    #[test]
    fn symmetric_smith_meets_its_absolute_tolerance() {
        // Against the full-accuracy Smith sum: the difference must stay below the
        // requested absolute tolerance (1-norm), for a loose and a tight tolerance.
        for n in [6, 40] {
            let a = test_matrix(n, 0.5);
            let mut q = test_matrix(n, 4.0);
            dense::gemm(&mut q, false, 1.0, &a, Op::N, &a, Op::T, n, n, n);
            for i in 0..n {
                q[i + i * n] += 1.0;
            }
            let mut ws = SmithWork::default();
            let mut exact = q.clone();
            smith_in_place(&mut exact, &a, Op::T, n, f64::EPSILON, &mut ws);
            let x_norm = dense::norm1(&exact, n, n);
            for abs_tol in [1e-6 * x_norm, 1e-14 * x_norm] {
                let mut x = q.clone();
                let its = smith_symmetric_in_place(&mut x, &a, Op::T, n, abs_tol, &mut ws);
                let diff: Vec<f64> = x.iter().zip(&exact).map(|(u, v)| u - v).collect();
                let err = dense::norm1(&diff, n, n);
                assert!(
                    err <= abs_tol,
                    "n={n}: error {err:e} above {abs_tol:e} after {its} steps"
                );
            }
        }
    }

    #[test]
    fn errors_name_the_argument() {
        let e = stein(
            mat![[1.0, 0.0], [0.0, 0.5]].as_ref(),
            Mat::<f64>::identity(2, 2).as_ref(),
        );
        assert!(matches!(e, Err(LinalgError::NotStable { name: "a", .. })));
        let e = stein(
            Mat::<f64>::identity(2, 2).as_ref(),
            Mat::<f64>::identity(3, 3).as_ref(),
        );
        assert!(matches!(e, Err(LinalgError::Dimension { name: "q", .. })));
        let e = stein(mat![[f64::NAN]].as_ref(), mat![[1.0]].as_ref());
        assert!(matches!(e, Err(LinalgError::NonFinite { name: "a", .. })));
        let e = stein(
            Mat::<f64>::zeros(0, 0).as_ref(),
            Mat::<f64>::zeros(0, 0).as_ref(),
        );
        assert!(matches!(e, Err(LinalgError::Empty { name: "a", .. })));
    }
}

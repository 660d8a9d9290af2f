//! The DARE for orders up to [`MAX_ORDER`](super::MAX_ORDER) on stack arrays.
//!
//! The algorithm of `crate::dare` (balanced structure-preserving doubling on the problem
//! with $S$ eliminated, then Newton-Hewer defect correction driven by a compensated
//! residual, then the same verification), with every matrix an `N x N` array: `n x m`,
//! `m x n` and `m x m` blocks (`m <= n`) sit in the leading rows and columns of one,
//! padded with zeros. Nothing allocates but the returned matrices and eigenvalue vector
//! (and, for `crate::dare_into` with storage of the right shapes, nothing at all).
//! On x86-64 CPUs with AVX2 and FMA the whole solver runs compiled for them (the same
//! operations, see [`solve_dispatch`]).
//!
//! One difference in the refinement: the Newton loop also stops after a step whose
//! predicted remainder (Smith truncation plus Newton's quadratic term, see
//! [`newton_converged`]) is below a quarter ulp of $X$, where the general path takes one
//! more Smith solve and compensated residual only to find a correction of $X$'s own
//! rounding (on every test problem it then rejected that candidate, so both return the
//! same $X$; the test `newton_stop_only_skips_work_that_would_be_discarded` checks it).
//!
//! Only the common case runs here: $R$ positive definite and well conditioned (no shift)
//! and a solution that passes every check. Anything else (singular or ill-conditioned
//! $R$, a singular doubling step, $R + B^T X B$ not positive definite, no convergence, a
//! closed loop that is not stable, invalid input, `m > n`) returns `None`, and [`dare`]
//! runs the general path, which then reports the typed error or handles the case.
//!
//! [`dare`]: crate::dare

use super::{Sq, lu_factor, mul, zeros};
use crate::dare::{DareInfo, DareMethod, DareParams, DareSolution};
use crate::dense;
use faer::{Mat, MatRef};

/// The solution by the fixed-size path, or `None` when the general path must run (see the
/// module documentation).
pub(crate) fn dare(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    params: &DareParams,
) -> Option<DareSolution> {
    let (n, m) = (a.nrows(), b.ncols());
    if !handles(n, m, params) {
        return None;
    }
    // Allocated before the solver runs, so that the allocator's work overlaps it.
    let mut out = DareSolution {
        x: Mat::zeros(n, n),
        k: Mat::zeros(m, n),
        closed_loop_eigenvalues: Vec::with_capacity(n),
        ..DareSolution::default()
    };
    solve_into(a, b, q, r, s, params, &mut out).map(|()| out)
}

/// Whether the fixed-size path takes a problem of order `n` with `m` inputs (before its
/// input checks).
fn handles(n: usize, m: usize, params: &DareParams) -> bool {
    // The fixed-size path always refines on the compensated residual.
    !(n == 0 || n > super::MAX_ORDER || m == 0 || m > n || n > params.compensated_up_to)
}

/// [`dare`] into the storage of `out`, resized where its shapes differ (then it allocates);
/// `None` when the general path must run, with `out`'s eigenvalue vector possibly
/// overwritten and the rest unchanged.
pub(crate) fn solve_into(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    params: &DareParams,
    out: &mut DareSolution,
) -> Option<()> {
    #[cfg(test)]
    if tests::GENERAL_ONLY.with(std::cell::Cell::get) {
        return None;
    }
    let n = a.nrows();
    let m = b.ncols();
    if !handles(n, m, params) {
        return None;
    }
    // Shapes here, finiteness and symmetry on the loaded arrays (`Data::valid`): on any
    // failure the general path reports it.
    let ok_shape =
        |x: MatRef<'_, f64>, rows: usize, cols: usize| x.nrows() == rows && x.ncols() == cols;
    if !(ok_shape(a, n, n) && ok_shape(b, n, m) && ok_shape(q, n, n) && ok_shape(r, m, m)) {
        return None;
    }
    if let Some(s) = s
        && !ok_shape(s, n, m)
    {
        return None;
    }
    match n {
        1 => solve_dispatch::<1>(a, b, q, r, s, m, params, out),
        2 => solve_dispatch::<2>(a, b, q, r, s, m, params, out),
        3 => solve_dispatch::<3>(a, b, q, r, s, m, params, out),
        4 => solve_dispatch::<4>(a, b, q, r, s, m, params, out),
        5 => solve_dispatch::<5>(a, b, q, r, s, m, params, out),
        6 => solve_dispatch::<6>(a, b, q, r, s, m, params, out),
        7 => solve_dispatch::<7>(a, b, q, r, s, m, params, out),
        8 => solve_dispatch::<8>(a, b, q, r, s, m, params, out),
        _ => None,
    }
}

/// [`solve`] compiled for AVX2 and FMA where the CPU has them (run-time detection), else
/// for the baseline target. The same operations either way, hence the same bits: Rust never
/// contracts a product and a sum into a fused multiply-add by itself (the compensated
/// residual's error terms are exact, so its explicit ones give the bits of Dekker's
/// product, see [`residual_dispatch`]), and the extra features change only the vector
/// width. Measured on `dare/paper` (callgrind): 56.8 k instructions a call without, 43.4 k
/// with (with the compensated residual's `dd_mul` a function rather than a closure).
fn solve_dispatch<const N: usize>(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    m: usize,
    params: &DareParams,
    out: &mut DareSolution,
) -> Option<()> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        #[allow(unsafe_code)]
        // SAFETY: the only requirement of `solve_avx2` is the `avx2` and `fma` target
        // features, detected at run time just above.
        return unsafe { solve_avx2::<N>(a, b, q, r, s, m, params, out) };
    }
    solve::<N, false>(a, b, q, r, s, m, params, out)
}

/// [`solve`] compiled with AVX2 and FMA instructions.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn solve_avx2<const N: usize>(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    m: usize,
    params: &DareParams,
    out: &mut DareSolution,
) -> Option<()> {
    solve::<N, true>(a, b, q, r, s, m, params, out)
}

/// Copies a `rows x cols` view into the leading block of an array.
#[inline(always)]
fn load<const N: usize>(x: MatRef<'_, f64>) -> Sq<N> {
    let mut out = zeros::<N>();
    let (rows, cols) = (x.nrows(), x.ncols());
    for (j, col) in out.iter_mut().enumerate() {
        for (i, v) in col.iter_mut().enumerate() {
            if i < rows && j < cols {
                *v = x[(i, j)];
            }
        }
    }
    out
}

/// `a'` (order 4 with AVX: [`super::transpose4_avx`]).
#[inline(always)]
fn transpose<const N: usize>(a: &Sq<N>) -> Sq<N> {
    #[cfg(target_arch = "x86_64")]
    if let Some(a4) = super::as4(a)
        && std::arch::is_x86_feature_detected!("avx")
    {
        #[allow(unsafe_code)]
        // SAFETY: the only requirement of `transpose4_avx` is the `avx` target feature,
        // detected at run time just above.
        return super::from4(unsafe { super::transpose4_avx(a4) });
    }
    let mut t = zeros::<N>();
    for j in 0..N {
        for i in 0..N {
            t[i][j] = a[j][i];
        }
    }
    t
}

/// `(a + a') / 2` in place, as `dense::symmetrize_in_place`.
#[inline(always)]
fn symmetrize<const N: usize>(a: &mut Sq<N>) {
    for j in 0..N {
        for i in 0..N {
            if i > j {
                let v = 0.5 * (a[j][i] + a[i][j]);
                a[j][i] = v;
                a[i][j] = v;
            }
        }
    }
}

/// 1-norm (largest absolute column sum; the column sums by
/// [`super::abs_col_sums4_avx`] for order 4 with AVX, the same bits).
#[inline(always)]
fn norm1<const N: usize>(a: &Sq<N>) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if let Some(a4) = super::as4(a)
        && std::arch::is_x86_feature_detected!("avx")
    {
        #[allow(unsafe_code)]
        // SAFETY: the only requirement of `abs_col_sums4_avx` is the `avx` target
        // feature, detected at run time just above.
        let sums = unsafe { super::abs_col_sums4_avx(a4) };
        let mut best = 0.0_f64;
        for s in sums {
            best = best.max(s);
        }
        return best;
    }
    let mut best = 0.0_f64;
    for col in a {
        let mut sum = 0.0;
        for x in col {
            sum += x.abs();
        }
        best = best.max(sum);
    }
    best
}

/// Frobenius norm: the plain sum of squares when it neither overflows nor comes near the
/// underflow range (then each square is exact to rounding and no scaling is needed), else
/// the scaled `dense::norm_fro`.
#[inline(always)]
fn norm_fro<const N: usize>(a: &Sq<N>) -> f64 {
    let mut s = 0.0;
    for x in a.as_flattened() {
        s += x * x;
    }
    if s.is_finite() && s >= 1e-280 {
        s.sqrt()
    } else {
        dense::norm_fro(a.as_flattened())
    }
}

/// Whether every entry is zero.
#[inline(always)]
fn all_zero<const N: usize>(a: &Sq<N>) -> bool {
    let mut nonzero = false;
    for &x in a.as_flattened() {
        nonzero |= x != 0.0;
    }
    !nonzero
}

/// Cholesky factor of the leading `m x m` block, as `dense::cholesky`; `None` at a pivot
/// that is not positive.
#[inline(always)]
fn cholesky<const N: usize>(a: &Sq<N>, m: usize) -> Option<Sq<N>> {
    let mut l = *a;
    for j in 0..m {
        let mut d = l[j][j];
        for p in 0..j {
            d -= l[p][j] * l[p][j];
        }
        if !(d > 0.0) {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..m {
            let mut s = l[j][i];
            for p in 0..j {
                s -= l[p][i] * l[p][j];
            }
            l[j][i] = s / d;
        }
        for i in 0..j {
            l[j][i] = 0.0;
        }
    }
    Some(l)
}

/// `x <- L^{-1} x` for the first `cols` columns (leading `m` rows).
#[inline(always)]
fn solve_lower<const N: usize>(l: &Sq<N>, m: usize, x: &mut Sq<N>, cols: usize) {
    for x in x.iter_mut().take(cols) {
        for j in 0..m {
            x[j] /= l[j][j];
            let xj = x[j];
            for i in j + 1..m {
                x[i] -= l[j][i] * xj;
            }
        }
    }
}

/// `x <- L^{-T} x` for the first `cols` columns (leading `m` rows).
#[inline(always)]
fn solve_lower_transpose<const N: usize>(l: &Sq<N>, m: usize, x: &mut Sq<N>, cols: usize) {
    for x in x.iter_mut().take(cols) {
        for j in (0..m).rev() {
            let mut s = x[j];
            for i in j + 1..m {
                s -= l[j][i] * x[i];
            }
            x[j] = s / l[j][j];
        }
    }
}

/// `a' b` over the leading `k` rows of both.
#[inline(always)]
fn mul_tn<const N: usize>(a: &Sq<N>, b: &Sq<N>, k: usize) -> Sq<N> {
    let mut out = zeros::<N>();
    for j in 0..N {
        for i in 0..N {
            let mut s = 0.0;
            for p in 0..k {
                s += a[i][p] * b[j][p];
            }
            out[j][i] = s;
        }
    }
    out
}

/// `a b'` for square `a`, `b` (order 4 with AVX: [`super::mul4_avx`]); equally `a c` for `c` stored by rows (`c[p][j]` is entry
/// `(p, j)`), which is how the doubling uses it.
#[inline(always)]
fn mul_nt<const N: usize>(a: &Sq<N>, b: &Sq<N>) -> Sq<N> {
    #[cfg(target_arch = "x86_64")]
    if let (Some(a4), Some(b4)) = (super::as4(a), super::as4(b))
        && std::arch::is_x86_feature_detected!("avx")
    {
        #[allow(unsafe_code)]
        // SAFETY: the only requirement of `mul4_avx` is the `avx` target feature,
        // detected at run time just above.
        return super::from4(unsafe { super::mul4_avx::<true>(a4, b4) });
    }
    let mut out = zeros::<N>();
    for j in 0..N {
        for p in 0..N {
            let s = b[p][j];
            for i in 0..N {
                out[j][i] += s * a[p][i];
            }
        }
    }
    out
}

/// `a b` with `b` nonzero only in its leading `k` rows (so `a` is used in its first `k`
/// columns): `n x k` times `k x n`.
#[inline(always)]
fn mul_k<const N: usize>(a: &Sq<N>, b: &Sq<N>, k: usize) -> Sq<N> {
    let mut out = zeros::<N>();
    for j in 0..N {
        for p in 0..k {
            let s = b[j][p];
            for i in 0..N {
                out[j][i] += s * a[p][i];
            }
        }
    }
    out
}

/// [`mul`] without the run-time feature test where `V` says the caller is compiled for
/// AVX2 (hence AVX): `V` is true only under [`solve_avx2`], entered after the test. The
/// doubling and the Smith solves run 80 to 90 products and norms a call, and the test
/// cost about 10 instructions each (callgrind).
#[inline(always)]
fn mul_v<const N: usize, const V: bool>(a: &Sq<N>, b: &Sq<N>) -> Sq<N> {
    #[cfg(target_arch = "x86_64")]
    if V && let (Some(a4), Some(b4)) = (super::as4(a), super::as4(b)) {
        #[allow(unsafe_code)]
        // SAFETY: `V` is true only under `solve_avx2`, whose caller detected AVX2 and
        // FMA; AVX2 includes AVX, the only requirement of `mul4_avx`.
        return super::from4(unsafe { super::mul4_avx::<false>(a4, b4) });
    }
    mul(a, b)
}

/// [`mul_nt`] as [`mul_v`].
#[inline(always)]
fn mul_nt_v<const N: usize, const V: bool>(a: &Sq<N>, b: &Sq<N>) -> Sq<N> {
    #[cfg(target_arch = "x86_64")]
    if V && let (Some(a4), Some(b4)) = (super::as4(a), super::as4(b)) {
        #[allow(unsafe_code)]
        // SAFETY: as in `mul_v`.
        return super::from4(unsafe { super::mul4_avx::<true>(a4, b4) });
    }
    mul_nt(a, b)
}

/// [`transpose`] as [`mul_v`].
#[inline(always)]
fn transpose_v<const N: usize, const V: bool>(a: &Sq<N>) -> Sq<N> {
    #[cfg(target_arch = "x86_64")]
    if V && let Some(a4) = super::as4(a) {
        #[allow(unsafe_code)]
        // SAFETY: as in `mul_v`.
        return super::from4(unsafe { super::transpose4_avx(a4) });
    }
    transpose(a)
}

/// [`norm1`] as [`mul_v`].
#[inline(always)]
fn norm1_v<const N: usize, const V: bool>(a: &Sq<N>) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if V && let Some(a4) = super::as4(a) {
        #[allow(unsafe_code)]
        // SAFETY: as in `mul_v`.
        let sums = unsafe { super::abs_col_sums4_avx(a4) };
        let mut best = 0.0_f64;
        for s in sums {
            best = best.max(s);
        }
        return best;
    }
    norm1(a)
}

/// The balanced, S-free problem of `crate::dare`: $\hat A$, $\hat Q$, $G = B R^{-1} B^T$.
struct Transformed<const N: usize> {
    a: Sq<N>,
    q: Sq<N>,
    g: Sq<N>,
}

/// Eliminates $S$; `None` when $R$ is not positive definite or is ill-conditioned (the
/// general path shifts or reports).
#[inline(always)]
fn transform<const N: usize>(
    a: &Sq<N>,
    b: &Sq<N>,
    q: &Sq<N>,
    r: &Sq<N>,
    s: Option<&Sq<N>>,
    m: usize,
) -> Option<Transformed<N>> {
    let l = cholesky(r, m)?;
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for (i, col) in l.iter().enumerate().take(m) {
        lo = lo.min(col[i]);
        hi = hi.max(col[i]);
    }
    if !((lo / hi) * (lo / hi) > 1e-8) {
        return None;
    }
    // bt = L^{-1} B' (m x n), G = bt' bt.
    let mut bt = transpose(b);
    solve_lower(&l, m, &mut bt, N);
    let mut g = mul_tn(&bt, &bt, m);
    symmetrize(&mut g);
    let mut a = *a;
    let mut q = *q;
    if let Some(s) = s {
        let mut st = transpose(s);
        solve_lower(&l, m, &mut st, N);
        let bs = mul_tn(&bt, &st, m);
        let ss = mul_tn(&st, &st, m);
        for j in 0..N {
            for i in 0..N {
                a[j][i] -= bs[j][i];
                q[j][i] -= ss[j][i];
            }
        }
        symmetrize(&mut q);
    }
    Some(Transformed { a, q, g })
}

/// Structure-preserving doubling, as `crate::dare::doubling`; returns $X$, the steps, the
/// balancing factor and whether $\hat Q$ is positive definite, or `None` for a singular
/// step.
#[inline(always)]
fn doubling<const N: usize, const V: bool>(
    t: &Transformed<N>,
    params: &DareParams,
) -> Option<(Sq<N>, usize, f64, bool)> {
    let qn = norm1_v::<N, V>(&t.q);
    let gn = norm1_v::<N, V>(&t.g);
    let c = if qn > 0.0 && gn > 0.0 {
        (qn / gn).sqrt()
    } else {
        1.0
    };
    let mut ak = t.a;
    let mut gk = zeros::<N>();
    let mut hk = zeros::<N>();
    for j in 0..N {
        for i in 0..N {
            gk[j][i] = c * t.g[j][i];
            hk[j][i] = t.q[j][i] / c;
        }
    }
    // As in `crate::dare::doubling`: with Q_hat positive definite the next increment of H
    // is bounded by the current A_k, so the doubling stops once that bound is below an ulp.
    let early_stop = cholesky(&t.q, N).is_some();
    let mut iterations = 0;
    let mut prev_change = f64::INFINITY;
    while iterations < params.max_iterations {
        iterations += 1;
        let mut w = mul_v::<N, V>(&gk, &hk);
        for (i, col) in w.iter_mut().enumerate() {
            col[i] += 1.0;
        }
        let (piv, ratio) = lu_factor(&mut w);
        // As in `crate::dare::doubling`: only an exactly singular W stops it.
        if !(ratio > 0.0) {
            return None;
        }
        // [Y1 | Y2] = W^{-1} [A | G], kept by rows (`y1[i]` is row i of Y1): A's rows
        // are the columns of A', and G is exactly symmetric. Products with A' use the
        // stored transpose (axpy form, vectorized).
        let akt = transpose_v::<N, V>(&ak);
        let mut y1 = akt;
        let mut y2 = gk;
        solve_rows(&w, &piv, &mut y1, &mut y2);
        // G += A Y2 A'.
        let t1 = mul_nt_v::<N, V>(&ak, &y2);
        let inc = mul_v::<N, V>(&t1, &akt);
        for j in 0..N {
            for i in 0..N {
                gk[j][i] += inc[j][i];
            }
        }
        symmetrize(&mut gk);
        // H += A' H Y1.
        let t1 = mul_nt_v::<N, V>(&hk, &y1);
        let t2 = mul_v::<N, V>(&akt, &t1);
        for j in 0..N {
            for i in 0..N {
                hk[j][i] += t2[j][i];
            }
        }
        symmetrize(&mut hk);
        ak = mul_nt_v::<N, V>(&ak, &y1);
        let hn = norm1_v::<N, V>(&hk);
        let change = if hn > 0.0 {
            norm1_v::<N, V>(&t2) / hn
        } else {
            norm1_v::<N, V>(&t2)
        };
        if !change.is_finite() {
            break;
        }
        if change <= 16.0 * f64::EPSILON || (change < 1e-10 && change >= prev_change) {
            break;
        }
        if all_zero(&ak) {
            break;
        }
        if early_stop && change < 1e-3 && next_change_bound::<N, V>(&ak) <= f64::EPSILON {
            break;
        }
        prev_change = change;
    }
    let mut x = zeros::<N>();
    for j in 0..N {
        for i in 0..N {
            x[j][i] = c * hk[j][i];
        }
    }
    symmetrize(&mut x);
    Some((x, iterations, c, early_stop))
}

/// `crate::dare::next_change_bound` on an array, with the same operations in the same
/// order (1-norm and largest row sum each summed in index order, the Frobenius norm by
/// `dense::norm_fro_fast`), hence the same value (tested): that keeps the doubling's stop,
/// and so its iteration count, that of the general path.
#[inline(always)]
fn next_change_bound<const N: usize, const V: bool>(a: &Sq<N>) -> f64 {
    let norm1 = norm1_v::<N, V>(a);
    let mut rows = [0.0_f64; N];
    for col in a {
        for (s, v) in rows.iter_mut().zip(col) {
            *s += v.abs();
        }
    }
    let mut row_sums = 0.0_f64;
    for s in rows {
        row_sums = row_sums.max(s);
    }
    let fro = dense::norm_fro_fast(a.as_flattened());
    (N as f64).sqrt() * (fro * fro).min(norm1 * row_sums)
}

/// `[Y1 | Y2] <- W^{-1} [Y1 | Y2]` with the factors of `W`, for right-hand sides stored by
/// rows (`y1[i][c]` is entry `(i, c)`): every right-hand side sees the operations of
/// `dense::Lu::solve_in_place` in the same order, but, as in [`super::lu_solve_rows`],
/// each step updates a whole row at once (vectorized across the `2N` right-hand sides).
#[inline(always)]
fn solve_rows<const N: usize>(lu: &Sq<N>, piv: &[usize; N], y1: &mut Sq<N>, y2: &mut Sq<N>) {
    for (k, &p) in piv.iter().enumerate() {
        y1.swap(k, p);
        y2.swap(k, p);
    }
    for j in 0..N {
        let (r1, r2) = (y1[j], y2[j]);
        for i in 0..N {
            if i > j {
                let l = lu[j][i];
                for c in 0..N {
                    y1[i][c] -= l * r1[c];
                    y2[i][c] -= l * r2[c];
                }
            }
        }
    }
    for j in (0..N).rev() {
        let d = lu[j][j];
        for c in 0..N {
            y1[j][c] /= d;
            y2[j][c] /= d;
        }
        let (r1, r2) = (y1[j], y2[j]);
        for i in 0..N {
            if i < j {
                let u = lu[j][i];
                for c in 0..N {
                    y1[i][c] -= u * r1[c];
                    y2[i][c] -= u * r2[c];
                }
            }
        }
    }
}

/// The problem data as arrays.
struct Data<const N: usize> {
    m: usize,
    a: Sq<N>,
    /// `A'`.
    at: Sq<N>,
    b: Sq<N>,
    q: Sq<N>,
    r: Sq<N>,
    s: Option<Sq<N>>,
}

impl<const N: usize> Data<N> {
    #[inline(always)]
    fn new(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        s: Option<MatRef<'_, f64>>,
        m: usize,
    ) -> Self {
        let a = load::<N>(a);
        Self {
            m,
            a,
            at: transpose(&a),
            b: load::<N>(b),
            q: load::<N>(q),
            r: load::<N>(r),
            s: s.map(load::<N>),
        }
    }
}

impl<const N: usize> Data<N> {
    /// Whether every entry is finite and $Q$ and $R$ pass `check::symmetric` (the same
    /// test: the largest difference $|x_{ij} - x_{ji}|$ at most $100\, n\, \varepsilon$
    /// times the largest entry), on the arrays rather than the views (the padding is
    /// zeros, finite and symmetric).
    #[inline(always)]
    fn valid(&self) -> bool {
        let mut finite = true;
        for x in [&self.a, &self.b, &self.q, &self.r]
            .into_iter()
            .chain(self.s.as_ref())
        {
            for v in x.as_flattened() {
                finite &= v.is_finite();
            }
        }
        finite
            && symmetric_within_tolerance(&self.q, N)
            && symmetric_within_tolerance(&self.r, self.m)
    }
}

/// `check::symmetric`'s test on the leading `n x n` block of `a` (the rest zeros).
#[inline(always)]
fn symmetric_within_tolerance<const N: usize>(a: &Sq<N>, n: usize) -> bool {
    let mut scale = 0.0_f64;
    let mut worst = 0.0_f64;
    for j in 0..N {
        for i in 0..N {
            scale = scale.max(a[j][i].abs());
            worst = worst.max((a[j][i] - a[i][j]).abs());
        }
    }
    worst <= 100.0 * n as f64 * f64::EPSILON * scale
}

/// What [`evaluate`] leaves: the gain `k` (`m x n`) and the residual matrix.
struct Evaluated<const N: usize> {
    residual: f64,
    /// The rounding floor of `residual` (`crate::dare::compensated_floor`).
    floor: f64,
    k: Sq<N>,
    res: Sq<N>,
}

/// Gain and relative residual at a candidate `x`, as `crate::dare::evaluate` with the
/// compensated residual (every order here is below its compensation limit); `None` when
/// $R + B^T X B$ is not positive definite, an infinite residual for non-finite `x`.
#[inline(always)]
fn evaluate<const N: usize>(d: &Data<N>, x: &Sq<N>) -> Option<Evaluated<N>> {
    let m = d.m;
    let mut finite = true;
    for x in x.as_flattened() {
        finite &= x.is_finite();
    }
    if !finite {
        return Some(Evaluated {
            residual: f64::INFINITY,
            floor: 0.0,
            k: zeros(),
            res: zeros(),
        });
    }
    // XB, R + B'XB, its Cholesky factor.
    let xb = mul(x, &d.b);
    let mut w = d.r;
    for j in 0..m {
        for i in 0..m {
            let mut s = 0.0;
            for p in 0..N {
                s += d.b[i][p] * xb[j][p];
            }
            w[j][i] += s;
        }
    }
    symmetrize(&mut w);
    let l = cholesky(&w, m)?;
    // T = A'XB + S, K = (R + B'XB)^{-1} T'.
    let mut tm = mul(&d.at, &xb);
    if let Some(s) = &d.s {
        for j in 0..m {
            for i in 0..N {
                tm[j][i] += s[j][i];
            }
        }
    }
    for col in tm.iter_mut().skip(m) {
        *col = [0.0; N];
    }
    let mut k = transpose(&tm);
    solve_lower(&l, m, &mut k, N);
    solve_lower_transpose(&l, m, &mut k, N);
    let (mut res, axa, tk) = residual_dispatch(d, x, &k);
    symmetrize(&mut res);
    let scale = norm_fro(&d.q) + axa + norm_fro(x) + tk;
    let residual = if scale > 0.0 {
        norm_fro(&res) / scale
    } else {
        0.0
    };
    let floor = crate::dare::compensated_floor(N, m, scale, tk);
    Some(Evaluated {
        residual,
        floor,
        k,
        res,
    })
}

/// [`compensated_residual`] with the error of each product from one fused multiply-add
/// where the CPU has them, else from Dekker's splitting: the same bits either way (both
/// are exact), and on the default x86-64 target, which has no FMA, `f64::mul_add` would be
/// a libm call. Measured on `dare/paper` (callgrind): the splitting costs about 7 k of the
/// 67 k instructions of a call; with FMA the error term is one instruction.
#[inline(always)]
fn residual_dispatch<const N: usize>(d: &Data<N>, x: &Sq<N>, k: &Sq<N>) -> (Sq<N>, f64, f64) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") {
        #[allow(unsafe_code)]
        // SAFETY: the only requirement of `residual_fma` is the `fma` target feature,
        // detected at run time just above.
        return unsafe { residual_fma(d, x, k) };
    }
    compensated_residual::<N, false>(d, x, k)
}

/// [`compensated_residual`] compiled with FMA instructions.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn residual_fma<const N: usize>(d: &Data<N>, x: &Sq<N>, k: &Sq<N>) -> (Sq<N>, f64, f64) {
    compensated_residual::<N, true>(d, x, k)
}

/// Veltkamp's splitting factor $2^{27} + 1$.
const SPLIT: f64 = 134_217_729.0;

/// `a = hi + lo` with `hi` of 26 significant bits (Veltkamp), so products of halves are
/// exact. With `FMA` the halves are not needed (zeros).
#[inline(always)]
fn split<const FMA: bool>(a: f64) -> (f64, f64) {
    if FMA {
        return (0.0, 0.0);
    }
    let c = SPLIT * a;
    let hi = c - (c - a);
    (hi, a - hi)
}

/// A column with its Veltkamp halves (zeros with `FMA`).
#[derive(Clone, Copy)]
struct SplitCol<const N: usize> {
    v: [f64; N],
    hi: [f64; N],
    lo: [f64; N],
}

impl<const N: usize> SplitCol<N> {
    #[inline(always)]
    fn new<const FMA: bool>(v: &[f64; N]) -> Self {
        let mut hi = [0.0; N];
        let mut lo = [0.0; N];
        if !FMA {
            for i in 0..N {
                (hi[i], lo[i]) = split::<FMA>(v[i]);
            }
        }
        Self { v: *v, hi, lo }
    }

    #[inline(always)]
    fn neg(&self) -> Self {
        let mut out = *self;
        for i in 0..N {
            out.v[i] = -out.v[i];
            out.hi[i] = -out.hi[i];
            out.lo[i] = -out.lo[i];
        }
        out
    }
}

#[inline(always)]
fn split_cols<const N: usize, const FMA: bool>(a: &Sq<N>) -> [SplitCol<N>; N] {
    std::array::from_fn(|j| SplitCol::new::<FMA>(&a[j]))
}

/// A column of compensated sums: entry `i` is `s[i] + c[i]`, accurate as if accumulated
/// in twice the working precision (Ogita, Rump, Oishi 2005, Dot2, with Dekker's product).
#[derive(Clone, Copy)]
struct Acc<const N: usize> {
    s: [f64; N],
    c: [f64; N],
}

impl<const N: usize> Acc<N> {
    #[inline(always)]
    fn new() -> Self {
        Self {
            s: [0.0; N],
            c: [0.0; N],
        }
    }

    /// `+= v` (Knuth's TwoSum).
    #[inline(always)]
    fn add(&mut self, v: &[f64; N]) {
        for i in 0..N {
            let s = self.s[i] + v[i];
            let bb = s - self.s[i];
            self.c[i] += (self.s[i] - (s - bb)) + (v[i] - bb);
            self.s[i] = s;
        }
    }

    /// `+= x y` for a column `x` and a scalar `y = yh + yl` (halves), exactly: the
    /// rounding error `e` of `p = x y` by Dekker's product, or with `FMA` as
    /// `fma(x, y, -p)` (also exact, so both give the same bits).
    #[inline(always)]
    fn add_prod<const FMA: bool>(&mut self, x: &SplitCol<N>, y: f64, yh: f64, yl: f64) {
        for i in 0..N {
            let p = x.v[i] * y;
            let e = if FMA {
                x.v[i].mul_add(y, -p)
            } else {
                ((x.hi[i] * yh - p) + x.hi[i] * yl + x.lo[i] * yh) + x.lo[i] * yl
            };
            let s = self.s[i] + p;
            let bb = s - self.s[i];
            self.c[i] += ((self.s[i] - (s - bb)) + (p - bb)) + e;
            self.s[i] = s;
        }
    }

    /// `+= x (y + y_lo)` for a double-double scalar: the low part's product is needed only
    /// to working precision.
    #[inline(always)]
    fn add_prod_dd<const FMA: bool>(&mut self, x: &SplitCol<N>, y: f64, y_lo: f64) {
        let (yh, yl) = split::<FMA>(y);
        self.add_prod::<FMA>(x, y, yh, yl);
        for i in 0..N {
            self.c[i] += x.v[i] * y_lo;
        }
    }

    /// The sum as an unevaluated pair of columns `(hi, lo)`.
    #[inline(always)]
    fn finish(&self) -> ([f64; N], [f64; N]) {
        let mut hi = [0.0; N];
        let mut lo = [0.0; N];
        for i in 0..N {
            hi[i] = self.s[i] + self.c[i];
            lo[i] = self.c[i] - (hi[i] - self.s[i]);
        }
        (hi, lo)
    }
}

/// Columns `j < cols` of `lhs` (`n x rows`) times `rhs` (`rows x cols`), double-double.
/// A function rather than a closure so that it is compiled with the caller's target
/// features (a closure in `residual_fma` was not, and called the library `fma`).
#[inline(always)]
fn dd_mul<const N: usize, const FMA: bool>(
    lhs: &[SplitCol<N>; N],
    rhs: &Sq<N>,
    cols: usize,
    rows: usize,
) -> (Sq<N>, Sq<N>) {
    let mut hi = zeros::<N>();
    let mut lo = zeros::<N>();
    for j in 0..cols {
        let mut acc = Acc::<N>::new();
        for l in 0..rows {
            let (h, t) = split::<FMA>(rhs[j][l]);
            acc.add_prod::<FMA>(&lhs[l], rhs[j][l], h, t);
        }
        (hi[j], lo[j]) = acc.finish();
    }
    (hi, lo)
}

/// The residual at `x` in the gain-stationary form of `crate::dare::compensated_residual`,
/// $Q + A^T X A - X - T K - K^T T^T + K^T W K$ with $T = A^T X B + S$ and
/// $W = R + B^T X B$, each entry accurate to about $\varepsilon^2$ of its terms before the
/// final rounding; also returns $\|A^T X A\|_F$ and $\|T K\|_F$ for the scale.
#[inline(always)]
fn compensated_residual<const N: usize, const FMA: bool>(
    d: &Data<N>,
    x: &Sq<N>,
    k: &Sq<N>,
) -> (Sq<N>, f64, f64) {
    let m = d.m;
    let xs = split_cols::<N, FMA>(x);
    let ats = split_cols::<N, FMA>(&d.at);
    // XA (n x n) and XB (n x m).
    let (xa_hi, xa_lo) = dd_mul::<N, FMA>(&xs, &d.a, N, N);
    let (xb_hi, xb_lo) = dd_mul::<N, FMA>(&xs, &d.b, m, N);
    // T = A' X B + S (n x m).
    let mut t_hi = zeros::<N>();
    let mut t_lo = zeros::<N>();
    for qq in 0..m {
        let mut acc = Acc::<N>::new();
        for l in 0..N {
            acc.add_prod_dd::<FMA>(&ats[l], xb_hi[qq][l], xb_lo[qq][l]);
        }
        if let Some(s) = &d.s {
            acc.add(&s[qq]);
        }
        (t_hi[qq], t_lo[qq]) = acc.finish();
    }
    // W = R + B' X B (m x m): B' as columns (rows of B), leading m entries.
    let bts = split_cols::<N, FMA>(&transpose(&d.b));
    let mut w_hi = zeros::<N>();
    let mut w_lo = zeros::<N>();
    for qq in 0..m {
        let mut acc = Acc::<N>::new();
        acc.add(&d.r[qq]);
        for l in 0..N {
            acc.add_prod_dd::<FMA>(&bts[l], xb_hi[qq][l], xb_lo[qq][l]);
        }
        (w_hi[qq], w_lo[qq]) = acc.finish();
    }
    // W K (m x n).
    let ws: [SplitCol<N>; N] = std::array::from_fn(|qq| SplitCol::new::<FMA>(&w_hi[qq]));
    let mut wk_hi = zeros::<N>();
    let mut wk_lo = zeros::<N>();
    for j in 0..N {
        let mut acc = Acc::<N>::new();
        for qq in 0..m {
            let (h, t) = split::<FMA>(k[j][qq]);
            acc.add_prod::<FMA>(&ws[qq], k[j][qq], h, t);
            for i in 0..N {
                acc.c[i] += w_lo[qq][i] * k[j][qq];
            }
        }
        (wk_hi[j], wk_lo[j]) = acc.finish();
    }
    // -T and -K' as split columns (K' is n x m: column q is row q of K).
    let kt = transpose(k);
    let nts: [SplitCol<N>; N] = std::array::from_fn(|qq| SplitCol::new::<FMA>(&t_hi[qq]).neg());
    let kts: [SplitCol<N>; N] = std::array::from_fn(|qq| SplitCol::new::<FMA>(&kt[qq]));
    let nkts: [SplitCol<N>; N] = std::array::from_fn(|qq| kts[qq].neg());
    let mut out = zeros::<N>();
    let mut axa = zeros::<N>();
    let mut tk = zeros::<N>();
    for j in 0..N {
        let mut acc = Acc::<N>::new();
        for l in 0..N {
            acc.add_prod_dd::<FMA>(&ats[l], xa_hi[j][l], xa_lo[j][l]);
        }
        for i in 0..N {
            axa[j][i] = acc.s[i] + acc.c[i];
        }
        acc.add(&d.q[j]);
        let neg_x: [f64; N] = std::array::from_fn(|i| -x[j][i]);
        acc.add(&neg_x);
        for qq in 0..m {
            let kqj = k[j][qq];
            let (h, t) = split::<FMA>(kqj);
            // - T(:, q) K(q, j)
            acc.add_prod::<FMA>(&nts[qq], kqj, h, t);
            for i in 0..N {
                acc.c[i] -= t_lo[qq][i] * kqj;
                tk[j][i] += t_hi[qq][i] * kqj;
            }
            // - K(q, :)' T(j, q)
            acc.add_prod_dd::<FMA>(&nkts[qq], t_hi[qq][j], t_lo[qq][j]);
            // + K(q, :)' (W K)(q, j)
            acc.add_prod_dd::<FMA>(&kts[qq], wk_hi[j][qq], wk_lo[j][qq]);
        }
        for i in 0..N {
            out[j][i] = acc.s[i] + acc.c[i];
        }
    }
    (out, norm_fro(&axa), norm_fro(&tk))
}

/// Smith doubling for $\Delta = A_c^T \Delta A_c + R$ (`x` holds $R$ on entry), as
/// `crate::stein::smith_in_place` with `Op::T` and the relative tolerance `rel_tol`;
/// returns the steps taken.
#[inline(always)]
fn smith_transposed<const N: usize, const V: bool>(
    x: &mut Sq<N>,
    ac: &Sq<N>,
    rel_tol: f64,
) -> usize {
    // X = T X T' + R with T = Ac'.
    let mut t = transpose_v::<N, V>(ac);
    let mut steps = 0;
    for _ in 0..64 {
        steps += 1;
        let tx = mul_v::<N, V>(&t, x);
        let inc = mul_nt_v::<N, V>(&tx, &t);
        let inc_norm = norm1_v::<N, V>(&inc);
        for j in 0..N {
            for i in 0..N {
                x[j][i] += inc[j][i];
            }
        }
        if inc_norm <= rel_tol * norm1_v::<N, V>(x) {
            break;
        }
        t = mul_v::<N, V>(&t, &t);
        if all_zero(&t) {
            break;
        }
    }
    steps
}

/// Relative tolerance of the Smith solves of the Newton steps (as in `crate::dare`: the
/// correction is tiny next to $X$, six correct digits of it are plenty).
const SMITH_TOL: f64 = 1e-6;

/// Whether the Newton step just taken, of 1-norm `step` from a residual matrix of 1-norm
/// `res`, left a correction that can no longer change $X$ (1-norm `x`) beyond its own
/// rounding, so that the next step (a Smith solve and a compensated residual, about a
/// tenth of the solve) is skipped.
///
/// After the step $X_1 = X_0 + \Delta$ the error of $X_1$ is the Smith solve's truncation,
/// at most `SMITH_TOL` $\|\Delta\|$, plus Newton's quadratic term
/// $\mathcal S^{-1}(\Delta\, B W^{-1} B^T \Delta)$ (Hewer 1971; $\mathcal S$ the Stein
/// operator $Y \mapsto Y - A_c^T Y A_c$). With $\hat Q \succ 0$, $X \succeq 0$, so
/// $B W^{-1} B^T \preceq B R^{-1} B^T = G$ and $\|B W^{-1} B^T\|_2 \le \|G\|_1$
/// (`g_bound`); $\|\mathcal S^{-1}\|$ is estimated by the step just solved,
/// $\|\Delta\|_1 / \|\mathcal R(X_0)\|_1$. When the sum is below a quarter ulp of $X$
/// the next correction is the rounding of $X_1$ itself: adding it moves entries by an ulp
/// at most, which is what the general path's next step does (on the DAREX and random
/// tests it never lowered the residual).
#[inline(always)]
fn newton_converged(step: f64, res: f64, g_bound: f64, x: f64) -> bool {
    if !(res > 0.0) {
        return false;
    }
    let quadratic = (step / res) * g_bound * step * step;
    SMITH_TOL * step + quadratic <= 0.25 * f64::EPSILON * x
}

/// `A - B K`.
#[inline(always)]
fn closed_loop<const N: usize>(d: &Data<N>, k: &Sq<N>) -> Sq<N> {
    let bk = mul_k(&d.b, k, d.m);
    let mut ac = d.a;
    for j in 0..N {
        for i in 0..N {
            ac[j][i] -= bk[j][i];
        }
    }
    ac
}

#[inline(always)]
fn solve<const N: usize, const V: bool>(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    m: usize,
    params: &DareParams,
    out: &mut DareSolution,
) -> Option<()> {
    let d = Data::new(a, b, q, r, s, m);
    if !d.valid() {
        return None;
    }
    let t = transform(&d.a, &d.b, &d.q, &d.r, d.s.as_ref(), m)?;
    let (mut x, iterations, scaling, q_definite) = doubling::<N, V>(&t, params)?;
    // ||G||_1 bounds the curvature of the Riccati map when Q_hat is positive definite
    // (see `newton_converged`); infinite otherwise, which disables that stop.
    let g_bound = if q_definite {
        norm1(&t.g)
    } else {
        f64::INFINITY
    };
    let mut best = evaluate(&d, &x)?;
    let mut residual = best.residual;
    let mut residual_evaluations = 1;
    let mut smith_steps = 0;
    let mut refinement_steps = 0;
    if residual > params.refine_above.max(best.floor) && params.max_refinement_steps > 0 {
        for _ in 0..params.max_refinement_steps {
            let ac = closed_loop(&d, &best.k);
            let mut delta = best.res;
            let res_norm = norm1(&delta);
            smith_steps += smith_transposed::<N, V>(&mut delta, &ac, SMITH_TOL);
            let step_norm = norm1(&delta);
            if step_norm <= 0.25 * f64::EPSILON * norm1(&x) {
                break;
            }
            let mut candidate = zeros::<N>();
            for j in 0..N {
                for i in 0..N {
                    candidate[j][i] = x[j][i] + delta[j][i];
                }
            }
            symmetrize(&mut candidate);
            residual_evaluations += 1;
            let Some(next) = evaluate(&d, &candidate) else {
                break;
            };
            if !(next.residual < residual) {
                break;
            }
            x = candidate;
            residual = next.residual;
            best = next;
            refinement_steps += 1;
            #[cfg(test)]
            let stop_allowed = !tests::NO_NEWTON_STOP.with(std::cell::Cell::get);
            #[cfg(not(test))]
            let stop_allowed = true;
            if residual <= params.refine_above.max(best.floor)
                || (stop_allowed && newton_converged(step_norm, res_norm, g_bound, norm1(&x)))
            {
                break;
            }
        }
    }
    let ac = closed_loop(&d, &best.k);
    let eigs = &mut out.closed_loop_eigenvalues;
    super::eig::eigenvalues(&ac, eigs).ok()?;
    let radius = eigs.first().map_or(0.0, |e| e.norm());
    if !(radius < 1.0 - params.stability_margin) || !(residual <= params.residual_tolerance) {
        return None;
    }
    let method = if refinement_steps > 0 {
        DareMethod::DoublingWithNewtonRefinement
    } else {
        DareMethod::Doubling
    };
    dense::fit_mat(&mut out.x, N, N);
    for (j, col) in x.iter().enumerate() {
        out.x.col_as_slice_mut(j).copy_from_slice(col);
    }
    dense::fit_mat(&mut out.k, m, N);
    for (j, col) in best.k.iter().enumerate() {
        out.k.col_as_slice_mut(j).copy_from_slice(&col[..m]);
    }
    out.residual = residual;
    out.info = DareInfo {
        method,
        iterations,
        low_rank_steps: 0,
        refinement_steps,
        smith_steps,
        residual_evaluations,
        scaling,
    };
    Some(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::LinalgError;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use serde_json::Value;
    use std::cell::Cell;

    thread_local! {
        /// Set by the tests to send [`crate::dare`] down the general path.
        pub(crate) static GENERAL_ONLY: Cell<bool> = const { Cell::new(false) };
        /// Set by the tests to run the Newton loop without the `newton_converged` stop.
        pub(crate) static NO_NEWTON_STOP: Cell<bool> = const { Cell::new(false) };
    }

    type Data4 = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>, Option<Mat<f64>>);

    fn run(d: &Data4, general: bool) -> Result<DareSolution, LinalgError> {
        GENERAL_ONLY.with(|g| g.set(general));
        let out = crate::dare(
            d.0.as_ref(),
            d.1.as_ref(),
            d.2.as_ref(),
            d.3.as_ref(),
            d.4.as_ref().map(|s| s.as_ref()),
            &DareParams::default(),
        );
        GENERAL_ONLY.with(|g| g.set(false));
        out
    }

    fn served(d: &Data4) -> bool {
        dare(
            d.0.as_ref(),
            d.1.as_ref(),
            d.2.as_ref(),
            d.3.as_ref(),
            d.4.as_ref().map(|s| s.as_ref()),
            &DareParams::default(),
        )
        .is_some()
    }

    fn max_abs(m: &Mat<f64>) -> f64 {
        let mut v = 0.0_f64;
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                v = v.max(m[(i, j)].abs());
            }
        }
        v
    }

    /// Largest entry difference relative to the largest entry of `want`.
    fn rel_diff(got: &Mat<f64>, want: &Mat<f64>) -> f64 {
        assert_eq!((got.nrows(), got.ncols()), (want.nrows(), want.ncols()));
        let mut d = 0.0_f64;
        for j in 0..got.ncols() {
            for i in 0..got.nrows() {
                d = d.max((got[(i, j)] - want[(i, j)]).abs());
            }
        }
        let s = max_abs(want);
        if s > 0.0 { d / s } else { d }
    }

    /// The small and the general path agree: X and K to `ulps` units of roundoff of their
    /// largest entry, the eigenvalues to `eig_tol` relative to the spectral radius (they
    /// are computed by the same routine from closed loops that differ by `B dK`, so the
    /// difference is that times their condition number), the same info, and both
    /// residuals at the rounding level. With `within_bound`, X and K may also differ by up
    /// to twice the forward error bound of `dare_condition` (both lie within it of the true
    /// solution): on ill-conditioned random problems (condition 4e6 in one case) the two
    /// paths' different roundings in the doubling make the Newton acceptance test go
    /// differently, and agreement to ulps is not a property either path has.
    fn compare(name: &str, d: &Data4, ulps: f64, eig_tol: f64, within_bound: bool) {
        let small = run(d, false).unwrap_or_else(|e| panic!("{name}: small path: {e}"));
        let general = run(d, true).unwrap_or_else(|e| panic!("{name}: general path: {e}"));
        let mut tol = ulps * f64::EPSILON;
        if within_bound {
            let cond = crate::dare_condition(
                d.0.as_ref(),
                d.1.as_ref(),
                d.2.as_ref(),
                d.3.as_ref(),
                d.4.as_ref().map(|s| s.as_ref()),
                &general,
            )
            .unwrap_or_else(|e| panic!("{name}: dare_condition: {e}"));
            tol = tol.max(2.0 * cond.forward_error_bound);
        }
        let dx = rel_diff(&small.x, &general.x);
        let dk = rel_diff(&small.k, &general.k);
        assert!(dx <= tol, "{name}: X differs by {dx:e}");
        assert!(dk <= tol, "{name}: K differs by {dk:e}");
        let radius = general.closed_loop_eigenvalues[0]
            .norm()
            .max(f64::MIN_POSITIVE);
        for (p, q) in small
            .closed_loop_eigenvalues
            .iter()
            .zip(&general.closed_loop_eigenvalues)
        {
            assert!(
                (p - q).norm() <= eig_tol * radius.max(1e-3),
                "{name}: eigenvalue {p} vs {q}"
            );
        }
        assert_eq!(small.info.iterations, general.info.iterations, "{name}");
        assert_eq!(small.info.scaling, general.info.scaling, "{name}");
        assert_eq!(
            small.closed_loop_eigenvalues.len(),
            general.closed_loop_eigenvalues.len()
        );
        assert!(
            small.residual <= 1e-14 && general.residual <= 1e-14,
            "{name}"
        );
        for i in 0..small.x.nrows() {
            for j in 0..i {
                assert_eq!(small.x[(i, j)], small.x[(j, i)], "{name}: X not symmetric");
            }
        }
    }

    fn mat(v: &Value) -> Mat<f64> {
        match v {
            Value::Number(x) => Mat::from_fn(1, 1, |_, _| x.as_f64().unwrap()),
            Value::Array(rows) if rows.iter().all(|r| r.is_number()) => {
                Mat::from_fn(rows.len(), 1, |i, _| rows[i].as_f64().unwrap())
            }
            Value::Array(rows) => {
                let cols = rows[0].as_array().map_or(0, |r| r.len());
                Mat::from_fn(rows.len(), cols, |i, j| rows[i][j].as_f64().unwrap())
            }
            other => panic!("not a matrix: {other}"),
        }
    }

    #[test]
    fn matches_the_general_path_on_the_darex_and_paper_fixtures() {
        // Tolerance: 8 ulps of the largest entry (the Newton step on a compensated
        // residual brings both to within about an ulp of the rounded solution).
        let text = include_str!("../../tests/fixtures/dare_cases.json");
        let v: Value = serde_json::from_str(text).unwrap();
        let mut names = Vec::new();
        for c in v["cases"].as_array().unwrap() {
            let name = c["name"].as_str().unwrap();
            let d: Data4 = (
                mat(&c["a"]),
                mat(&c["b"]),
                mat(&c["q"]),
                mat(&c["r"]),
                (!c["s"].is_null()).then(|| mat(&c["s"])),
            );
            if !served(&d) {
                // Falls back: whatever dare() returns is the general path's answer.
                let (p, q) = (run(&d, false), run(&d, true));
                match (p, q) {
                    (Ok(p), Ok(q)) => assert_eq!(p.x, q.x, "{name}"),
                    (Err(p), Err(q)) => assert_eq!(format!("{p:?}"), format!("{q:?}"), "{name}"),
                    (p, q) => panic!("{name}: {p:?} vs {q:?}"),
                }
                continue;
            }
            compare(name, &d, 8.0, 8.0 * f64::EPSILON, false);
            names.push(name);
        }
        for want in [
            "paper_lqr",
            "paper_kalman",
            "darex_1.3",
            "darex_1.5",
            "darex_1.6",
        ] {
            assert!(names.contains(&want), "{want} not served: {names:?}");
        }
        assert!(names.contains(&"cross_term_3x3"), "{names:?}");
        assert!(names.len() >= 20, "{names:?}");
    }

    /// The small path with and without the `newton_converged` stop.
    fn with_and_without_stop(d: &Data4) -> (DareSolution, DareSolution) {
        let go = || {
            dare(
                d.0.as_ref(),
                d.1.as_ref(),
                d.2.as_ref(),
                d.3.as_ref(),
                d.4.as_ref().map(|s| s.as_ref()),
                &DareParams::default(),
            )
        };
        let with = go();
        NO_NEWTON_STOP.with(|g| g.set(true));
        let without = go();
        NO_NEWTON_STOP.with(|g| g.set(false));
        (with.unwrap(), without.unwrap())
    }

    #[test]
    fn newton_stop_only_skips_work_that_would_be_discarded() {
        // Where the stop fires, the loop without it takes one more Newton step whose
        // candidate it rejects (or which moves X by its own rounding): the same X, K and
        // residual, bit for bit, on the fixtures and on random systems of every order
        // (tolerance: none). The stop must fire on the paper's LQR problem.
        let text = include_str!("../../tests/fixtures/dare_cases.json");
        let v: Value = serde_json::from_str(text).unwrap();
        let mut cases: Vec<(String, Data4)> = Vec::new();
        for c in v["cases"].as_array().unwrap() {
            let d: Data4 = (
                mat(&c["a"]),
                mat(&c["b"]),
                mat(&c["q"]),
                mat(&c["r"]),
                (!c["s"].is_null()).then(|| mat(&c["s"])),
            );
            cases.push((c["name"].as_str().unwrap().to_string(), d));
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut draw = move || -> f64 { StandardNormal.sample(&mut rng) };
        for n in 1..=super::super::MAX_ORDER {
            let m = n.div_ceil(2);
            let a = Mat::from_fn(n, n, |_, _| 1.1 / (n as f64).sqrt() * draw());
            let b = Mat::from_fn(n, m, |_, _| draw());
            let cq = Mat::from_fn(n, n, |_, _| draw());
            let q = &cq * cq.transpose() + Mat::<f64>::identity(n, n);
            let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
            cases.push((
                format!("random n = {n}"),
                (a, b, q, Mat::identity(m, m), None),
            ));
        }
        let mut fired = Vec::new();
        for (name, d) in &cases {
            if !served(d) {
                continue;
            }
            let (with, without) = with_and_without_stop(d);
            assert_eq!(with.x, without.x, "{name}");
            assert_eq!(with.k, without.k, "{name}");
            assert_eq!(
                with.residual.to_bits(),
                without.residual.to_bits(),
                "{name}"
            );
            assert_eq!(with.info.iterations, without.info.iterations, "{name}");
            assert_eq!(
                with.info.refinement_steps, without.info.refinement_steps,
                "{name}"
            );
            // Where the stop fired, the loop without it ran one more Stein solve (and,
            // unless that correction was negligible, evaluated one more candidate).
            let (w, wo) = (&with.info, &without.info);
            assert!(w.smith_steps <= wo.smith_steps, "{name}: {w:?} vs {wo:?}");
            if w.smith_steps < wo.smith_steps {
                assert!(
                    wo.residual_evaluations - w.residual_evaluations <= 1,
                    "{name}: {w:?} vs {wo:?}"
                );
                fired.push(name.clone());
            } else {
                assert_eq!(w.residual_evaluations, wo.residual_evaluations, "{name}");
            }
        }
        assert!(fired.iter().any(|n| n == "paper_lqr"), "{fired:?}");
    }

    #[test]
    fn newton_converged_weighs_the_smith_tail_and_the_quadratic_term() {
        let eps = f64::EPSILON;
        // A step of 1e-15 |X| with a unit Stein estimate and ||G|| = 1: both terms tiny.
        assert!(newton_converged(1e-15, 1e-15, 1.0, 1.0));
        // A step of 1e-9 |X|: the Smith tail alone (1e-15) exceeds a quarter ulp.
        assert!(!newton_converged(1e-9, 1e-9, 1.0, 1.0));
        // A step of 1e-12 |X| with a Stein estimate of 1e6 and ||G|| = 1e2: the quadratic
        // term 1e6 * 1e2 * 1e-24 = 1e-16 exceeds a quarter ulp (5.6e-17).
        assert!(!newton_converged(1e-12, 1e-18, 1e2, 1.0));
        assert!(0.25 * eps < 1e-16);
        // No bound on G (Q_hat not definite) or a zero residual: never.
        assert!(!newton_converged(1e-17, 1e-17, f64::INFINITY, 1.0));
        assert!(!newton_converged(0.0, 0.0, 1.0, 1.0));
    }

    #[test]
    fn matches_the_general_path_on_random_small_systems() {
        // Every order and input count the path serves, with and without a cross term and
        // with a nondiagonal R. Tolerance: 64 ulps of the largest entry (random closed
        // loops are less well conditioned than the fixtures); eigenvalues to 1e-12 of the
        // spectral radius (nonnormal random closed loops amplify the gain's ulps).
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(20261213);
        let mut draw = move || -> f64 { StandardNormal.sample(&mut rng) };
        let mut count = 0;
        for n in 1..=super::super::MAX_ORDER {
            for m in 1..=n {
                for with_s in [false, true] {
                    let scale = 1.1 / (n as f64).sqrt();
                    let a = Mat::from_fn(n, n, |_, _| scale * draw());
                    let b = Mat::from_fn(n, m, |_, _| draw());
                    let cq = Mat::from_fn(n, n, |_, _| draw());
                    let q = &cq * cq.transpose() + Mat::<f64>::identity(n, n);
                    let cr = Mat::from_fn(m, m, |_, _| 0.3 * draw());
                    let r = &cr * cr.transpose() + Mat::<f64>::identity(m, m);
                    let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
                    let r = Mat::from_fn(m, m, |i, j| 0.5 * (r[(i, j)] + r[(j, i)]));
                    let s = with_s.then(|| Mat::from_fn(n, m, |_, _| 0.1 * draw()));
                    let d: Data4 = (a, b, q, r, s);
                    assert!(served(&d), "n = {n}, m = {m}, s: {with_s}");
                    let name = format!("n = {n}, m = {m}, s: {with_s}");
                    compare(&name, &d, 64.0, 1e-12, true);
                    count += 1;
                }
            }
        }
        assert_eq!(count, 72);
    }

    fn fma_and_dekker_agree<const N: usize>(seed: u64, m: usize) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut draw = move || -> f64 { StandardNormal.sample(&mut rng) };
        let mut random =
            |rows: usize, cols: usize, scale: f64| Mat::from_fn(rows, cols, |_, _| scale * draw());
        let (a, b, q, r, s) = (
            random(N, N, 1.0),
            random(N, m, 3.0),
            random(N, N, 1e3),
            random(m, m, 1.0),
            random(N, m, 0.1),
        );
        let d = Data::<N>::new(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            Some(s.as_ref()),
            m,
        );
        let x = load::<N>(random(N, N, 1e2).as_ref());
        let k = load::<N>(random(m, N, 0.7).as_ref());
        let dekker = compensated_residual::<N, false>(&d, &x, &k);
        let dispatched = residual_dispatch(&d, &x, &k);
        assert_eq!(dekker.0, dispatched.0, "N = {N}, m = {m}");
        assert_eq!(dekker.1.to_bits(), dispatched.1.to_bits());
        assert_eq!(dekker.2.to_bits(), dispatched.2.to_bits());
    }

    fn bound_agrees<const N: usize>(seed: u64) {
        let mut stream = crate::eig::tests::Stream(seed);
        for trial in 0..30 {
            let scale = [1e-170, 1e-3, 1.0, 1e3, 1e150][trial % 5];
            let mut a = zeros::<N>();
            for x in a.as_flattened_mut() {
                *x = scale * stream.next();
            }
            if trial % 7 == 0 {
                a[0] = [0.0; N];
            }
            let want = crate::dare::next_change_bound(a.as_flattened(), N);
            assert_eq!(
                next_change_bound::<N, false>(&a).to_bits(),
                want.to_bits(),
                "N = {N}, trial {trial}"
            );
        }
    }

    #[test]
    fn next_change_bound_is_the_general_paths_bit_for_bit() {
        // Tolerance: none (the same operations), so the doubling stops after the same
        // step on both paths.
        bound_agrees::<1>(1);
        bound_agrees::<2>(2);
        bound_agrees::<3>(3);
        bound_agrees::<4>(4);
        bound_agrees::<5>(5);
        bound_agrees::<6>(6);
        bound_agrees::<7>(7);
        bound_agrees::<8>(8);
    }

    #[test]
    fn input_checks_on_the_arrays_decide_as_check_finite_and_symmetric() {
        // q and r perturbed off symmetry by multiples of check::symmetric's tolerance
        // (100 n eps max|x|) on either side of it, and non-finite entries anywhere.
        let (n, m) = (4, 2);
        let mut stream = crate::eig::tests::Stream(5);
        let mut next = move || stream.next();
        let base_q = Mat::from_fn(n, n, |i, j| 1.0 + (i + j) as f64);
        let base_r = Mat::from_fn(m, m, |i, j| 3.0 + (i * j) as f64);
        let a = Mat::from_fn(n, n, |_, _| next());
        let b = Mat::from_fn(n, m, |_, _| next());
        let s = Mat::from_fn(n, m, |_, _| next());
        let tol = |x: &Mat<f64>| 100.0 * x.nrows() as f64 * f64::EPSILON * max_abs(x);
        let mut checked = 0;
        for factor in [0.0, 0.5, 0.99, 1.01, 2.0, 1e6] {
            for which in 0..2 {
                let (mut q, mut r) = (base_q.clone(), base_r.clone());
                if which == 0 {
                    q[(2, 1)] += factor * tol(&base_q);
                } else {
                    r[(1, 0)] -= factor * tol(&base_r);
                }
                for bad in [None, Some(0), Some(1), Some(2), Some(3), Some(4)] {
                    let mut mats = [a.clone(), b.clone(), q.clone(), r.clone(), s.clone()];
                    if let Some(k) = bad {
                        mats[k][(0, 0)] = [f64::NAN, f64::INFINITY][k % 2];
                    }
                    let [a, b, q, r, s] = &mats;
                    let d = Data::<4>::new(
                        a.as_ref(),
                        b.as_ref(),
                        q.as_ref(),
                        r.as_ref(),
                        Some(s.as_ref()),
                        m,
                    );
                    let want = mats
                        .iter()
                        .all(|x| crate::check::finite("x", x.as_ref()).is_ok())
                        && crate::check::symmetric("q", q.as_ref()).is_ok()
                        && crate::check::symmetric("r", r.as_ref()).is_ok();
                    assert_eq!(
                        d.valid(),
                        want,
                        "factor {factor}, which {which}, bad {bad:?}"
                    );
                    checked += usize::from(want);
                }
            }
        }
        // Both outcomes occur.
        assert!(checked > 0 && checked < 72, "{checked}");
    }

    #[test]
    fn fma_and_dekker_residuals_give_the_same_bits() {
        // Both error terms are exact, so the compensated sums agree bit for bit (tolerance:
        // none). On a CPU without FMA both sides run Dekker's product.
        for seed in 0..20 {
            fma_and_dekker_agree::<1>(seed, 1);
            fma_and_dekker_agree::<4>(seed, 1);
            fma_and_dekker_agree::<4>(seed, 3);
            fma_and_dekker_agree::<8>(seed, 5);
        }
    }

    #[test]
    fn falls_back_to_the_general_path_for_what_it_does_not_handle() {
        let one = Mat::from_fn(1, 1, |_, _| 1.0);
        let cases: Vec<(&str, Data4)> = vec![
            (
                "unobserved marginal mode",
                (
                    faer::mat![[1.0, 0.0], [0.0, 0.5]],
                    faer::mat![[1.0], [1.0]],
                    faer::mat![[0.0, 0.0], [0.0, 1.0]],
                    one.clone(),
                    None,
                ),
            ),
            (
                "unreachable unstable mode",
                (
                    faer::mat![[1.2, 0.0], [0.0, 0.5]],
                    faer::mat![[0.0], [1.0]],
                    Mat::identity(2, 2),
                    one.clone(),
                    None,
                ),
            ),
            (
                "singular r (shifted in the general path)",
                (
                    faer::mat![[1.0, 1.0], [0.0, 1.0]],
                    faer::mat![[0.0], [1.0]],
                    Mat::identity(2, 2),
                    faer::mat![[0.0]],
                    None,
                ),
            ),
            (
                "indefinite r",
                (
                    Mat::identity(2, 2),
                    faer::mat![[0.0], [1.0]],
                    Mat::identity(2, 2),
                    faer::mat![[-1.0]],
                    None,
                ),
            ),
            (
                "nonsymmetric q",
                (
                    Mat::identity(2, 2),
                    faer::mat![[0.0], [1.0]],
                    faer::mat![[1.0, 0.5], [0.0, 1.0]],
                    one.clone(),
                    None,
                ),
            ),
            (
                "more inputs than states",
                (
                    faer::mat![[0.5]],
                    faer::mat![[1.0, 2.0]],
                    one.clone(),
                    Mat::identity(2, 2),
                    None,
                ),
            ),
            (
                "non-finite b",
                (
                    Mat::identity(2, 2),
                    faer::mat![[f64::NAN], [1.0]],
                    Mat::identity(2, 2),
                    one.clone(),
                    None,
                ),
            ),
        ];
        for (name, d) in &cases {
            assert!(!served(d), "{name}");
            let (p, q) = (run(d, false), run(d, true));
            match (p, q) {
                (Ok(p), Ok(q)) => {
                    assert_eq!(p.x, q.x, "{name}");
                    assert!(p.residual <= 1e-14, "{name}");
                }
                // Debug strings: a NaN in an error compares unequal to itself.
                (Err(p), Err(q)) => assert_eq!(format!("{p:?}"), format!("{q:?}"), "{name}"),
                (p, q) => panic!("{name}: {p:?} vs {q:?}"),
            }
        }
        // The singular-R problem is solved (by the general path's shift).
        assert!(run(&cases[2].1, false).is_ok());
        // Typed errors survive the dispatch.
        assert!(matches!(
            run(&cases[0].1, false),
            Err(LinalgError::NoStabilizingSolution { .. })
        ));
        assert!(matches!(
            run(&cases[3].1, false),
            Err(LinalgError::NotPositiveDefinite { name: "r", .. })
        ));
    }
}

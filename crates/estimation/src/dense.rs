//! Column-major slice kernels for the per-step recursions: plain loops, no allocation.
//!
//! Matrix `a` with `r` rows stores entry `(i, j)` at `a[i + j * r]`. The orders here are
//! those of a plant model (a handful of states), where loops beat any dispatch; products
//! of 64 x 64 entries and more go to faer.

use faer::{Accum, MatMut, MatRef, Par};

/// Read access to a dense matrix: a column-major slice or a faer view.
pub(crate) trait View {
    /// Entry `(i, j)`.
    fn at(&self, i: usize, j: usize) -> f64;
}

/// A column-major slice with `rows` rows.
#[derive(Clone, Copy)]
pub(crate) struct Cm<'a> {
    pub data: &'a [f64],
    pub rows: usize,
}

impl View for Cm<'_> {
    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.data[i + j * self.rows]
    }
}

impl View for MatRef<'_, f64> {
    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> f64 {
        self[(i, j)]
    }
}

/// Copies a faer view into a column-major vector.
pub(crate) fn to_vec(a: MatRef<'_, f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(a.nrows() * a.ncols());
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            v.push(a[(i, j)]);
        }
    }
    v
}

/// `y = a x` for `a` `rows x cols`, or `y += a x` when `accumulate`.
#[inline]
pub(crate) fn gemv(
    y: &mut [f64],
    a: &impl View,
    rows: usize,
    cols: usize,
    x: &[f64],
    accumulate: bool,
) {
    if !accumulate {
        y[..rows].fill(0.0);
    }
    for j in 0..cols {
        let xj = x[j];
        for i in 0..rows {
            y[i] += a.at(i, j) * xj;
        }
    }
}

/// Where [`gemv_slice`] starts from.
#[derive(Clone, Copy)]
pub(crate) enum Start<'a> {
    /// `y += alpha a x`.
    Keep,
    /// `y = alpha a x`.
    Zero,
    /// `y = base + alpha a x` (`base` has the length of `y`).
    From(&'a [f64]),
}

/// `y = start + alpha a x` for a contiguous column-major `a` with `y.len()` rows: the
/// per-step kernel of the steady-state observers. Up to 8 rows a copy specialized for
/// the row count runs, accumulating in registers (callgrind: 649 instructions for one
/// `lqg_step/paper` with the general loop and separate copies); the operations and
/// their order are the same on both paths, so are the bits.
#[inline(always)]
pub(crate) fn gemv_slice(y: &mut [f64], start: Start<'_>, a: &[f64], x: &[f64], alpha: f64) {
    #[inline(always)]
    fn fixed<const R: usize>(y: &mut [f64], start: Start<'_>, a: &[f64], x: &[f64], alpha: f64) {
        // Callers pass y (and base) of length R (the match below), so these succeed.
        let Ok(y) = <&mut [f64; R]>::try_from(y) else {
            return;
        };
        let mut acc = match start {
            Start::Keep => *y,
            Start::Zero => [0.0; R],
            Start::From(base) => match <&[f64; R]>::try_from(base) {
                Ok(b) => *b,
                Err(_) => return,
            },
        };
        let (cols, _) = a.as_chunks::<R>();
        for (col, &xj) in cols.iter().zip(x) {
            let s = alpha * xj;
            for i in 0..R {
                acc[i] += col[i] * s;
            }
        }
        *y = acc;
    }
    #[inline(always)]
    fn general(y: &mut [f64], start: Start<'_>, a: &[f64], x: &[f64], alpha: f64) {
        match start {
            Start::Keep => {}
            Start::Zero => y.fill(0.0),
            Start::From(base) => y.copy_from_slice(base),
        }
        let rows = y.len();
        if rows * x.len() >= FAER_GEMV_FROM {
            faer_gemv(y, a, x, alpha);
            return;
        }
        for (col, &xj) in a.chunks_exact(rows).zip(x) {
            let s = alpha * xj;
            for (yi, aij) in y.iter_mut().zip(col) {
                *yi += aij * s;
            }
        }
    }
    match y.len() {
        1 => fixed::<1>(y, start, a, x, alpha),
        2 => fixed::<2>(y, start, a, x, alpha),
        3 => fixed::<3>(y, start, a, x, alpha),
        4 => fixed::<4>(y, start, a, x, alpha),
        5 => fixed::<5>(y, start, a, x, alpha),
        6 => fixed::<6>(y, start, a, x, alpha),
        7 => fixed::<7>(y, start, a, x, alpha),
        8 => fixed::<8>(y, start, a, x, alpha),
        _ => general(y, start, a, x, alpha),
    }
}

/// `c = a b` with `a` `m x k`, `b` `k x n`, `c` `m x n` (column-major, `m` rows).
#[inline]
pub(crate) fn gemm(c: &mut [f64], a: &impl View, b: &impl View, m: usize, k: usize, n: usize) {
    for j in 0..n {
        for i in 0..m {
            let mut s = 0.0;
            for l in 0..k {
                s += a.at(i, l) * b.at(l, j);
            }
            c[i + j * m] = s;
        }
    }
}

/// `c = a b'` with `a` `m x k`, `b` `n x k`, `c` `m x n`.
#[inline]
pub(crate) fn gemm_nt(c: &mut [f64], a: &impl View, b: &impl View, m: usize, k: usize, n: usize) {
    for j in 0..n {
        for i in 0..m {
            let mut s = 0.0;
            for l in 0..k {
                s += a.at(i, l) * b.at(j, l);
            }
            c[i + j * m] = s;
        }
    }
}

/// Replaces the `n x n` matrix `a` by its symmetric part.
#[inline]
pub(crate) fn symmetrize(a: &mut [f64], n: usize) {
    for j in 0..n {
        for i in j + 1..n {
            let v = 0.5 * (a[i + j * n] + a[j + i * n]);
            a[i + j * n] = v;
            a[j + i * n] = v;
        }
    }
}

/// Lower Cholesky factor `l` of the symmetric `n x n` matrix `a` (`a = l l'`; the upper
/// triangle of `l` is zeroed). On failure returns the index of the first non-positive
/// pivot.
pub(crate) fn cholesky(l: &mut [f64], a: &[f64], n: usize) -> Result<(), usize> {
    for j in 0..n {
        let mut d = a[j + j * n];
        for k in 0..j {
            d -= l[j + k * n] * l[j + k * n];
        }
        if !(d > 0.0) {
            return Err(j);
        }
        let d = d.sqrt();
        l[j + j * n] = d;
        for i in 0..j {
            l[i + j * n] = 0.0;
        }
        for i in j + 1..n {
            let mut s = a[i + j * n];
            for k in 0..j {
                s -= l[i + k * n] * l[j + k * n];
            }
            l[i + j * n] = s / d;
        }
    }
    Ok(())
}

/// Solves `l w = v` in place (`l` lower triangular `n x n`).
#[inline]
pub(crate) fn forward_solve(l: &[f64], v: &mut [f64], n: usize) {
    for i in 0..n {
        let mut s = v[i];
        for k in 0..i {
            s -= l[i + k * n] * v[k];
        }
        v[i] = s / l[i + i * n];
    }
}

/// Solves `l' w = v` in place (`l` lower triangular `n x n`).
#[inline]
pub(crate) fn backward_solve_t(l: &[f64], v: &mut [f64], n: usize) {
    for i in (0..n).rev() {
        let mut s = v[i];
        for k in i + 1..n {
            s -= l[k + i * n] * v[k];
        }
        v[i] = s / l[i + i * n];
    }
}

/// `y = start + alpha a x` for a contiguous column-major `a` of `R x C`, both known at
/// compile time: the kernel of the observers' steps for small orders, chosen once at
/// construction (see `fixed_kernel!`). The same operations in the
/// same order as [`gemv_slice`], so the same bits; with the sizes fixed the loops unroll
/// completely and the length checks fold into one per slice (callgrind, one
/// `lqg_step/paper`: 412 instructions through `gemv_slice`, see `docs/performance.md`).
///
/// # Panics
/// When a slice is shorter than its compile-time size (callers pass vectors sized at
/// construction).
#[inline(always)]
pub(crate) fn gemv_fixed<const R: usize, const C: usize>(
    y: &mut [f64],
    start: Start<'_>,
    a: &[f64],
    x: &[f64],
    alpha: f64,
) {
    let mut acc = [0.0; R];
    match start {
        Start::Keep => acc.copy_from_slice(&y[..R]),
        Start::Zero => {}
        Start::From(base) => acc.copy_from_slice(&base[..R]),
    }
    let mut xs = [0.0; C];
    xs.copy_from_slice(&x[..C]);
    gemv_acc::<R, C>(&mut acc, a, &xs, alpha);
    y[..R].copy_from_slice(&acc);
}

/// `acc += alpha a x` for a contiguous column-major `a` of `R x C` (the loop of
/// [`gemv_fixed`], on values kept in registers).
///
/// # Panics
/// When `a` is shorter than `R * C`.
#[inline(always)]
pub(crate) fn gemv_acc<const R: usize, const C: usize>(
    acc: &mut [f64; R],
    a: &[f64],
    x: &[f64; C],
    alpha: f64,
) {
    let a = &a[..R * C];
    for j in 0..C {
        let s = alpha * x[j];
        for i in 0..R {
            acc[i] += a[i + j * R] * s;
        }
    }
}

/// `u = u0 - K x` for `K` `M x N` row-major: the feedback law of
/// [`Observer::step_feedback`](crate::Observer::step_feedback), on register values.
///
/// # Panics
/// When `k` is shorter than `M * N`.
#[inline(always)]
pub(crate) fn feedback_law<const N: usize, const M: usize>(
    u0: &[f64; M],
    k: &[f64],
    x: &[f64; N],
) -> [f64; M] {
    let k = &k[..M * N];
    let mut u = [0.0; M];
    for i in 0..M {
        let mut acc = u0[i];
        for j in 0..N {
            acc -= k[i * N + j] * x[j];
        }
        u[i] = acc;
    }
    u
}

/// Matrix sizes (rows x columns) from which the per-step products go to faer's
/// matrix-vector kernels (SIMD, blocked) instead of the plain loops: bench-compare's
/// scaling study had our step slower than a numpy step from n = 128 on (45 us against
/// 24 us at n = 256). Below it the loops win (no dispatch) and keep their exact operation
/// order; above it the result is deterministic on a given machine, as faer is.
const FAER_GEMV_FROM: usize = 64 * 64;

/// `y += alpha a x` by faer (`a` column-major, `y.len()` rows, `x.len()` columns).
#[inline(never)]
fn faer_gemv(y: &mut [f64], a: &[f64], x: &[f64], alpha: f64) {
    let (rows, cols) = (y.len(), x.len());
    let Some(a) = a.get(..rows * cols) else {
        return;
    };
    faer::linalg::matmul::matmul(
        MatMut::from_column_major_slice_mut(y, rows, 1),
        Accum::Add,
        MatRef::from_column_major_slice(a, rows, cols),
        MatRef::from_column_major_slice(x, cols, 1),
        alpha,
        Par::Seq,
    );
    // The plain loops that follow would pay for faer's dirty upper register halves.
    lqg_linalg::end_faer_simd();
}

/// `u = u0 - K x` for any orders (`K` `u.len() x x.len()` row-major).
#[inline]
pub(crate) fn feedback_law_general(u: &mut [f64], u0: &[f64], k: &[f64], x: &[f64]) {
    if x.is_empty() {
        u.copy_from_slice(u0);
        return;
    }
    if u.len() * x.len() >= FAER_GEMV_FROM {
        // Row-major K is column-major K' (x.len() rows): u = u0 - (K')' x.
        u.copy_from_slice(u0);
        let Some(k) = k.get(..u.len() * x.len()) else {
            return;
        };
        let (m, n) = (u.len(), x.len());
        faer::linalg::matmul::matmul(
            MatMut::from_column_major_slice_mut(u, m, 1),
            Accum::Add,
            MatRef::from_column_major_slice(k, n, m).transpose(),
            MatRef::from_column_major_slice(x, n, 1),
            -1.0,
            Par::Seq,
        );
        lqg_linalg::end_faer_simd();
        return;
    }
    for ((ui, &u0i), row) in u.iter_mut().zip(u0).zip(k.chunks_exact(x.len())) {
        let mut acc = u0i;
        for (a, b) in row.iter().zip(x) {
            acc -= a * b;
        }
        *ui = acc;
    }
}

/// Copies the first `N` entries of `v` into an array.
///
/// # Panics
/// When `v` is shorter than `N`.
#[inline(always)]
pub(crate) fn load<const N: usize>(v: &[f64]) -> [f64; N] {
    let mut a = [0.0; N];
    a.copy_from_slice(&v[..N]);
    a
}

/// Picks `$f::<A, B>` for the runtime pair `($a, $b)` among the listed literals, as a
/// function pointer of type `$t` (`None` outside the lists): the one-time dispatch of the
/// observers' and the controller's fixed-order steps.
macro_rules! fixed_kernel {
    ($t:ty, $f:ident, $a:expr, $b:expr, [$($A:literal)*], $B:tt) => {
        match $a {
            $( $A => fixed_kernel!(@inner $t, $f, $A, $b, $B), )*
            _ => None,
        }
    };
    (@inner $t:ty, $f:ident, $A:literal, $b:expr, [$($B:literal)*]) => {
        match $b {
            $( $B => Some($f::<$A, $B> as $t), )*
            _ => None,
        }
    };
}

/// [`fixed_kernel!`] over three orders: `$f::<A, B, C>` for the runtime triple.
macro_rules! fixed_kernel3 {
    ($t:ty, $f:ident, $a:expr, $b:expr, $c:expr, [$($A:literal)*], $B:tt, $C:tt) => {
        match $a {
            $( $A => fixed_kernel3!(@b $t, $f, $A, $b, $c, $B, $C), )*
            _ => None,
        }
    };
    (@b $t:ty, $f:ident, $A:literal, $b:expr, $c:expr, [$($B:literal)*], $C:tt) => {
        match $b {
            $( $B => fixed_kernel3!(@c $t, $f, $A, $B, $c, $C), )*
            _ => None,
        }
    };
    (@c $t:ty, $f:ident, $A:literal, $B:literal, $c:expr, [$($C:literal)*]) => {
        match $c {
            $( $C => Some($f::<$A, $B, $C> as $t), )*
            _ => None,
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeded SplitMix64 numbers in [-1, 1).
    fn stream(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// The faer branch (from 64 x 64 entries) gives the plain sums to rounding: each entry
    /// within 4 n eps of the sum of absolute terms (the classical dot-product bound).
    #[test]
    fn large_products_through_faer_match_the_plain_sums() {
        let mut next = stream(7);
        for (rows, cols) in [(64, 64), (80, 70), (100, 400), (5, 1000)] {
            assert!(rows * cols >= FAER_GEMV_FROM);
            let a: Vec<f64> = (0..rows * cols).map(|_| next()).collect();
            let x: Vec<f64> = (0..cols).map(|_| next()).collect();
            let base: Vec<f64> = (0..rows).map(|_| next()).collect();
            let alpha = -0.75;
            let mut y = vec![0.0; rows];
            gemv_slice(&mut y, Start::From(&base), &a, &x, alpha);
            for i in 0..rows {
                let (mut want, mut abs) = (base[i], base[i].abs());
                for j in 0..cols {
                    want += alpha * a[i + j * rows] * x[j];
                    abs += (alpha * a[i + j * rows] * x[j]).abs();
                }
                let tol = 4.0 * cols as f64 * f64::EPSILON * abs;
                assert!((y[i] - want).abs() <= tol, "{rows}x{cols} row {i}");
            }
            // u = u0 - K x with K row-major (rows x cols).
            let mut u = vec![0.0; rows];
            let k: Vec<f64> = (0..rows * cols).map(|_| next()).collect();
            feedback_law_general(&mut u, &base, &k, &x);
            for i in 0..rows {
                let (mut want, mut abs) = (base[i], base[i].abs());
                for j in 0..cols {
                    want -= k[i * cols + j] * x[j];
                    abs += (k[i * cols + j] * x[j]).abs();
                }
                let tol = 4.0 * cols as f64 * f64::EPSILON * abs;
                assert!((u[i] - want).abs() <= tol, "feedback {rows}x{cols} row {i}");
            }
        }
    }
}

//! Fixed-size, allocation-free kernels for orders up to [`MAX_ORDER`], and the small-order
//! paths of [`crate::expm`] and [`crate::dare`] built on them.
//!
//! A matrix is a column-major array `[[f64; N]; N]` (`a[j][i]` is $A_{ij}$) on the stack.
//! With the order a compile-time constant every loop unrolls and no bounds check or
//! dispatch is left; the kernels perform the same floating-point operations in the same
//! order as the slice kernels of `dense`, so both paths round identically where they share
//! an algorithm (products, LU, solves). Callers dispatch on the runtime order with one
//! `match` over `1..=MAX_ORDER` and fall back to the general path above it. The solvers
//! built on them (`expm`, `dare`) also dispatch once on the CPU: where AVX2 and FMA are
//! present they run a copy compiled with those features (wider vectors; Rust never fuses a
//! product and a sum by itself, so the operations and bits are the same).

/// `Some(go::<N>(a))` for the order `n` in `1..=8` as a compile-time constant, `None`
/// otherwise: the one dispatch of the fixed-size entry points.
macro_rules! by_order {
    ($n:expr, $go:ident, $a:expr) => {
        match $n {
            1 => Some($go::<1>($a)),
            2 => Some($go::<2>($a)),
            3 => Some($go::<3>($a)),
            4 => Some($go::<4>($a)),
            5 => Some($go::<5>($a)),
            6 => Some($go::<6>($a)),
            7 => Some($go::<7>($a)),
            8 => Some($go::<8>($a)),
            _ => None,
        }
    };
}

pub(crate) mod dare;
pub(crate) mod eig;
pub(crate) mod expm;

/// Largest order served by the fixed-size paths.
pub(crate) const MAX_ORDER: usize = 8;

/// A column-major `N x N` matrix: `m[j][i]` is entry `(i, j)`.
pub(crate) type Sq<const N: usize> = [[f64; N]; N];

/// The `N x N` zero matrix.
#[inline(always)]
pub(crate) const fn zeros<const N: usize>() -> Sq<N> {
    [[0.0; N]; N]
}

/// `a b`, accumulated as in `dense::gemm` (column `j` of the result is
/// $\sum_p b_{pj} a_{:,p}$, `p` increasing). Order 4 on a CPU with AVX runs [`mul4_avx`]
/// (the same operations).
#[inline(always)]
pub(crate) fn mul<const N: usize>(a: &Sq<N>, b: &Sq<N>) -> Sq<N> {
    #[cfg(target_arch = "x86_64")]
    if let (Some(a4), Some(b4)) = (as4(a), as4(b))
        && std::arch::is_x86_feature_detected!("avx")
    {
        #[allow(unsafe_code)]
        // SAFETY: the only requirement of `mul4_avx` is the `avx` target feature,
        // detected at run time just above.
        return from4(unsafe { mul4_avx::<false>(a4, b4) });
    }
    mul_scalar(a, b)
}

/// [`mul`] without the vector kernel.
#[inline(always)]
pub(crate) fn mul_scalar<const N: usize>(a: &Sq<N>, b: &Sq<N>) -> Sq<N> {
    let mut out = zeros::<N>();
    for j in 0..N {
        for p in 0..N {
            let s = b[j][p];
            for i in 0..N {
                out[j][i] += s * a[p][i];
            }
        }
    }
    out
}

/// `a b` (`TRANSPOSED = false`) or `a b'` (`true`) of order 4 with AVX vectors: column
/// `j` of the result is $0 + \sum_p s_p a_{:,p}$ (`p` increasing, $s_p = b_{pj}$, or
/// $b_{jp}$ for `b'`), a product and a sum per term, which are the operations of [`mul`]
/// (and of `dare`'s `mul_nt`) with the four rows of a column in one register. Rust never
/// fuses them into a multiply-add, so the bits are the same. Written out because LLVM,
/// given the whole unrolled solver, vectorized the scalar loops poorly: on the doubling
/// of `dare/paper` (42 products) 110 to 170 instructions a product, against about 50
/// here (callgrind).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn mul4_avx<const TRANSPOSED: bool>(a: &Sq<4>, b: &Sq<4>) -> Sq<4> {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd,
        _mm256_storeu_pd,
    };
    #[allow(unsafe_code)]
    // SAFETY: each pointer is that of a `[f64; 4]`, valid for reading four `f64`; the
    // loads have no alignment requirement.
    let cols = unsafe {
        [
            _mm256_loadu_pd(a[0].as_ptr()),
            _mm256_loadu_pd(a[1].as_ptr()),
            _mm256_loadu_pd(a[2].as_ptr()),
            _mm256_loadu_pd(a[3].as_ptr()),
        ]
    };
    let mut out = [[0.0; 4]; 4];
    for (j, out_col) in out.iter_mut().enumerate() {
        let mut acc = _mm256_setzero_pd();
        for (p, col) in cols.iter().enumerate() {
            let s = if TRANSPOSED { b[p][j] } else { b[j][p] };
            acc = _mm256_add_pd(acc, _mm256_mul_pd(_mm256_set1_pd(s), *col));
        }
        #[allow(unsafe_code)]
        // SAFETY: the pointer is that of a `[f64; 4]`, valid for writing four `f64`; the
        // store has no alignment requirement.
        unsafe {
            _mm256_storeu_pd(out_col.as_mut_ptr(), acc);
        }
    }
    out
}

/// The transpose of an order-4 matrix with AVX shuffles (exact).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn transpose4_avx(a: &Sq<4>) -> Sq<4> {
    let rows = rows4_avx(a, false);
    let mut out = [[0.0; 4]; 4];
    for (o, r) in out.iter_mut().zip(rows) {
        #[allow(unsafe_code)]
        // SAFETY: the pointer is that of a `[f64; 4]`, valid for writing four `f64`; the
        // store has no alignment requirement.
        unsafe {
            std::arch::x86_64::_mm256_storeu_pd(o.as_mut_ptr(), r);
        }
    }
    out
}

/// The column sums of $|a|$ of an order-4 matrix with AVX, each summed in row order from
/// row 0 (as a scalar loop from 0.0 would: $0 + |a_{0j}| = |a_{0j}|$ exactly), so the
/// same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn abs_col_sums4_avx(a: &Sq<4>) -> [f64; 4] {
    use std::arch::x86_64::{_mm256_add_pd, _mm256_storeu_pd};
    let [r0, r1, r2, r3] = rows4_avx(a, true);
    let sums = _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(r0, r1), r2), r3);
    let mut out = [0.0; 4];
    #[allow(unsafe_code)]
    // SAFETY: the pointer is that of a `[f64; 4]`, valid for writing four `f64`; the store
    // has no alignment requirement.
    unsafe {
        _mm256_storeu_pd(out.as_mut_ptr(), sums);
    }
    out
}

/// The rows of an order-4 matrix (of $|a|$ with `abs`) as AVX registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
fn rows4_avx(a: &Sq<4>, abs: bool) -> [std::arch::x86_64::__m256d; 4] {
    use std::arch::x86_64::{
        _mm256_and_pd, _mm256_castsi256_pd, _mm256_loadu_pd, _mm256_permute2f128_pd,
        _mm256_set1_epi64x, _mm256_unpackhi_pd, _mm256_unpacklo_pd,
    };
    #[allow(unsafe_code)]
    // SAFETY: each pointer is that of a `[f64; 4]`, valid for reading four `f64`; the
    // loads have no alignment requirement.
    let mut c = unsafe {
        [
            _mm256_loadu_pd(a[0].as_ptr()),
            _mm256_loadu_pd(a[1].as_ptr()),
            _mm256_loadu_pd(a[2].as_ptr()),
            _mm256_loadu_pd(a[3].as_ptr()),
        ]
    };
    if abs {
        let mask = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
        for x in &mut c {
            *x = _mm256_and_pd(*x, mask);
        }
    }
    // t0 = (a00, a01, a20, a21)... in (row, column) terms: entries of rows 0 and 2.
    let t0 = _mm256_unpacklo_pd(c[0], c[1]);
    let t1 = _mm256_unpackhi_pd(c[0], c[1]);
    let t2 = _mm256_unpacklo_pd(c[2], c[3]);
    let t3 = _mm256_unpackhi_pd(c[2], c[3]);
    [
        _mm256_permute2f128_pd::<0x20>(t0, t2),
        _mm256_permute2f128_pd::<0x20>(t1, t3),
        _mm256_permute2f128_pd::<0x31>(t0, t2),
        _mm256_permute2f128_pd::<0x31>(t1, t3),
    ]
}

/// `a` as an order-4 matrix when `N` is 4 (a no-op then), else `None`.
#[inline(always)]
pub(crate) fn as4<const N: usize>(a: &Sq<N>) -> Option<&Sq<4>> {
    a.as_flattened().as_chunks::<4>().0.try_into().ok()
}

/// An order-4 matrix as an `N x N` one; only called with `N` = 4 (see [`as4`]).
#[inline(always)]
pub(crate) fn from4<const N: usize>(r: Sq<4>) -> Sq<N> {
    let mut out = zeros::<N>();
    for (o, v) in out.as_flattened_mut().iter_mut().zip(r.as_flattened()) {
        *o = *v;
    }
    out
}

/// 1-norm (largest absolute column sum); a NaN entry counts as infinite.
#[inline(always)]
pub(crate) fn norm1_nan_inf<const N: usize>(a: &Sq<N>) -> f64 {
    let mut best = 0.0_f64;
    for col in a {
        let mut sum = 0.0;
        for x in col {
            sum += x.abs();
        }
        if sum.is_nan() {
            return f64::INFINITY;
        }
        best = best.max(sum);
    }
    best
}

/// LU factorization with partial pivoting in place (LAPACK `getrf` layout), the same
/// operations as `dense::Lu::factor`; returns the pivot indices and the smallest-to-largest
/// pivot ratio (0 for an exactly singular matrix).
///
/// Every loop runs over the whole `0..N` with the triangle selected by a test of the
/// indices (`i > k`), which folds once the loops unroll: with ranges such as `k + 1..N`
/// LLVM kept the loops, and an order-4 factorization took about 600 instructions instead
/// of 170 (callgrind). The same for the other triangular kernels of this module.
#[inline(always)]
pub(crate) fn lu_factor<const N: usize>(lu: &mut Sq<N>) -> ([usize; N], f64) {
    let mut piv = [0usize; N];
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for k in 0..N {
        let mut p = k;
        let mut best = lu[k][k].abs();
        for i in 0..N {
            if i > k {
                let v = lu[k][i].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
        }
        piv[k] = p;
        if p != k {
            for col in lu.iter_mut() {
                col.swap(k, p);
            }
        }
        lo = lo.min(best);
        hi = hi.max(best);
        let d = lu[k][k];
        if d == 0.0 {
            continue;
        }
        let inv = 1.0 / d;
        for i in 0..N {
            if i > k {
                lu[k][i] *= inv;
            }
        }
        for j in 0..N {
            if j > k {
                let ukj = lu[j][k];
                for i in 0..N {
                    if i > k {
                        lu[j][i] -= lu[k][i] * ukj;
                    }
                }
            }
        }
    }
    let ratio = if hi > 0.0 && lo.is_finite() {
        lo / hi
    } else {
        0.0
    };
    (piv, ratio)
}

/// Overwrites the right-hand sides `b`, stored by rows (`b[i][c]` is entry `(i, c)`), with
/// $A^{-1} b$ from the factors of [`lu_factor`]: every right-hand side sees the operations
/// of `dense::Lu::solve_in_place` on a column in the same order (tested), but each
/// step updates a whole row at once (vectorized across the `K` right-hand sides, where one
/// column at a time would be a chain of dependent scalar operations and divisions). The
/// loops keep their triangular ranges: on `expm/5x5` the `0..N` form that helps
/// [`lu_factor`] measured about 20 ns slower here.
#[inline(always)]
pub(crate) fn lu_solve_rows<const N: usize, const K: usize>(
    lu: &Sq<N>,
    piv: &[usize; N],
    b: &mut [[f64; K]; N],
) {
    for (k, &p) in piv.iter().enumerate() {
        b.swap(k, p);
    }
    for j in 0..N {
        let xj = b[j];
        for i in j + 1..N {
            let l = lu[j][i];
            for (x, y) in b[i].iter_mut().zip(&xj) {
                *x -= l * y;
            }
        }
    }
    for j in (0..N).rev() {
        let d = lu[j][j];
        for x in b[j].iter_mut() {
            *x /= d;
        }
        let xj = b[j];
        for i in 0..j {
            let u = lu[j][i];
            for (x, y) in b[i].iter_mut().zip(&xj) {
                *x -= u * y;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solve_rows_gives_the_bits_of_the_general_solve() {
        // Tolerance: none (the same operations in the same order).
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        const N: usize = 6;
        const K: usize = 3;
        for trial in 0..50 {
            let mut a = zeros::<N>();
            for x in a.as_flattened_mut() {
                *x = next();
            }
            if trial % 5 == 0 {
                a[0][0] = 0.0; // forces a row interchange
            }
            let mut b = [[0.0; K]; N];
            for x in b.as_flattened_mut() {
                *x = next();
            }
            let (general, _) = crate::dense::Lu::factor(a.as_flattened(), N);
            let mut cols = vec![0.0; N * K];
            for c in 0..K {
                for i in 0..N {
                    cols[i + c * N] = b[i][c];
                }
            }
            general.solve_in_place(&mut cols, K);
            let mut lu = a;
            let (piv, _) = lu_factor(&mut lu);
            lu_solve_rows(&lu, &piv, &mut b);
            for c in 0..K {
                for i in 0..N {
                    assert_eq!(
                        b[i][c].to_bits(),
                        cols[i + c * N].to_bits(),
                        "trial {trial}"
                    );
                }
            }
        }
    }

    /// Order-4 matrices with entries of mixed signs and scales, signed zeros, and
    /// products that round.
    fn matrices(seed: u64) -> Vec<Sq<4>> {
        let mut stream = crate::eig::tests::Stream(seed);
        let mut out = Vec::new();
        for trial in 0..40 {
            let scale = [1e-160, 1e-3, 1.0, 3.0, 1e150][trial % 5];
            let mut a = [[0.0; 4]; 4];
            for x in a.as_flattened_mut() {
                *x = scale * stream.next();
            }
            if trial % 3 == 0 {
                a[1][2] = -0.0;
                a[3][0] = 0.0;
                a[2] = [-0.0; 4];
            }
            out.push(a);
        }
        out
    }

    fn bits(a: &Sq<4>) -> Vec<u64> {
        a.as_flattened().iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn order_4_vector_kernels_give_the_bits_of_the_scalar_loops() {
        // Tolerance: none (the same operations; on a CPU without AVX both sides are the
        // scalar loops). Includes signed zeros (0 + -0 = +0 in both) and overflow.
        let ms = matrices(11);
        for (t, a) in ms.iter().enumerate() {
            let b = &ms[(t * 7 + 3) % ms.len()];
            assert_eq!(bits(&mul(a, b)), bits(&mul_scalar(a, b)), "mul {t}");
            let mut bt = [[0.0; 4]; 4];
            for j in 0..4 {
                for i in 0..4 {
                    bt[i][j] = b[j][i];
                }
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx") {
                #[allow(unsafe_code)]
                // SAFETY: AVX detected just above.
                let (nt, tr, sums) = unsafe {
                    (
                        mul4_avx::<true>(a, &bt),
                        transpose4_avx(b),
                        abs_col_sums4_avx(a),
                    )
                };
                assert_eq!(bits(&nt), bits(&mul_scalar(a, b)), "a (b')' {t}");
                assert_eq!(bits(&tr), bits(&bt), "transpose {t}");
                for (j, col) in a.iter().enumerate() {
                    let mut s = 0.0_f64;
                    for x in col {
                        s += x.abs();
                    }
                    assert_eq!(sums[j].to_bits(), s.to_bits(), "column sum {t} {j}");
                }
            }
        }
    }
}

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
/// $\sum_p b_{pj} a_{:,p}$, `p` increasing).
#[inline(always)]
pub(crate) fn mul<const N: usize>(a: &Sq<N>, b: &Sq<N>) -> Sq<N> {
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
#[inline(always)]
pub(crate) fn lu_factor<const N: usize>(lu: &mut Sq<N>) -> ([usize; N], f64) {
    let mut piv = [0usize; N];
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for k in 0..N {
        let mut p = k;
        let mut best = lu[k][k].abs();
        for i in k + 1..N {
            let v = lu[k][i].abs();
            if v > best {
                best = v;
                p = i;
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
        for i in k + 1..N {
            lu[k][i] *= inv;
        }
        for j in k + 1..N {
            let ukj = lu[j][k];
            for i in k + 1..N {
                lu[j][i] -= lu[k][i] * ukj;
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
/// column at a time would be a chain of dependent scalar operations and divisions).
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
}

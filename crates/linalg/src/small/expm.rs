//! $e^A$ for orders up to [`MAX_ORDER`](super::MAX_ORDER) on stack arrays.
//!
//! The same algorithm as the general kernel in `crate::expm` (Al-Mohy & Higham 2009,
//! Algorithm 5.1 with exact power norms; Higham 2005 for the degree-13 scheme), step for
//! step and in the same floating-point order, so both give the same bits (only the early
//! exit of ℓ tests its bounds in another order, with the same result); what changes is
//! the cost: no allocation, no dispatch, unrolled loops (`docs/performance.md`), and on
//! x86-64 CPUs with AVX2 and FMA the kernel compiled for them (wider vectors, the same
//! operations; see [`expm_dispatch`]).

use super::{Sq, lu_factor, lu_solve_rows, mul, norm1_nan_inf, zeros};
use crate::expm::{
    B3, B5, B7, B9, B13, ExpmInfo, MAX_ABS_POWER, PowerNorms, Shape, THETA, abs_scale_exponent,
    check_result, ell_from, ell_zero_limit, exp_offdiag, keep_in_range, log2_norm1,
    log2_scaled_max, log2_upper, pow2, power_bound, scale_pow2, shape_of, squarings_13,
    squarings_for,
};
use crate::{LinalgError, check, dense};
use faer::{Mat, MatMut, MatRef};

/// $e^A$ and what the run did for a square `a` of order at most
/// [`MAX_ORDER`](super::MAX_ORDER), with the errors of `crate::expm_with_info` for a
/// non-finite entry of `a` or of the result; `None` for larger orders. The checks run on
/// the stack copies (contiguous, so a few vector comparisons), the result is allocated
/// only once it is known to be finite.
pub(crate) fn expm(a: MatRef<'_, f64>) -> Option<Result<(Mat<f64>, ExpmInfo), LinalgError>> {
    fn go<const N: usize>(a: MatRef<'_, f64>) -> Result<(Mat<f64>, ExpmInfo), LinalgError> {
        let mut m = zeros::<N>();
        load_finite(a, &mut m)?;
        // Allocated before the kernel runs: the allocator's integer work then overlaps the
        // kernel's floating-point work.
        let mut value = Mat::<f64>::zeros(N, N);
        let (e, info) = expm_dispatch(&m);
        check_result(e.as_flattened(), N)?;
        for (j, col) in e.iter().enumerate() {
            value.col_as_slice_mut(j).copy_from_slice(col);
        }
        Ok((value, info))
    }
    if a.nrows() != a.ncols() || a.nrows() > super::MAX_ORDER {
        return None;
    }
    by_order!(a.nrows(), go, a)
}

/// [`expm`] into `out` (of the shape of `a`, checked by the caller), written only when the
/// result is finite; no allocation.
pub(crate) fn expm_into(
    a: MatRef<'_, f64>,
    out: MatMut<'_, f64>,
) -> Option<Result<ExpmInfo, LinalgError>> {
    fn go<const N: usize>(
        (a, mut out): (MatRef<'_, f64>, MatMut<'_, f64>),
    ) -> Result<ExpmInfo, LinalgError> {
        let mut m = zeros::<N>();
        load_finite(a, &mut m)?;
        let (e, info) = expm_dispatch(&m);
        check_result(e.as_flattened(), N)?;
        // Column by column: faer's `copy_from` took 420 instructions more a call on
        // `expm_into/5x5` (callgrind).
        for (j, col) in e.iter().enumerate() {
            match out.as_mut().col_mut(j).try_as_col_major_mut() {
                Some(dst) => dst.as_slice_mut().copy_from_slice(col),
                None => {
                    for (i, v) in col.iter().enumerate() {
                        out[(i, j)] = *v;
                    }
                }
            }
        }
        Ok(info)
    }
    if a.nrows() != a.ncols() || a.nrows() > super::MAX_ORDER {
        return None;
    }
    by_order!(a.nrows(), go, (a, out))
}

/// Copies the `N x N` matrix `a` into `m`, or returns the error naming its first
/// non-finite entry. (Filling the caller's array rather than returning it in a `Result`
/// spares a copy of the array: 54 instructions of `expm/5x5`, callgrind.)
#[inline(always)]
fn load_finite<const N: usize>(a: MatRef<'_, f64>, m: &mut Sq<N>) -> Result<(), LinalgError> {
    for (j, col) in m.iter_mut().enumerate() {
        match a.col(j).try_as_col_major() {
            Some(src) if src.nrows() == N => col.copy_from_slice(src.as_slice()),
            _ => {
                for (i, x) in col.iter_mut().enumerate() {
                    *x = a[(i, j)];
                }
            }
        }
    }
    if !dense::all_finite(m.as_flattened()) {
        // Names the first non-finite entry.
        check::finite("a", a)?;
    }
    Ok(())
}

/// The kernel's raw result for a finite `a` of order 1 to 8, without the checks of
/// [`expm`] (overflowed entries included), for the tests against the general kernel.
#[cfg(test)]
pub(crate) fn expm_unchecked(a: MatRef<'_, f64>) -> Option<(Mat<f64>, ExpmInfo)> {
    fn go<const N: usize>(a: MatRef<'_, f64>) -> (Mat<f64>, ExpmInfo) {
        let m: Sq<N> = std::array::from_fn(|j| std::array::from_fn(|i| a[(i, j)]));
        let (e, info) = expm_dispatch(&m);
        (Mat::from_fn(N, N, |i, j| e[j][i]), info)
    }
    by_order!(a.nrows(), go, a)
}

/// [`expm_fixed`] compiled for AVX2 and FMA where the CPU has them (run-time detection),
/// else for the baseline target. The same operations either way, hence the same bits: Rust
/// never contracts a product and a sum into a fused multiply-add by itself, so the extra
/// features change only the vector width. Measured on `expm/5x5` (callgrind): 8.4 k instructions a call without, 7.0 k with.
#[inline(always)]
fn expm_dispatch<const N: usize>(a: &Sq<N>) -> (Sq<N>, ExpmInfo) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        #[allow(unsafe_code)]
        // SAFETY: the only requirement of `expm_avx2` is the `avx2` and `fma` target
        // features, detected at run time just above.
        return unsafe { expm_avx2(a) };
    }
    expm_fixed(a)
}

/// [`expm_fixed`] compiled with AVX2 and FMA instructions.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn expm_avx2<const N: usize>(a: &Sq<N>) -> (Sq<N>, ExpmInfo) {
    expm_fixed(a)
}

/// Powers of `|A|` that [`AbsPowers::ell`] forms in one unrolled run before it tests
/// their exit bounds. On the paper's `expm_into/5x5`, whose exit comes at the fifth power,
/// a run of 5 took 480-513 ns against 537-569 ns for the per-step loop alone, and `expm`
/// 597 ns against 650 (six interleaved runs each, best of 15 x 200 k calls; a host at
/// 25-35 GFlop/s one-thread peak, not quiet).
const ELL_BLOCK: usize = 5;

/// `log2 || |A|^p ||_1` for increasing `p`, and the early exit of ℓ (see
/// `crate::expm::AbsPowers`, whose arithmetic this repeats on arrays).
struct AbsPowers<const N: usize> {
    /// `|A|^T 2^{-a_exp}` (row-major `|A|`).
    abs_a: Sq<N>,
    v: [f64; N],
    p: usize,
    exp: i32,
    a_exp: i32,
    /// `log2_upper[k]`: an upper bound on `log2 || |A|^k ||_1` for `k <= p`.
    log2_upper: [f64; MAX_ABS_POWER + 1],
}

impl<const N: usize> AbsPowers<N> {
    #[inline(always)]
    fn new(a: &Sq<N>) -> Self {
        // Stored transposed, `abs_a[i][j] = |a_ij|`, so that `v' |A|` runs as axpys over
        // the rows (vectorizable) while each entry still sums over `i` in increasing order,
        // the order of the general kernel's dot products.
        let mut abs_a = zeros::<N>();
        for (j, src) in a.iter().enumerate() {
            for (i, y) in src.iter().enumerate() {
                abs_a[i][j] = y.abs();
            }
        }
        let top = max_of(abs_a.as_flattened());
        let a_exp = abs_scale_exponent(top);
        // The general kernel multiplies by the scale inside every product; the same
        // rounded factor `x * a_scale`, formed once.
        let a_scale = scale_pow2(1.0, -a_exp);
        for x in abs_a.as_flattened_mut() {
            *x *= a_scale;
        }
        Self {
            abs_a,
            v: [1.0; N],
            p: 0,
            exp: 0,
            a_exp,
            log2_upper: [0.0; MAX_ABS_POWER + 1],
        }
    }

    /// The next power from `(v, exp)`: `(v' |A|, exp + a_exp)` kept in range, and the
    /// upper bound on its `log2` norm; `None` if the power is zero.
    #[inline(always)]
    fn next_power(&self, v: &[f64; N], exp: i32) -> Option<([f64; N], i32, f64)> {
        let mut w = [0.0; N];
        for (row, &vi) in self.abs_a.iter().zip(v) {
            for (wj, x) in w.iter_mut().zip(row) {
                *wj += x * vi;
            }
        }
        let big = max_of(&w);
        let mut exp = exp + self.a_exp;
        if big == 0.0 {
            return None;
        }
        let bound = log2_upper(big, exp);
        keep_in_range(&mut w, &mut exp, big);
        Some((w, exp, bound))
    }

    /// The state after a zero power: every later power is zero too.
    #[inline(always)]
    fn vanish(&mut self) {
        self.v = [0.0; N];
        self.p += 1;
        self.exp += self.a_exp;
    }

    /// One more power: `v <- v' |A|`; `false` if the power is zero.
    #[inline(always)]
    fn step(&mut self) -> bool {
        match self.next_power(&self.v, self.exp) {
            Some((v, exp, bound)) => {
                (self.v, self.exp) = (v, exp);
                self.p += 1;
                self.log2_upper[self.p] = bound;
                true
            }
            None => {
                self.vanish();
                false
            }
        }
    }

    /// ℓ(2^{-s} A, m) as `crate::expm::AbsPowers::ell`, with its early exit, tested in a
    /// different order: while [`ELL_BLOCK`] powers remain below `2m + 1`, they are formed
    /// in one unrolled run, the power vector in registers, and the exit bounds of the
    /// powers reached are tested after the run rather than before each step (the general
    /// kernel's loop keeps the vector in memory and tests between steps, a dependency
    /// chain through memory on every step). The same bounds decide, on the same power
    /// vectors, and a successful exit proves ℓ = 0 (see `crate::expm::ell_zero_limit`),
    /// so ℓ and the bits are unchanged; the run may form a few powers the exit would have
    /// skipped.
    #[inline(always)]
    fn ell(&mut self, m: usize, log2_norm_a: f64, s: u32) -> u32 {
        let p = 2 * m + 1;
        let limit = ell_zero_limit(m, log2_norm_a, s);
        while self.p + ELL_BLOCK <= p {
            let first = self.p.max(1);
            let (mut v, mut exp) = (self.v, self.exp);
            for _ in 0..ELL_BLOCK {
                let Some((w, e, bound)) = self.next_power(&v, exp) else {
                    self.exp = exp;
                    self.vanish();
                    return 0;
                };
                (v, exp) = (w, e);
                self.p += 1;
                self.log2_upper[self.p] = bound;
            }
            (self.v, self.exp) = (v, exp);
            for k in first..=self.p.min(p - 1) {
                if power_bound(&self.log2_upper, k, p) <= limit {
                    return 0;
                }
            }
        }
        while self.p < p {
            if self.p > 0 && power_bound(&self.log2_upper, self.p, p) <= limit {
                return 0;
            }
            if !self.step() {
                return 0;
            }
        }
        ell_from(log2_scaled_max(&self.v, self.exp), m, log2_norm_a, s)
    }
}

/// The largest of `xs` and 0, for entries that are not NaN (then the same as folding
/// with `f64::max`): one comparison and select per entry, where `f64::max`, which also
/// orders NaN, takes a second comparison and a blend.
#[inline(always)]
fn max_of(xs: &[f64]) -> f64 {
    xs.iter().fold(0.0, |m, &x| if x > m { x } else { m })
}

/// `t = sum_k b_{2k+3} A^{2k+2}`, `v = sum_k b_{2k+2} A^{2k+2}` over the `K` even powers
/// given, accumulated from `0.0` in increasing `k` as in the general kernel. Entry by entry
/// over the flattened arrays: `N * N` contiguous entries vectorize better than `N` columns
/// of `N` (on `expm/5x5`, 140 instructions fewer; callgrind).
#[inline(always)]
fn combine<const N: usize, const K: usize>(b: &[f64], powers: [&Sq<N>; K]) -> (Sq<N>, Sq<N>) {
    let mut t = zeros::<N>();
    let mut v = zeros::<N>();
    let powers = powers.map(|pk| pk.as_flattened());
    for (e, (te, ve)) in t
        .as_flattened_mut()
        .iter_mut()
        .zip(v.as_flattened_mut())
        .enumerate()
    {
        let (mut odd, mut even) = (0.0, 0.0);
        for (k, pk) in powers.iter().enumerate() {
            odd += b[2 * k + 3] * pk[e];
            even += b[2 * k + 2] * pk[e];
        }
        *te = odd;
        *ve = even;
    }
    (t, v)
}

#[inline(always)]
fn add_diag<const N: usize>(a: &mut Sq<N>, x: f64) {
    for (i, col) in a.iter_mut().enumerate() {
        col[i] += x;
    }
}

/// Code Fragment 2.1 of Al-Mohy & Higham (2009), as `crate::expm::fix_triangle`.
#[inline(always)]
fn fix_triangle<const N: usize>(x: &mut Sq<N>, a: &Sq<N>, shape: Shape, k: u32) {
    let k = -(k as i32);
    let diag = |i: usize| scale_pow2(a[i][i], k);
    for i in 0..N {
        x[i][i] = diag(i).exp();
    }
    for i in 0..N.saturating_sub(1) {
        let (l1, l2) = (diag(i), diag(i + 1));
        match shape {
            Shape::Upper => x[i + 1][i] = exp_offdiag(l1, l2, scale_pow2(a[i + 1][i], k)),
            Shape::Lower => x[i][i + 1] = exp_offdiag(l1, l2, scale_pow2(a[i][i + 1], k)),
            Shape::Diagonal | Shape::General => {}
        }
    }
}

/// $e^A$ by the algorithm of `crate::expm::expm_core`, on arrays.
#[inline(always)]
pub(crate) fn expm_fixed<const N: usize>(a: &Sq<N>) -> (Sq<N>, ExpmInfo) {
    let shape = shape_of(a.as_flattened(), N);
    let n1 = norm1_nan_inf(a);
    let log2_n1 = log2_norm1(a.as_flattened(), N, n1);
    let mut abs_powers = AbsPowers::new(a);

    let mut a2 = mul(a, a);
    let mut a4 = zeros::<N>();
    let mut a6 = zeros::<N>();
    let mut a8 = zeros::<N>();
    let mut p = PowerNorms::new(n1, norm1_nan_inf(&a2));

    let mut degree = 0;
    for &(m, theta) in &THETA[..2] {
        if p.eta_low_above(theta) && p.n4.is_none() {
            a4 = mul(&a2, &a2);
            p.set_n4(norm1_nan_inf(&a4));
        }
        if p.eta_low_above(theta) && p.d4 <= theta && p.n6.is_none() {
            a6 = mul(&a2, &a4);
            p.set_n6(norm1_nan_inf(&a6));
        }
        if !p.eta_low_above(theta) && abs_powers.ell(m, log2_n1, 0) == 0 {
            degree = m;
            break;
        }
    }
    if degree == 0 {
        if p.n4.is_none() {
            a4 = mul(&a2, &a2);
            p.set_n4(norm1_nan_inf(&a4));
        }
        if p.n6.is_none() {
            a6 = mul(&a2, &a4);
            p.set_n6(norm1_nan_inf(&a6));
        }
        for &(m, theta) in &THETA[2..] {
            if p.eta_mid_above(theta) && p.d6_at_most(theta) && p.n8.is_none() {
                a8 = mul(&a4, &a4);
                p.set_n8(norm1_nan_inf(&a8));
            }
            if p.eta_mid_at_most(theta) && abs_powers.ell(m, log2_n1, 0) == 0 {
                degree = m;
                break;
            }
        }
    }

    let mut s = 0;
    let (u, v) = match degree {
        3 | 5 | 7 | 9 => {
            let b: &[f64] = match degree {
                3 => &B3,
                5 => &B5,
                7 => &B7,
                _ => &B9,
            };
            if degree >= 5 && p.n4.is_none() {
                a4 = mul(&a2, &a2);
            }
            if degree == 9 && p.n8.is_none() {
                a8 = mul(&a4, &a4);
            }
            let (mut t, mut v) = match degree {
                3 => combine(b, [&a2]),
                5 => combine(b, [&a2, &a4]),
                7 => combine(b, [&a2, &a4, &a6]),
                _ => combine(b, [&a2, &a4, &a6, &a8]),
            };
            add_diag(&mut t, b[1]);
            add_diag(&mut v, b[0]);
            (mul(a, &t), v)
        }
        _ => {
            degree = 13;
            if p.n8.is_none() && squarings_for(p.eta_13()) > 0 {
                a8 = mul(&a4, &a4);
                p.set_n8(norm1_nan_inf(&a8));
            }
            if squarings_for(p.eta_13()) > squarings_for(p.d8) {
                p.n10 = Some(norm1_nan_inf(&mul(&a4, &a6)));
            }
            s = squarings_13(p.eta_13(), log2_n1);
            s += abs_powers.ell(13, log2_n1, s);

            let si = s as i32;
            let mut a_s = zeros::<N>();
            for (x, y) in a_s.as_flattened_mut().iter_mut().zip(a.as_flattened()) {
                *x = scale_pow2(*y, -si);
            }
            let powers_ok = [p.n2, p.n4.unwrap_or(0.0), p.n6.unwrap_or(0.0)]
                .iter()
                .all(|x| x.is_finite());
            if s > 0 && 6 * s <= 1000 && powers_ok {
                let (f2, f4, f6) = (pow2(-2 * si), pow2(-4 * si), pow2(-6 * si));
                for (x2, (x4, x6)) in a2
                    .as_flattened_mut()
                    .iter_mut()
                    .zip(a4.as_flattened_mut().iter_mut().zip(a6.as_flattened_mut()))
                {
                    *x2 *= f2;
                    *x4 *= f4;
                    *x6 *= f6;
                }
            } else if s > 0 {
                a2 = mul(&a_s, &a_s);
                a4 = mul(&a2, &a2);
                a6 = mul(&a2, &a4);
            }
            let b = &B13;
            let mut t = zeros::<N>();
            let mut w = zeros::<N>();
            let (p2, p4, p6) = (a2.as_flattened(), a4.as_flattened(), a6.as_flattened());
            for (e, (te, we)) in t
                .as_flattened_mut()
                .iter_mut()
                .zip(w.as_flattened_mut())
                .enumerate()
            {
                *te = b[13] * p6[e] + b[11] * p4[e] + b[9] * p2[e];
                *we = b[12] * p6[e] + b[10] * p4[e] + b[8] * p2[e];
            }
            let mut u = mul(&a6, &t);
            let mut v = mul(&a6, &w);
            for (e, (ue, ve)) in u
                .as_flattened_mut()
                .iter_mut()
                .zip(v.as_flattened_mut())
                .enumerate()
            {
                *ue += b[7] * p6[e] + b[5] * p4[e] + b[3] * p2[e];
                *ve += b[6] * p6[e] + b[4] * p4[e] + b[2] * p2[e];
            }
            add_diag(&mut u, b[1]);
            add_diag(&mut v, b[0]);
            (mul(&a_s, &u), v)
        }
    };

    // r_m = (V - U)^{-1} (V + U), as in the general kernel; the right-hand sides by rows.
    let mut den = zeros::<N>();
    let mut rows = zeros::<N>();
    for j in 0..N {
        for i in 0..N {
            den[j][i] = v[j][i] - u[j][i];
            rows[i][j] = v[j][i] + u[j][i];
        }
    }
    let (piv, _pivot_ratio) = lu_factor(&mut den);
    lu_solve_rows(&den, &piv, &mut rows);
    let mut out = zeros::<N>();
    for j in 0..N {
        for i in 0..N {
            out[j][i] = rows[i][j];
        }
    }

    let triangular = shape != Shape::General;
    if triangular {
        fix_triangle(&mut out, a, shape, s);
    }
    for k in (0..s).rev() {
        out = mul(&out, &out);
        if triangular {
            fix_triangle(&mut out, a, shape, k);
        }
    }
    (
        out,
        ExpmInfo {
            pade_degree: degree,
            squarings: s,
        },
    )
}

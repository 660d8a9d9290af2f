//! Eigenvalues of a real matrix of order up to [`MAX_ORDER`](super::MAX_ORDER), on stack
//! arrays: the small-order algorithm of `crate::eig` (LAPACK `dgebal` balancing,
//! `dgehd2` Hessenberg reduction, `dlahqr` Francis double-shift QR, `dlanv2` 2x2
//! standardization). The Hessenberg reduction is `crate::eig`'s own function, called with
//! the order a compile-time constant (it is always inlined, so that the index arithmetic
//! folds and the workspace lives on the stack); balancing and the Francis iteration are
//! [`balance`] and [`francis_qr`], line-by-line copies of `crate::eig`'s on the array
//! `h[j][i]`, with the same operations in the same order. Hence the same bits as
//! `crate::eig::eigenvalues` (tested).

use super::Sq;
use crate::LinalgError;
use crate::eig::{
    DAT1, DAT2, KEXSH, METHOD_QR, eig_2x2, max_abs, range_exponent, reflector, scale_entries,
    unscale_eigenvalues,
};
use faer::{MatRef, c64};

/// The eigenvalues of the finite square `a` by [`eigenvalues`] when its order is in
/// `1..=MAX_ORDER`, `None` otherwise: the fixed-size path of the public
/// `crate::eigenvalues`, with the same bits as the general routine (tested below).
pub(crate) fn eigenvalues_of(a: MatRef<'_, f64>) -> Option<Result<Vec<c64>, LinalgError>> {
    fn go<const N: usize>(a: MatRef<'_, f64>) -> Result<Vec<c64>, LinalgError> {
        let m: Sq<N> = std::array::from_fn(|j| std::array::from_fn(|i| a[(i, j)]));
        let mut out = Vec::with_capacity(N);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            #[allow(unsafe_code)]
            // SAFETY: the only requirement of `eigenvalues_avx2` is the `avx2` and `fma`
            // target features, detected at run time just above.
            unsafe { eigenvalues_avx2(&m, &mut out) }?;
            return Ok(out);
        }
        eigenvalues(&m, &mut out)?;
        Ok(out)
    }
    if a.nrows() != a.ncols() {
        return None;
    }
    by_order!(a.nrows(), go, a)
}

/// [`eigenvalues`] compiled with AVX2 and FMA instructions (the same operations, hence the
/// same bits: Rust never fuses a product and a sum by itself). As compiled inside the
/// fixed-size DARE path, which runs the same code under the same features.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn eigenvalues_avx2<const N: usize>(a: &Sq<N>, out: &mut Vec<c64>) -> Result<(), LinalgError> {
    eigenvalues(a, out)
}

/// Eigenvalues of the finite matrix `a` into `out` (cleared first), sorted as by
/// `crate::eig::eigenvalues`: decreasing modulus, then real part, then imaginary part.
#[inline(always)]
pub(crate) fn eigenvalues<const N: usize>(
    a: &Sq<N>,
    out: &mut Vec<c64>,
) -> Result<(), LinalgError> {
    out.clear();
    if N == 0 {
        return Ok(());
    }
    let mut hm = *a;
    let mut scale = [0.0; N];
    let mut v = [0.0; N];
    let mut w = [0.0; N];
    // As `crate::eig::francis_eigenvalues`.
    let k = range_exponent(max_abs(hm.as_flattened()));
    if k != 0 {
        scale_entries(hm.as_flattened_mut(), k);
    }
    let (ilo, ihi) = balance(&mut hm, &mut scale);
    for (j, col) in hm.iter().enumerate() {
        if j < ilo || j > ihi {
            out.push(c64::new(col[j] + 0.0, 0.0));
        }
    }
    if ilo == ihi {
        out.push(c64::new(hm[ilo][ilo] + 0.0, 0.0));
    } else {
        crate::eig::hessenberg(hm.as_flattened_mut(), N, ilo, ihi, &mut v, &mut w);
        francis_qr(out, &mut hm, ilo, ihi)?;
    }
    crate::eig::sort_small(out, &mut scale);
    if k != 0 {
        unscale_eigenvalues(out, k)?;
    }
    Ok(())
}

/// `crate::eig::balance` (LAPACK `dgebal`, job `'B'`) on a fixed-size array, a
/// line-by-line copy with the loops over `0..N` and index tests as in [`francis_qr`]: the
/// same permutations, and the same sums of squares, norms and power-of-two scalings in
/// the same order, hence the same bits (the eigenvalue tests compare bits). Returns
/// `(ilo, ihi)`; `scale` is scratch.
#[inline(always)]
fn balance<const N: usize>(h: &mut Sq<N>, scale: &mut [f64; N]) -> (usize, usize) {
    // Columns i and j in rows 0..=l, then rows i and j in columns k..N.
    let swap = |h: &mut Sq<N>, i: usize, j: usize, k: usize, l: usize| {
        for r in 0..N {
            if r <= l {
                let t = h[i][r];
                h[i][r] = h[j][r];
                h[j][r] = t;
            }
        }
        for col in h.iter_mut().skip(k) {
            col.swap(i, j);
        }
    };
    let (mut k, mut l) = (0usize, N - 1);
    // Rows with no off-diagonal entry in columns 0..=l: push down.
    loop {
        let mut found = None;
        for i in (0..=l).rev() {
            if (0..=l).all(|j| j == i || h[j][i] == 0.0) {
                found = Some(i);
                break;
            }
        }
        let Some(i) = found else { break };
        if i != l {
            swap(h, i, l, k, l);
        }
        if l == 0 {
            return (0, 0);
        }
        l -= 1;
    }
    // Columns with no off-diagonal entry in rows k..=l: push left.
    while k < l {
        let mut found = None;
        for j in k..=l {
            if (k..=l).all(|i| i == j || h[j][i] == 0.0) {
                found = Some(j);
                break;
            }
        }
        let Some(j) = found else { break };
        if j != k {
            swap(h, j, k, k, l);
        }
        k += 1;
    }
    if k == l {
        return (k, l);
    }

    const RADIX: f64 = 2.0;
    const FACTOR: f64 = 0.95;
    const TINY: f64 = f64::MIN_POSITIVE / f64::EPSILON;
    let sfmin1 = f64::MIN_POSITIVE / f64::EPSILON;
    let sfmax1 = 1.0 / sfmin1;
    let sfmin2 = sfmin1 * RADIX;
    let sfmax2 = 1.0 / sfmin2;
    let window = |x: usize| x >= k && x <= l;
    for (x, sc) in scale.iter_mut().enumerate() {
        if window(x) {
            *sc = 1.0;
        }
    }
    loop {
        let mut noconv = false;
        for i in k..=l {
            // Column i and row i over the window, each summed in index order.
            let (mut c2, mut r2) = (0.0_f64, 0.0_f64);
            for x in 0..N {
                if window(x) {
                    c2 += h[i][x] * h[i][x];
                }
            }
            for x in 0..N {
                if window(x) {
                    r2 += h[x][i] * h[x][i];
                }
            }
            let safe = (TINY..=f64::MAX).contains(&c2) && (TINY..=f64::MAX).contains(&r2);
            if safe && c2 >= 0.25 * r2 && 0.25 * c2 < r2 {
                continue;
            }
            let (mut c, mut ca) = crate::eig::norm_and_max(h[i][k..=l].iter().copied());
            let (mut r, mut ra) = crate::eig::norm_and_max((k..=l).map(|j| h[j][i]));
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut g = r / RADIX;
            let mut f = 1.0_f64;
            let s = c + r;
            while c < g && f.max(c).max(ca) < sfmax2 && r.min(g).min(ra) > sfmin2 {
                f *= RADIX;
                c *= RADIX;
                ca *= RADIX;
                r /= RADIX;
                g /= RADIX;
                ra /= RADIX;
            }
            g = c / RADIX;
            while g >= r && r.max(ra) < sfmax2 && f.min(c).min(g).min(ca) > sfmin2 {
                f /= RADIX;
                c /= RADIX;
                g /= RADIX;
                ca /= RADIX;
                r *= RADIX;
                ra *= RADIX;
            }
            if c + r >= FACTOR * s {
                continue;
            }
            if f < 1.0 && scale[i] < 1.0 && f * scale[i] <= sfmin1 {
                continue;
            }
            if f > 1.0 && scale[i] > 1.0 && scale[i] >= sfmax1 / f {
                continue;
            }
            scale[i] *= f;
            noconv = true;
            let g = 1.0 / f;
            for x in 0..N {
                if window(x) {
                    h[x][i] *= g;
                }
            }
            for x in 0..N {
                if window(x) {
                    h[i][x] *= f;
                }
            }
        }
        if !noconv {
            break;
        }
    }
    (k, l)
}

/// `crate::eig::francis_qr` on a fixed-size array (`h[j][i]` is $H_{ij}$): Francis
/// double-shift QR on the Hessenberg window `ilo..=ihi` (LAPACK `dlahqr`, eigenvalues
/// only), pushing the window's eigenvalues to `out`. The same operations in the same
/// order, written for constant-size loops: the row and column updates of a sweep run over
/// `0..N` with the active range selected by index tests, which fold once LLVM unrolls
/// them, in place of slice iterators with their bounds checks. On `dare/paper`'s closed
/// loop (order 4) this saved 1.9 k of the eigenvalues' 12 k instructions (callgrind).
#[inline(always)]
fn francis_qr<const N: usize>(
    out: &mut Vec<c64>,
    h: &mut Sq<N>,
    ilo: usize,
    ihi: usize,
) -> Result<(), LinalgError> {
    let nh = ihi - ilo + 1;
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (nh as f64 / ulp);
    let itmax = 30 * nh.max(10);
    let mut kdefl = 0usize;

    // Rows and columns i+1..=ihi have converged; the active window is l..=i.
    let mut i = ihi;
    loop {
        let mut l = ilo;
        let mut its = 0;
        let converged = loop {
            if its > itmax {
                break false;
            }
            // Look for a single negligible subdiagonal entry.
            let mut k = i;
            while k > l {
                let sub = h[k - 1][k].abs();
                if sub <= smlnum {
                    break;
                }
                let (hkk, hpp) = (h[k][k], h[k - 1][k - 1]);
                let mut tst = hpp.abs() + hkk.abs();
                if tst == 0.0 {
                    if k >= ilo + 2 {
                        tst += h[k - 2][k - 1].abs();
                    }
                    if k < ihi {
                        tst += h[k][k + 1].abs();
                    }
                }
                // Ahues & Tisseur (LAWN 122).
                if sub <= ulp * tst {
                    let sup = h[k][k - 1].abs();
                    let (ab, ba) = (sub.max(sup), sub.min(sup));
                    let diff = (hpp - hkk).abs();
                    let (aa, bb) = (hkk.abs().max(diff), hkk.abs().min(diff));
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > ilo {
                h[l - 1][l] = 0.0;
            }
            if l + 1 >= i {
                break true;
            }
            kdefl += 1;

            // Shifts: the eigenvalues of the trailing 2x2 block, or exceptional ones.
            let (h11, h12, h21, h22) = if kdefl.is_multiple_of(2 * KEXSH) {
                let s = h[i - 1][i].abs() + h[i - 2][i - 1].abs();
                let h11 = DAT1 * s + h[i][i];
                (h11, DAT2 * s, s, h11)
            } else if kdefl.is_multiple_of(KEXSH) {
                let s = h[l][l + 1].abs() + h[l + 1][l + 2].abs();
                let h11 = DAT1 * s + h[l][l];
                (h11, DAT2 * s, s, h11)
            } else {
                (h[i - 1][i - 1], h[i][i - 1], h[i - 1][i], h[i][i])
            };
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i) = if s == 0.0 {
                (0.0, 0.0, 0.0, 0.0)
            } else {
                let r = 1.0 / s;
                let (h11, h12, h21, h22) = (h11 * r, h12 * r, h21 * r, h22 * r);
                let tr = 0.5 * (h11 + h22);
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    (tr * s, rtdisc * s, tr * s, -rtdisc * s)
                } else {
                    let (a, b) = (tr + rtdisc, tr - rtdisc);
                    let r = if (a - h22).abs() <= (b - h22).abs() {
                        a
                    } else {
                        b
                    } * s;
                    (r, 0.0, r, 0.0)
                }
            };

            // Look for two consecutive small subdiagonal entries: start the bulge at m.
            let mut m = i - 2;
            let mut v = [0.0_f64; 3];
            loop {
                let hmm = h[m][m];
                let h21 = h[m][m + 1];
                let r = 1.0 / ((hmm - rt2r).abs() + rt2i.abs() + h21.abs());
                let h21s = h21 * r;
                v[0] = h21s * h[m + 1][m] + (hmm - rt1r) * ((hmm - rt2r) * r) - rt1i * (rt2i * r);
                v[1] = h21s * (hmm + h[m + 1][m + 1] - rt1r - rt2r);
                v[2] = h21s * h[m + 1][m + 2];
                let r = 1.0 / (v[0].abs() + v[1].abs() + v[2].abs());
                v[0] *= r;
                v[1] *= r;
                v[2] *= r;
                if m == l {
                    break;
                }
                let lhs = h[m - 1][m].abs() * (v[1].abs() + v[2].abs());
                let rhs =
                    ulp * v[0].abs() * (h[m - 1][m - 1].abs() + hmm.abs() + h[m + 1][m + 1].abs());
                if lhs <= rhs {
                    break;
                }
                m -= 1;
            }

            // Double-shift QR sweep: introduce the bulge at m and chase it down to i.
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    v[0] = h[k - 1][k];
                    v[1] = h[k - 1][k + 1];
                    v[2] = if nr == 3 { h[k - 1][k + 2] } else { 0.0 };
                }
                let t1 = reflector(nr, &mut v);
                if k > m {
                    h[k - 1][k] = v[0];
                    h[k - 1][k + 1] = 0.0;
                    if nr == 3 {
                        h[k - 1][k + 2] = 0.0;
                    }
                } else if m > l {
                    // Not simply a sign flip, in case v[1] and v[2] underflowed (dlahqr).
                    h[k - 1][k] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    // Rows k..k+3 of columns k..=i.
                    for (j, col) in h.iter_mut().enumerate() {
                        if j >= k && j <= i {
                            let sum = col[k] + v2 * col[k + 1] + v3 * col[k + 2];
                            col[k] -= sum * t1;
                            col[k + 1] -= sum * t2;
                            col[k + 2] -= sum * t3;
                        }
                    }
                    // Columns k..k+3 of rows l..=min(k + 3, i).
                    let last = (k + 3).min(i);
                    for r in 0..N {
                        if r >= l && r <= last {
                            let sum = h[k][r] + v2 * h[k + 1][r] + v3 * h[k + 2][r];
                            h[k][r] -= sum * t1;
                            h[k + 1][r] -= sum * t2;
                            h[k + 2][r] -= sum * t3;
                        }
                    }
                } else {
                    for (j, col) in h.iter_mut().enumerate() {
                        if j >= k && j <= i {
                            let sum = col[k] + v2 * col[k + 1];
                            col[k] -= sum * t1;
                            col[k + 1] -= sum * t2;
                        }
                    }
                    for r in 0..N {
                        if r >= l && r <= i {
                            let sum = h[k][r] + v2 * h[k + 1][r];
                            h[k][r] -= sum * t1;
                            h[k + 1][r] -= sum * t2;
                        }
                    }
                }
            }
            its += 1;
        };
        if !converged {
            let sub = h[i - 1][i].abs();
            let diag = h[i - 1][i - 1].abs() + h[i][i].abs();
            return Err(LinalgError::NoConvergence {
                method: METHOD_QR,
                iterations: its,
                residual: if diag > 0.0 { sub / diag } else { sub },
            });
        }
        if l == i {
            out.push(c64::new(h[i][i] + 0.0, 0.0));
        } else {
            let (z1, z2) = eig_2x2(h[i - 1][i - 1], h[i][i - 1], h[i - 1][i], h[i][i]);
            out.push(z1);
            out.push(z2);
        }
        kdefl = 0;
        if l == ilo {
            return Ok(());
        }
        i = l - 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    fn check<const N: usize>(a: &Sq<N>, what: &str) {
        // The general routine on slices (the public `crate::eigenvalues` now takes the
        // fixed-size path for these orders).
        let mut want = Vec::new();
        let mut work = crate::eig::EigWork::default();
        crate::eig::eigenvalues_in_place(&mut want, a.as_flattened(), N, &mut work).unwrap();
        let mut got = Vec::new();
        eigenvalues(a, &mut got).unwrap();
        let view = Mat::from_fn(N, N, |i, j| a[j][i]);
        let public = crate::eigenvalues(view.as_ref()).unwrap();
        assert_eq!(got.len(), want.len(), "{what}");
        assert_eq!(public.len(), want.len(), "{what}");
        for ((g, w), p) in got.iter().zip(&want).zip(&public) {
            assert_eq!(
                (g.re.to_bits(), g.im.to_bits()),
                (w.re.to_bits(), w.im.to_bits()),
                "{what}: {g} vs {w}"
            );
            assert_eq!(
                (p.re.to_bits(), p.im.to_bits()),
                (w.re.to_bits(), w.im.to_bits()),
                "{what} (public): {p} vs {w}"
            );
        }
    }

    fn all_shapes<const N: usize>(seed: u64) {
        let mut stream = crate::eig::tests::Stream(seed);
        let mut next = || stream.next();
        for trial in 0..20 {
            let scale = [1e-3, 1.0, 1e3, 1e150][trial % 4];
            let mut a = [[0.0; N]; N];
            for x in a.as_flattened_mut() {
                *x = scale * next();
            }
            check(&a, &format!("N = {N}, dense {trial}"));
            // Upper triangular (isolated by the balancing), Hessenberg, a zero column,
            // badly scaled rows.
            let mut t = a;
            let mut hess = a;
            for (j, col) in t.iter_mut().enumerate() {
                for (i, x) in col.iter_mut().enumerate() {
                    if i > j {
                        *x = 0.0;
                    }
                    if i > j + 1 {
                        hess[j][i] = 0.0;
                    }
                }
            }
            check(&t, &format!("N = {N}, triangular {trial}"));
            check(&hess, &format!("N = {N}, Hessenberg {trial}"));
            let mut z = a;
            z[0] = [0.0; N];
            check(&z, &format!("N = {N}, zero column {trial}"));
            let mut bad = a;
            for (j, col) in bad.iter_mut().enumerate() {
                for (i, x) in col.iter_mut().enumerate() {
                    *x *= 2f64.powi(8 * (i as i32 - j as i32));
                }
            }
            check(&bad, &format!("N = {N}, badly scaled {trial}"));
        }
        // Rotation blocks (complex pairs), a Jordan block, the zero matrix.
        let mut rot = [[0.0; N]; N];
        for k in 0..N {
            rot[k][k] = 0.9;
            if k + 1 < N && k % 2 == 0 {
                rot[k + 1][k] = -0.4;
                rot[k][k + 1] = 0.4;
            }
        }
        check(&rot, &format!("N = {N}, rotations"));
        let mut jordan = [[0.0; N]; N];
        for k in 0..N {
            jordan[k][k] = 0.5;
            if k + 1 < N {
                jordan[k + 1][k] = 1.0;
            }
        }
        check(&jordan, &format!("N = {N}, Jordan"));
        check(&[[0.0; N]; N], &format!("N = {N}, zero"));
    }

    #[test]
    fn same_bits_as_the_general_routine() {
        // Tolerance: none (the same operations in the same order).
        all_shapes::<1>(1);
        all_shapes::<2>(2);
        all_shapes::<3>(3);
        all_shapes::<4>(4);
        all_shapes::<5>(5);
        all_shapes::<6>(6);
        all_shapes::<7>(7);
        all_shapes::<8>(8);
    }
}

//! Eigenvalues of a real matrix of order up to [`MAX_ORDER`](super::MAX_ORDER), on stack
//! arrays: the small-order algorithm of `crate::eig` (LAPACK `dgebal` balancing,
//! `dgehd2` Hessenberg reduction, `dlahqr` Francis double-shift QR, `dlanv2` 2x2
//! standardization), copied with the order a compile-time constant so that the index
//! arithmetic folds and the workspace lives on the stack. Same operations in the same
//! order, hence the same bits as `crate::eig::eigenvalues` (tested).

use super::Sq;
use crate::LinalgError;
use faer::c64;

/// Name of the method in [`LinalgError::NoConvergence`] (as in `crate::eig`).
const METHOD_QR: &str = "eigenvalues (Francis QR)";
/// Iterations between exceptional shifts (`KEXSH` in `dlahqr`).
const KEXSH: usize = 10;
/// Exceptional-shift coefficients (`DAT1`, `DAT2` in `dlahqr`).
const DAT1: f64 = 0.75;
const DAT2: f64 = -0.4375;

/// Eigenvalues of the finite matrix `a` into `out` (cleared first), sorted as by
/// `crate::eig::eigenvalues`: decreasing modulus, then real part, then imaginary part.
pub(crate) fn eigenvalues<const N: usize>(
    a: &Sq<N>,
    out: &mut Vec<c64>,
) -> Result<(), LinalgError> {
    out.clear();
    if N == 0 {
        return Ok(());
    }
    let mut hm = *a;
    let h = hm.as_flattened_mut();
    let mut scale = [0.0; N];
    let mut v = [0.0; N];
    let mut w = [0.0; N];
    let n = N;
    let (ilo, ihi) = balance::<N>(h, &mut scale);
    for j in (0..ilo).chain(ihi + 1..n) {
        out.push(c64::new(h[j + j * n] + 0.0, 0.0));
    }
    if ilo == ihi {
        out.push(c64::new(h[ilo + ilo * n] + 0.0, 0.0));
    } else {
        hessenberg::<N>(h, ilo, ihi, &mut v, &mut w);
        francis_qr::<N>(out, h, ilo, ihi)?;
    }
    sort_small(out, &mut scale);
    Ok(())
}

/// `sqrt(a^2 + b^2)`, by the plain formula when no intermediate can over- or underflow.
#[inline(always)]
fn lapy2(a: f64, b: f64) -> f64 {
    // Below TINY the squares may have lost bits to gradual underflow.
    const TINY: f64 = f64::MIN_POSITIVE / f64::EPSILON;
    let s = a * a + b * b;
    if (TINY..=f64::MAX).contains(&s) {
        s.sqrt()
    } else {
        a.hypot(b)
    }
}

/// Euclidean norm of a short vector, rescaled only when the plain sum of squares is unsafe.
#[inline]
fn norm2(x: &[f64]) -> f64 {
    const TINY: f64 = f64::MIN_POSITIVE / f64::EPSILON;
    let s: f64 = x.iter().map(|v| v * v).sum();
    if (TINY..=f64::MAX).contains(&s) {
        return s.sqrt();
    }
    let big = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if big == 0.0 {
        return 0.0;
    }
    let t: f64 = x.iter().map(|v| (v / big) * (v / big)).sum();
    big * t.sqrt()
}

/// Euclidean norm and largest absolute value of a sequence, safe from over- and underflow.
fn norm_and_max(x: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let big = x.clone().fold(0.0_f64, |m, v| m.max(v.abs()));
    if big == 0.0 {
        return (0.0, 0.0);
    }
    let t: f64 = x.map(|v| (v / big) * (v / big)).sum();
    (big * t.sqrt(), big)
}

/// Modulus of an eigenvalue as used for sorting.
#[inline]
fn modulus(z: &c64) -> f64 {
    if z.im == 0.0 {
        z.re.abs()
    } else {
        lapy2(z.re, z.im)
    }
}

/// The sort order of [`eigenvalues`]: decreasing modulus, real part, imaginary part.
fn order(x: &c64, mx: f64, y: &c64, my: f64) -> std::cmp::Ordering {
    my.total_cmp(&mx)
        .then(y.re.total_cmp(&x.re))
        .then(y.im.total_cmp(&x.im))
}

/// Insertion sort by [`order`], with the moduli computed once into `moduli`.
fn sort_small(out: &mut [c64], moduli: &mut [f64]) {
    let n = out.len();
    for (m, z) in moduli[..n].iter_mut().zip(out.iter()) {
        *m = modulus(z);
    }
    for i in 1..n {
        let (z, mz) = (out[i], moduli[i]);
        let mut j = i;
        while j > 0 && order(&z, mz, &out[j - 1], moduli[j - 1]).is_lt() {
            out[j] = out[j - 1];
            moduli[j] = moduli[j - 1];
            j -= 1;
        }
        out[j] = z;
        moduli[j] = mz;
    }
}

/// Balances `h` in place (LAPACK `dgebal`, job `'B'`), for eigenvalues only.
///
/// Permutes rows and columns that isolate eigenvalues to the bottom and top, then scales
/// the remaining window `ilo..=ihi` by powers of two until its row and column 2-norms are
/// comparable. Returns `(ilo, ihi)`: every diagonal entry outside the window is an
/// eigenvalue, and the window holds the others. Only the window is scaled, since nothing
/// outside it is read afterwards. `scale` (length `n`) is scratch.
fn balance<const N: usize>(h: &mut [f64], scale: &mut [f64]) -> (usize, usize) {
    let n = N;
    let swap = |h: &mut [f64], i: usize, j: usize, k: usize, l: usize| {
        // Columns i and j in rows 0..=l, rows i and j in columns k..n.
        for r in 0..=l {
            h.swap(r + i * n, r + j * n);
        }
        for c in k..n {
            h.swap(i + c * n, j + c * n);
        }
    };
    let (mut k, mut l) = (0usize, n - 1);
    // Rows with no off-diagonal entry in columns 0..=l: push down.
    loop {
        let found = (0..=l)
            .rev()
            .find(|&i| (0..=l).all(|j| j == i || h[i + j * n] == 0.0));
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
        let found = (k..=l).find(|&j| (k..=l).all(|i| i == j || h[i + j * n] == 0.0));
        let Some(j) = found else { break };
        if j != k {
            swap(h, j, k, k, l);
        }
        k += 1;
    }
    if k == l {
        return (k, l);
    }

    // Scaling by powers of two (LAPACK 3.5+ dgebal, 2-norm version).
    const RADIX: f64 = 2.0;
    const FACTOR: f64 = 0.95;
    let sfmin1 = f64::MIN_POSITIVE / f64::EPSILON;
    let sfmax1 = 1.0 / sfmin1;
    let sfmin2 = sfmin1 * RADIX;
    let sfmax2 = 1.0 / sfmin2;
    scale[k..=l].fill(1.0);
    loop {
        let mut noconv = false;
        for i in k..=l {
            // Sums of squares first: when the column and row norms are within a factor
            // of two of each other (the common case) nothing is scaled and no square
            // root is needed.
            const TINY: f64 = f64::MIN_POSITIVE / f64::EPSILON;
            let col = &h[k + i * n..=l + i * n];
            let c2: f64 = col.iter().map(|v| v * v).sum();
            let r2: f64 = (k..=l).map(|j| h[i + j * n] * h[i + j * n]).sum();
            let safe = (TINY..=f64::MAX).contains(&c2) && (TINY..=f64::MAX).contains(&r2);
            if safe && c2 >= 0.25 * r2 && 0.25 * c2 < r2 {
                continue;
            }
            let (mut c, mut ca) = norm_and_max(col.iter().copied());
            let (mut r, mut ra) = norm_and_max((k..=l).map(|j| h[i + j * n]));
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
            for j in k..=l {
                h[i + j * n] *= g;
            }
            for x in &mut h[k + i * n..=l + i * n] {
                *x *= f;
            }
        }
        if !noconv {
            break;
        }
    }
    (k, l)
}

/// Reduces the window `ilo..=ihi` of `h` to upper Hessenberg form by Householder
/// similarity transformations (LAPACK `dgehd2`), applied to the window only.
///
/// `v` and `w` (length `n`) are scratch. Entries below the subdiagonal are set to zero.
fn hessenberg<const N: usize>(h: &mut [f64], ilo: usize, ihi: usize, v: &mut [f64], w: &mut [f64]) {
    let n = N;
    for k in ilo..ihi.saturating_sub(1) {
        // Reflector I - tau u u' with u = [1; v[k+2..=ihi]] mapping h[k+1..=ihi, k] to
        // beta e_1.
        let col = k * n;
        let alpha = h[k + 1 + col];
        let xnorm = norm2(&h[k + 2 + col..=ihi + col]);
        if xnorm == 0.0 {
            continue;
        }
        let beta = -lapy2(alpha, xnorm).copysign(alpha);
        let tau = (beta - alpha) / beta;
        let inv = 1.0 / (alpha - beta);
        v[k + 1] = 1.0;
        for i in k + 2..=ihi {
            v[i] = h[i + col] * inv;
            h[i + col] = 0.0;
        }
        h[k + 1 + col] = beta;
        let u = &v[k + 1..=ihi];

        // From the left: rows k+1..=ihi, columns k+1..=ihi.
        for j in k + 1..=ihi {
            let cj = &mut h[k + 1 + j * n..=ihi + j * n];
            let s: f64 = cj.iter().zip(u).map(|(x, y)| x * y).sum::<f64>() * tau;
            for (x, y) in cj.iter_mut().zip(u) {
                *x -= s * y;
            }
        }
        // From the right: rows ilo..=ihi, columns k+1..=ihi.
        let w = &mut w[ilo..=ihi];
        w.fill(0.0);
        for (j, uj) in (k + 1..=ihi).zip(u) {
            for (wi, x) in w.iter_mut().zip(&h[ilo + j * n..=ihi + j * n]) {
                *wi += x * uj;
            }
        }
        for (j, uj) in (k + 1..=ihi).zip(u) {
            let s = tau * uj;
            for (x, wi) in h[ilo + j * n..=ihi + j * n].iter_mut().zip(w.iter()) {
                *x -= wi * s;
            }
        }
    }
}

/// Householder reflector of order 2 or 3 (LAPACK `dlarfg`): overwrites `v` with
/// `[beta, u_2, u_3]` such that `(I - tau u u') v_in = beta e_1` with `u_1 = 1`; returns
/// `tau` (0 when no reflection is needed).
#[inline(always)]
fn reflector(nr: usize, v: &mut [f64; 3]) -> f64 {
    const TINY: f64 = f64::MIN_POSITIVE / f64::EPSILON;
    let alpha = v[0];
    if v[1] == 0.0 && v[2] == 0.0 {
        return 0.0;
    }
    // One square root when the sum of squares is safe (the common case).
    let s = alpha * alpha + v[1] * v[1] + v[2] * v[2];
    let norm = if (TINY..=f64::MAX).contains(&s) {
        s.sqrt()
    } else {
        let xnorm = if nr == 3 {
            v[1].hypot(v[2])
        } else {
            v[1].abs()
        };
        alpha.hypot(xnorm)
    };
    let beta = -norm.copysign(alpha);
    let tau = (beta - alpha) / beta;
    let inv = 1.0 / (alpha - beta);
    v[1] *= inv;
    v[2] *= inv;
    v[0] = beta;
    tau
}

/// Francis double-shift QR on the Hessenberg window `ilo..=ihi` of `h` (LAPACK `dlahqr`,
/// eigenvalues only); pushes the window's eigenvalues to `out`.
fn francis_qr<const N: usize>(
    out: &mut Vec<c64>,
    h: &mut [f64],
    ilo: usize,
    ihi: usize,
) -> Result<(), LinalgError> {
    let n = N;
    let at = |i: usize, j: usize| i + j * n;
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
                let sub = h[at(k, k - 1)].abs();
                if sub <= smlnum {
                    break;
                }
                let (hkk, hpp) = (h[at(k, k)], h[at(k - 1, k - 1)]);
                let mut tst = hpp.abs() + hkk.abs();
                if tst == 0.0 {
                    if k >= ilo + 2 {
                        tst += h[at(k - 1, k - 2)].abs();
                    }
                    if k < ihi {
                        tst += h[at(k + 1, k)].abs();
                    }
                }
                // Ahues & Tisseur (LAWN 122): compare the subdiagonal with the
                // perturbation it causes in the eigenvalues of the trailing 2x2 block.
                if sub <= ulp * tst {
                    let sup = h[at(k - 1, k)].abs();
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
                h[at(l, l - 1)] = 0.0;
            }
            if l + 1 >= i {
                break true;
            }
            kdefl += 1;

            // Shifts: the eigenvalues of the trailing 2x2 block, or exceptional ones.
            let (h11, h12, h21, h22) = if kdefl.is_multiple_of(2 * KEXSH) {
                let s = h[at(i, i - 1)].abs() + h[at(i - 1, i - 2)].abs();
                let h11 = DAT1 * s + h[at(i, i)];
                (h11, DAT2 * s, s, h11)
            } else if kdefl.is_multiple_of(KEXSH) {
                let s = h[at(l + 1, l)].abs() + h[at(l + 2, l + 1)].abs();
                let h11 = DAT1 * s + h[at(l, l)];
                (h11, DAT2 * s, s, h11)
            } else {
                (
                    h[at(i - 1, i - 1)],
                    h[at(i - 1, i)],
                    h[at(i, i - 1)],
                    h[at(i, i)],
                )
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
                    // Complex conjugate shifts.
                    (tr * s, rtdisc * s, tr * s, -rtdisc * s)
                } else {
                    // Real shifts: use twice the one closer to h22.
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
                let hmm = h[at(m, m)];
                let h21 = h[at(m + 1, m)];
                // First column of (H - s1 I)(H - s2 I) at row m, scaled against
                // over- and underflow.
                let r = 1.0 / ((hmm - rt2r).abs() + rt2i.abs() + h21.abs());
                let h21s = h21 * r;
                v[0] =
                    h21s * h[at(m, m + 1)] + (hmm - rt1r) * ((hmm - rt2r) * r) - rt1i * (rt2i * r);
                v[1] = h21s * (hmm + h[at(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[at(m + 2, m + 1)];
                let r = 1.0 / (v[0].abs() + v[1].abs() + v[2].abs());
                v[0] *= r;
                v[1] *= r;
                v[2] *= r;
                if m == l {
                    break;
                }
                let lhs = h[at(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let rhs = ulp
                    * v[0].abs()
                    * (h[at(m - 1, m - 1)].abs() + hmm.abs() + h[at(m + 1, m + 1)].abs());
                if lhs <= rhs {
                    break;
                }
                m -= 1;
            }

            // Double-shift QR sweep: introduce the bulge at m and chase it down to i.
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    v[0] = h[at(k, k - 1)];
                    v[1] = h[at(k + 1, k - 1)];
                    v[2] = if nr == 3 { h[at(k + 2, k - 1)] } else { 0.0 };
                }
                let t1 = reflector(nr, &mut v);
                if k > m {
                    h[at(k, k - 1)] = v[0];
                    h[at(k + 1, k - 1)] = 0.0;
                    if nr == 3 {
                        h[at(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    // Not simply a sign flip, in case v[1] and v[2] underflowed (dlahqr).
                    h[at(k, k - 1)] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    for j in k..=i {
                        let c = &mut h[at(k, j)..at(k, j) + 3];
                        let sum = c[0] + v2 * c[1] + v3 * c[2];
                        c[0] -= sum * t1;
                        c[1] -= sum * t2;
                        c[2] -= sum * t3;
                    }
                    let last = (k + 3).min(i);
                    let (left, right) = h.split_at_mut(at(0, k + 1));
                    let c0 = &mut left[at(l, k)..=at(last, k)];
                    let (c1, c2) = right.split_at_mut(n);
                    let c1 = &mut c1[l..=last];
                    let c2 = &mut c2[l..=last];
                    for ((x, y), z) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
                        let sum = *x + v2 * *y + v3 * *z;
                        *x -= sum * t1;
                        *y -= sum * t2;
                        *z -= sum * t3;
                    }
                } else {
                    for j in k..=i {
                        let c = &mut h[at(k, j)..at(k, j) + 2];
                        let sum = c[0] + v2 * c[1];
                        c[0] -= sum * t1;
                        c[1] -= sum * t2;
                    }
                    let (left, right) = h.split_at_mut(at(0, k + 1));
                    let c0 = &mut left[at(l, k)..=at(i, k)];
                    let c1 = &mut right[l..=i];
                    for (x, y) in c0.iter_mut().zip(c1.iter_mut()) {
                        let sum = *x + v2 * *y;
                        *x -= sum * t1;
                        *y -= sum * t2;
                    }
                }
            }
            its += 1;
        };
        if !converged {
            let sub = h[at(i, i - 1)].abs();
            let diag = h[at(i - 1, i - 1)].abs() + h[at(i, i)].abs();
            return Err(LinalgError::NoConvergence {
                method: METHOD_QR,
                iterations: its,
                residual: if diag > 0.0 { sub / diag } else { sub },
            });
        }
        if l == i {
            out.push(c64::new(h[at(i, i)] + 0.0, 0.0));
        } else {
            let (z1, z2) = eig_2x2(
                h[at(i - 1, i - 1)],
                h[at(i - 1, i)],
                h[at(i, i - 1)],
                h[at(i, i)],
            );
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

/// Eigenvalues of `[a b; c d]` through its standardized Schur form (LAPACK `dlanv2`):
/// either upper triangular (two real eigenvalues, returned with `im == 0.0`) or with equal
/// diagonal and off-diagonals of opposite sign (a pair `a ± i sqrt(|b| |c|)`, positive
/// imaginary part first).
fn eig_2x2(mut a: f64, mut b: f64, mut c: f64, mut d: f64) -> (c64, c64) {
    let sign = |x: f64| 1.0_f64.copysign(x);
    if c == 0.0 {
    } else if b == 0.0 {
        // Swap rows and columns.
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && sign(b) != sign(c) {
        // Already standard.
    } else {
        let temp = a - d;
        let p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * sign(b) * sign(c);
        let scale = p.abs().max(bcmax);
        let z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= 4.0 * f64::EPSILON {
            // Real eigenvalues: compute a and d without cancellation.
            let z = p + (scale.sqrt() * z.sqrt()).copysign(p);
            a = d + z;
            d -= (bcmax / z) * bcmis;
            c = 0.0;
        } else {
            // Complex or nearly equal real eigenvalues: make the diagonal equal.
            let sigma = b + c;
            let tau = lapy2(sigma, temp);
            let cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            let sn = -(p / (tau * cs)) * sign(sigma);
            let (aa, bb) = (a * cs + b * sn, -a * sn + b * cs);
            let (cc, dd) = (c * cs + d * sn, -c * sn + d * cs);
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            let mid = 0.5 * ((aa * cs + cc * sn) + (-bb * sn + dd * cs));
            a = mid;
            d = mid;
            if c != 0.0 {
                if b != 0.0 {
                    if sign(b) == sign(c) {
                        // Real after all: split the equal diagonal.
                        let p = (b.abs().sqrt() * c.abs().sqrt()).copysign(c);
                        a = mid + p;
                        d = mid - p;
                        c = 0.0;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                }
            }
        }
    }
    if c == 0.0 {
        (c64::new(a + 0.0, 0.0), c64::new(d + 0.0, 0.0))
    } else {
        // One rounding fewer than sqrt|b| sqrt|c| unless the product over- or underflows.
        let bc = b.abs() * c.abs();
        let im = if bc.is_normal() {
            bc.sqrt()
        } else {
            b.abs().sqrt() * c.abs().sqrt()
        };
        (c64::new(a + 0.0, im), c64::new(d + 0.0, -im))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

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

    fn check<const N: usize>(a: &Sq<N>, what: &str) {
        let view = Mat::from_fn(N, N, |i, j| a[j][i]);
        let want = crate::eigenvalues(view.as_ref()).unwrap();
        let mut got = Vec::new();
        eigenvalues(a, &mut got).unwrap();
        assert_eq!(got.len(), want.len(), "{what}");
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(
                (g.re.to_bits(), g.im.to_bits()),
                (w.re.to_bits(), w.im.to_bits()),
                "{what}: {g} vs {w}"
            );
        }
    }

    fn all_shapes<const N: usize>(seed: u64) {
        let mut next = stream(seed);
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

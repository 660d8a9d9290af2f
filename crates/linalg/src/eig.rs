//! Eigenvalues of a real square matrix: the $\lambda \in \mathbb{C}$ with $\det(A - \lambda I) = 0$.
//!
//! Up to order [`FRANCIS_UP_TO`] (160) the work is done here, on a contiguous column-major
//! copy and a caller-owned workspace: faer's per-call setup dominates on 4x4 matrices, and
//! up to order 160 its eigenvalue path was slower than these loops (see the constant):
//! balancing (permutation and power-of-two scaling, LAPACK `dgebal`), Householder reduction
//! to upper Hessenberg form (`dgehd2`), and the Francis double-shift implicit QR iteration
//! of LAPACK `dlahqr` with the 2x2 standardization of `dlanv2`. Above that order faer's
//! multishift QR with aggressive early deflation takes over.

use crate::dense;
use crate::{LinalgError, check};
use faer::linalg::evd::SchurParams;
use faer::{MatRef, Par, c64};

/// Orders up to which [`eigenvalues_in_place`] runs its own Francis QR rather than
/// faer's solver. faer's eigenvalue path (no balancing, unblocked Hessenberg reduction
/// and `lahqr` below order 75, multishift QR with aggressive early deflation above) was
/// slower at every order measured up to 160 (best of 20..200 on one core): random
/// matrices of order 64 take 0.45 ms here against 0.82 ms, of order 128 3.2 ms against
/// 3.6 ms, of order 160 5.6 ms against 6.3 ms, but of order 200 10.7 ms against 9.5 ms;
/// the closed loop of `dare/random_n64` 0.39 ms against 0.67 ms, of `dare/random_n128`
/// 2.6 ms against 2.7 ms.
const FRANCIS_UP_TO: usize = 160;

/// Name of the small-order method in [`LinalgError::NoConvergence`].
pub(crate) const METHOD_QR: &str = "eigenvalues (Francis QR)";
/// Name of the large-order method in [`LinalgError::NoConvergence`].
const METHOD_FAER: &str = "eigenvalues (faer)";

/// Iterations between exceptional shifts (`KEXSH` in `dlahqr`).
pub(crate) const KEXSH: usize = 10;
/// Exceptional-shift coefficients (`DAT1`, `DAT2` in `dlahqr`).
pub(crate) const DAT1: f64 = 0.75;
pub(crate) const DAT2: f64 = -0.4375;

/// Eigenvalues of a real square matrix $A$: the roots of $\det(A - \lambda I) = 0$, each
/// repeated by its algebraic multiplicity.
///
/// Corresponds to MATLAB `eig(A)` (which also balances by default). The result is sorted
/// by decreasing modulus, then decreasing real part, then decreasing imaginary part, so a
/// conjugate pair $\alpha \pm i\beta$ comes with $+\beta$ first. Exactly real eigenvalues
/// have `im == 0.0`, and the two members of a complex pair are exact conjugates.
///
/// # Errors
///
/// - [`LinalgError::Empty`] or [`LinalgError::Dimension`] if `a` is empty or not square;
/// - [`LinalgError::NonFinite`] if an entry of `a` is NaN or infinite (named `a`), or an
///   eigenvalue is beyond `f64::MAX` (named `eigenvalues(a)`, its index in the sorted
///   result as the row);
/// - [`LinalgError::NoConvergence`] if the QR iteration does not converge (method
///   `"eigenvalues (Francis QR)"`, with the iterations spent on the window that failed and
///   its last subdiagonal relative to the neighbouring diagonal entries), or faer's solver
///   fails for orders above 160 (method `"eigenvalues (faer)"`, iterations and residual
///   unknown: 0 and NaN). Neither has been observed on finite input.
///
/// # Accuracy
///
/// The computed eigenvalues are exact for a matrix $A + E$ with
/// $\lVert E \rVert \lesssim p(n)\,\varepsilon \lVert A \rVert$ (backward stability of
/// the Hessenberg QR algorithm), where the norm is that of the balanced matrix. The error
/// in a simple eigenvalue is therefore about $\varepsilon \lVert A \rVert$ times its
/// condition number; an eigenvalue in a Jordan block of size $k$ is perturbed by about
/// $\varepsilon^{1/k} \lVert A \rVert$. Eigenvalues isolated by the balancing permutation
/// (for example those of a triangular matrix) are returned exactly.
///
/// # Algorithm
///
/// Up to order 160: balancing as in LAPACK `dgebal` (Parlett & Reinsch 1969, with the
/// 2-norm criterion of James, Langou & Lowery 2014), Householder reduction to Hessenberg
/// form, and the Francis double-shift QR iteration as in LAPACK `dlahqr` (eigenvalues only;
/// Francis 1961/62; deflation criterion of Ahues & Tisseur, LAPACK Working Note 122, 1997;
/// exceptional shifts every 10 iterations without deflation; at most $30\max(10, n_w)$
/// iterations for a window of order $n_w$), with 2x2 blocks resolved by the
/// standardization of LAPACK `dlanv2` (Bai & Demmel 1993). See also Golub & Van Loan,
/// *Matrix Computations*, 4th ed., algorithms 7.4.2 and 7.5.2. Orders up to 8 run the
/// same steps on stack arrays, with the same bits and no allocation but the result's.
/// Above order 160, faer's `eigenvalues`. On all paths, a matrix whose largest entry is
/// above $2^{459}$ or below $2^{-459}$ is first scaled by a power of two into that range,
/// as LAPACK `dgeev` does (and the eigenvalues back, exactly).
///
/// # Example
///
/// ```
/// use faer::mat;
/// use lqg_linalg::eigenvalues;
///
/// // A rotation by 0.3 rad scaled by 0.9 and a real mode at -0.5.
/// let (c, s) = (0.9 * 0.3f64.cos(), 0.9 * 0.3f64.sin());
/// let a = mat![[c, -s, 1.0], [s, c, 2.0], [0.0, 0.0, -0.5]];
/// let lambda = eigenvalues(a.as_ref())?;
/// assert!((lambda[0].re - c).abs() < 1e-15 && (lambda[0].im - s).abs() < 1e-15);
/// assert_eq!(lambda[1], lambda[0].conj());
/// assert_eq!((lambda[2].re, lambda[2].im), (-0.5, 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn eigenvalues(a: MatRef<'_, f64>) -> Result<Vec<c64>, LinalgError> {
    let n = check::square("a", a)?;
    check::finite("a", a)?;
    if let Some(small) = crate::small::eig::eigenvalues_of(a) {
        return small;
    }
    let a = dense::to_vec(a);
    let mut out = Vec::with_capacity(n);
    let mut work = EigWork::default();
    eigenvalues_in_place(&mut out, &a, n, &mut work)?;
    Ok(out)
}

/// The scratch of [`eigenvalues_in_place`], for callers that solve repeatedly.
#[derive(Default)]
pub(crate) struct EigWork {
    /// Up to [`FRANCIS_UP_TO`], the copy of the matrix and three vectors (`n * n + 3 * n`
    /// entries); above it, the real and imaginary parts faer writes (`2 * n`).
    f: Vec<f64>,
    /// faer's scratch above [`FRANCIS_UP_TO`].
    faer: dense::KeptScratch,
}

/// Eigenvalues of the `n x n` matrix stored column-major in `a`, written to `out` (cleared
/// first) in the order of [`eigenvalues`].
///
/// `work` is scratch, sized on first use, after which repeated calls of the same order
/// (or, above [`FRANCIS_UP_TO`], of no larger order) do not allocate (`out` needs
/// capacity `n`). The input must be finite (unchecked).
pub(crate) fn eigenvalues_in_place(
    out: &mut Vec<c64>,
    a: &[f64],
    n: usize,
    work: &mut EigWork,
) -> Result<(), LinalgError> {
    debug_assert_eq!(a.len(), n * n);
    out.clear();
    if n == 0 {
        return Ok(());
    }
    if n > FRANCIS_UP_TO {
        let k = range_exponent(max_abs(a));
        if k == 0 {
            faer_eigenvalues(out, MatRef::from_column_major_slice(a, n, n), work)?;
        } else {
            // Only for entries out of range: a scaled copy (allocated).
            let mut scaled = a.to_vec();
            scale_entries(&mut scaled, k);
            faer_eigenvalues(out, MatRef::from_column_major_slice(&scaled, n, n), work)?;
        }
        // Unstable, so in place (the stable sort takes a heap buffer above 4 kB, order
        // 256): `order` is total, ties are equal bits, so the result is the same.
        out.sort_unstable_by(|x, y| order(x, modulus(x), y, modulus(y)));
        if k != 0 {
            unscale_eigenvalues(out, k)?;
        }
        return Ok(());
    }
    let work = &mut work.f;
    let need = n * n + 3 * n;
    if work.len() < need {
        work.resize(need, 0.0);
    }
    let (h, rest) = work.split_at_mut(n * n);
    let (scale, rest) = rest.split_at_mut(n);
    let (v, rest) = rest.split_at_mut(n);
    let w = &mut rest[..n];
    h.copy_from_slice(a);
    if n < dense::FAER_THRESHOLD {
        return francis_eigenvalues(out, h, n, scale, v, w);
    }
    faer::traits::pulp::Arch::new().dispatch(Francis {
        out,
        h,
        n,
        scale,
        v,
        w,
    })
}

/// [`francis_eigenvalues`] compiled for the best instruction set of the machine (pulp's
/// runtime dispatch, as faer's kernels), for orders from [`dense::FAER_THRESHOLD`] on: VEX
/// encoding and four-wide loops took the closed loop of `dare/random_n64` from 0.39 ms
/// to 0.34 ms (best of 200). The same operations in the same order (Rust never contracts
/// a product and a sum into an FMA), so the same bits as the baseline build.
struct Francis<'a> {
    out: &'a mut Vec<c64>,
    h: &'a mut [f64],
    n: usize,
    scale: &'a mut [f64],
    v: &'a mut [f64],
    w: &'a mut [f64],
}

impl faer::traits::pulp::WithSimd for Francis<'_> {
    type Output = Result<(), LinalgError>;
    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) -> Self::Output {
        francis_eigenvalues(self.out, self.h, self.n, self.scale, self.v, self.w)
    }
}

/// The small-order algorithm on the `n x n` column-major matrix `h` (overwritten), with
/// scratch `scale`, `v`, `w` of length `n` each: balancing, Hessenberg reduction, Francis
/// QR, sorting. `out` must be empty.
///
/// Always inlined into its two callers. `crate::small::eig` does not call it: it runs the
/// same steps on a fixed-size array (its own copies of [`balance`] and [`francis_qr`],
/// this [`hessenberg`] and [`sort_small`]), with the same operations, hence the same
/// bits (tested there); a change to the algorithm here must be made there too.
#[inline(always)]
pub(crate) fn francis_eigenvalues(
    out: &mut Vec<c64>,
    h: &mut [f64],
    n: usize,
    scale: &mut [f64],
    v: &mut [f64],
    w: &mut [f64],
) -> Result<(), LinalgError> {
    let k = range_exponent(max_abs(h));
    if k != 0 {
        scale_entries(h, k);
    }
    let (ilo, ihi) = balance(h, n, scale);
    for j in (0..ilo).chain(ihi + 1..n) {
        out.push(c64::new(h[j + j * n] + 0.0, 0.0));
    }
    if ilo == ihi {
        out.push(c64::new(h[ilo + ilo * n] + 0.0, 0.0));
    } else {
        hessenberg(h, n, ilo, ihi, v, w);
        francis_qr(out, h, n, ilo, ihi)?;
    }
    sort_small(out, scale);
    if k != 0 {
        unscale_eigenvalues(out, k)?;
    }
    Ok(())
}

/// Shifts per multishift QR sweep: faer's default, capped at [`MAX_SHIFTS`].
extern "C" fn shift_count(dim: usize, active: usize) -> usize {
    let faer_default = <SchurParams as faer::Auto<f64>>::auto().recommended_shift_count;
    faer_default(dim, active).min(MAX_SHIFTS)
}

/// Aggressive-early-deflation window: faer's default, capped at [`MAX_SHIFTS`].
extern "C" fn deflation_window(dim: usize, active: usize) -> usize {
    let faer_default = <SchurParams as faer::Auto<f64>>::auto().recommended_deflation_window;
    faer_default(dim, active).min(MAX_SHIFTS)
}

/// Cap on faer's shift count and deflation window (its defaults are 32 and $n/\log_2 n$
/// for orders 150..590). For eigenvalues only, fewer and smaller sweeps are faster here:
/// order 256, best of 8 under load, 19.0-20.7 ms with the defaults, 14.4-16.7 ms with
/// 8..16 shifts and windows; order 400: 92-95 ms against 78-81 ms with 16. Measured
/// again once faer's kernels no longer left the vector registers dirty (closed loop of
/// `dare/random_n256`, best of 20 interleaved rounds under load 4.7 on 2 cores): the
/// window is what counts, 11.5-11.6 ms with a cap of 16, 10.3 ms with 10 (8: 10.1-10.3,
/// 12: 10.4-10.5; 10 shifts with a window of 16: 11.5); order 400: 27.4 ms with 10
/// against 27.5 with 16. Callgrind, `dare/random_n256`: 623.4 M against 613.5 M
/// instructions a call.
const MAX_SHIFTS: usize = 10;

/// faer's parameters for [`faer_eigenvalues`]: its defaults with the capped shift count
/// and deflation window.
fn faer_params() -> faer::Spec<faer::linalg::evd::EvdParams, f64> {
    let mut params = <faer::linalg::evd::EvdParams as faer::Auto<f64>>::auto();
    params.schur.recommended_shift_count = shift_count;
    params.schur.recommended_deflation_window = deflation_window;
    faer::Spec::new(params)
}

/// Eigenvalues by faer (Hessenberg reduction, multishift QR with aggressive early
/// deflation, eigenvalues only), sequential, appended to `out` unsorted; the real and
/// imaginary parts and faer's scratch in `work`, kept for the next call.
fn faer_eigenvalues(
    out: &mut Vec<c64>,
    a: MatRef<'_, f64>,
    work: &mut EigWork,
) -> Result<(), LinalgError> {
    use faer::dyn_stack::MemStack;
    use faer::linalg::evd::{self, ComputeEigenvectors};
    let n = a.nrows();
    let params = faer_params();
    let no = ComputeEigenvectors::No;
    let req = evd::evd_scratch::<f64>(n, no, no, Par::Seq, params);
    let EigWork { f, faer } = work;
    let buf = faer.get(req);
    if f.len() < 2 * n {
        f.resize(2 * n, 0.0);
    }
    let (re, im) = f[..2 * n].split_at_mut(n);
    evd::evd_real(
        a,
        faer::ColMut::from_slice_mut(re).as_diagonal_mut(),
        faer::ColMut::from_slice_mut(im).as_diagonal_mut(),
        None,
        None,
        Par::Seq,
        MemStack::new(buf),
        params,
    )
    .map_err(|_| LinalgError::NoConvergence {
        method: METHOD_FAER,
        iterations: 0,
        residual: f64::NAN,
    })?;
    dense::end_faer_simd();
    out.extend(
        re.iter()
            .zip(im.iter())
            .map(|(&x, &y)| c64::new(x + 0.0, y + 0.0)),
    );
    Ok(())
}

/// The power of two `2^k` by which the QR iteration sees the matrix with largest entry
/// `top` (finite): 1 (`k = 0`) when `top` lies in `[2^-459, 2^459]`, else the one that
/// brings `top` to about an end of that range. LAPACK `dgeev` scales into
/// `[sqrt(safmin) / eps, eps / sqrt(safmin)]` (about `2^±459`) the same way, there by
/// the exact ratio: nearer `f64::MAX` the iteration overflows (faer's solver, above order
/// 160, failed an internal assertion from entries of about 1e307, and the Francis QR did
/// not converge), and nearer the subnormals its tests lose digits. A power of two keeps
/// the entries exact (but for those it makes subnormal, below `2^-1000` of the largest).
#[inline(always)]
pub(crate) fn range_exponent(top: f64) -> i32 {
    const HIGH: f64 = crate::expm::pow2(459);
    const LOW: f64 = crate::expm::pow2(-459);
    if top > HIGH {
        458 - top.log2().floor() as i32
    } else if top > 0.0 && top < LOW {
        -458 - top.log2().floor() as i32
    } else {
        0
    }
}

/// The largest modulus of the entries of `a` (finite).
#[inline(always)]
pub(crate) fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// Scales `a` by `2^k` in place ([`range_exponent`]).
#[inline(always)]
pub(crate) fn scale_entries(a: &mut [f64], k: i32) {
    for x in a {
        *x = crate::expm::scale_pow2(*x, k);
    }
}

/// Undoes [`range_exponent`]'s `2^k` on the eigenvalues `out` (exact, but for those that
/// become subnormal); an eigenvalue beyond `f64::MAX` is a [`LinalgError::NonFinite`]
/// named `eigenvalues(a)` (its index in `out` as the row).
#[inline(always)]
pub(crate) fn unscale_eigenvalues(out: &mut [c64], k: i32) -> Result<(), LinalgError> {
    for (row, z) in out.iter_mut().enumerate() {
        let (re, im) = (
            crate::expm::scale_pow2(z.re, -k),
            crate::expm::scale_pow2(z.im, -k),
        );
        if !(re.is_finite() && im.is_finite()) {
            return Err(LinalgError::NonFinite {
                name: "eigenvalues(a)",
                row,
                col: 0,
                value: if re.is_finite() { im } else { re },
            });
        }
        *z = c64::new(re, im);
    }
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
pub(crate) fn norm_and_max(x: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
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
pub(crate) fn sort_small(out: &mut [c64], moduli: &mut [f64]) {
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
///
/// `crate::small::eig::balance` is a copy on fixed-size arrays (same operations).
#[inline(always)]
fn balance(h: &mut [f64], n: usize, scale: &mut [f64]) -> (usize, usize) {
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

    scale_window(h, n, k, l, scale);
    (k, l)
}

/// The scaling of [`balance`] (LAPACK 3.5+ `dgebal`, 2-norm version) on the window
/// `k..=l` of `h`: rows and columns by powers of two until their 2-norms are comparable,
/// `h` overwritten with $D^{-1} H D$ and $D$ (on `k..=l`) in `scale`.
#[inline(always)]
pub(crate) fn scale_window(h: &mut [f64], n: usize, k: usize, l: usize, scale: &mut [f64]) {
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
}

/// Reduces the window `ilo..=ihi` of `h` to upper Hessenberg form by Householder
/// similarity transformations (LAPACK `dgehd2`), applied to the window only.
///
/// `v` and `w` (length `n`) are scratch. Entries below the subdiagonal are set to zero.
#[inline(always)]
pub(crate) fn hessenberg(
    h: &mut [f64],
    n: usize,
    ilo: usize,
    ihi: usize,
    v: &mut [f64],
    w: &mut [f64],
) {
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

        // From the left: rows k+1..=ihi, columns k+1..=ihi. From order 16 on, four
        // columns at a time: their dot products with u are independent chains of
        // additions, each in the order (and with the bits) of the one-column loop.
        let rows = k + 1..=ihi;
        let mut j = k + 1;
        if n >= 16 {
            let zero: f64 = core::iter::empty::<f64>().sum();
            while j + 3 <= ihi {
                let block = &mut h[j * n..(j + 4) * n];
                let (c0, rest) = block.split_at_mut(n);
                let (c1, rest) = rest.split_at_mut(n);
                let (c2, c3) = rest.split_at_mut(n);
                let cols = [
                    &mut c0[rows.clone()],
                    &mut c1[rows.clone()],
                    &mut c2[rows.clone()],
                    &mut c3[rows.clone()],
                ];
                let mut s = [zero; 4];
                for (r, y) in u.iter().enumerate() {
                    for (sc, col) in s.iter_mut().zip(&cols) {
                        *sc += col[r] * y;
                    }
                }
                for (sc, col) in s.into_iter().zip(cols) {
                    let sc = sc * tau;
                    for (x, y) in col.iter_mut().zip(u) {
                        *x -= sc * y;
                    }
                }
                j += 4;
            }
        }
        for j in j..=ihi {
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
pub(crate) fn reflector(nr: usize, v: &mut [f64; 3]) -> f64 {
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
///
/// `crate::small::eig::francis_qr` is a copy on fixed-size arrays (same operations).
#[inline(always)]
fn francis_qr(
    out: &mut Vec<c64>,
    h: &mut [f64],
    n: usize,
    ilo: usize,
    ihi: usize,
) -> Result<(), LinalgError> {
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
                    // Rows k..k+2 of columns k..=i: one chunk of the column-major storage
                    // per column, each starting at row k (the remainder holds the last
                    // column's three rows), which spares the per-column index arithmetic
                    // and range checks.
                    let row3 = |c: &mut [f64]| {
                        let sum = c[0] + v2 * c[1] + v3 * c[2];
                        c[0] -= sum * t1;
                        c[1] -= sum * t2;
                        c[2] -= sum * t3;
                    };
                    let mut cols = h[at(k, k)..at(k, i) + 3].chunks_exact_mut(n);
                    for c in &mut cols {
                        row3(c);
                    }
                    let rest = cols.into_remainder();
                    if !rest.is_empty() {
                        row3(rest);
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
                    let row2 = |c: &mut [f64]| {
                        let sum = c[0] + v2 * c[1];
                        c[0] -= sum * t1;
                        c[1] -= sum * t2;
                    };
                    let mut cols = h[at(k, k)..at(k, i) + 2].chunks_exact_mut(n);
                    for c in &mut cols {
                        row2(c);
                    }
                    let rest = cols.into_remainder();
                    if !rest.is_empty() {
                        row2(rest);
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
pub(crate) fn eig_2x2(mut a: f64, mut b: f64, mut c: f64, mut d: f64) -> (c64, c64) {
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
pub(crate) mod tests {
    use super::*;
    use faer::Mat;

    const EPS: f64 = f64::EPSILON;

    /// Seeded SplitMix64 stream of uniform numbers in [-1, 1) (tests only; no dependency;
    /// small/eig.rs's tests draw from it too).
    pub(crate) struct Stream(pub(crate) u64);
    impl Stream {
        pub(crate) fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
        fn matrix(&mut self, n: usize) -> Mat<f64> {
            Mat::from_fn(n, n, |_, _| self.next())
        }
    }

    fn eig(a: &Mat<f64>) -> Vec<c64> {
        eigenvalues(a.as_ref()).expect("eigenvalues")
    }

    fn fro(a: &Mat<f64>) -> f64 {
        dense::norm_fro(&dense::to_vec(a.as_ref()))
    }

    /// Asserts that `got` is sorted by the documented order.
    fn assert_sorted(got: &[c64]) {
        for w in got.windows(2) {
            let o = order(&w[0], modulus(&w[0]), &w[1], modulus(&w[1]));
            assert!(o.is_le(), "out of order: {:?} before {:?}", w[0], w[1]);
        }
    }

    /// Checks `got` against `want` as multisets: each expected value is matched to the
    /// nearest unused computed one, within `tol`.
    fn check(got: &[c64], want: &[c64], tol: f64) {
        assert_eq!(got.len(), want.len());
        assert_sorted(got);
        let mut used = vec![false; got.len()];
        for w in want {
            let (best, dist) = got
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .map(|(k, z)| (k, (z - w).norm()))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap();
            assert!(
                dist <= tol,
                "eigenvalue {w:?}: nearest {:?} at {dist:e} > {tol:e}",
                got[best]
            );
            used[best] = true;
        }
        // Conjugate pairs are exact, positive imaginary part first; real ones have im 0.
        let mut k = 0;
        while k < got.len() {
            if got[k].im != 0.0 {
                assert!(got[k].im > 0.0, "{:?}", got[k]);
                assert_eq!(got[k + 1], got[k].conj());
                k += 2;
            } else {
                k += 1;
            }
        }
    }

    fn real(values: &[f64]) -> Vec<c64> {
        values.iter().map(|&x| c64::new(x, 0.0)).collect()
    }

    /// Companion matrix of the monic polynomial with the given roots.
    fn companion(roots: &[c64]) -> Mat<f64> {
        let n = roots.len();
        let mut p = vec![c64::new(1.0, 0.0)];
        for r in roots {
            let mut q = vec![c64::new(0.0, 0.0); p.len() + 1];
            for (k, pk) in p.iter().enumerate() {
                q[k + 1] += pk;
                q[k] -= pk * r;
            }
            p = q;
        }
        // p[k] is the coefficient of x^k; the last column is -p[0..n].
        Mat::from_fn(n, n, |i, j| {
            if j == n - 1 {
                -p[i].re
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        })
    }

    /// `S D S^-1` for a block diagonal `D` with the given real eigenvalues and pairs.
    fn similar(reals: &[f64], pairs: &[(f64, f64)], seed: u64) -> (Mat<f64>, Vec<c64>) {
        let n = reals.len() + 2 * pairs.len();
        let mut d = Mat::<f64>::zeros(n, n);
        let mut want = Vec::new();
        for (k, &(re, im)) in pairs.iter().enumerate() {
            let j = 2 * k;
            d[(j, j)] = re;
            d[(j + 1, j + 1)] = re;
            d[(j, j + 1)] = 2.0 * im;
            d[(j + 1, j)] = -0.5 * im;
            want.push(c64::new(re, im));
            want.push(c64::new(re, -im));
        }
        for (k, &x) in reals.iter().enumerate() {
            let j = 2 * pairs.len() + k;
            d[(j, j)] = x;
            want.push(c64::new(x, 0.0));
        }
        let mut rng = Stream(seed);
        let s = Mat::from_fn(n, n, |i, j| f64::from(u8::from(i == j)) + 0.3 * rng.next());
        (&s * &d * inverse(&s), want)
    }

    /// Inverse of a well-conditioned matrix through the crate's LU.
    fn inverse(s: &Mat<f64>) -> Mat<f64> {
        let n = s.nrows();
        let (lu, ratio) = dense::Lu::factor(&dense::to_vec(s.as_ref()), n);
        assert!(ratio > 1e-3, "ill-conditioned test similarity");
        let mut x = dense::to_vec(Mat::<f64>::identity(n, n).as_ref());
        lu.solve_in_place(&mut x, n);
        dense::to_mat(&x, n, n)
    }

    #[test]
    fn one_by_one_is_exact() {
        for x in [-3.5, 0.0, 1e-300, 7e200] {
            assert_eq!(eig(&Mat::from_fn(1, 1, |_, _| x)), vec![c64::new(x, 0.0)]);
        }
    }

    #[test]
    fn rotation_gives_cos_plus_minus_i_sin() {
        // Tolerance: 4 eps (the entries themselves are rounded).
        for k in 1..32 {
            let t = 0.1 * k as f64;
            let (c, s) = (t.cos(), t.sin());
            let a = faer::mat![[c, -s], [s, c]];
            let got = eig(&a);
            check(
                &got,
                &[c64::new(c, s.abs()), c64::new(c, -s.abs())],
                4.0 * EPS,
            );
        }
    }

    #[test]
    fn triangular_gives_the_diagonal_exactly() {
        // Tolerance: exact (the balancing permutation isolates every diagonal entry).
        let mut rng = Stream(11);
        for n in 1..=23 {
            let diag: Vec<f64> = (0..n).map(|_| 3.0 * rng.next()).collect();
            let upper = Mat::from_fn(n, n, |i, j| {
                if i == j {
                    diag[i]
                } else if i < j {
                    rng.next()
                } else {
                    0.0
                }
            });
            let lower = upper.transpose().to_owned();
            for a in [&upper, &lower] {
                check(&eig(a), &real(&diag), 0.0);
            }
        }
    }

    #[test]
    fn companion_matrices_give_their_roots() {
        // Tolerances: 1e-11 for the well separated roots 1..4 (condition ~ 1e3);
        // 1e-13 for the mixed case.
        let r = |x: f64| c64::new(x, 0.0);
        let cases: [(Vec<c64>, f64); 3] = [
            (vec![r(1.0), r(2.0), r(3.0), r(4.0)], 1e-11),
            (
                vec![c64::new(0.5, 0.3), c64::new(0.5, -0.3), r(-0.8), r(2.0)],
                1e-13,
            ),
            (
                vec![
                    c64::new(0.5, 0.3),
                    c64::new(0.5, -0.3),
                    c64::new(-0.2, 0.9),
                    c64::new(-0.2, -0.9),
                    r(0.1),
                ],
                1e-13,
            ),
        ];
        for (roots, tol) in cases {
            check(&eig(&companion(&roots)), &roots, tol);
        }
    }

    #[test]
    fn similarity_to_known_block_diagonal() {
        // Tolerance: 1e-12, cond(S) is about 10 and the eigenvalues are well separated.
        for seed in 0..20 {
            let (a, want) = similar(&[2.0, -1.5, 0.25], &[(0.3, 0.8), (-1.0, 0.1)], seed);
            check(&eig(&a), &want, 1e-12);
            let (a, want) = similar(&[0.9, -0.7], &[(0.5, 0.5), (-0.2, 0.6)], seed + 100);
            check(&eig(&a), &want, 1e-12);
        }
    }

    /// Entries near `f64::MAX` or near the subnormals: the QR sees the matrix scaled by a
    /// power of two into LAPACK `dgeev`'s range, and the eigenvalues come back scaled
    /// exactly. Before, the Francis QR did not converge at entries near 1e307 and faer's
    /// solver (above order 160) failed an assertion. All three paths: stack arrays, the
    /// Francis QR, faer.
    #[test]
    fn entries_near_the_ends_of_the_range_are_scaled() {
        for n in [5, 40, 200] {
            // S D S^-1 with S = I + (0.3 / sqrt n) R: cond(S) near 2 at every order.
            let pairs = [(0.3, 0.8), (-1.0, 0.1)];
            let reals: Vec<f64> = (0..n - 4)
                .map(|k| -1.5 + 3.0 * k as f64 / (n - 4) as f64)
                .collect();
            let mut d = Mat::<f64>::zeros(n, n);
            let mut want = Vec::new();
            for (k, &(re, im)) in pairs.iter().enumerate() {
                let j = 2 * k;
                d[(j, j)] = re;
                d[(j + 1, j + 1)] = re;
                d[(j, j + 1)] = im;
                d[(j + 1, j)] = -im;
                want.extend([c64::new(re, im), c64::new(re, -im)]);
            }
            for (k, &x) in reals.iter().enumerate() {
                d[(4 + k, 4 + k)] = x;
                want.push(c64::new(x, 0.0));
            }
            let mut rng = Stream(7 + n as u64);
            let c = 0.3 / (n as f64).sqrt();
            let s = Mat::from_fn(n, n, |i, j| f64::from(u8::from(i == j)) + c * rng.next());
            let a = &s * &d * inverse(&s);
            assert!(a.norm_max() < 8.0);
            for e in [1020, -1000] {
                let scaled = Mat::from_fn(n, n, |i, j| crate::expm::scale_pow2(a[(i, j)], e));
                assert!(e < 0 || scaled.norm_max() > 1e307);
                let want: Vec<c64> = want
                    .iter()
                    .map(|z| {
                        c64::new(
                            crate::expm::scale_pow2(z.re, e),
                            crate::expm::scale_pow2(z.im, e),
                        )
                    })
                    .collect();
                // As at unit scale: cond(S) about 2, eigenvalues 0.015 apart at n = 200.
                let tol = crate::expm::scale_pow2(1e-12, e);
                check(&eig(&scaled), &want, tol);
            }
        }
        // An eigenvalue beyond f64::MAX: the all-(MAX / 2) matrix has n MAX / 2.
        for n in [3, 40, 200] {
            let a = Mat::full(n, n, f64::MAX / 2.0);
            assert!(matches!(
                eigenvalues(a.as_ref()),
                Err(LinalgError::NonFinite { name: "eigenvalues(a)", row: 0, col: 0, value })
                    if value == f64::INFINITY
            ));
        }
    }

    #[test]
    fn jordan_block_within_eps_to_the_one_over_k() {
        // A Jordan block of size k behind a dense similarity: the eigenvalue splits by
        // about eps^(1/k) |A|; tolerance 10 eps^(1/k) |A|_F. The mean stays accurate
        // (trace): tolerance 100 eps |A|_F.
        for k in 2..=5 {
            let lambda = 0.7;
            let n = k + 1;
            let mut rng = Stream(k as u64);
            let j = Mat::from_fn(n, n, |r, c| {
                if r == c {
                    if r < k { lambda } else { -2.0 }
                } else if c == r + 1 && c < k {
                    1.0
                } else {
                    0.0
                }
            });
            let s = Mat::from_fn(n, n, |r, c| f64::from(u8::from(r == c)) + 0.2 * rng.next());
            let a = &s * &j * inverse(&s);
            let norm = fro(&a);
            let got = eig(&a);
            let mut want = vec![c64::new(lambda, 0.0); k];
            want.insert(0, c64::new(-2.0, 0.0));
            check(&got, &want, 10.0 * EPS.powf(1.0 / k as f64) * norm);
            let mean = got
                .iter()
                .filter(|z| (z.re - lambda).abs() < 0.5)
                .map(|z| z.re)
                .sum::<f64>()
                / k as f64;
            assert!(
                (mean - lambda).abs() <= 100.0 * EPS * norm,
                "k = {k}: mean {mean}"
            );
        }
    }

    #[test]
    fn zero_matrix_gives_zeros() {
        // Tolerance: exact.
        for n in 1..=8 {
            let got = eig(&Mat::zeros(n, n));
            assert_eq!(got, vec![c64::new(0.0, 0.0); n]);
        }
    }

    #[test]
    fn badly_scaled_matrix_is_balanced() {
        // D A D^-1 with D spanning 1e-12..1e12 has the eigenvalues of A; balancing
        // undoes D up to powers of two. Tolerance 1e-12, as for the unscaled matrix.
        let (a, want) = similar(&[2.0, -1.5, 0.25], &[(0.3, 0.8)], 7);
        let d = [1e-12, 1e6, 1.0, 1e12, 1e-6];
        let scaled = Mat::from_fn(5, 5, |i, j| d[i] * a[(i, j)] / d[j]);
        check(&eig(&scaled), &want, 1e-12);
    }

    /// Our eigenvalues of the seeded random matrices of order `n` against faer's solver:
    /// 1e-10 |A|_F, and their sum against the trace to 10 n eps |A|_F.
    fn agrees_with_faer(n: usize, seeds: std::ops::Range<u64>) {
        for seed in seeds {
            let a = Stream(1000 * n as u64 + seed).matrix(n);
            let got = eig(&a);
            let want: Vec<c64> = a.eigenvalues().unwrap();
            let norm = fro(&a);
            check(&got, &want, 1e-10 * norm);
            let sum: f64 = got.iter().map(|z| z.re).sum();
            let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
            assert!(
                (sum - trace).abs() <= 10.0 * n as f64 * EPS * norm,
                "n = {n}"
            );
        }
    }

    #[test]
    fn random_matrices_agree_with_faer() {
        // faer's solver as an independent implementation. Tolerance: 1e-10 |A|_F (random
        // matrices have well conditioned eigenvalues; any near-defective draw would show
        // as a larger gap and is not expected with these seeds). The sum must match the
        // trace to 10 n eps |A|_F.
        for n in 5..=23 {
            agrees_with_faer(n, 0..6);
        }
    }

    #[test]
    fn order_30_matches_known_spectrum() {
        // Through our Francis QR (it went through faer before FRANCIS_UP_TO; the faer
        // path is tested at order 200 below). Tolerance: 1e-10 (cond(S) about 30 at this
        // order).
        let reals: Vec<f64> = (0..20).map(|k| 1.5 - 0.13 * k as f64).collect();
        let pairs: Vec<(f64, f64)> = (0..5)
            .map(|k| (0.2 * k as f64 - 0.5, 0.3 + 0.1 * k as f64))
            .collect();
        let (a, want) = similar(&reals, &pairs, 3);
        assert_eq!(a.nrows(), 30);
        assert!(a.nrows() >= dense::FAER_THRESHOLD && a.nrows() <= FRANCIS_UP_TO);
        check(&eig(&a), &want, 1e-10);
    }

    #[test]
    fn dispatched_francis_gives_the_bits_of_the_baseline_build() {
        for n in [24, 64, 101] {
            let a = Stream(77 + n as u64).matrix(n);
            let flat = dense::to_vec(a.as_ref());
            let (mut got, mut work) = (Vec::new(), EigWork::default());
            eigenvalues_in_place(&mut got, &flat, n, &mut work).unwrap();
            let mut h = flat.clone();
            let (mut scale, mut v, mut w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let mut want = Vec::new();
            francis_eigenvalues(&mut want, &mut h, n, &mut scale, &mut v, &mut w).unwrap();
            assert_eq!(got.len(), n);
            for (x, y) in got.iter().zip(&want) {
                assert_eq!(
                    (x.re.to_bits(), x.im.to_bits()),
                    (y.re.to_bits(), y.im.to_bits())
                );
            }
        }
    }

    #[test]
    fn orders_24_to_160_agree_with_faer() {
        // Our Francis QR where it replaced faer's solver, against faer's solver (an
        // independent implementation: no balancing, faer's Hessenberg reduction, lahqr or
        // multishift QR) as in `random_matrices_agree_with_faer`, with its tolerances:
        // 1e-10 |A|_F, and the sum against the trace to 10 n eps |A|_F.
        for n in [24, 37, 64, 75, 100, 128, FRANCIS_UP_TO] {
            agrees_with_faer(n, 0..2);
        }
    }

    #[test]
    fn order_200_with_capped_shifts_matches_known_spectrum() {
        // Through the multishift QR with aggressive early deflation and the capped
        // shift count (orders from 150 on). Known spectrum; tolerance 1e-9.
        let reals: Vec<f64> = (0..150).map(|k| 1.2 - 0.015 * k as f64).collect();
        let pairs: Vec<(f64, f64)> = (0..25)
            .map(|k| (0.04 * k as f64 - 0.5, 0.2 + 0.03 * k as f64))
            .collect();
        let (a, want) = similar(&reals, &pairs, 5);
        assert_eq!(a.nrows(), 200);
        check(&eig(&a), &want, 1e-9);
    }

    #[test]
    fn sort_order_contract() {
        // Eigenvalues 2, -2, 2i, -2i, 1 + i, 1 - i, -1, 0.5 on the diagonal and in 2x2
        // rotation blocks. Exact order; values to 4 eps.
        let a = faer::mat![
            [0.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -2.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0],
        ];
        let got = eig(&a);
        let want = [
            c64::new(2.0, 0.0),
            c64::new(0.0, 2.0),
            c64::new(0.0, -2.0),
            c64::new(-2.0, 0.0),
            c64::new(1.0, 1.0),
            c64::new(1.0, -1.0),
            c64::new(-1.0, 0.0),
            c64::new(0.5, 0.0),
        ];
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).norm() <= 4.0 * EPS, "{got:?}");
        }
        assert_sorted(&got);
        // Real eigenvalues are exactly real.
        for z in [got[0], got[3], got[6], got[7]] {
            assert_eq!(z.im, 0.0);
        }
    }

    #[test]
    fn closed_loop_4x4_with_two_pairs() {
        // A 4x4 nonsymmetric matrix with pairs 0.9 e^{+-0.4i} and 0.6 e^{+-1.2i} (the
        // shape of the lqg closed loop); tolerance 1e-14.
        let (a, want) = similar(
            &[],
            &[
                (0.9 * 0.4f64.cos(), 0.9 * 0.4f64.sin()),
                (0.6 * 1.2f64.cos(), 0.6 * 1.2f64.sin()),
            ],
            5,
        );
        check(&eig(&a), &want, 1e-14);
    }

    /// Above [`FRANCIS_UP_TO`], faer's path into kept buffers gives the bits of faer's
    /// eigensolver run as it allocates (a fresh scratch of the exact size and fresh
    /// `Diag`s), also when the buffers were made for a larger order.
    #[test]
    fn kept_faer_buffers_give_the_bits_of_fresh_ones() {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::linalg::evd::{self, ComputeEigenvectors};
        let mut work = EigWork::default();
        for n in [240, 170, 200] {
            let a = Stream(900 + n as u64).matrix(n);
            let mut got = Vec::new();
            faer_eigenvalues(&mut got, a.as_ref(), &mut work).unwrap();
            let params = faer_params();
            let no = ComputeEigenvectors::No;
            let mut re = faer::diag::Diag::<f64>::zeros(n);
            let mut im = faer::diag::Diag::<f64>::zeros(n);
            let mut buf = MemBuffer::new(evd::evd_scratch::<f64>(n, no, no, Par::Seq, params));
            let stack = MemStack::new(&mut buf);
            evd::evd_real(
                a.as_ref(),
                re.as_mut(),
                im.as_mut(),
                None,
                None,
                Par::Seq,
                stack,
                params,
            )
            .unwrap();
            let (re, im) = (re.column_vector(), im.column_vector());
            for (i, z) in got.iter().enumerate() {
                assert_eq!(
                    (z.re.to_bits(), z.im.to_bits()),
                    ((re[i] + 0.0).to_bits(), (im[i] + 0.0).to_bits()),
                    "n = {n}, eigenvalue {i}"
                );
            }
        }
        assert!(work.faer.is_kept() && work.f.len() == 2 * 240);
    }

    #[test]
    fn in_place_reuses_its_buffers() {
        // Same order twice: no reallocation of `work` or `out`.
        let a = dense::to_vec(Stream(9).matrix(6).as_ref());
        let (mut out, mut work) = (Vec::new(), EigWork::default());
        eigenvalues_in_place(&mut out, &a, 6, &mut work).unwrap();
        let (pw, po, first) = (work.f.as_ptr(), out.as_ptr(), out.clone());
        eigenvalues_in_place(&mut out, &a, 6, &mut work).unwrap();
        assert_eq!((work.f.as_ptr(), out.as_ptr()), (pw, po));
        assert_eq!(out, first);
        assert_eq!(work.f.len(), 6 * 6 + 3 * 6);
    }

    #[test]
    fn invalid_input_is_rejected() {
        let e = eigenvalues(Mat::<f64>::zeros(2, 3).as_ref()).unwrap_err();
        assert!(matches!(
            e,
            LinalgError::Dimension {
                name: "a",
                rows: 2,
                cols: 3,
                ..
            }
        ));
        let e = eigenvalues(Mat::<f64>::zeros(0, 0).as_ref()).unwrap_err();
        assert!(matches!(e, LinalgError::Empty { name: "a", .. }));
        let mut a = Mat::<f64>::zeros(3, 3);
        a[(1, 2)] = f64::NAN;
        let e = eigenvalues(a.as_ref()).unwrap_err();
        assert!(matches!(
            e,
            LinalgError::NonFinite {
                name: "a",
                row: 1,
                col: 2,
                ..
            }
        ));
    }
}

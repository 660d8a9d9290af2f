//! The matrix exponential, $e^A = \sum_{k \ge 0} A^k / k!$.
//!
//! Computed by scaling and squaring with a diagonal Padé approximant,
//! $e^A \approx \left(r_m(2^{-s} A)\right)^{2^s}$ with $m \in \{3, 5, 7, 9, 13\}$, choosing
//! $m$ and $s$ as in Al-Mohy & Higham (2009) from exact 1-norms of powers of $A$, so that a
//! nonnormal $A$ with a large norm but small powers is not overscaled. Triangular input gets
//! its diagonal and first off-diagonal recomputed in closed form after every squaring.
//!
//! References:
//! - N. J. Higham, "The scaling and squaring method for the matrix exponential revisited",
//!   SIAM J. Matrix Anal. Appl. 26(4):1179–1193, 2005 (Padé coefficients, $\theta_m$ of
//!   Table 2.3, the degree-13 evaluation scheme).
//! - A. H. Al-Mohy and N. J. Higham, "A new scaling and squaring algorithm for the matrix
//!   exponential", SIAM J. Matrix Anal. Appl. 31(3):970–989, 2009 (Algorithm 5.1: the
//!   $\|A^k\|^{1/k}$ bounds, the correction $\ell(A, m)$, Code Fragment 2.1 for triangular $A$).

use crate::dense::{self, Lu, Op};
use crate::{LinalgError, check, small};
use faer::{Mat, MatMut, MatRef};

/// What the scaling-and-squaring run did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExpmInfo {
    /// Degree $m$ of the diagonal Padé approximant $r_m$: 3, 5, 7, 9 or 13.
    pub pade_degree: usize,
    /// Number $s$ of squarings: $e^A \approx r_m(2^{-s} A)^{2^s}$.
    pub squarings: u32,
}

/// The result of [`expm_with_info`]: $e^A$ and how it was computed.
#[derive(Clone, Debug)]
pub struct ExpmOutput {
    /// $e^A$.
    pub value: Mat<f64>,
    /// Padé degree and number of squarings used.
    pub info: ExpmInfo,
}

/// The matrix exponential $e^A = \sum_{k \ge 0} A^k / k!$ (MATLAB `expm`).
///
/// Same as [`expm_with_info`] without the run information.
///
/// # Errors
///
/// - [`LinalgError::Empty`] if `a` has no entries, [`LinalgError::Dimension`] if it is not
///   square, [`LinalgError::NonFinite`] (named `a`) if an entry is NaN or infinite.
/// - [`LinalgError::NonFinite`] named `expm(a)` if $e^A$ overflows, e.g. `a = [[710]]`,
///   or its evaluation does (entries near `f64::MAX` that do not cancel: some triangular
///   `a` with a finite $e^A$ among them); the error carries the first non-finite entry
///   (column-major order).
///
/// # Accuracy
///
/// The Padé degree and scaling are chosen so that, in exact arithmetic, the result is
/// $e^{A + \Delta A}$ with $\|\Delta A\|_1 \le u \|A\|_1$, $u = 2^{-53}$ (Al-Mohy & Higham
/// 2009, Section 3). Rounding errors in the evaluation and the squarings are not bounded a
/// priori; the forward error is typically a modest multiple of $\kappa_{\exp}(A)\,u$ (on the
/// crate's mpmath reference cases: relative 1-norm error at most a few $10^{-16}$). Triangular
/// `a` gives a triangular result whose diagonal is `exp` of the diagonal of `a` to within one
/// rounding.
///
/// # Algorithm
///
/// Scaling and squaring with Padé approximants of degree 3, 5, 7, 9 or 13, degree and
/// scaling chosen by Algorithm 5.1 of A. H. Al-Mohy and N. J. Higham, "A new scaling and
/// squaring algorithm for the matrix exponential", SIAM J. Matrix Anal. Appl.
/// 31(3):970–989, 2009, with $\|A^k\|_1$ computed exactly (no norm estimator); the degree-13
/// approximant is evaluated with 6 products and one LU solve as in N. J. Higham, SIAM J.
/// Matrix Anal. Appl. 26(4):1179–1193, 2005. Cost for $m = 13$: $6 + s$ to $8 + s$ matrix
/// products, one LU factorization with $n$ right-hand sides, and $O(n^2)$ work per
/// matrix-vector product in the exact $\| |A|^{27} \|_1$. Orders up to 8 run the same
/// steps on stack arrays, allocation-free but for the result, giving the same bits.
///
/// # Example
///
/// The exponential of a rotation generator is a rotation:
///
/// ```
/// use faer::mat;
/// use lqg_linalg::expm;
///
/// let t = 1.3_f64;
/// let e = expm(mat![[0.0, -t], [t, 0.0]].as_ref())?;
/// let want = [[t.cos(), -t.sin()], [t.sin(), t.cos()]];
/// for i in 0..2 {
///     for j in 0..2 {
///         assert!((e[(i, j)] - want[i][j]).abs() < 1e-15);
///     }
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn expm(a: MatRef<'_, f64>) -> Result<Mat<f64>, LinalgError> {
    expm_with_info(a).map(|output| output.value)
}

/// The matrix exponential $e^A = \sum_{k \ge 0} A^k / k!$ (MATLAB `expm`), with the Padé
/// degree and the number of squarings used.
///
/// # Errors
///
/// - [`LinalgError::Empty`] if `a` has no entries, [`LinalgError::Dimension`] if it is not
///   square, [`LinalgError::NonFinite`] (named `a`) if an entry is NaN or infinite.
/// - [`LinalgError::NonFinite`] named `expm(a)` if $e^A$ overflows, e.g. `a = [[710]]`,
///   or its evaluation does (entries near `f64::MAX` that do not cancel: some triangular
///   `a` with a finite $e^A$ among them); the error carries the first non-finite entry
///   (column-major order).
///
/// # Accuracy
///
/// As for [`expm`]: in exact arithmetic the result is $e^{A + \Delta A}$ with
/// $\|\Delta A\|_1 \le 2^{-53} \|A\|_1$; the forward error is typically a modest multiple of
/// $\kappa_{\exp}(A)\,u$.
///
/// # Algorithm
///
/// Al-Mohy & Higham (2009), Algorithm 5.1, with exact $\|A^k\|_1$: the smallest degree
/// $m \in \{3, 5, 7, 9\}$ with $\max(\|A^{p}\|^{1/p}, \|A^{p+2}\|^{1/(p+2)}) \le \theta_m$
/// (for the two powers $p, p + 2$ the degree needs) and no correction
/// $\ell(A, m) = \max(\lceil \log_2(\alpha / u) / 2m \rceil, 0)$,
/// $\alpha = |c_{2m+1}|\, \| |A|^{2m+1} \|_1 / \|A\|_1$; otherwise $m = 13$ and the
/// smallest $s \ge 0$ with
/// $2^{-s} \min(\max(d_6, d_8), \max(d_8, d_{10})) \le \theta_{13} = 4.25$,
/// $d_k = \|A^k\|_1^{1/k}$, plus $\ell(2^{-s} A, 13)$. $\theta_3, \dots, \theta_9$ are from
/// Higham (2005), Table 2.3. The approximant $r_m = (V - U)^{-1}(V + U)$ is formed with one
/// LU solve; the degree-13 scheme uses $A^2, A^4, A^6$ (Higham 2005, eq. 2.11).
///
/// # Example
///
/// Zero-order hold of a double integrator: the exponential of the augmented matrix
/// $h \begin{bmatrix} 0 & 1 & 0 \\ 0 & 0 & 1 \\ 0 & 0 & 0 \end{bmatrix}$ is
/// $\begin{bmatrix} 1 & h & h^2/2 \\ 0 & 1 & h \\ 0 & 0 & 1 \end{bmatrix}$:
///
/// ```
/// use faer::mat;
/// use lqg_linalg::expm_with_info;
///
/// let h = 0.1_f64;
/// let out = expm_with_info(mat![[0.0, h, 0.0], [0.0, 0.0, h], [0.0, 0.0, 0.0]].as_ref())?;
/// let want = [[1.0, h, h * h / 2.0], [0.0, 1.0, h], [0.0, 0.0, 1.0]];
/// for i in 0..3 {
///     for j in 0..3 {
///         assert!((out.value[(i, j)] - want[i][j]).abs() < 1e-16);
///     }
/// }
/// // A nilpotent matrix has tiny powers: no scaling is needed.
/// assert_eq!(out.info.squarings, 0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn expm_with_info(a: MatRef<'_, f64>) -> Result<ExpmOutput, LinalgError> {
    let n = check::square("a", a)?;
    // Orders up to 8: the same algorithm on stack arrays (no allocation but the result),
    // with the same checks.
    if let Some(out) = small::expm::expm(a) {
        return out.map(|(value, info)| ExpmOutput { value, info });
    }
    general(a, n, |e| dense::to_mat(e, n, n)).map(|(value, info)| ExpmOutput { value, info })
}

/// $e^A$ written into `out` (MATLAB `expm`), for callers that exponentiate in a loop
/// (discretization inside a parameter sweep, gain scheduling): the same result as
/// [`expm_with_info`], bit for bit, without allocating the returned matrix. Up to order 8
/// nothing is allocated; above, the call allocates its workspace.
///
/// `out` may be any `n x n` view (for instance a block of a larger matrix); it is written
/// only when the call succeeds, and left as it was on every error.
///
/// # Errors
///
/// Those of [`expm_with_info`], and [`LinalgError::Dimension`] (named `out`) when `out`
/// is not of the shape of `a`.
///
/// # Example
///
/// The zero-order-hold blocks of a double integrator, written into a preallocated matrix:
///
/// ```
/// use faer::{Mat, mat};
/// use lqg_linalg::expm_into;
///
/// let h = 0.5_f64;
/// let mut e = Mat::<f64>::zeros(3, 3);
/// let info = expm_into(mat![[0.0, h, 0.0], [0.0, 0.0, h], [0.0, 0.0, 0.0]].as_ref(), e.as_mut())?;
/// assert_eq!((e[(0, 1)], e[(0, 2)], e[(1, 2)]), (h, h * h / 2.0, h));
/// assert_eq!(info.squarings, 0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn expm_into(a: MatRef<'_, f64>, mut out: MatMut<'_, f64>) -> Result<ExpmInfo, LinalgError> {
    let n = check::square("a", a)?;
    check::shape("out", out.as_ref(), n, n, || format!("{n}x{n} (as a)"))?;
    if let Some(info) = small::expm::expm_into(a, out.as_mut()) {
        return info;
    }
    general(a, n, |e| {
        out.copy_from(MatRef::from_column_major_slice(e, n, n))
    })
    .map(|((), info)| info)
}

/// The general kernel for a square `a` of order `n` (above the fixed-size orders), with the
/// checks of [`expm_with_info`]; `emit` receives the finite result (column-major).
fn general<T>(
    a: MatRef<'_, f64>,
    n: usize,
    emit: impl FnOnce(&[f64]) -> T,
) -> Result<(T, ExpmInfo), LinalgError> {
    check::finite("a", a)?;
    let nn = n * n;
    // One allocation for the input copy, the result and the workspace.
    let mut buf = vec![0.0; 2 * nn + work_len(n)];
    let (a_copy, rest) = buf.split_at_mut(nn);
    let (out, work) = rest.split_at_mut(nn);
    for j in 0..n {
        for i in 0..n {
            a_copy[i + j * n] = a[(i, j)];
        }
    }
    let info = expm_core(out, a_copy, n, work);
    check_result(out, n)?;
    Ok((emit(out), info))
}

/// The error of [`expm`] for a result (`n x n`, column-major) with a non-finite entry,
/// naming the first in column-major order; both kernels' last check.
#[inline(always)]
pub(crate) fn check_result(e: &[f64], n: usize) -> Result<(), LinalgError> {
    if dense::all_finite(e) {
        return Ok(());
    }
    let k = e.iter().position(|v| !v.is_finite()).unwrap_or(0);
    Err(LinalgError::NonFinite {
        name: "expm(a)",
        row: k % n,
        col: k / n,
        value: e[k],
    })
}

/// Workspace length of [`expm_core`]: nine `n x n` matrices and two vectors.
fn work_len(n: usize) -> usize {
    9 * n * n + 2 * n
}

/// θ_m for m = 3, 5, 7, 9: the largest η with backward error of r_m at most u
/// (Higham 2005, Table 2.3).
pub(crate) const THETA: [(usize, f64); 4] = [
    (3, 1.495585217958292e-2),
    (5, 2.53939833006323e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
];

/// θ_13 of Al-Mohy & Higham (2009), used with the α_p bounds (Higham 2005 has 5.37 for the
/// plain norm test).
pub(crate) const THETA_13: f64 = 4.25;

/// Padé numerator coefficients b_j = (2m - j)! / (j! (m - j)!), j = 0..=m, normalized so
/// that b_m = 1 (Higham 2005, eq. 2.3; the denominator is p_m(-x)).
pub(crate) const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
pub(crate) const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
pub(crate) const B7: [f64; 8] = [
    17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
];
pub(crate) const B9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
pub(crate) const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

/// $1 / |c_{2m+1}| = (2m)!\,(2m+1)! / (m!)^2$, the reciprocal leading coefficient of the
/// backward error series of r_m (Al-Mohy & Higham 2009, eq. 5.1), for m = 3, 5, 7, 9, 13;
/// the kernels use its logarithm, [`log2_recip_c`].
#[cfg(test)]
pub(crate) fn recip_c(m: usize) -> f64 {
    match m {
        3 => 100800.0,
        5 => 10059033600.0,
        7 => 4487938430976000.0,
        9 => 5914384781877411840000.0,
        _ => 113250775606021113483283660800000000.0,
    }
}

/// `log2(recip_c(m))`, the same values as computing it (tested), without a call to `log2`.
pub(crate) fn log2_recip_c(m: usize) -> f64 {
    match m {
        3 => 16.62113611327464,
        5 => 33.227772656854164,
        7 => 51.994974307382165,
        9 => 72.32471809893495,
        _ => 116.447004251763,
    }
}

/// Base-2 logarithm of the unit roundoff.
pub(crate) const LOG2_U: f64 = -53.0;

/// `x * 2^k`, exact unless the result is subnormal; valid for |k| up to about 2000.
pub(crate) fn scale_pow2(x: f64, k: i32) -> f64 {
    let half = k / 2;
    x * pow2(half) * pow2(k - half)
}

/// `2^k` for `-1022 <= k <= 1023`.
pub(crate) const fn pow2(k: i32) -> f64 {
    f64::from_bits(((1023 + k) as u64) << 52)
}

/// 1-norm; a NaN entry counts as infinite so that an overflowed power never passes a test.
fn norm1(a: &[f64], n: usize) -> f64 {
    let mut best = 0.0_f64;
    for col in a.chunks_exact(n) {
        let sum: f64 = col.iter().map(|x| x.abs()).sum();
        if sum.is_nan() {
            return f64::INFINITY;
        }
        best = best.max(sum);
    }
    best
}

/// Exact 1-norms of the even powers of A formed so far (`None`: not formed), and the
/// resulting values of, or upper bounds on, d_k = ||A^k||^{1/k} (submultiplicativity where
/// the power has not been formed; each d_k is also at most ||A||).
#[derive(Clone, Debug)]
pub(crate) struct PowerNorms {
    pub(crate) n1: f64,
    pub(crate) n2: f64,
    pub(crate) n4: Option<f64>,
    pub(crate) n6: Option<f64>,
    pub(crate) n8: Option<f64>,
    pub(crate) n10: Option<f64>,
    pub(crate) d4: f64,
    /// d6, formed when first needed (NaN until then: its cube root is often not).
    d6: std::cell::Cell<f64>,
    pub(crate) d8: f64,
}

impl PowerNorms {
    pub(crate) fn new(n1: f64, n2: f64) -> Self {
        let mut p = Self {
            n1,
            n2,
            n4: None,
            n6: None,
            n8: None,
            n10: None,
            d4: 0.0,
            d6: std::cell::Cell::new(f64::NAN),
            d8: 0.0,
        };
        p.d4 = p.d4_now();
        p.d8 = p.d8_now();
        p
    }

    /// d4 from the norms formed so far.
    fn d4_now(&self) -> f64 {
        match self.n4 {
            Some(n4) => n4.sqrt().sqrt(),
            None => self.n2.sqrt(),
        }
        .min(self.n1)
    }

    /// d6 from the norms formed so far.
    fn d6_now(&self) -> f64 {
        let root2 = self.n2.sqrt();
        match (self.n6, self.n4) {
            (Some(n6), _) => n6.sqrt().cbrt(),
            (None, Some(n4)) => root2.min((n4 * self.n2).sqrt().cbrt()),
            (None, None) => root2,
        }
        .min(self.n1)
    }

    /// d8 from the norms formed so far and the current d4.
    fn d8_now(&self) -> f64 {
        match (self.n8, self.n6) {
            (Some(n8), _) => n8.sqrt().sqrt().sqrt(),
            (None, Some(n6)) => self.d4.min((n6 * self.n2).sqrt().sqrt().sqrt()),
            (None, None) => self.d4,
        }
        .min(self.n1)
    }

    /// Adds ||A^4||: updates the d_k that depend on it (the others keep their values, so
    /// the result is that of recomputing all three, without the roots that cannot change).
    pub(crate) fn set_n4(&mut self, v: f64) {
        self.n4 = Some(v);
        self.d4 = self.d4_now();
        if self.n6.is_none() {
            self.d6.set(f64::NAN);
        }
        if self.n8.is_none() {
            self.d8 = self.d8_now();
        }
    }

    /// Adds ||A^6|| (see [`PowerNorms::set_n4`]).
    pub(crate) fn set_n6(&mut self, v: f64) {
        self.n6 = Some(v);
        self.d6.set(f64::NAN);
        if self.n8.is_none() {
            self.d8 = self.d8_now();
        }
    }

    /// Adds ||A^8|| (see [`PowerNorms::set_n4`]).
    pub(crate) fn set_n8(&mut self, v: f64) {
        self.n8 = Some(v);
        self.d8 = self.d8_now();
    }

    pub(crate) fn d10(&self) -> f64 {
        if let Some(n10) = self.n10 {
            return n10.powf(0.1).min(self.n1);
        }
        let mut v = self.n2.sqrt();
        if let (Some(n4), Some(n6)) = (self.n4, self.n6) {
            v = v.min((n4 * n6).powf(0.1));
        }
        if let Some(n8) = self.n8 {
            v = v.min((n8 * self.n2).powf(0.1));
        }
        v.min(self.n1)
    }

    /// d6 from the norms formed so far.
    pub(crate) fn d6(&self) -> f64 {
        let d6 = self.d6.get();
        if !d6.is_nan() {
            return d6;
        }
        let d6 = self.d6_now();
        self.d6.set(d6);
        d6
    }

    /// Whether d6 > `theta` (`Some(true)`) or d6 <= `theta` (`Some(false)`), told without
    /// d6's cube root when the norm under it is clearly on one side of `theta^6`; `None`
    /// when that is not clear (or d6 is already formed, or the norms are not finite and
    /// positive): the caller then compares d6 itself.
    ///
    /// The answer is the one d6 would give. d6 is the minimum of the root
    /// $r = \mathrm{fl}(\sqrt[3]{\mathrm{fl}(\sqrt x)})$ of $x = \|A^6\|$ (or
    /// $\mathrm{fl}(\|A^4\| \|A^2\|)$) and of values compared here directly ($\|A\|$,
    /// and $\sqrt{\|A^2\|}$ when $A^6$ is not formed). The square root is correctly
    /// rounded and the cube root within an ulp, so $r = x^{1/6} (1 + \delta)$ with
    /// $|\delta| < 10^{-15}$; `theta^6`, three products, is within $10^{-15}$ of
    /// $\theta^6$. Outside a relative band of $10^{-13}$ around it, $x^{1/6}$ is more than
    /// $10^{-14}$ away from $\theta$ and no rounding can move $r$ across.
    fn d6_side(&self, theta: f64) -> Option<bool> {
        const BAND: f64 = 1e-13;
        if !self.d6.get().is_nan() {
            return None;
        }
        let (x, other) = match (self.n6, self.n4) {
            (Some(n6), _) => (n6, self.n1),
            (None, Some(n4)) => (n4 * self.n2, self.n2.sqrt().min(self.n1)),
            (None, None) => return None,
        };
        let t2 = theta * theta;
        let t6 = t2 * t2 * t2;
        if !(x.is_finite() && x > 0.0 && t6.is_normal() && !other.is_nan()) {
            return None;
        }
        if x < t6 * (1.0 - BAND) {
            // r < theta, so d6 = min(r, other) < theta.
            Some(false)
        } else if x > t6 * (1.0 + BAND) {
            // r > theta: d6 > theta exactly when the other terms are.
            Some(other > theta)
        } else {
            None
        }
    }

    /// `self.d6() > theta`, without the cube root where [`PowerNorms::d6_side`] decides.
    fn d6_above(&self, theta: f64) -> bool {
        self.d6_side(theta).unwrap_or_else(|| self.d6() > theta)
    }

    /// `self.d6() <= theta`, without the cube root where [`PowerNorms::d6_side`] decides.
    pub(crate) fn d6_at_most(&self, theta: f64) -> bool {
        self.d6_side(theta)
            .map_or_else(|| self.d6() <= theta, |above| !above)
    }

    /// Whether η for degrees 3 and 5 (Al-Mohy & Higham 2009, η_1, η_2),
    /// `max(d4, d6)`, exceeds `theta`, without forming d6 when d4 or
    /// [`PowerNorms::d6_side`] already decides (the same answer as comparing the maximum,
    /// also for a NaN d6, which `max` skips).
    pub(crate) fn eta_low_above(&self, theta: f64) -> bool {
        self.d4 > theta || self.d6_above(theta)
    }

    /// η for degrees 7 and 9 (η_3).
    pub(crate) fn eta_mid(&self) -> f64 {
        self.d6().max(self.d8)
    }

    /// `self.eta_mid() > theta`, without d6's cube root where [`PowerNorms::d6_side`]
    /// decides (d6 is then a number, so the maximum exceeds `theta` when either does; a
    /// NaN d8, which `max` skips, compares false).
    pub(crate) fn eta_mid_above(&self, theta: f64) -> bool {
        match self.d6_side(theta) {
            Some(true) => true,
            Some(false) => self.d8 > theta,
            None => self.eta_mid() > theta,
        }
    }

    /// `self.eta_mid() <= theta` (see [`PowerNorms::eta_mid_above`]; with a NaN d8 the
    /// maximum is d6).
    pub(crate) fn eta_mid_at_most(&self, theta: f64) -> bool {
        match self.d6_side(theta) {
            Some(true) => false,
            Some(false) => self.d8 <= theta || self.d8.is_nan(),
            None => self.eta_mid() <= theta,
        }
    }

    /// η for degree 13 (η_5).
    pub(crate) fn eta_13(&self) -> f64 {
        self.eta_mid().min(self.d8.max(self.d10()))
    }
}

/// Smallest s >= 0 with 2^{-s} eta <= θ_13 (`u32::MAX` for an infinite `eta`: only to
/// compare; the count itself comes from [`squarings_13`]).
pub(crate) fn squarings_for(eta: f64) -> u32 {
    if eta <= THETA_13 {
        0
    } else {
        (eta / THETA_13).log2().ceil() as u32
    }
}

/// The squarings of the degree-13 approximant: [`squarings_for`] of a finite `eta`
/// (below `||A||_1`, so at most 1022), else (the column sums of `|A|` overflowed, and with
/// them every power norm) the smallest s with `2^{-s} ||A||_1 <= θ_13`, from
/// `log2_n1` = [`log2_norm1`]: at most 1025 + log2 n, where before the count was
/// `u32::MAX` (an overflow in `6 s`, or four billion squarings).
pub(crate) fn squarings_13(eta: f64, log2_n1: f64) -> u32 {
    if eta.is_finite() {
        squarings_for(eta)
    } else {
        (log2_n1 - THETA_13.log2()).ceil().max(0.0) as u32
    }
}

/// `log2 ||A||_1` of the column-major `n x n` `a` (finite entries) from its 1-norm `n1`:
/// `n1.log2()`, or where the column sums overflowed (`n1` infinite; the norm is below
/// `n 2^1024`), `64 + log2 ||2^{-64} A||_1`.
pub(crate) fn log2_norm1(a: &[f64], n: usize, n1: f64) -> f64 {
    if n1.is_finite() || n == 0 {
        return n1.log2();
    }
    let scaled = a
        .chunks_exact(n)
        .map(|col| col.iter().map(|x| scale_pow2(x.abs(), -64)).sum::<f64>())
        .fold(0.0, f64::max);
    64.0 + scaled.log2()
}

/// `log2 || |A|^p ||_1` for increasing `p`, by row-vector products `e' |A|^p` (exact:
/// `|A|` is nonnegative, so the 1-norm is the largest entry of `e' |A|^p`), for the
/// correction ℓ. ℓ needs the power `2m + 1`, but it often shows ℓ = 0 well before: after
/// `k` products, `|| |A|^{2m+1} || <= || |A|^k ||^q || |A|^r ||` (`2m + 1 = qk + r`), and
/// once that bound (from upper bounds on the logarithms, see [`log2_upper`]) is below the
/// limit of [`ell_zero_limit`], ℓ = 0 without the remaining products. The exit never
/// changes ℓ, only skips work; the products are a serial chain (each needs the last),
/// the latency that dominates the small orders (`expm/5x5`: 15 products, 5 with the exit).
#[derive(Debug)]
struct AbsPowers<'w> {
    /// `|A|`: `(v' |A|)_j` is the dot product of `v` with column `j`.
    abs_a: &'w [f64],
    n: usize,
    v: &'w mut [f64],
    w: &'w mut [f64],
    /// Power reached: `v = 2^{-exp} e' |A|^p`.
    p: usize,
    exp: i32,
    /// `|A|` enters the products scaled by the exact power of two `2^{-a_exp}` that
    /// brings its largest entry into `[1, 2)`, so no product overflows even for entries
    /// near `f64::MAX`; each power adds `a_exp` to `exp`.
    a_scale: f64,
    a_exp: i32,
    /// `log2_upper[k]`: an upper bound on `log2 || |A|^k ||_1` for `1 <= k <= p`
    /// (`log2_upper[0] = 0`).
    log2_upper: [f64; MAX_ABS_POWER + 1],
}

impl<'w> AbsPowers<'w> {
    fn new(abs_a: &'w [f64], n: usize, v: &'w mut [f64], w: &'w mut [f64]) -> Self {
        v.fill(1.0);
        let top = abs_a.iter().fold(0.0_f64, |m, &x| m.max(x));
        let a_exp = abs_scale_exponent(top);
        Self {
            abs_a,
            n,
            v,
            w,
            p: 0,
            exp: 0,
            a_scale: scale_pow2(1.0, -a_exp),
            a_exp,
            log2_upper: [0.0; MAX_ABS_POWER + 1],
        }
    }

    /// One more power, `v <- v' |A|`; `false` if the power is zero.
    fn step(&mut self) -> bool {
        let n = self.n;
        let mut big = 0.0_f64;
        for (wj, col) in self.w.iter_mut().zip(self.abs_a.chunks_exact(n)) {
            let s: f64 = col
                .iter()
                .zip(self.v.iter())
                .map(|(x, y)| (x * self.a_scale) * y)
                .sum();
            *wj = s;
            big = big.max(s);
        }
        std::mem::swap(&mut self.v, &mut self.w);
        self.p += 1;
        self.exp += self.a_exp;
        if big == 0.0 {
            return false;
        }
        self.log2_upper[self.p] = log2_upper(big, self.exp);
        keep_in_range(self.v, &mut self.exp, big);
        true
    }

    /// The correction ℓ(2^{-s} A, m) of Al-Mohy & Higham (2009), eq. 5.4: extra squarings
    /// needed because |A| is far from normal. `m` must not decrease between calls.
    fn ell(&mut self, m: usize, log2_norm_a: f64, s: u32) -> u32 {
        let p = 2 * m + 1;
        let limit = ell_zero_limit(m, log2_norm_a, s);
        while self.p < p {
            if self.p > 0 && power_bound(&self.log2_upper, self.p, p) <= limit {
                return 0;
            }
            if !self.step() {
                return 0;
            }
        }
        ell_from(log2_scaled_max(self.v, self.exp), m, log2_norm_a, s)
    }
}

/// The exponent `a_exp` with which `|A|` (largest entry `top`) enters the power products
/// scaled by `2^{-a_exp}`, its largest entry then in `[1, 2)`: the [`binary_exponent`] of
/// `top` (`floor(log2(top))` in exact arithmetic; the rounded `log2` reaches the next
/// integer a few ulps below a power of two), clamped to `[-1000, 1000]` (a subnormal
/// `top` gives -1000); 0 for a zero or non-finite `top`.
#[inline(always)]
pub(crate) fn abs_scale_exponent(top: f64) -> i32 {
    if top > 0.0 && top.is_finite() {
        binary_exponent(top).clamp(-1000, 1000)
    } else {
        0
    }
}

/// The unbiased exponent field of `x`: `e` with `x = 2^e (1 + f)`, `0 <= f < 1`, for a
/// positive normal `x`; -1023 for zero and subnormals.
#[inline(always)]
fn binary_exponent(x: f64) -> i32 {
    ((x.to_bits() >> 52) & 0x7ff) as i32 - 1023
}

/// Keeps the power vector `v` (largest entry `big`, not zero) in range by an exact
/// power-of-two rescaling recorded in `exp`.
#[inline(always)]
pub(crate) fn keep_in_range(v: &mut [f64], exp: &mut i32, big: f64) {
    if !(pow2(-500)..=pow2(500)).contains(&big) {
        let e = big.log2().floor() as i32;
        for x in v.iter_mut() {
            *x = scale_pow2(*x, -e);
        }
        *exp += e;
    }
}

/// `log2 (2^exp max(v))`, `-inf` for a zero vector.
#[inline(always)]
pub(crate) fn log2_scaled_max(v: &[f64], exp: i32) -> f64 {
    let big = v.iter().fold(0.0_f64, |m, &x| m.max(x));
    if big == 0.0 {
        f64::NEG_INFINITY
    } else {
        big.log2() + f64::from(exp)
    }
}

/// Largest power of `|A|` whose norm ℓ needs: `2m + 1` for `m = 13`.
pub(crate) const MAX_ABS_POWER: usize = 27;

/// An upper bound on `log2(2^exp big)` for a positive normal `big`, from its bits: with
/// `big = 2^e (1 + f)`, `0 <= f < 1`, `log2(1 + f) <= min(f log2(e), 1)`.
#[inline(always)]
pub(crate) fn log2_upper(big: f64, exp: i32) -> f64 {
    const MANTISSA: u64 = (1 << 52) - 1;
    let f = f64::from_bits((big.to_bits() & MANTISSA) | (1023 << 52)) - 1.0;
    f64::from(binary_exponent(big) + exp) + (f * std::f64::consts::LOG2_E).min(1.0)
}

/// Upper bound on `log2 || |A|^p ||_1` from the bounds `log2_upper[j]` on
/// `log2 || |A|^j ||_1`, `j <= k` (`log2_upper[0] = 0`): submultiplicativity,
/// `|| |A|^p || <= || |A|^k ||^{q} || |A|^r ||` with `p = qk + r`.
#[inline(always)]
pub(crate) fn power_bound(log2_upper: &[f64], k: usize, p: usize) -> f64 {
    let (q, r) = QUOTIENT_REMAINDER[p][k];
    f64::from(q) * log2_upper[k] + log2_upper[usize::from(r)]
}

/// `(p / k, p % k)` for `p, k <= MAX_ABS_POWER`, `k >= 1`, as [`power_bound`] needs them
/// on every step of ℓ: a table lookup in place of an integer division.
const QUOTIENT_REMAINDER: [[(u8, u8); MAX_ABS_POWER + 1]; MAX_ABS_POWER + 1] = {
    let mut t = [[(0, 0); MAX_ABS_POWER + 1]; MAX_ABS_POWER + 1];
    let mut p = 0;
    while p <= MAX_ABS_POWER {
        let mut k = 1;
        while k <= MAX_ABS_POWER {
            t[p][k] = ((p / k) as u8, (p % k) as u8);
            k += 1;
        }
        p += 1;
    }
    t
};

/// The largest bound on `log2 || |A|^{2m+1} ||_1` that proves ℓ(2^{-s} A, m) = 0 (see
/// [`ell_from`]), less a margin of 2^-30 that covers, many times over, the rounding of
/// the computed norms (relative errors of order `p n u`), so that the exact power then
/// also gives ℓ = 0: the early exit of ℓ never changes its value.
#[inline(always)]
pub(crate) fn ell_zero_limit(m: usize, log2_norm_a: f64, s: u32) -> f64 {
    LOG2_U + log2_recip_c(m) + log2_norm_a + (2 * m) as f64 * f64::from(s) - pow2(-30)
}

/// The correction ℓ(2^{-s} A, m) from `log2_abs` = log2 || |A|^{2m+1} ||_1 (`-inf` for a
/// zero power): α(2^{-s} A) = |c| || |A|^p || 2^{-ps} / (||A|| 2^{-s}).
#[inline(always)]
pub(crate) fn ell_from(log2_abs: f64, m: usize, log2_norm_a: f64, s: u32) -> u32 {
    if log2_abs == f64::NEG_INFINITY {
        return 0;
    }
    let log2_alpha = log2_abs - log2_recip_c(m) - log2_norm_a - (2 * m) as f64 * f64::from(s);
    let l = ((log2_alpha - LOG2_U) / (2 * m) as f64).ceil();
    if l > 0.0 { l as u32 } else { 0 }
}

/// `c = a * b` for `n x n` column-major matrices.
fn mul(c: &mut [f64], a: &[f64], b: &[f64], n: usize) {
    dense::gemm(c, false, 1.0, a, Op::N, b, Op::N, n, n, n);
}

/// Adds `x` to the diagonal of the `n x n` matrix `a`.
fn add_diag(a: &mut [f64], n: usize, x: f64) {
    for i in 0..n {
        a[i + i * n] += x;
    }
}

/// $e^{t_{12}}$ entry of the exponential of the 2x2 triangular $[[l_1, t], [0, l_2]]$:
/// $t (e^{l_2} - e^{l_1}) / (l_2 - l_1)$, stably as
/// $t\, e^{(l_1 + l_2)/2} \sinh(\delta) / \delta$, $\delta = (l_2 - l_1)/2$ (Higham,
/// *Functions of Matrices*, 2008, eq. 10.42).
pub(crate) fn exp_offdiag(l1: f64, l2: f64, t: f64) -> f64 {
    let ave = 0.5 * (l1 + l2);
    let delta = 0.5 * (l2 - l1);
    if ave.abs().max(delta.abs()) < f64::MAX.ln() {
        let sinch = if delta == 0.0 {
            1.0
        } else {
            delta.sinh() / delta
        };
        t * ave.exp() * sinch
    } else {
        // The product form would overflow in a factor; the result itself may not.
        t * (l2.exp() - l1.exp()) / (l2 - l1)
    }
}

/// Which triangle of A is known to be zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Shape {
    General,
    Upper,
    Lower,
    Diagonal,
}

/// Which triangle of `a` (column-major, `n x n`) holds its nonzero entries.
#[inline]
pub(crate) fn shape_of(a: &[f64], n: usize) -> Shape {
    let mut upper = true;
    let mut lower = true;
    for j in 0..n {
        for i in 0..n {
            if a[i + j * n] != 0.0 {
                upper &= i <= j;
                lower &= i >= j;
            }
        }
    }
    match (upper, lower) {
        (true, true) => Shape::Diagonal,
        (true, false) => Shape::Upper,
        (false, true) => Shape::Lower,
        (false, false) => Shape::General,
    }
}

/// Code Fragment 2.1 of Al-Mohy & Higham (2009): overwrite the diagonal and the nonzero
/// first off-diagonal of `x` with those of $e^{2^{-k} A}$ for triangular `a`.
fn fix_triangle(x: &mut [f64], a: &[f64], n: usize, shape: Shape, k: u32) {
    let k = -(k as i32);
    let diag = |i: usize| scale_pow2(a[i + i * n], k);
    for i in 0..n {
        x[i + i * n] = diag(i).exp();
    }
    for i in 0..n.saturating_sub(1) {
        let (l1, l2) = (diag(i), diag(i + 1));
        match shape {
            Shape::Upper => {
                let t = scale_pow2(a[i + (i + 1) * n], k);
                x[i + (i + 1) * n] = exp_offdiag(l1, l2, t);
            }
            Shape::Lower => {
                let t = scale_pow2(a[i + 1 + i * n], k);
                x[i + 1 + i * n] = exp_offdiag(l1, l2, t);
            }
            Shape::Diagonal | Shape::General => {}
        }
    }
}

/// The kernel: `out = e^A`, with `work` of exactly [`work_len`]`(n)` entries.
fn expm_core(out: &mut [f64], a: &[f64], n: usize, work: &mut [f64]) -> ExpmInfo {
    let nn = n * n;
    debug_assert_eq!(out.len(), nn);
    debug_assert_eq!(a.len(), nn);
    debug_assert_eq!(work.len(), work_len(n));
    if n == 0 {
        return ExpmInfo {
            pade_degree: 3,
            squarings: 0,
        };
    }
    let (mats, vecs) = work.split_at_mut(9 * nn);
    let (abs_a, mats) = mats.split_at_mut(nn);
    let (a_s, mats) = mats.split_at_mut(nn);
    let (a2, mats) = mats.split_at_mut(nn);
    let (a4, mats) = mats.split_at_mut(nn);
    let (a6, mats) = mats.split_at_mut(nn);
    let (a8, mats) = mats.split_at_mut(nn);
    let (u, mats) = mats.split_at_mut(nn);
    let (v, t) = mats.split_at_mut(nn);
    let (vec_v, vec_w) = vecs.split_at_mut(n);

    let shape = shape_of(a, n);
    let n1 = norm1(a, n);
    let log2_n1 = log2_norm1(a, n, n1);
    for (x, y) in abs_a.iter_mut().zip(a) {
        *x = y.abs();
    }
    let mut abs_powers = AbsPowers::new(abs_a, n, vec_v, vec_w);

    mul(a2, a, a, n);
    let mut p = PowerNorms::new(n1, norm1(a2, n));

    // Degrees 3 and 5: need d4, d6.
    let mut degree = 0;
    for &(m, theta) in &THETA[..2] {
        if p.eta_low_above(theta) && p.n4.is_none() {
            mul(a4, a2, a2, n);
            p.set_n4(norm1(a4, n));
        }
        if p.eta_low_above(theta) && p.d4 <= theta && p.n6.is_none() {
            mul(a6, a2, a4, n);
            p.set_n6(norm1(a6, n));
        }
        if !p.eta_low_above(theta) && abs_powers.ell(m, log2_n1, 0) == 0 {
            degree = m;
            break;
        }
    }
    // Degrees 7 and 9: need d6, d8; both evaluate with A^6.
    if degree == 0 {
        if p.n4.is_none() {
            mul(a4, a2, a2, n);
            p.set_n4(norm1(a4, n));
        }
        if p.n6.is_none() {
            mul(a6, a2, a4, n);
            p.set_n6(norm1(a6, n));
        }
        for &(m, theta) in &THETA[2..] {
            if p.eta_mid_above(theta) && p.d6_at_most(theta) && p.n8.is_none() {
                mul(a8, a4, a4, n);
                p.set_n8(norm1(a8, n));
            }
            if p.eta_mid_at_most(theta) && abs_powers.ell(m, log2_n1, 0) == 0 {
                degree = m;
                break;
            }
        }
    }

    let mut s = 0;
    match degree {
        3 | 5 | 7 | 9 => {
            let b: &[f64] = match degree {
                3 => &B3,
                5 => &B5,
                7 => &B7,
                _ => &B9,
            };
            // The degree tests may pass on bounds before a power is formed.
            if degree >= 5 && p.n4.is_none() {
                mul(a4, a2, a2, n);
            }
            if degree == 9 && p.n8.is_none() {
                mul(a8, a4, a4, n);
            }
            let powers: [&[f64]; 4] = [a2, a4, a6, a8];
            let powers = &powers[..(degree - 1) / 2];
            // t = sum b_{2k+1} A^{2k}, v = sum b_{2k} A^{2k}, k >= 1 here; identity below.
            for idx in 0..nn {
                let (mut odd, mut even) = (0.0, 0.0);
                for (k, pk) in powers.iter().enumerate() {
                    odd += b[2 * k + 3] * pk[idx];
                    even += b[2 * k + 2] * pk[idx];
                }
                t[idx] = odd;
                v[idx] = even;
            }
            add_diag(t, n, b[1]);
            add_diag(v, n, b[0]);
            mul(u, a, t, n);
        }
        _ => {
            degree = 13;
            if p.n8.is_none() && squarings_for(p.eta_13()) > 0 {
                mul(a8, a4, a4, n);
                p.set_n8(norm1(a8, n));
            }
            // eta_13 >= d8, so d10 only matters when it could lower s below s(d8).
            if squarings_for(p.eta_13()) > squarings_for(p.d8) {
                mul(t, a4, a6, n);
                p.n10 = Some(norm1(t, n));
            }
            s = squarings_13(p.eta_13(), log2_n1);
            s += abs_powers.ell(13, log2_n1, s);

            let si = s as i32;
            for (x, y) in a_s.iter_mut().zip(a) {
                *x = scale_pow2(*y, -si);
            }
            let powers_ok = [p.n2, p.n4.unwrap_or(0.0), p.n6.unwrap_or(0.0)]
                .iter()
                .all(|x| x.is_finite());
            if s > 0 && 6 * s <= 1000 && powers_ok {
                let (f2, f4, f6) = (pow2(-2 * si), pow2(-4 * si), pow2(-6 * si));
                for idx in 0..nn {
                    a2[idx] *= f2;
                    a4[idx] *= f4;
                    a6[idx] *= f6;
                }
            } else if s > 0 {
                // Powers overflowed, or their scale factors would underflow: recompute.
                mul(a2, a_s, a_s, n);
                mul(a4, a2, a2, n);
                mul(a6, a2, a4, n);
            }
            let b = &B13;
            // U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I]
            // V =    A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I
            let w = a8;
            for idx in 0..nn {
                t[idx] = b[13] * a6[idx] + b[11] * a4[idx] + b[9] * a2[idx];
                w[idx] = b[12] * a6[idx] + b[10] * a4[idx] + b[8] * a2[idx];
            }
            mul(u, a6, t, n);
            mul(v, a6, w, n);
            for idx in 0..nn {
                u[idx] += b[7] * a6[idx] + b[5] * a4[idx] + b[3] * a2[idx];
                v[idx] += b[6] * a6[idx] + b[4] * a4[idx] + b[2] * a2[idx];
            }
            add_diag(u, n, b[1]);
            add_diag(v, n, b[0]);
            mul(t, a_s, u, n);
            u.copy_from_slice(t);
        }
    }

    // r_m = (V - U)^{-1} (V + U). The θ_m keep V - U well conditioned (Higham 2005,
    // Section 2), so the pivot ratio is not checked; an exact zero pivot would show up as a
    // non-finite result.
    for idx in 0..nn {
        t[idx] = v[idx] - u[idx];
        out[idx] = v[idx] + u[idx];
    }
    let (lu, _pivot_ratio) = Lu::factor(t, n);
    lu.solve_in_place(out, n);

    let triangular = shape != Shape::General;
    if triangular {
        fix_triangle(out, a, n, shape, s);
    }
    let mut cur: &mut [f64] = out;
    let mut next: &mut [f64] = t;
    for k in (0..s).rev() {
        mul(next, cur, cur, n);
        std::mem::swap(&mut cur, &mut next);
        if triangular {
            fix_triangle(cur, a, n, shape, k);
        }
    }
    if s % 2 == 1 {
        // After an odd number of swaps the result sits in the workspace.
        next.copy_from_slice(cur);
    }
    ExpmInfo {
        pade_degree: degree,
        squarings: s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d6_side_gives_the_answers_of_the_cube_root() {
        // The predicates that skip d6's cube root against the same comparisons on d6
        // itself (formed by `eta_mid`), for norms on both sides of theta^6 and inside the
        // band around it, with and without A^6 formed, and for zero, infinite and NaN
        // norms. Tolerance: none (the same booleans).
        let mut checked = 0;
        let mut decided = 0;
        for &(_, theta) in THETA.iter() {
            let t6 = (theta * theta) * (theta * theta) * (theta * theta);
            let mut xs: Vec<f64> = [1e-300, 1e-20, 0.5, 0.99, 0.999_999_9, 1.0]
                .iter()
                .flat_map(|&f| [f * t6, t6 / f])
                .collect();
            for k in -40..=40 {
                xs.push(t6 * (1.0 + f64::from(k) * 1e-15));
                xs.push(t6 * (1.0 + f64::from(k) * 1e-12));
            }
            xs.extend([0.0, f64::INFINITY, f64::NAN, theta.powi(6), theta.powf(6.0)]);
            for &x in &xs {
                for n1 in [0.5 * theta, theta, 2.0 * theta, 1e10] {
                    for n2 in [0.25 * theta * theta, 4.0 * theta * theta, 1e20] {
                        for with_a6 in [false, true] {
                            let mut p = PowerNorms::new(n1, n2);
                            if with_a6 {
                                p.set_n4(1.0);
                                p.set_n6(x);
                            } else {
                                // The bound from ||A^4|| ||A^2||: x = n4 n2.
                                p.set_n4(x / n2);
                            }
                            decided += usize::from(p.d6_side(theta).is_some());
                            let fast = (
                                p.eta_low_above(theta),
                                p.eta_mid_above(theta),
                                p.eta_mid_at_most(theta),
                                p.d6_at_most(theta),
                            );
                            let fresh = p.clone();
                            let (d4, d6, d8) = (fresh.d4, fresh.d6(), fresh.d8);
                            let eta_mid = d6.max(d8);
                            let exact = (
                                d4 > theta || d6 > theta,
                                eta_mid > theta,
                                eta_mid <= theta,
                                d6 <= theta,
                            );
                            assert_eq!(
                                fast, exact,
                                "theta {theta} x {x:e} n1 {n1} n2 {n2} a6 {with_a6}: d6 {d6}"
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        // Most cases are decided without the root; those in the band are not.
        assert!(decided > checked / 2, "{decided} of {checked}");
    }

    /// Writes $e^A$ of the `n x n` column-major `a` to `out` and returns what the run did.
    ///
    /// `work` is grown to the needed length (`9 n^2 + 2 n`) if shorter, so repeated calls of
    /// the same order reuse it. Does not validate: a non-finite result is left in `out` for the
    /// caller to detect.
    fn expm_in_place(out: &mut [f64], a: &[f64], n: usize, work: &mut Vec<f64>) -> ExpmInfo {
        let need = work_len(n);
        if work.len() < need {
            work.resize(need, 0.0);
        }
        expm_core(out, a, n, &mut work[..need])
    }

    const EPS: f64 = f64::EPSILON;

    /// Column-major from rows.
    fn from_rows(rows: &[&[f64]]) -> Vec<f64> {
        let n = rows.len();
        let mut a = vec![0.0; n * n];
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(row.len(), n);
            for (j, x) in row.iter().enumerate() {
                a[i + j * n] = *x;
            }
        }
        a
    }

    fn run(a: &[f64], n: usize) -> (Vec<f64>, ExpmInfo) {
        let mut out = vec![0.0; n * n];
        let mut work = Vec::new();
        let info = expm_in_place(&mut out, a, n, &mut work);
        (out, info)
    }

    fn product(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
        let mut c = vec![0.0; n * n];
        mul(&mut c, a, b, n);
        c
    }

    fn identity(n: usize) -> Vec<f64> {
        let mut e = vec![0.0; n * n];
        add_diag(&mut e, n, 1.0);
        e
    }

    /// ||x - y||_1 / ||y||_1 (absolute if y = 0).
    fn rel_err(x: &[f64], y: &[f64], n: usize) -> f64 {
        let d: Vec<f64> = x.iter().zip(y).map(|(p, q)| p - q).collect();
        let ny = dense::norm1(y, n, n);
        dense::norm1(&d, n, n) / if ny > 0.0 { ny } else { 1.0 }
    }

    /// Deterministic, well-spread entries (no random generator in this crate).
    fn filled(n: usize, seed: f64, norm: f64) -> Vec<f64> {
        let a: Vec<f64> = (0..n * n).map(|i| (seed + 1.7 * i as f64).sin()).collect();
        let s = norm / dense::norm1(&a, n, n);
        a.into_iter().map(|x| x * s).collect()
    }

    /// Independent reference: Taylor series of 2^{-k} A with ||2^{-k} A|| <= 1/8 to 30
    /// terms (truncation below 1e-40), then k squarings.
    fn taylor_reference(a: &[f64], n: usize) -> Vec<f64> {
        let norm = dense::norm1(a, n, n);
        let k = if norm > 0.125 {
            (norm / 0.125).log2().ceil() as i32
        } else {
            0
        };
        let b: Vec<f64> = a.iter().map(|x| x * 2f64.powi(-k)).collect();
        let mut sum = identity(n);
        let mut term = identity(n);
        for j in 1..=30 {
            let next = product(&term, &b, n);
            term = next.iter().map(|x| x / j as f64).collect();
            for (s, t) in sum.iter_mut().zip(&term) {
                *s += t;
            }
        }
        for _ in 0..k {
            sum = product(&sum, &sum, n);
        }
        sum
    }

    #[test]
    fn pade_coefficients_and_error_constants_match_their_formulas() {
        // b_j = (2m - j)! / (j! (m - j)!), |c_{2m+1}| = (m!)^2 / ((2m)! (2m+1)!);
        // tolerance: a few roundings of the f64 factorials.
        let fact = |k: usize| (1..=k).map(|i| i as f64).product::<f64>();
        let tables: [(usize, &[f64]); 5] = [(3, &B3), (5, &B5), (7, &B7), (9, &B9), (13, &B13)];
        for (m, b) in tables {
            assert_eq!(b.len(), m + 1);
            for (j, &bj) in b.iter().enumerate() {
                let want = fact(2 * m - j) / (fact(j) * fact(m - j));
                assert!((bj - want).abs() <= 1e-14 * want, "b_{j} of degree {m}");
            }
            let want = fact(2 * m) * fact(2 * m + 1) / (fact(m) * fact(m));
            assert!((recip_c(m) - want).abs() <= 1e-14 * want, "c of degree {m}");
        }
    }

    #[test]
    fn log2_recip_c_is_the_computed_logarithm() {
        // Tolerance: none (the table must give the same decisions as computing it).
        for m in [3, 5, 7, 9, 13] {
            assert_eq!(
                log2_recip_c(m).to_bits(),
                recip_c(m).log2().to_bits(),
                "m = {m}"
            );
        }
    }

    #[test]
    fn abs_scale_exponent_brings_the_largest_entry_into_one_two() {
        // Normal values, also a few ulps below a power of two, where floor(log2(x)) of the
        // rounded logarithm is one too large. The exponent is clamped to [-1000, 1000]
        // (beyond, the entries are not brought into [1, 2), as before), subnormals
        // included; zero, infinite and NaN give 0.
        let mut xs = vec![1.0, 2.0, 0.5, 3.924, 1e300, 1e-300];
        for k in [-999, -3, 1, 2, 3, 10, 500] {
            let p = pow2(k);
            xs.extend([
                p,
                p * (1.0 - f64::EPSILON / 2.0),
                p * (1.0 - f64::EPSILON),
                p * (1.0 + f64::EPSILON),
            ]);
        }
        for &x in &xs {
            let e = abs_scale_exponent(x);
            let scaled = scale_pow2(x, -e);
            assert!((1.0..2.0).contains(&scaled), "{x:e}: 2^{e}, {scaled}");
        }
        // The largest double below 2^10: its logarithm, 10 - 1.6e-16, rounds to 10.
        let below = pow2(10) * (1.0 - f64::EPSILON / 2.0);
        assert_eq!(below.log2().floor(), 10.0, "the case log2 rounds up");
        assert_eq!(abs_scale_exponent(below), 9);
        assert_eq!(abs_scale_exponent(f64::MIN_POSITIVE), -1000);
        assert_eq!(abs_scale_exponent(f64::MIN_POSITIVE / 8.0), -1000);
        assert_eq!(abs_scale_exponent(f64::MAX), 1000);
        for x in [0.0, f64::INFINITY, f64::NAN] {
            assert_eq!(abs_scale_exponent(x), 0);
        }
    }

    #[test]
    fn log2_upper_bounds_the_logarithm() {
        // Upper bound within one bit (min(f log2 e, 1) - log2(1 + f) <= 0.45), on powers of
        // two, their neighbours and spread mantissas.
        let mut xs = vec![1.0, 2.0, 0.5, 1.5, 1.0 + f64::EPSILON, 2.0 - f64::EPSILON];
        xs.extend(
            (0..2000).map(|k| (1.0 + (k as f64 * 0.618_033_988_7).fract()) * pow2(k % 900 - 450)),
        );
        for &x in &xs {
            for exp in [-700, -1, 0, 3, 600] {
                let want = x.log2() + f64::from(exp);
                let got = log2_upper(x, exp);
                assert!(
                    got >= want && got <= want + 0.45,
                    "{x:e} 2^{exp}: {got} vs {want}"
                );
            }
        }
    }

    /// ℓ by the full chain of products, without the early exit.
    fn ell_reference(a: &[f64], n: usize, m: usize, log2_norm_a: f64, s: u32) -> u32 {
        let abs_a: Vec<f64> = a.iter().map(|x| x.abs()).collect();
        let (mut v, mut w) = (vec![0.0; n], vec![0.0; n]);
        let mut powers = AbsPowers::new(&abs_a, n, &mut v, &mut w);
        for _ in 0..2 * m + 1 {
            if !powers.step() {
                return 0;
            }
        }
        ell_from(log2_scaled_max(powers.v, powers.exp), m, log2_norm_a, s)
    }

    #[test]
    fn early_exit_of_ell_never_changes_it() {
        // Matrices with ℓ = 0 and ℓ > 0: spread norms, strongly nonnormal (triangular with
        // a large coupling), nilpotent and the paper's; every degree and scaling the
        // kernel asks for, in its order (m increasing, the chain state carried over).
        let mut cases: Vec<(usize, Vec<f64>)> = Vec::new();
        for n in [2, 5, 8, 12] {
            for (k, norm) in [1e-3, 0.1, 0.9, 2.0, 6.0, 40.0, 1e3]
                .into_iter()
                .enumerate()
            {
                cases.push((n, filled(n, k as f64 + 0.3, norm)));
            }
            let mut t = filled(n, 9.1, 0.5);
            for j in 0..n {
                for i in j + 1..n {
                    t[i + j * n] = 0.0;
                }
            }
            t[(n - 1) * n] = 1e6;
            cases.push((n, t));
        }
        cases.push((
            3,
            from_rows(&[&[0.0, 1e4, 0.0], &[0.0, 0.0, 1e4], &[0.0, 0.0, 0.0]]),
        ));
        let paper = from_rows(&[
            &[0.0, 0.4, 0.0, 0.0, 0.0],
            &[0.0, -0.166, 0.0, -0.00444, 2.508],
            &[0.0, 0.0, 0.0, 0.4, 0.0],
            &[3.924, -0.572, 0.0, -0.00792, 3.924],
            &[0.0, 0.0, 0.0, 0.0, 0.0],
        ]);
        cases.push((5, paper));
        let mut exits = 0;
        let mut positive = 0;
        for (n, a) in &cases {
            let n = *n;
            let abs_a: Vec<f64> = a.iter().map(|x| x.abs()).collect();
            let log2_norm_a = dense::norm1(a, n, n).log2();
            for s in [0, 1, 4, 20] {
                let (mut v, mut w) = (vec![0.0; n], vec![0.0; n]);
                let mut powers = AbsPowers::new(&abs_a, n, &mut v, &mut w);
                for m in [3, 5, 7, 9, 13] {
                    let want = ell_reference(a, n, m, log2_norm_a, s);
                    let got = powers.ell(m, log2_norm_a, s);
                    assert_eq!(got, want, "n = {n}, m = {m}, s = {s}");
                    exits += usize::from(powers.p < 2 * m + 1);
                    positive += usize::from(want > 0);
                }
            }
        }
        // The test must exercise both outcomes and the exit itself.
        assert!(
            exits > 20 && positive > 20,
            "exits {exits}, positive {positive}"
        );
    }

    #[test]
    fn zero_matrix_gives_identity_exactly() {
        // Tolerance: none (r_m(0) = b_0 I / b_0 I is exact).
        for n in [1, 2, 5, 30] {
            let (e, info) = run(&vec![0.0; n * n], n);
            assert_eq!(e, identity(n), "n = {n}");
            assert_eq!(
                info,
                ExpmInfo {
                    pade_degree: 3,
                    squarings: 0
                }
            );
        }
    }

    #[test]
    fn diagonal_gives_exp_of_entries() {
        // Tolerance: one rounding (the triangular fix sets the diagonal to exp(a_ii)).
        let d = [1.0, -2.0, 0.5, 3.0, -40.0, 1e-9, 7.0];
        let n = d.len();
        let mut a = vec![0.0; n * n];
        for (i, x) in d.iter().enumerate() {
            a[i + i * n] = *x;
        }
        let (e, _) = run(&a, n);
        for j in 0..n {
            for i in 0..n {
                let want = if i == j { d[i].exp() } else { 0.0 };
                assert!(
                    (e[i + j * n] - want).abs() <= EPS * want.abs(),
                    "({i}, {j})"
                );
            }
        }
    }

    #[test]
    fn nilpotent_matches_finite_taylor_series() {
        // N strictly upper triangular: e^N = I + N + N^2/2 + N^3/6 exactly.
        // Tolerance: 4 eps ||e^N||_1 (rounding of the evaluation and of the reference).
        for scale in [1e-3, 1.0, 30.0] {
            let a: Vec<f64> = from_rows(&[
                &[0.0, 1.0, 2.0, 3.0],
                &[0.0, 0.0, 4.0, 5.0],
                &[0.0, 0.0, 0.0, 6.0],
                &[0.0, 0.0, 0.0, 0.0],
            ])
            .iter()
            .map(|x| x * scale)
            .collect();
            let n = 4;
            let a2 = product(&a, &a, n);
            let a3 = product(&a2, &a, n);
            let mut want = identity(n);
            for idx in 0..n * n {
                want[idx] += a[idx] + a2[idx] / 2.0 + a3[idx] / 6.0;
            }
            let (e, _) = run(&a, n);
            assert!(rel_err(&e, &want, n) <= 4.0 * EPS, "scale {scale}");
        }
    }

    #[test]
    fn rotation_generator_gives_cos_sin() {
        // Tolerance: 4 eps max(1, t), the conditioning of the phase.
        for t in [1e-3, 0.5, 1.3, 10.0, 100.0] {
            let a = from_rows(&[&[0.0, -t], &[t, 0.0]]);
            let (e, _) = run(&a, 2);
            let want = from_rows(&[&[t.cos(), -t.sin()], &[t.sin(), t.cos()]]);
            let err = rel_err(&e, &want, 2);
            assert!(err <= 4.0 * EPS * t.max(1.0), "t = {t}: {err:e}");
        }
    }

    #[test]
    fn one_by_one_is_scalar_exp() {
        // Tolerance: one rounding.
        for x in [-745.0, -700.0, -5.0, -1e-10, 0.0, 1e-10, 1.0, 3.5, 700.0] {
            let (e, _) = run(&[x], 1);
            assert!((e[0] - x.exp()).abs() <= EPS * x.exp(), "x = {x}");
        }
    }

    /// exp of [[l1, c], [0, l2]]: the off-diagonal via e^{l2} expm1(l1 - l2) / (l1 - l2).
    fn triangular_2x2(l1: f64, c: f64, l2: f64) -> Vec<f64> {
        let dd = if l1 == l2 {
            l1.exp()
        } else {
            l2.exp() * (l1 - l2).exp_m1() / (l1 - l2)
        };
        from_rows(&[&[l1.exp(), c * dd], &[0.0, l2.exp()]])
    }

    #[test]
    fn badly_scaled_norm_1e3_matches_closed_form() {
        // Nonnormal upper triangular with 1-norm ~1e3; the last one underflows to 0.
        // Tolerance: 8 eps relative (triangular path: closed-form diagonal and superdiagonal).
        for (l1, c, l2) in [
            (-1.0, 1000.0, -2.0),
            (-1.0, 1000.0, -1.5),
            (-10.0, 900.0, -11.0),
            (-1000.0, 900.0, -1001.0),
            (3.0, -1000.0, 3.0),
        ] {
            let a = from_rows(&[&[l1, c], &[0.0, l2]]);
            let want = triangular_2x2(l1, c, l2);
            let (e, info) = run(&a, 2);
            let err = rel_err(&e, &want, 2);
            assert!(err <= 8.0 * EPS, "({l1}, {c}, {l2}): {err:e} {info:?}");
            // The transposed (lower triangular) case takes the same path.
            let at = from_rows(&[&[l1, 0.0], &[c, l2]]);
            let (et, _) = run(&at, 2);
            assert_eq!(et[1], e[2]);
        }
    }

    #[test]
    fn badly_scaled_general_matches_similarity_transform() {
        // A = S T S^{-1} = [[-1001, 1000], [-999, 998]] (exact in f64) with
        // T = [[-1, 1000], [0, -2]], S = [[1, 0], [1, 1]]: not triangular, so the general
        // path with the ℓ correction runs. Reference S e^T S^{-1}, good to a few eps.
        // Tolerance: 16 κ u with κ_exp(A) = 6.6e5 (scipy.linalg.expm_cond); scipy's expm
        // is off by 3.4e-10 here.
        let s = from_rows(&[&[1.0, 0.0], &[1.0, 1.0]]);
        let s_inv = from_rows(&[&[1.0, 0.0], &[-1.0, 1.0]]);
        let t = from_rows(&[&[-1.0, 1000.0], &[0.0, -2.0]]);
        let a = product(&product(&s, &t, 2), &s_inv, 2);
        assert_eq!(a, from_rows(&[&[-1001.0, 1000.0], &[-999.0, 998.0]]));
        let want = product(
            &product(&s, &triangular_2x2(-1.0, 1000.0, -2.0), 2),
            &s_inv,
            2,
        );
        let (e, info) = run(&a, 2);
        let err = rel_err(&e, &want, 2);
        assert!(err <= 16.0 * 6.6e5 * EPS / 2.0, "{err:e} {info:?}");
    }

    #[test]
    fn tiny_norm_matches_second_order_taylor() {
        // ||A|| ~ 3e-8: e^A = I + A + A^2/2 + O(1e-24). Tolerance: 4 eps (||e^A|| ~ 1).
        let t = from_rows(&[&[0.3, -1.2, 0.5], &[2.0, 0.1, -0.7], &[-0.4, 0.9, 1.5]]);
        let a: Vec<f64> = t.iter().map(|x| x * 1e-8).collect();
        let a2 = product(&a, &a, 3);
        let mut want = identity(3);
        for idx in 0..9 {
            want[idx] += a[idx] + a2[idx] / 2.0;
        }
        let (e, info) = run(&a, 3);
        assert!(rel_err(&e, &want, 3) <= 4.0 * EPS);
        assert_eq!(
            info,
            ExpmInfo {
                pade_degree: 3,
                squarings: 0
            }
        );
    }

    #[test]
    fn paper_augmented_zoh_matrix() {
        // M = 0.4 [[A, B], [0, 0]], A, B from eq. (7) of the paper: exp(M) = [[F, G], [0, 1]].
        // Exact structure (zero last row and zero third column of M), and agreement with an
        // independent Taylor reference. Tolerance: 1e-14 relative.
        let h = 0.4;
        let m: Vec<f64> = from_rows(&[
            &[0.0, 1.0, 0.0, 0.0, 0.0],
            &[0.0, -0.415, 0.0, -0.0111, 6.27],
            &[0.0, 0.0, 0.0, 1.0, 0.0],
            &[9.81, -1.430, 0.0, -0.0198, 9.81],
            &[0.0, 0.0, 0.0, 0.0, 0.0],
        ])
        .iter()
        .map(|x| x * h)
        .collect();
        let n = 5;
        let (e, info) = run(&m, n);
        for j in 0..n {
            assert_eq!(e[4 + j * n], if j == 4 { 1.0 } else { 0.0 });
            assert_eq!(e[j + 2 * n], if j == 2 { 1.0 } else { 0.0 });
        }
        let err = rel_err(&e, &taylor_reference(&m, n), n);
        assert!(err <= 1e-14, "{err:e} {info:?}");
    }

    #[test]
    fn faer_path_30x30_inverse_and_similarity() {
        // n = 30 >= FAER_THRESHOLD: products and LU go to faer.
        // (1) e^A e^{-A} = I. Tolerance: 100 n eps ||e^A|| ||e^{-A}||.
        let n = 30;
        let a = filled(n, 0.3, 8.0);
        let neg: Vec<f64> = a.iter().map(|x| -x).collect();
        let (e, info) = run(&a, n);
        let (f, _) = run(&neg, n);
        let tol = 100.0 * n as f64 * EPS * dense::norm1(&e, n, n) * dense::norm1(&f, n, n);
        let err = rel_err(&product(&e, &f, n), &identity(n), n);
        assert!(err <= tol, "{err:e} > {tol:e} {info:?}");
        assert!(rel_err(&e, &taylor_reference(&a, n), n) <= 1e-13);
        // (2) A = S D S^{-1}, S = I + x y' with y'x = 0, so S^{-1} = I - x y'.
        // Tolerance: 1e-13 relative (κ(S) ~ 10).
        let x: Vec<f64> = (0..n).map(|i| (0.7 * i as f64).cos()).collect();
        let mut y: Vec<f64> = (0..n).map(|i| (1.3 * i as f64 + 0.2).sin()).collect();
        let proj = y.iter().zip(&x).map(|(p, q)| p * q).sum::<f64>()
            / x.iter().map(|q| q * q).sum::<f64>();
        for (yi, xi) in y.iter_mut().zip(&x) {
            *yi -= proj * xi;
        }
        let mut sm = identity(n);
        let mut si = identity(n);
        for j in 0..n {
            for i in 0..n {
                sm[i + j * n] += x[i] * y[j];
                si[i + j * n] -= x[i] * y[j];
            }
        }
        let d: Vec<f64> = (0..n).map(|i| -3.0 + 0.2 * i as f64).collect();
        let mut dm = vec![0.0; n * n];
        let mut ed = vec![0.0; n * n];
        for i in 0..n {
            dm[i + i * n] = d[i];
            ed[i + i * n] = d[i].exp();
        }
        let a = product(&product(&sm, &dm, n), &si, n);
        let want = product(&product(&sm, &ed, n), &si, n);
        let (e, info) = run(&a, n);
        let err = rel_err(&e, &want, n);
        assert!(err <= 1e-13, "{err:e} {info:?}");
    }

    #[test]
    fn exp_a_squared_is_exp_2a() {
        // A commutes with itself: (e^A)^2 = e^{2A}. Tolerance: 50 n eps relative.
        for (n, norm) in [(2, 0.1), (3, 1.0), (5, 3.0), (8, 6.0), (30, 12.0)] {
            let a = filled(n, 1.1 + n as f64, norm);
            let a2: Vec<f64> = a.iter().map(|x| 2.0 * x).collect();
            let (e, _) = run(&a, n);
            let (e2, _) = run(&a2, n);
            let err = rel_err(&product(&e, &e, n), &e2, n);
            assert!(err <= 50.0 * n as f64 * EPS, "n = {n}: {err:e}");
        }
    }

    #[test]
    fn matches_taylor_reference_over_sizes_and_norms() {
        // Tolerance: 1e-13 relative. The reference's own squarings limit it: at norm 20
        // it is off by 1e-13 where expm agrees with mpmath to 5e-16, so norms stay <= 8.
        for n in [2, 3, 4, 6, 10, 23, 24, 25] {
            for norm in [1e-3, 0.1, 0.9, 2.0, 5.0, 8.0] {
                let a = filled(n, 0.5 * n as f64, norm);
                let (e, info) = run(&a, n);
                let err = rel_err(&e, &taylor_reference(&a, n), n);
                assert!(err <= 1e-13, "n = {n}, norm = {norm}: {err:e} {info:?}");
            }
        }
    }

    #[test]
    fn huge_norm_does_not_produce_nan() {
        // -1e300 (I + 0.1 J): eigenvalues -1.1e300, -0.9e300, so e^A = 0. A^2 overflows;
        // the powers are recomputed from the scaled matrix. Tolerance: exact zeros.
        let a = from_rows(&[&[-1e300, -1e299], &[-1e299, -1e300]]);
        let (e, info) = run(&a, 2);
        assert_eq!(e, vec![0.0; 4], "{info:?}");
        assert!(info.squarings > 990);
    }

    #[test]
    fn public_functions_validate_and_report_overflow() {
        use faer::mat;
        fn check(a: Mat<f64>, expected: Result<(), LinalgError>) {
            let got = expm(a.as_ref()).map(|_| ());
            assert_eq!(got, expected);
        }
        check(
            mat![[1.0, 2.0]],
            Err(LinalgError::Dimension {
                name: "a",
                expected: "a square matrix".into(),
                rows: 1,
                cols: 2,
            }),
        );
        check(
            Mat::zeros(0, 0),
            Err(LinalgError::Empty {
                name: "a",
                rows: 0,
                cols: 0,
            }),
        );
        let nan = f64::NAN;
        let got = expm(mat![[1.0, 0.0], [nan, 1.0]].as_ref());
        assert!(matches!(
            got,
            Err(LinalgError::NonFinite {
                name: "a",
                row: 1,
                col: 0,
                ..
            })
        ));
        check(
            mat![[710.0]],
            Err(LinalgError::NonFinite {
                name: "expm(a)",
                row: 0,
                col: 0,
                value: f64::INFINITY,
            }),
        );
        check(mat![[709.0]], Ok(()));
    }

    #[test]
    fn expm_into_gives_the_bits_of_expm_into_any_view() {
        // Tolerance: none (the same kernels). Orders on the fixed-size path (1, 5, 8) and
        // the general one (9, 30), norms that select low degrees and squarings, into a
        // contiguous matrix and into a block of a larger one (strided columns); the entries
        // around the block stay untouched.
        for n in [1, 5, 8, 9, 30] {
            for norm in [0.1, 3.0, 40.0] {
                let a = filled(n, 0.3 + n as f64, norm);
                let view = MatRef::from_column_major_slice(&a, n, n);
                let want = expm_with_info(view).unwrap();
                let mut dense_out = Mat::<f64>::zeros(n, n);
                assert_eq!(expm_into(view, dense_out.as_mut()).unwrap(), want.info);
                let mut big = Mat::<f64>::from_fn(n + 3, n + 2, |i, j| (i * 100 + j) as f64);
                let info = expm_into(view, big.as_mut().submatrix_mut(2, 1, n, n)).unwrap();
                assert_eq!(info, want.info);
                for j in 0..n + 2 {
                    for i in 0..n + 3 {
                        let inside = (2..n + 2).contains(&i) && (1..n + 1).contains(&j);
                        let got = big[(i, j)];
                        if inside {
                            let w = want.value[(i - 2, j - 1)];
                            assert_eq!(got.to_bits(), w.to_bits(), "n = {n}, ({i}, {j})");
                            assert_eq!(dense_out[(i - 2, j - 1)].to_bits(), w.to_bits());
                        } else {
                            assert_eq!(got, (i * 100 + j) as f64, "n = {n}: outside the block");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn expm_into_checks_out_and_leaves_it_alone_on_errors() {
        use faer::mat;
        let mut out = Mat::<f64>::from_fn(2, 3, |i, j| (i + 10 * j) as f64);
        let got = expm_into(mat![[1.0, 0.0], [0.0, 1.0]].as_ref(), out.as_mut());
        assert_eq!(
            got,
            Err(LinalgError::Dimension {
                name: "out",
                expected: "2x2 (as a)".into(),
                rows: 2,
                cols: 3,
            })
        );
        // Input and overflow errors, on both paths: `out` keeps its entries.
        for n in [1, 12] {
            let fill = |i: usize, j: usize| (i + 10 * j) as f64;
            let mut out = Mat::<f64>::from_fn(n, n, fill);
            let mut a = Mat::<f64>::identity(n, n);
            for (entry, name) in [(710.0, "expm(a)"), (f64::NAN, "a")] {
                a[(0, 0)] = entry;
                let got = expm_into(a.as_ref(), out.as_mut());
                assert!(
                    matches!(got, Err(LinalgError::NonFinite { name: got_name, row: 0, col: 0, .. }) if got_name == name),
                    "n = {n}, a_00 = {entry}: {got:?}"
                );
            }
            assert_eq!(out, Mat::<f64>::from_fn(n, n, fill), "n = {n}");
        }
        assert!(matches!(
            expm_into(
                Mat::<f64>::zeros(0, 0).as_ref(),
                Mat::<f64>::zeros(0, 0).as_mut()
            ),
            Err(LinalgError::Empty { name: "a", .. })
        ));
    }

    #[test]
    fn wrapper_matches_kernel_and_kernel_reuses_work() {
        // Tolerance: none (same arithmetic).
        let n = 6;
        let a = filled(n, 2.0, 3.0);
        let view = MatRef::from_column_major_slice(&a, n, n);
        let ExpmOutput { value, info } = expm_with_info(view).unwrap();
        let mut out = vec![0.0; n * n];
        let mut work = Vec::new();
        assert_eq!(expm_in_place(&mut out, &a, n, &mut work), info);
        let ptr = work.as_ptr();
        assert_eq!(expm_in_place(&mut out, &a, n, &mut work), info);
        assert_eq!(work.as_ptr(), ptr);
        for j in 0..n {
            for i in 0..n {
                assert_eq!(value[(i, j)], out[i + j * n]);
            }
        }
    }

    #[test]
    fn fixed_size_path_gives_the_same_bits_as_the_general_kernel() {
        // The small path repeats the general kernel's arithmetic in the same order, so the
        // two agree exactly (tolerance: none) over every order it serves, norms that select
        // each Padé degree and squarings, triangular shapes and extreme scalings.
        let check = |a: &[f64], n: usize, what: &str| {
            let (want, want_info) = run(a, n);
            let view = MatRef::from_column_major_slice(a, n, n);
            let (got, info) =
                small::expm::expm_unchecked(view).expect("order served by the small path");
            assert_eq!(info, want_info, "{what}");
            for j in 0..n {
                for i in 0..n {
                    assert_eq!(
                        got[(i, j)].to_bits(),
                        want[i + j * n].to_bits(),
                        "{what}: ({i}, {j}) {} vs {}",
                        got[(i, j)],
                        want[i + j * n]
                    );
                }
            }
        };
        let mut degrees = std::collections::BTreeSet::new();
        for n in 1..=small::MAX_ORDER {
            for norm in [
                0.0, 1e-9, 1e-3, 0.1, 0.5, 0.9, 2.0, 5.0, 8.0, 30.0, 1e3, 1e300,
            ] {
                let a = filled(n, 0.3 + n as f64, norm);
                check(&a, n, &format!("n = {n}, norm = {norm}"));
                degrees.insert(run(&a, n).1.pade_degree);
                let mut upper = a.clone();
                let mut lower = a.clone();
                for j in 0..n {
                    for i in 0..n {
                        if i > j {
                            upper[i + j * n] = 0.0;
                        }
                        if i < j {
                            lower[i + j * n] = 0.0;
                        }
                    }
                }
                check(&upper, n, &format!("upper, n = {n}, norm = {norm}"));
                check(&lower, n, &format!("lower, n = {n}, norm = {norm}"));
                // Strictly upper triangular: nilpotent, so a power of |A| vanishes inside
                // the small path's unrolled run of powers.
                for j in 0..n {
                    upper[j + j * n] = 0.0;
                }
                check(&upper, n, &format!("nilpotent, n = {n}, norm = {norm}"));
            }
        }
        assert_eq!(
            degrees.into_iter().collect::<Vec<_>>(),
            vec![3, 5, 7, 9, 13]
        );
        check(
            &from_rows(&[&[-1001.0, 1000.0], &[-999.0, 998.0]]),
            2,
            "ell correction",
        );
        check(
            &from_rows(&[&[-1e300, -1e299], &[-1e299, -1e300]]),
            2,
            "huge",
        );
        // Above the small orders the general kernel runs.
        let a = filled(9, 1.0, 1.0);
        assert!(small::expm::expm(MatRef::from_column_major_slice(&a, 9, 9)).is_none());
        assert!(small::expm::expm_unchecked(MatRef::from_column_major_slice(&a, 9, 9)).is_none());
    }

    /// Regression (found by the CLI fuzz target): entries near `f64::MAX` overflowed the
    /// |A|-power recursion (an i32 exponent overflow, a panic in debug builds). Now the
    /// exponential of a huge matrix is reported as overflowing, and a tiny one is exact.
    /// Finite entries whose column sums overflow (1-norm above f64::MAX): the squarings
    /// come from the logarithm of the scaled norm (about 1030), where the count was
    /// `u32::MAX` (an overflow panic in debug builds, four billion squarings in release).
    /// Both code paths (orders up to 8 and above).
    #[test]
    fn overflowing_norms_error_instead_of_panicking() {
        let overflows = |a: &Mat<f64>| {
            matches!(
                expm(a.as_ref()),
                Err(LinalgError::NonFinite {
                    name: "expm(a)",
                    ..
                })
            )
        };
        for n in [2, 5, 8, 9, 12] {
            assert!(norm1(&dense::to_vec(Mat::<f64>::full(n, n, 1e308).as_ref()), n).is_infinite());
            assert!(overflows(&Mat::full(n, n, 1e308)), "{n}");
            let upper = Mat::from_fn(n, n, |i, j| if i <= j { 1e308 } else { 0.0 });
            assert!(overflows(&upper), "{n}");
            let mixed = Mat::from_fn(n, n, |i, j| 1e308 * ((7 * i + 3 * j) as f64).sin());
            assert!(overflows(&mixed), "{n}");
        }
    }

    #[test]
    fn extreme_entries_error_instead_of_panicking() {
        for v in [1e308, f64::MAX, -1e308] {
            let a = Mat::from_fn(1, 1, |_, _| v);
            let r = expm(a.as_ref());
            if v > 0.0 {
                assert!(
                    matches!(
                        r,
                        Err(LinalgError::NonFinite {
                            name: "expm(a)",
                            ..
                        })
                    ),
                    "{v}: {r:?}"
                );
            } else {
                assert_eq!(r.unwrap()[(0, 0)], 0.0);
            }
        }
        let big = Mat::from_fn(5, 5, |i, j| {
            if i == j {
                0.0
            } else {
                1e300 * (1.0 + i as f64 - j as f64)
            }
        });
        assert!(expm(big.as_ref()).is_err());
        let tiny = Mat::from_fn(3, 3, |i, j| if i < j { 1e-310 } else { 0.0 });
        let e = expm(tiny.as_ref()).unwrap();
        assert_eq!(e[(0, 0)], 1.0);
        assert_eq!(e[(0, 1)], 1e-310);
    }
}

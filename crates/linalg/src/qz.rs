//! The stabilizing DARE solution from the ordered generalized Schur (QZ) form of the
//! extended symplectic pencil: the fallback of [`crate::dare`] when the structure-preserving
//! doubling fails in rounding (the method of SciPy's `solve_discrete_are` and, in real
//! arithmetic, of SLICOT SB02OD).
//!
//! The pencil (Van Dooren 1981, "A generalized eigenvalue approach for solving Riccati
//! equations", SIAM J. Sci. Stat. Comput. 2(2)) of order $2n + m$,
//! $$H = \begin{bmatrix} A & 0 & B \\ -Q & I & -S \\ S^T & 0 & R \end{bmatrix},\quad
//!   J = \begin{bmatrix} I & 0 & 0 \\ 0 & A^T & 0 \\ 0 & -B^T & 0 \end{bmatrix},$$
//! needs no inverse of $R$ or $A$. It is balanced (a diagonal similarity of the form
//! $\operatorname{diag}(E, E^{-1}, F)$, which keeps the structure; Benner 1997), its last
//! $m$ columns are compressed away by an orthogonal transformation from the left, and the
//! remaining $2n \times 2n$ pencil (and, for a second candidate, its Cayley transform) is
//! brought to complex generalized Schur form
//! $Q^H H Z = S$, $Q^H J Z = T$ by faer's QZ. Swaps of adjacent diagonal pairs by unitary
//! rotations (as LAPACK `ztgex2`) move the $n$ eigenvalues inside the unit circle to the
//! front; the first $n$ columns of $Z$, $[Z_{1}; Z_{2}]$, then span the stable deflating
//! subspace, and $X = Z_{2} Z_{1}^{-1}$.
//!
//! What is returned is a candidate only: [`crate::dare`] refines and verifies it as it does
//! the doubling's.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::gevd::{ComputeEigenvectors, GeneralizedSchurParams, gen_hessenberg, qz_cplx};
use faer::{Mat, Par, c64};

/// The data of a DARE, column-major (`a`, `q` `n x n`, `b`, `s` `n x m`, `r` `m x m`).
pub(crate) struct Riccati<'a> {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) a: &'a [f64],
    pub(crate) b: &'a [f64],
    pub(crate) q: &'a [f64],
    pub(crate) r: &'a [f64],
    pub(crate) s: Option<&'a [f64]>,
}

/// Why the generalized Schur method gave no candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Failure {
    /// The pencil does not have exactly `n` eigenvalues strictly inside the unit circle
    /// (in rounding).
    StableCount,
    /// No usable Schur form: faer's QZ left a block unreduced or a non-finite diagonal,
    /// or a swap of the reordering was unstable.
    Decomposition,
    /// $Z_1$ is singular to working precision (the stable subspace is not a graph).
    SingularBasis,
}

/// The candidate stabilizing solutions ($n \times n$, column-major, symmetrized) from the
/// pencil and from its Cayley transform, each or why it failed; an error when neither
/// can be formed (the pencil overflows).
pub(crate) fn stabilizing_solution(
    d: &Riccati<'_>,
) -> Result<[Result<Vec<f64>, Failure>; 2], Failure> {
    let (n, m) = (d.n, d.m);
    let big = 2 * n + m;
    let (mut h, mut j) = pencil(d);
    // Scaling both by a power of two changes neither eigenvalues nor deflating subspaces,
    // and keeps |H| + |J|, the balancing's norms and H -+ J below overflow.
    scale_to_unit(&mut h, &mut j)?;
    let e = balance(&h, &j, n, m);
    for col in 0..big {
        for row in 0..big {
            let f = e[row] / e[col];
            h[row + col * big] *= f;
            j[row + col * big] *= f;
        }
    }
    // Compress: with Q_c' [H3] = [R3; 0] (H3 the last m columns), the pencil's finite part
    // is the last 2n rows of Q_c' [H1, J1] restricted to the first 2n columns.
    let nn2 = 2 * n;
    let mut c = h[nn2 * big..].to_vec();
    let mut h1 = h[..nn2 * big].to_vec();
    let mut j1 = j[..nn2 * big].to_vec();
    householder_qr(&mut c, big, m, &mut [&mut h1, &mut j1], nn2);
    let take = |v: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; nn2 * nn2];
        for col in 0..nn2 {
            out[col * nn2..(col + 1) * nn2].copy_from_slice(&v[m + col * big..big + col * big]);
        }
        out
    };
    // Two candidates: from the pencil itself, and from its Cayley transform
    // (H - J) z = mu (H + J) z, mu = (lambda - 1) / (lambda + 1), which has the same
    // deflating subspaces, the unit circle on the imaginary axis, and no infinite
    // eigenvalue (lambda = 0 and infinity, from a singular A, become -1 and 1). faer 0.24's
    // QZ mishandles those: its chase of a zero on T's diagonal rotates rows of Q, not
    // columns, and on the mixed-mode sweep (tests/dare_mixed_modes.rs) its Schur forms of
    // pencils with a near-singular T did not reproduce the pencil (169 of 900, measured
    // with that Q, which `candidate` no longer uses). The
    // transform's rounding costs digits elsewhere (seed 23, trial 314: 2.7e-4 against
    // 2.2e-6 directly), so `crate::dare` verifies both and keeps the smaller residual.
    // Scaled again after the balancing; entries below 2^-110 of the largest go to zero: a
    // perturbation 1e17 times below the QZ's own backward error, which keeps subnormal
    // numbers (a hundred times slower) out of the iteration.
    let (mut h2, mut j2) = (take(&h1), take(&j1));
    scale_to_unit(&mut h2, &mut j2)?;
    Ok([
        candidate(&h2, &j2, &e, n, false),
        candidate(&h2, &j2, &e, n, true),
    ])
}

/// The candidate from the ordered Schur form of the compressed, balanced pencil `(h2, j2)`
/// (`2n x 2n`, balancing `e`), directly (`cayley` false: the eigenvalues inside the unit
/// circle first) or Cayley transformed (those in the left half plane first).
fn candidate(
    h2: &[f64],
    j2: &[f64],
    e: &[f64],
    n: usize,
    cayley: bool,
) -> Result<Vec<f64>, Failure> {
    let nn2 = 2 * n;
    let tiny = (-110.0_f64).exp2();
    let flush = |v: f64| if v.abs() < tiny { 0.0 } else { v };
    let (minus, plus): (Vec<f64>, Vec<f64>) = if cayley {
        (
            h2.iter().zip(j2).map(|(h, j)| flush(h - j)).collect(),
            h2.iter().zip(j2).map(|(h, j)| flush(h + j)).collect(),
        )
    } else {
        (
            h2.iter().map(|&h| flush(h)).collect(),
            j2.iter().map(|&j| flush(j)).collect(),
        )
    };
    // No Q: only Z gives the candidate, and `crate::dare` verifies the candidate itself
    // (residual, symmetry, a closed loop stable beyond the rounding of forming it), which
    // a wrong Z cannot pass. Checking that Q S Z^H and Q T Z^H reproduce the pencil, as
    // this did before, refused good candidates: faer 0.24's QZ spoils Q (rows rotated in
    // the chase of a zero on T's diagonal) where Z and the ordered S, T are sound. On
    // the mixed-mode sweep (tests/dare_mixed_modes.rs, seeds 1, 2, 3 and 23, 900 problems
    // each) dropping the check answered 30 problems that had been refused (one with a
    // wrong claim of an unreachable mode) and lowered 52 errors more than twofold; 4
    // rose, to at most 3.6e-12.
    let mut schur = Schur::new(&minus, &plus, nn2, false)?;
    let stable = schur.order_stable_first(cayley)?;
    if stable != n {
        return Err(Failure::StableCount);
    }
    // X_bal Z1 = Z2, i.e. Z1' X_bal' = Z2'; then X = E X_bal E. Its imaginary part is
    // rounding when the stable eigenvalues are closed under conjugation; when they are not
    // (a pair split by the unit circle in rounding) the real part does not verify.
    let z1t = Mat::<c64>::from_fn(n, n, |r, k| schur.z[(k, r)]);
    let z2t = Mat::<c64>::from_fn(n, n, |r, k| schur.z[(n + k, r)]);
    let xt = solve_complex(z1t, z2t).ok_or(Failure::SingularBasis)?;
    let mut x = vec![0.0; n * n];
    for col in 0..n {
        for row in 0..n {
            x[row + col * n] = xt[(col, row)].re * e[row] * e[col];
        }
    }
    crate::dense::symmetrize_in_place(&mut x, n);
    if crate::dense::all_finite(&x) {
        Ok(x)
    } else {
        Err(Failure::SingularBasis)
    }
}

/// Scales `h` and `j` by one power of two to a largest entry in $[2^{-1/2}, 2^{1/2})$;
/// refuses a non-finite or zero pencil (the data are finite; the balancing may overflow).
fn scale_to_unit(h: &mut [f64], j: &mut [f64]) -> Result<(), Failure> {
    // `max_abs` skips NaN (the balancing's factors can make one of inf * 0).
    if !(crate::dense::all_finite(h) && crate::dense::all_finite(j)) {
        return Err(Failure::Decomposition);
    }
    let top = crate::dense::max_abs(h).max(crate::dense::max_abs(j));
    if !(top > 0.0) {
        return Err(Failure::Decomposition);
    }
    let unit = (-top.log2().round()).exp2();
    for v in h.iter_mut().chain(j.iter_mut()) {
        *v *= unit;
    }
    Ok(())
}

/// The extended pencil $(H, J)$ of the module docs, column-major of order $2n + m$.
fn pencil(d: &Riccati<'_>) -> (Vec<f64>, Vec<f64>) {
    let (n, m) = (d.n, d.m);
    let big = 2 * n + m;
    let mut h = vec![0.0; big * big];
    let mut j = vec![0.0; big * big];
    let at = |v: &mut Vec<f64>, row: usize, col: usize, x: f64| v[row + col * big] = x;
    for col in 0..n {
        for row in 0..n {
            at(&mut h, row, col, d.a[row + col * n]);
            at(&mut h, n + row, col, -d.q[row + col * n]);
            at(&mut j, n + row, n + col, d.a[col + row * n]);
        }
        at(&mut h, n + col, n + col, 1.0);
        at(&mut j, col, col, 1.0);
    }
    for k in 0..m {
        for row in 0..n {
            let bv = d.b[row + k * n];
            let sv = d.s.map_or(0.0, |s| s[row + k * n]);
            at(&mut h, row, 2 * n + k, bv);
            at(&mut h, n + row, 2 * n + k, -sv);
            at(&mut h, 2 * n + k, row, sv);
            at(&mut j, 2 * n + k, n + row, -bv);
        }
        for row in 0..m {
            at(&mut h, 2 * n + row, 2 * n + k, d.r[row + k * m]);
        }
    }
    (h, j)
}

/// The diagonal similarity $D$ ($H \leftarrow D H D^{-1}$) that balances the pencil while
/// keeping its structure: LAPACK `dgebal`'s scaling (powers of two, no permutation) of
/// $|H| + |J|$ without its diagonal gives $D_0^{-1} M D_0$, and $D$ pairs state $i$ with
/// co-state $n + i$ as $2^{\pm s_i}$, $s_i$ the rounded mean of their exponents (as SciPy
/// does, after Benner 1997).
fn balance(h: &[f64], j: &[f64], n: usize, m: usize) -> Vec<f64> {
    let big = 2 * n + m;
    let mut w: Vec<f64> = h.iter().zip(j).map(|(a, b)| a.abs() + b.abs()).collect();
    for i in 0..big {
        w[i + i * big] = 0.0;
    }
    let mut d0 = vec![1.0; big];
    crate::eig::scale_window(&mut w, big, 0, big - 1, &mut d0);
    let mut e = vec![1.0; big];
    for i in 0..n {
        let s = ((d0[n + i].log2() - d0[i].log2()) / 2.0).round_ties_even();
        e[i] = s.exp2();
        e[n + i] = (-s).exp2();
    }
    for k in 0..m {
        e[2 * n + k] = 1.0 / d0[2 * n + k];
    }
    e
}

/// Householder QR of the `rows x cols` column-major `a` (`rows >= cols`) in place: `a`
/// becomes $R$ on and above its diagonal (below it, the rounding left by the
/// reflections); the same reflections, $Q^T$, are applied from the left to each of
/// `others` (`rows x ncols` each).
fn householder_qr(
    a: &mut [f64],
    rows: usize,
    cols: usize,
    others: &mut [&mut Vec<f64>],
    ncols: usize,
) {
    let mut v = vec![0.0; rows];
    for k in 0..cols.min(rows.saturating_sub(1)) {
        let x = &a[k + k * rows..(k + 1) * rows];
        let norm = x.iter().map(|t| t * t).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if x[0] > 0.0 { -norm } else { norm };
        let len = rows - k;
        v[..len].copy_from_slice(x);
        v[0] -= alpha;
        let vv = v[..len].iter().map(|t| t * t).sum::<f64>();
        if vv == 0.0 {
            continue;
        }
        let tau = 2.0 / vv;
        let reflect = |m: &mut [f64], from: usize, to: usize| {
            for col in from..to {
                let c = &mut m[k + col * rows..(col + 1) * rows];
                let dot = c.iter().zip(&v[..len]).map(|(a, b)| a * b).sum::<f64>() * tau;
                for (ci, vi) in c.iter_mut().zip(&v[..len]) {
                    *ci -= dot * vi;
                }
            }
        };
        reflect(a, k, cols);
        for o in others.iter_mut() {
            reflect(o, 0, ncols);
        }
    }
}

/// A complex generalized Schur form $H = Q S Z^H$, $J = Q T Z^H$ ($S$, $T$ upper
/// triangular), with $Q$ when asked for (the tests check the form with it).
struct Schur {
    s: Mat<c64>,
    t: Mat<c64>,
    q: Option<Mat<c64>>,
    z: Mat<c64>,
}

impl Schur {
    /// The complex generalized Schur form of the real `size x size` pencil `(h, j)`
    /// (column-major), by our Householder QR of `j` and faer's Hessenberg-triangular
    /// reduction and QZ iteration; $Q$ only `with_q`.
    ///
    /// faer 0.24's QZ gives up silently after $30 n$ sweeps (a Hessenberg block left
    /// unreduced: 45 of the mixed-mode sweep's 900 pencils); resuming it from where it
    /// stopped finished all but 3 within four more calls. Still unreduced after those (or
    /// after a call that reduced nothing more), the form is refused.
    fn new(h: &[f64], j: &[f64], size: usize, with_q: bool) -> Result<Self, Failure> {
        // T upper triangular (faer's Hessenberg reduction wants it), H along; the same
        // reflections applied to the identity give Q_j'.
        let (mut ha, mut jt) = (h.to_vec(), j.to_vec());
        let mut qt = Vec::new();
        if with_q {
            qt.resize(size * size, 0.0);
            for i in 0..size {
                qt[i + i * size] = 1.0;
            }
            householder_qr(&mut jt, size, size, &mut [&mut ha, &mut qt], size);
        } else {
            householder_qr(&mut jt, size, size, &mut [&mut ha], size);
        }
        let cplx = |v: &[f64], row: usize, col: usize| c64::new(v[row + col * size], 0.0);
        let mut s = Mat::<c64>::from_fn(size, size, |r, k| cplx(&ha, r, k));
        let mut t = Mat::<c64>::from_fn(size, size, |r, k| {
            if r > k {
                c64::new(0.0, 0.0)
            } else {
                cplx(&jt, r, k)
            }
        });
        let mut q = with_q.then(|| Mat::<c64>::from_fn(size, size, |r, k| cplx(&qt, k, r)));
        let mut z = Mat::<c64>::identity(size, size);
        let hp = <gen_hessenberg::GeneralizedHessenbergParams as faer::Auto<c64>>::auto();
        let sp = <GeneralizedSchurParams as faer::Auto<c64>>::auto();
        let mut buf = MemBuffer::new(
            gen_hessenberg::generalized_hessenberg_scratch::<c64>(size, hp)
                .or(qz_cplx::hessenberg_to_qz_scratch::<c64>(size, Par::Seq, sp)),
        );
        let stack = MemStack::new(&mut buf);
        gen_hessenberg::generalized_hessenberg(
            s.as_mut(),
            t.as_mut(),
            q.as_mut().map(|q| q.as_mut()),
            Some(z.as_mut()),
            Par::Seq,
            stack,
            hp,
        );
        let mut alpha = faer::Col::<c64>::zeros(size);
        let mut beta = faer::Col::<c64>::zeros(size);
        let zero = c64::new(0.0, 0.0);
        let unreduced = |s: &Mat<c64>| (1..size).filter(|&k| s[(k, k - 1)] != zero).count();
        let mut left = size;
        for _ in 0..5 {
            qz_cplx::hessenberg_to_qz(
                s.as_mut(),
                t.as_mut(),
                q.as_mut().map(|q| q.as_mut()),
                Some(z.as_mut()),
                alpha.as_mut(),
                beta.as_mut(),
                ComputeEigenvectors::Yes,
                Par::Seq,
                sp,
                stack,
            );
            crate::dense::end_faer_simd();
            if !(0..size).all(|k| s[(k, k)].is_finite() && t[(k, k)].is_finite()) {
                return Err(Failure::Decomposition);
            }
            let now = unreduced(&s);
            if now == 0 {
                return Ok(Self { s, t, q, z });
            }
            // Resumed only while it makes progress.
            if now >= left {
                break;
            }
            left = now;
        }
        Err(Failure::Decomposition)
    }

    /// Moves the stable eigenvalues to the leading positions by adjacent swaps, keeping the
    /// others' order; returns how many there are. Stable: with `cayley`, in the open left
    /// half plane ($\operatorname{Re}(s_{kk} \bar t_{kk}) < 0$; of the Cayley-transformed
    /// pencil, those of the original pencil strictly inside the unit circle), else inside
    /// the unit circle ($|s_{kk}| < |t_{kk}|$).
    fn order_stable_first(&mut self, cayley: bool) -> Result<usize, Failure> {
        let size = self.s.nrows();
        let mut stable: Vec<bool> = (0..size)
            .map(|k| {
                let (s, t) = (self.s[(k, k)], self.t[(k, k)]);
                if cayley {
                    (s * t.conj()).re < 0.0
                } else {
                    s.norm() < t.norm()
                }
            })
            .collect();
        let mut placed = 0;
        for i in 0..size {
            if !stable[i] {
                continue;
            }
            for k in (placed..i).rev() {
                self.swap(k)?;
                stable.swap(k, k + 1);
            }
            placed += 1;
        }
        Ok(placed)
    }

    /// Exchanges the diagonal pairs at `k` and `k + 1` (LAPACK `ztgex2`'s rotations).
    fn swap(&mut self, k: usize) -> Result<(), Failure> {
        let size = self.s.nrows();
        let (s11, s12, s22) = (self.s[(k, k)], self.s[(k, k + 1)], self.s[(k + 1, k + 1)]);
        let (t11, t12, t22) = (self.t[(k, k)], self.t[(k, k + 1)], self.t[(k + 1, k + 1)]);
        // The right eigenvector of the 2x2 pencil for the pair (s22, t22) spans the null
        // space of t22 S - s22 T, whose second row is zero.
        let f = t22 * s11 - s22 * t11;
        let g = t22 * s12 - s22 * t12;
        let (v1, v2) = unit(g, -f).ok_or(Failure::Decomposition)?;
        // Z_r = [v, v_perp]: columns k, k + 1 of S, T (rows up to k + 1) and of Z.
        let rotate_cols = |m: &mut Mat<c64>, rows: usize| {
            for r in 0..rows {
                let (a, b) = (m[(r, k)], m[(r, k + 1)]);
                m[(r, k)] = a * v1 + b * v2;
                m[(r, k + 1)] = b * v1.conj() - a * v2.conj();
            }
        };
        rotate_cols(&mut self.s, k + 2);
        rotate_cols(&mut self.t, k + 2);
        rotate_cols(&mut self.z, size);
        // Q_r's first column is the common direction of S v and T v: take the larger
        // relative to its block.
        let norm = |a: c64, b: c64, c: c64| (a.norm_sqr() + b.norm_sqr() + c.norm_sqr()).sqrt();
        let (ns, nt) = (norm(s11, s12, s22), norm(t11, t12, t22));
        let (sv, tv) = (
            (self.s[(k, k)], self.s[(k + 1, k)]),
            (self.t[(k, k)], self.t[(k + 1, k)]),
        );
        let ws = (sv.0.norm_sqr() + sv.1.norm_sqr()).sqrt() / ns.max(f64::MIN_POSITIVE);
        let wt = (tv.0.norm_sqr() + tv.1.norm_sqr()).sqrt() / nt.max(f64::MIN_POSITIVE);
        let (w1, w2) = if ws >= wt { sv } else { tv };
        let (w1, w2) = unit(w1, w2).ok_or(Failure::Decomposition)?;
        // Rows k, k + 1 of S and T by Q_r^H; columns k, k + 1 of Q by Q_r.
        let rotate_rows = |m: &mut Mat<c64>| {
            for c in k..size {
                let (a, b) = (m[(k, c)], m[(k + 1, c)]);
                m[(k, c)] = a * w1.conj() + b * w2.conj();
                m[(k + 1, c)] = b * w1 - a * w2;
            }
        };
        rotate_rows(&mut self.s);
        rotate_rows(&mut self.t);
        if let Some(q) = &mut self.q {
            for r in 0..size {
                let (a, b) = (q[(r, k)], q[(r, k + 1)]);
                q[(r, k)] = a * w1 + b * w2;
                q[(r, k + 1)] = b * w1.conj() - a * w2.conj();
            }
        }
        // What is left below the diagonal is the swap's error: at most 20 eps of the
        // blocks (ztgex2's weak stability test; 1e3 eps gave the same answers on the
        // mixed-mode sweep's seeds 23 and 1).
        let tol = 20.0 * f64::EPSILON;
        if !(self.s[(k + 1, k)].norm() <= tol * ns && self.t[(k + 1, k)].norm() <= tol * nt) {
            return Err(Failure::Decomposition);
        }
        self.s[(k + 1, k)] = c64::new(0.0, 0.0);
        self.t[(k + 1, k)] = c64::new(0.0, 0.0);
        Ok(())
    }

    /// Whether $Q S Z^H$ and $Q T Z^H$ reproduce `h` and `j` (real, column-major) to a
    /// small multiple of rounding in norm (a form made `with_q`).
    #[cfg(test)]
    fn reproduces(&self, h: &[f64], j: &[f64]) -> bool {
        let Some(q) = &self.q else {
            return false;
        };
        let size = self.s.nrows();
        let mut qm = Mat::<c64>::zeros(size, size);
        let mut prod = Mat::<c64>::zeros(size, size);
        let one = c64::new(1.0, 0.0);
        let mut check = |m: &Mat<c64>, want: &[f64]| {
            // faer's products with the parallelism named (its operators read the global
            // setting), then the plain loops' register state restored.
            faer::linalg::matmul::matmul(
                qm.as_mut(),
                faer::Accum::Replace,
                q.as_ref(),
                m.as_ref(),
                one,
                Par::Seq,
            );
            faer::linalg::matmul::matmul(
                prod.as_mut(),
                faer::Accum::Replace,
                qm.as_ref(),
                self.z.adjoint(),
                one,
                Par::Seq,
            );
            crate::dense::end_faer_simd();
            let (mut err, mut scale) = (0.0_f64, 0.0_f64);
            for c in 0..size {
                for r in 0..size {
                    let w = want[r + c * size];
                    err += (prod[(r, c)] - c64::new(w, 0.0)).norm_sqr();
                    scale += w * w;
                }
            }
            err.sqrt() <= 1e3 * (size as f64) * f64::EPSILON * scale.sqrt()
        };
        check(&self.s, h) && check(&self.t, j)
    }
}

/// $(a, b) / \|(a, b)\|$, or `None` for a zero or non-finite vector.
fn unit(a: c64, b: c64) -> Option<(c64, c64)> {
    let norm = (a.norm_sqr() + b.norm_sqr()).sqrt();
    (norm > 0.0 && norm.is_finite()).then(|| (a / norm, b / norm))
}

/// $A^{-1} B$ by Gaussian elimination with partial pivoting, or `None` when a pivot is at
/// most $\varepsilon$ times $A$'s largest entry (singular to working precision; a cruder
/// test than SciPy's reciprocal condition of the triangular factor).
fn solve_complex(mut a: Mat<c64>, mut b: Mat<c64>) -> Option<Mat<c64>> {
    let n = a.nrows();
    let nrhs = b.ncols();
    let scale = (0..n)
        .flat_map(|c| (0..n).map(move |r| (r, c)))
        .fold(0.0_f64, |acc, (r, c)| acc.max(a[(r, c)].norm()));
    for k in 0..n {
        let p = (k..n).max_by(|&x, &y| a[(x, k)].norm().total_cmp(&a[(y, k)].norm()))?;
        if !(a[(p, k)].norm() > f64::EPSILON * scale) {
            return None;
        }
        for c in 0..n {
            let t = a[(k, c)];
            a[(k, c)] = a[(p, c)];
            a[(p, c)] = t;
        }
        for c in 0..nrhs {
            let t = b[(k, c)];
            b[(k, c)] = b[(p, c)];
            b[(p, c)] = t;
        }
        let pivot = a[(k, k)];
        for r in k + 1..n {
            let l = a[(r, k)] / pivot;
            if l == c64::new(0.0, 0.0) {
                continue;
            }
            for c in k..n {
                let v = a[(k, c)];
                a[(r, c)] -= l * v;
            }
            for c in 0..nrhs {
                let v = b[(k, c)];
                b[(r, c)] -= l * v;
            }
        }
    }
    for c in 0..nrhs {
        for r in (0..n).rev() {
            let mut v = b[(r, c)];
            for k in r + 1..n {
                v -= a[(r, k)] * b[(k, c)];
            }
            b[(r, c)] = v / a[(r, r)];
        }
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solve(a: &[f64], b: &[f64], q: &[f64], r: &[f64], n: usize, m: usize) -> Vec<f64> {
        let d = Riccati {
            n,
            m,
            a,
            b,
            q,
            r,
            s: None,
        };
        // Both candidates must be accurate on these well-conditioned problems.
        let [direct, cayley] = stabilizing_solution(&d).expect("a pencil");
        let (direct, cayley) = (direct.expect("direct"), cayley.expect("Cayley"));
        let scale = crate::dense::max_abs(&direct);
        for (u, v) in direct.iter().zip(&cayley) {
            assert!(
                (u - v).abs() <= 1e-10 * scale,
                "{direct:?} against {cayley:?}"
            );
        }
        direct
    }

    #[test]
    fn scaling_refuses_non_finite_and_zero_pencils() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (mut h, mut j) = (vec![1.0, bad, 2.0, 3.0], vec![1.0; 4]);
            assert_eq!(
                scale_to_unit(&mut h, &mut j),
                Err(Failure::Decomposition),
                "{bad}"
            );
            let (mut h, mut j) = (vec![1.0; 4], vec![0.5, 0.0, bad, 1.0]);
            assert_eq!(
                scale_to_unit(&mut h, &mut j),
                Err(Failure::Decomposition),
                "{bad}"
            );
        }
        let (mut h, mut j) = (vec![0.0; 4], vec![0.0; 4]);
        assert_eq!(scale_to_unit(&mut h, &mut j), Err(Failure::Decomposition));
        // A finite pencil: the largest entry lands in [2^-1/2, 2^1/2), by a power of two.
        let (mut h, mut j) = (vec![3e10, -1.0, 0.0, 2.0], vec![1e-3, 5e9, 0.0, 0.0]);
        scale_to_unit(&mut h, &mut j).unwrap();
        let f = h[1].abs().recip();
        assert_eq!(f, f.log2().round().exp2());
        assert!((0.5f64.sqrt()..2f64.sqrt()).contains(&h[0]), "{h:?}");
        assert_eq!(j[1] * f, 5e9);
    }

    #[test]
    fn scalar_closed_form() {
        // x = a^2 x - (a b x)^2 / (r + b^2 x) + q with a = 2, b = q = r = 1:
        // x^2 - 4x - 1 = 0, stabilizing root 2 + sqrt 5.
        let x = solve(&[2.0], &[1.0], &[1.0], &[1.0], 1, 1);
        assert!((x[0] - (2.0 + 5f64.sqrt())).abs() < 1e-14 * x[0], "{x:?}");
        // Badly scaled: a = 0.5, b = 1e4, q = 1e-8, r = 1e8; closed form below.
        let (a, b, q, r) = (0.5_f64, 1e4, 1e-8, 1e8);
        let lin = r * (1.0 - a * a) - q * b * b;
        let want = 2.0 * q * r / (lin + (lin * lin + 4.0 * b * b * q * r).sqrt());
        let x = solve(&[a], &[b], &[q], &[r], 1, 1);
        assert!((x[0] - want).abs() < 1e-13 * want, "{} vs {want}", x[0]);
    }

    #[test]
    fn decoupled_modes_match_their_scalar_solutions() {
        // diag(2, 0.5, -3, 0, 1e-8) with b = diag(1, 1e-2, 1e3, 1, 1) on five inputs; x_ii
        // solves the i-th scalar DARE (closed form as in scalar_closed_form). The zero and
        // 1e-8 modes put eigenvalues at and near 0 and infinity in the pencil.
        let modes = [
            (2.0, 1.0, 1.0, 1.0),
            (0.5, 1e-2, 1e3, 1e-3),
            (-3.0, 1e3, 1e-4, 1e2),
            (0.0, 1.0, 2.0, 1.0),
            (1e-8, 1.0, 1.0, 1.0),
        ];
        let n = modes.len();
        let diag = |k: usize| {
            let mut v = vec![0.0; n * n];
            for (i, m) in modes.iter().enumerate() {
                v[i + i * n] = [m.0, m.1, m.2, m.3][k];
            }
            v
        };
        let x = solve(&diag(0), &diag(1), &diag(2), &diag(3), n, n);
        for (i, &(a, b, q, r)) in modes.iter().enumerate() {
            let lin = r * (1.0 - a * a) - q * b * b;
            let disc = (lin * lin + 4.0 * b * b * q * r).sqrt();
            let want = if lin > 0.0 {
                2.0 * q * r / (lin + disc)
            } else {
                (-lin + disc) / (2.0 * b * b)
            };
            assert!(
                (x[i + i * n] - want).abs() <= 1e-12 * want,
                "mode {i}: {} vs {want}",
                x[i + i * n]
            );
            for j in 0..n {
                if j != i {
                    assert!(
                        x[i + j * n].abs() <= 1e-12 * want,
                        "x[{i},{j}] = {}",
                        x[i + j * n]
                    );
                }
            }
        }
    }

    #[test]
    fn reordering_keeps_the_decomposition() {
        // Random pencils (seeded normal entries) of orders 6 and 40 (faer's blocked QZ) in
        // Schur form, reordered both ways (Cayley: the left half plane first; direct: the
        // inside of the unit circle first): they must still reproduce the pencil, with
        // the same eigenvalues, the stable ones first.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        for n in [6, 40] {
            let mut normal = || rng.sample::<f64, _>(rand_distr::StandardNormal);
            let h: Vec<f64> = (0..n * n).map(|_| normal()).collect();
            let j: Vec<f64> = (0..n * n).map(|_| normal()).collect();
            for cayley in [true, false] {
                let is_stable = |e: &c64| if cayley { e.re < 0.0 } else { e.norm() < 1.0 };
                let mut schur = Schur::new(&h, &j, n, true).expect("a Schur form");
                assert!(schur.reproduces(&h, &j), "QZ itself");
                let eigs = |sc: &Schur| -> Vec<c64> {
                    (0..n).map(|k| sc.s[(k, k)] / sc.t[(k, k)]).collect()
                };
                let before = eigs(&schur);
                let stable = schur.order_stable_first(cayley).expect("swaps");
                assert!(schur.reproduces(&h, &j), "after reordering ({cayley})");
                let after = eigs(&schur);
                assert_eq!(stable, before.iter().filter(|e| is_stable(e)).count());
                assert!(stable > 0 && stable < n, "{before:?}");
                assert!(
                    after[..stable].iter().all(is_stable) && !after[stable..].iter().any(is_stable),
                    "{after:?} ({cayley})"
                );
                // The same eigenvalues: each of before has one of after within rounding.
                for e in &before {
                    let nearest = after
                        .iter()
                        .map(|f| (e - f).norm())
                        .fold(f64::INFINITY, f64::min);
                    assert!(nearest <= 1e-10 * e.norm().max(1.0), "{e} lost: {after:?}");
                }
            }
        }
    }
}

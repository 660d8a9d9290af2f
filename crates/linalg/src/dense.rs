//! Dense kernels on column-major slices: $C \leftarrow C + \alpha\,\mathrm{op}(A)\,\mathrm{op}(B)$,
//! LU with partial pivoting, Cholesky, norms.
//!
//! Every matrix here is a contiguous column-major slice whose leading dimension is its
//! number of rows. Small problems run in plain loops, because faer's per-call overhead
//! dominates on 4x4 matrices (see `docs/performance.md`); from [`GEMM_FAER_FROM`]
//! (products) and [`LU_FAER_FROM`] (LU) on, the kernels hand zero-copy views to faer, and
//! the other order-dependent choices of the crate switch at [`FAER_THRESHOLD`]. Nothing
//! here allocates except the large-size LU and Cholesky paths, which own faer's
//! factorizations and grow their buffers once.

use faer::{Accum, MatMut, MatRef, Par};

/// From this order on, faer's kernels take the rest of the crate's order-dependent work
/// (the triangular solves, Cholesky checks, symmetric products and residual of the DARE,
/// the Stein solver, the vectorized build of the eigenvalue iteration). Moving these to
/// order 10 with the products made the DARE on the formula-defined order-16 system of
/// `tests/dare_properties.rs` less accurate (relative residual 7.8e-14 against 8.8e-15),
/// so they stay.
pub(crate) const FAER_THRESHOLD: usize = 24;

/// From this order (the largest of the three dimensions) on, [`gemm`] calls faer's
/// product. Measured on the DARE of seeded random systems (m = n/4, spectral radius 1.2;
/// minimum of 1000 calls, µs): with the loops up to order 23 n = 10: 41.7, 12: 61.5,
/// 16: 113.9, 20: 200, 23: 347; with faer's product from order 10 (and its LU, below)
/// 30.5, 41.7, 65.3, 102, 154; order 9 is no faster with faer (46.6 against 39.2).
const GEMM_FAER_FROM: usize = 10;

/// From this order on, [`Lu`] factors and solves with faer (see [`GEMM_FAER_FROM`]).
const LU_FAER_FROM: usize = 10;

/// Clears the upper halves of the vector registers (`vzeroupper`) after a faer kernel.
///
/// Some of faer's AVX-512 matrix-product kernels return with the upper register halves
/// dirty. Code compiled for the baseline target (SSE2 encoding, as this workspace is)
/// then pays for the dirty state on every vector instruction: the Francis QR on the
/// 64 x 64 closed loop of `dare/random_n64` took 1.26 ms after a faer product against
/// 0.45 ms without one (the same instructions; best of 200). Call this after a faer call
/// whose result plain loops then work on (the other crates of the workspace do, after
/// their own faer products). A no-op without AVX; safe (pulp's checked intrinsic).
#[inline]
pub fn end_faer_simd() {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx) = faer::traits::pulp::core_arch::x86::Avx::try_new() {
        avx._mm256_zeroupper();
    }
}

/// Whether an operand is used as stored or transposed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Op {
    /// As stored.
    N,
    /// Transposed.
    T,
}

#[inline(always)]
fn at(a: &[f64], rows: usize, op: Op, i: usize, j: usize) -> f64 {
    match op {
        Op::N => a[i + j * rows],
        Op::T => a[j + i * rows],
    }
}

/// `c (m x n) = [c +] alpha * op(a) * op(b)`, with `op(a)` of shape `m x k`.
///
/// `accumulate` adds to `c` instead of overwriting it.
pub(crate) fn gemm(
    c: &mut [f64],
    accumulate: bool,
    alpha: f64,
    a: &[f64],
    op_a: Op,
    b: &[f64],
    op_b: Op,
    m: usize,
    n: usize,
    k: usize,
) {
    debug_assert_eq!(c.len(), m * n);
    debug_assert_eq!(a.len(), m * k);
    debug_assert_eq!(b.len(), k * n);
    if m.max(n).max(k) >= GEMM_FAER_FROM {
        let (ar, ac) = if op_a == Op::N { (m, k) } else { (k, m) };
        let (br, bc) = if op_b == Op::N { (k, n) } else { (n, k) };
        let av = MatRef::from_column_major_slice(a, ar, ac);
        let bv = MatRef::from_column_major_slice(b, br, bc);
        let av = if op_a == Op::N { av } else { av.transpose() };
        let bv = if op_b == Op::N { bv } else { bv.transpose() };
        let cv = MatMut::from_column_major_slice_mut(c, m, n);
        let beta = if accumulate {
            Accum::Add
        } else {
            Accum::Replace
        };
        faer::linalg::matmul::matmul(cv, beta, av, bv, alpha, Par::Seq);
        end_faer_simd();
        return;
    }
    if m == n && n == k && gemm_square_fixed(c, accumulate, alpha, a, op_a, b, op_b, n) {
        return;
    }
    let a_rows = if op_a == Op::N { m } else { k };
    let b_rows = if op_b == Op::N { k } else { n };
    if !accumulate {
        c.fill(0.0);
    }
    match (op_a, op_b) {
        (Op::N, _) => {
            // Column-oriented axpy form, unit stride on a and c:
            // c[:, j] += alpha * sum_p op(b)[p, j] a[:, p]. No zero test on the scalar:
            // it would block vectorization and costs more than it saves on dense data.
            for j in 0..n {
                let cj = &mut c[j * m..(j + 1) * m];
                for p in 0..k {
                    let s = alpha
                        * match op_b {
                            Op::N => b[p + j * k],
                            Op::T => b[j + p * n],
                        };
                    let ap = &a[p * m..(p + 1) * m];
                    for (ci, ai) in cj.iter_mut().zip(ap) {
                        *ci += s * ai;
                    }
                }
            }
        }
        (Op::T, Op::N) => {
            // Dot-product form: unit stride on both columns.
            for j in 0..n {
                let bj = &b[j * k..(j + 1) * k];
                for i in 0..m {
                    let ai = &a[i * k..(i + 1) * k];
                    let mut s = 0.0;
                    for (x, y) in ai.iter().zip(bj) {
                        s += x * y;
                    }
                    c[i + j * m] += alpha * s;
                }
            }
        }
        (Op::T, Op::T) => {
            for j in 0..n {
                for p in 0..k {
                    let s = alpha * at(b, b_rows, op_b, p, j);
                    for i in 0..m {
                        c[i + j * m] += s * at(a, a_rows, op_a, i, p);
                    }
                }
            }
        }
    }
}

/// Square products of order 2..=8 with the order and the transpositions known at compile
/// time, so the loops unroll: about 3x faster than the general loops on 4x4 (measured,
/// `docs/performance.md`). Returns false (doing nothing) for other orders.
fn gemm_square_fixed(
    c: &mut [f64],
    accumulate: bool,
    alpha: f64,
    a: &[f64],
    op_a: Op,
    b: &[f64],
    op_b: Op,
    n: usize,
) -> bool {
    macro_rules! go {
        ($n:literal) => {
            match (op_a, op_b) {
                (Op::N, Op::N) => fixed::<$n, false, false>(c, accumulate, alpha, a, b),
                (Op::N, Op::T) => fixed::<$n, false, true>(c, accumulate, alpha, a, b),
                (Op::T, Op::N) => fixed::<$n, true, false>(c, accumulate, alpha, a, b),
                (Op::T, Op::T) => fixed::<$n, true, true>(c, accumulate, alpha, a, b),
            }
        };
    }
    match n {
        2 => go!(2),
        3 => go!(3),
        4 => go!(4),
        5 => go!(5),
        6 => go!(6),
        7 => go!(7),
        8 => go!(8),
        _ => false,
    }
}

/// `c = [c +] alpha op(a) op(b)` for `N x N` column-major arrays; `TA`, `TB` transpose.
#[inline(always)]
fn fixed<const N: usize, const TA: bool, const TB: bool>(
    c: &mut [f64],
    accumulate: bool,
    alpha: f64,
    a: &[f64],
    b: &[f64],
) -> bool {
    let (Ok(a), Ok(b)) = (
        <&[[f64; N]; N]>::try_from(a.as_chunks::<N>().0),
        <&[[f64; N]; N]>::try_from(b.as_chunks::<N>().0),
    ) else {
        return false;
    };
    let Ok(c) = <&mut [[f64; N]; N]>::try_from(c.as_chunks_mut::<N>().0) else {
        return false;
    };
    // Columns: a[j][i] is A(i, j).
    let mut out = [[0.0; N]; N];
    for j in 0..N {
        for p in 0..N {
            let s = if TB { b[p][j] } else { b[j][p] };
            for i in 0..N {
                let v = if TA { a[i][p] } else { a[p][i] };
                out[j][i] += s * v;
            }
        }
    }
    for j in 0..N {
        for i in 0..N {
            let v = alpha * out[j][i];
            c[j][i] = if accumulate { c[j][i] + v } else { v };
        }
    }
    true
}

/// An LU factorization with partial pivoting of a square matrix, `P A = L U`.
#[derive(Debug)]
pub(crate) enum Lu {
    /// Factors and row interchanges stored in place (LAPACK `getrf` layout).
    Small {
        n: usize,
        lu: Vec<f64>,
        piv: Vec<usize>,
    },
    /// faer's factorization (`lu_in_place`, sequential), for large orders, in buffers this
    /// value owns: refactoring and solving allocate nothing once they have grown.
    Large(LargeLu),
}

/// The buffers of [`Lu::Large`]: `L` (unit lower) and `U` packed in `lu`, the row
/// permutation and its inverse, and faer's scratch with the number of right-hand sides
/// it is sized for (in a `RefCell`, so that solving takes `&self`).
pub(crate) struct LargeLu {
    n: usize,
    lu: Vec<f64>,
    fwd: Vec<usize>,
    bwd: Vec<usize>,
    scratch: core::cell::RefCell<(faer::dyn_stack::MemBuffer, usize)>,
}

impl core::fmt::Debug for LargeLu {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LargeLu")
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

impl LargeLu {
    fn scratch_req(n: usize, nrhs: usize) -> faer::dyn_stack::StackReq {
        use faer::linalg::lu::partial_pivoting::{factor, solve};
        let params = faer::Spec::new(<factor::PartialPivLuParams as faer::Auto<f64>>::auto());
        factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, params).or(
            solve::solve_in_place_scratch::<usize, f64>(n, nrhs, Par::Seq),
        )
    }

    /// Factors `a` into the buffers (grown when `n` changed); returns the pivot ratio.
    fn factor(&mut self, a: &[f64], n: usize) -> f64 {
        use faer::linalg::lu::partial_pivoting::factor;
        if self.n != n {
            self.n = n;
            self.lu.resize(n * n, 0.0);
            self.fwd.resize(n, 0);
            self.bwd.resize(n, 0);
            self.scratch.get_mut().1 = 0;
        }
        let (scratch, rhs) = self.scratch.get_mut();
        if *rhs < n {
            *scratch = faer::dyn_stack::MemBuffer::new(Self::scratch_req(n, n));
            *rhs = n;
        }
        self.lu.copy_from_slice(&a[..n * n]);
        let params = faer::Spec::new(<factor::PartialPivLuParams as faer::Auto<f64>>::auto());
        factor::lu_in_place(
            MatMut::from_column_major_slice_mut(&mut self.lu, n, n),
            &mut self.fwd,
            &mut self.bwd,
            Par::Seq,
            faer::dyn_stack::MemStack::new(scratch),
            params,
        );
        end_faer_simd();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
        for i in 0..n {
            let p = self.lu[i + i * n].abs();
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if hi > 0.0 { lo / hi } else { 0.0 }
    }

    fn solve_in_place(&self, b: &mut [f64], nrhs: usize) {
        let n = self.n;
        // Only this method borrows the scratch, and it does not call itself.
        let mut guard = self.scratch.borrow_mut();
        let (scratch, rhs) = &mut *guard;
        if *rhs < nrhs {
            *scratch = faer::dyn_stack::MemBuffer::new(Self::scratch_req(n, nrhs));
            *rhs = nrhs;
        }
        let lu = MatRef::from_column_major_slice(&self.lu, n, n);
        // `fwd` and `bwd` come from `lu_in_place`, so they are inverse permutations.
        let perm = faer::perm::PermRef::new_checked(&self.fwd, &self.bwd, n);
        // The unit lower solve reads only the strict lower triangle, the upper one only
        // the upper triangle: the packed factors serve as both.
        faer::linalg::lu::partial_pivoting::solve::solve_in_place_with_conj(
            lu,
            lu,
            perm,
            faer::Conj::No,
            MatMut::from_column_major_slice_mut(b, n, nrhs),
            Par::Seq,
            faer::dyn_stack::MemStack::new(scratch),
        );
        end_faer_simd();
    }

    /// `dst = A^{-1} src` (`n x nrhs`), with the row permutation applied while copying:
    /// one pass over the right-hand sides where a copy and [`LargeLu::solve_in_place`]
    /// (whose permutation goes through faer's scratch and back) make three. The same
    /// triangular solves, so the same bits.
    fn solve_into(&self, src: &[f64], dst: &mut [f64], nrhs: usize) {
        let n = self.n;
        let dst = &mut dst[..n * nrhs];
        for (d, s) in dst.chunks_exact_mut(n).zip(src.chunks_exact(n)) {
            for (x, &p) in d.iter_mut().zip(&self.fwd) {
                *x = s[p];
            }
        }
        let lu = MatRef::from_column_major_slice(&self.lu, n, n);
        let mut rhs = MatMut::from_column_major_slice_mut(dst, n, nrhs);
        faer::linalg::triangular_solve::solve_unit_lower_triangular_in_place(
            lu,
            rhs.as_mut(),
            Par::Seq,
        );
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(lu, rhs, Par::Seq);
        end_faer_simd();
    }
}

impl Lu {
    /// Factors the `n x n` matrix `a` (consumed as workspace for small orders).
    ///
    /// Returns the smallest-to-largest pivot ratio with the factors, so callers can
    /// reject numerically singular matrices.
    pub(crate) fn factor(a: &[f64], n: usize) -> (Self, f64) {
        let mut lu = Lu::Small {
            n: 0,
            lu: Vec::new(),
            piv: Vec::new(),
        };
        let ratio = lu.refactor(a, n);
        (lu, ratio)
    }

    /// Factors `a` again, reusing this value's buffers when the size class (below or from
    /// [`LU_FAER_FROM`]) is unchanged (no allocation in iterative loops). Returns the
    /// pivot ratio as [`Lu::factor`] does.
    pub(crate) fn refactor(&mut self, a: &[f64], n: usize) -> f64 {
        if n >= LU_FAER_FROM {
            if !matches!(self, Lu::Large(_)) {
                *self = Lu::Large(LargeLu {
                    n: usize::MAX,
                    lu: Vec::new(),
                    fwd: Vec::new(),
                    bwd: Vec::new(),
                    scratch: core::cell::RefCell::new((
                        faer::dyn_stack::MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
                        0,
                    )),
                });
            }
            let Lu::Large(large) = self else {
                unreachable!("set just above")
            };
            return large.factor(a, n);
        }
        if !matches!(self, Lu::Small { .. }) {
            *self = Lu::Small {
                n: 0,
                lu: Vec::new(),
                piv: Vec::new(),
            };
        }
        let Lu::Small { n: old, lu, piv } = self else {
            unreachable!("set just above")
        };
        if *old != n || lu.len() != n * n {
            lu.resize(n * n, 0.0);
            piv.resize(n, 0);
            *old = n;
        }
        lu.copy_from_slice(&a[..n * n]);
        factor_small(lu, piv, n)
    }

    /// `dst = A^{-1} src` for `n x nrhs` matrices; the bits of copying `src` to `dst` and
    /// calling [`Lu::solve_in_place`], with fewer passes over memory for large orders.
    pub(crate) fn solve_into(&self, src: &[f64], dst: &mut [f64], nrhs: usize) {
        match self {
            Lu::Large(lu) => lu.solve_into(src, dst, nrhs),
            Lu::Small { .. } => {
                dst.copy_from_slice(src);
                self.solve_in_place(dst, nrhs);
            }
        }
    }

    /// Overwrites the `n x nrhs` matrix `b` with `A^{-1} b`.
    pub(crate) fn solve_in_place(&self, b: &mut [f64], nrhs: usize) {
        match self {
            Lu::Large(lu) => lu.solve_in_place(b, nrhs),
            Lu::Small { n, lu, piv } => {
                fn fixed<const N: usize>(lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize) {
                    solve_core(&lu[..N * N], &piv[..N], b, nrhs, N);
                }
                match *n {
                    1 => fixed::<1>(lu, piv, b, nrhs),
                    2 => fixed::<2>(lu, piv, b, nrhs),
                    3 => fixed::<3>(lu, piv, b, nrhs),
                    4 => fixed::<4>(lu, piv, b, nrhs),
                    5 => fixed::<5>(lu, piv, b, nrhs),
                    6 => fixed::<6>(lu, piv, b, nrhs),
                    7 => fixed::<7>(lu, piv, b, nrhs),
                    8 => fixed::<8>(lu, piv, b, nrhs),
                    n => solve_core(lu, piv, b, nrhs, n),
                }
            }
        }
    }
}

/// Forward and back substitution with the `getrf`-layout factors, all right-hand sides.
#[inline(always)]
fn solve_core(lu: &[f64], piv: &[usize], b: &mut [f64], nrhs: usize, n: usize) {
    for x in b[..n * nrhs].chunks_exact_mut(n) {
        for k in 0..n {
            x.swap(k, piv[k]);
        }
        // Unit lower triangle, column by column.
        for j in 0..n {
            let xj = x[j];
            for i in j + 1..n {
                x[i] -= lu[i + j * n] * xj;
            }
        }
        // Upper triangle, backwards.
        for j in (0..n).rev() {
            let xj = x[j] / lu[j + j * n];
            x[j] = xj;
            for i in 0..j {
                x[i] -= lu[i + j * n] * xj;
            }
        }
    }
}

/// Unblocked right-looking LU with partial pivoting, in place; returns the pivot ratio.
///
/// Orders up to 8 run a copy specialized for the order (loops unrolled, bounds checks
/// gone): a 4x4 factorization drops from about 1300 to about 300 instructions (callgrind).
fn factor_small(lu: &mut [f64], piv: &mut [usize], n: usize) -> f64 {
    fn fixed<const N: usize>(lu: &mut [f64], piv: &mut [usize]) -> f64 {
        factor_core(&mut lu[..N * N], &mut piv[..N], N)
    }
    match n {
        1 => fixed::<1>(lu, piv),
        2 => fixed::<2>(lu, piv),
        3 => fixed::<3>(lu, piv),
        4 => fixed::<4>(lu, piv),
        5 => fixed::<5>(lu, piv),
        6 => fixed::<6>(lu, piv),
        7 => fixed::<7>(lu, piv),
        8 => fixed::<8>(lu, piv),
        _ => factor_core(lu, piv, n),
    }
}

#[inline(always)]
fn factor_core(lu: &mut [f64], piv: &mut [usize], n: usize) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
    for k in 0..n {
        let mut p = k;
        let mut best = lu[k + k * n].abs();
        for i in k + 1..n {
            let v = lu[i + k * n].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                lu.swap(k + j * n, p + j * n);
            }
        }
        lo = lo.min(best);
        hi = hi.max(best);
        let d = lu[k + k * n];
        if d == 0.0 {
            continue;
        }
        let inv = 1.0 / d;
        for i in k + 1..n {
            lu[i + k * n] *= inv;
        }
        for j in k + 1..n {
            let ukj = lu[k + j * n];
            for i in k + 1..n {
                lu[i + j * n] -= lu[i + k * n] * ukj;
            }
        }
    }
    if hi > 0.0 && lo.is_finite() {
        lo / hi
    } else {
        0.0
    }
}

/// faer's Cholesky factorization (`llt::factor::cholesky_in_place`, sequential, default
/// parameters and no regularization: the arithmetic of `Llt::new(a, Side::Lower)`) in
/// buffers this value keeps, for the orders from [`FAER_THRESHOLD`] on: factoring again at
/// an order factored before allocates nothing.
///
/// Each order gets its own factor storage, a `Mat::zeros` as `Llt::new` allocates it, so
/// that the memory layout the kernels see (stride and alignment) depends on the order
/// alone and not on what the buffers held before: the same bits as `Llt::new`, whatever
/// ran earlier. The orders a DARE factors at are few (its order, and the ranks of the
/// Woodbury steps, which double from step to step).
#[derive(Default)]
pub(crate) struct LargeLlt {
    factors: Vec<faer::Mat<f64>>,
    scratch: Option<faer::dyn_stack::MemBuffer>,
    scratch_for: usize,
}

impl core::fmt::Debug for LargeLlt {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LargeLlt")
            .field(
                "orders",
                &self.factors.iter().map(|l| l.nrows()).collect::<Vec<_>>(),
            )
            .finish_non_exhaustive()
    }
}

impl LargeLlt {
    /// Factors the symmetric `n x n` matrix `a` (its lower triangle is read) as
    /// $A = L L^T$; `None` when faer finds it not positive definite (the verdict of
    /// `Llt::new`).
    pub(crate) fn factor(&mut self, a: &[f64], n: usize) -> Option<MatRef<'_, f64>> {
        use faer::linalg::cholesky::llt::factor;
        let at = match self.factors.iter().position(|l| l.nrows() == n) {
            Some(at) => at,
            None => {
                self.factors.push(faer::Mat::zeros(n, n));
                self.factors.len() - 1
            }
        };
        if self.scratch.is_none() || self.scratch_for < n {
            self.scratch = Some(faer::dyn_stack::MemBuffer::new(
                factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default()),
            ));
            self.scratch_for = n;
        }
        let src = MatRef::from_column_major_slice(&a[..n * n], n, n);
        let scratch = self.scratch.as_mut()?;
        if !llt_factor(&mut self.factors[at], src, scratch) {
            return None;
        }
        Some(self.factors[at].as_ref())
    }
}

/// faer scratch kept between calls: made for the first request, remade only when a later
/// one needs more size or alignment.
pub(crate) struct KeptScratch {
    buf: Option<faer::dyn_stack::MemBuffer>,
    /// The size and alignment in bytes `buf` was made for.
    made_for: (usize, usize),
}

impl KeptScratch {
    /// No buffer yet.
    pub(crate) const fn new() -> Self {
        Self {
            buf: None,
            made_for: (0, 0),
        }
    }

    /// A buffer that serves `req`.
    pub(crate) fn get(
        &mut self,
        req: faer::dyn_stack::StackReq,
    ) -> &mut faer::dyn_stack::MemBuffer {
        let need = (req.size_bytes(), req.align_bytes());
        let fits = self.made_for.0 >= need.0 && self.made_for.1 >= need.1;
        if !fits || self.buf.is_none() {
            self.made_for = need;
            self.buf = None;
        }
        self.buf
            .get_or_insert_with(|| faer::dyn_stack::MemBuffer::new(req))
    }

    /// Whether a buffer is kept.
    #[cfg(test)]
    pub(crate) fn is_kept(&self) -> bool {
        self.buf.is_some()
    }
}

impl Default for KeptScratch {
    fn default() -> Self {
        Self::new()
    }
}

/// Factors the symmetric `src` (its lower triangle is read) into `l`, a matrix of its
/// shape, as `Llt::new(src, Side::Lower)` does: its lower triangle on zeros, faer's
/// `cholesky_in_place` (sequential, default parameters, no regularization) with
/// `scratch` (at least `cholesky_in_place_scratch` of the order), and the strict upper
/// triangle cleared after. Whether `src` is positive definite (faer's verdict).
pub(crate) fn llt_factor(
    l: &mut faer::Mat<f64>,
    src: MatRef<'_, f64>,
    scratch: &mut faer::dyn_stack::MemBuffer,
) -> bool {
    let n = src.nrows();
    for j in 0..n {
        let col = l.col_as_slice_mut(j);
        col[..j].fill(0.0);
        for (i, x) in col.iter_mut().enumerate().skip(j) {
            *x = src[(i, j)];
        }
    }
    let definite = faer::linalg::cholesky::llt::factor::cholesky_in_place(
        l.as_mut(),
        Default::default(),
        Par::Seq,
        faer::dyn_stack::MemStack::new(scratch),
        Default::default(),
    )
    .is_ok();
    end_faer_simd();
    if definite {
        for j in 1..n {
            l.col_as_slice_mut(j)[..j].fill(0.0);
        }
    }
    definite
}

/// Overwrites the `n x nrhs` matrix `b` with $L^{-1} b$, or with $(L L^T)^{-1} b$ when
/// `full`, for a factor `l` of [`LargeLlt::factor`]: faer's triangular solves, sequential
/// (those of `Llt`'s `solve_in_place`). No allocation.
pub(crate) fn llt_solve_in_place(l: MatRef<'_, f64>, b: &mut [f64], nrhs: usize, full: bool) {
    let n = l.nrows();
    let b = MatMut::from_column_major_slice_mut(b, n, nrhs);
    if full {
        let stack = faer::dyn_stack::MemStack::new(&mut []);
        faer::linalg::cholesky::llt::solve::solve_in_place_with_conj(
            l,
            faer::Conj::No,
            b,
            Par::Seq,
            stack,
        );
    } else {
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, b, Par::Seq);
    }
    end_faer_simd();
}

/// Cholesky factor of a symmetric matrix, or the index and value of the first pivot that
/// is not positive. Reads only the lower triangle of `a`; writes `L` to `l`.
pub(crate) fn cholesky(l: &mut [f64], a: &[f64], n: usize) -> Result<(), (usize, f64)> {
    l.copy_from_slice(a);
    cholesky_in_place(l, n)
}

/// [`cholesky`] of the matrix in `l`, overwritten by its factor.
pub(crate) fn cholesky_in_place(l: &mut [f64], n: usize) -> Result<(), (usize, f64)> {
    for j in 0..n {
        let mut d = l[j + j * n];
        for p in 0..j {
            d -= l[j + p * n] * l[j + p * n];
        }
        if !(d > 0.0) {
            return Err((j, d));
        }
        let d = d.sqrt();
        l[j + j * n] = d;
        for i in j + 1..n {
            let mut s = l[i + j * n];
            for p in 0..j {
                s -= l[i + p * n] * l[j + p * n];
            }
            l[i + j * n] = s / d;
        }
        for i in 0..j {
            l[i + j * n] = 0.0;
        }
    }
    Ok(())
}

/// Overwrites the `n x nrhs` matrix `b` with `L^{-1} b` for lower-triangular `L` (`l`).
///
/// Four right-hand sides go through each column of `L` together, each with the operations
/// (and bits) of its own substitution: one at a time, every step waits for the division
/// before it, and the `m = 16` solves of `dare/random_n64` took 5 % of its time.
pub(crate) fn solve_lower_in_place(l: &[f64], n: usize, b: &mut [f64], nrhs: usize) {
    let step = |x: &mut [f64], j: usize| {
        x[j] /= l[j + j * n];
        let xj = x[j];
        if xj != 0.0 {
            for (xi, lij) in x[j + 1..].iter_mut().zip(&l[j + 1 + j * n..(j + 1) * n]) {
                *xi -= lij * xj;
            }
        }
    };
    let b = &mut b[..n * nrhs];
    let mut blocks = b.chunks_exact_mut(4 * n.max(1));
    for block in &mut blocks {
        let mut xs: [&mut [f64]; 4] = split4(block, n);
        for j in 0..n {
            for x in xs.iter_mut() {
                step(x, j);
            }
        }
    }
    for x in blocks.into_remainder().chunks_exact_mut(n.max(1)) {
        for j in 0..n {
            step(x, j);
        }
    }
}

/// Overwrites the `n x nrhs` matrix `b` with `L^{-T} b` for lower-triangular `L` (`l`),
/// four right-hand sides at a time as [`solve_lower_in_place`].
pub(crate) fn solve_lower_transpose_in_place(l: &[f64], n: usize, b: &mut [f64], nrhs: usize) {
    let step = |x: &mut [f64], j: usize| {
        let mut s = x[j];
        for (lij, xi) in l[j + 1 + j * n..(j + 1) * n].iter().zip(&x[j + 1..]) {
            s -= lij * xi;
        }
        x[j] = s / l[j + j * n];
    };
    let b = &mut b[..n * nrhs];
    let mut blocks = b.chunks_exact_mut(4 * n.max(1));
    for block in &mut blocks {
        let mut xs: [&mut [f64]; 4] = split4(block, n);
        for j in (0..n).rev() {
            for x in xs.iter_mut() {
                step(x, j);
            }
        }
    }
    for x in blocks.into_remainder().chunks_exact_mut(n.max(1)) {
        for j in (0..n).rev() {
            step(x, j);
        }
    }
}

/// The four consecutive length-`n` columns of `block` (`4 n` long).
fn split4(block: &mut [f64], n: usize) -> [&mut [f64]; 4] {
    let (x0, rest) = block.split_at_mut(n);
    let (x1, rest) = rest.split_at_mut(n);
    let (x2, x3) = rest.split_at_mut(n);
    [x0, x1, x2, x3]
}

/// Matrix 1-norm (largest absolute column sum).
///
/// Four columns are summed side by side, each from its first row down as a plain loop
/// would (so the same bits): one column at a time, every addition waits for the one
/// before, which made the norms of the doubling loop a tenth of `dare/random_n64`.
pub(crate) fn norm1(a: &[f64], rows: usize, cols: usize) -> f64 {
    const LANES: usize = 4;
    let a = &a[..rows * cols];
    let mut best = 0.0_f64;
    let mut blocks = a.chunks_exact(LANES * rows.max(1));
    for block in &mut blocks {
        let (c0, rest) = block.split_at(rows);
        let (c1, rest) = rest.split_at(rows);
        let (c2, c3) = rest.split_at(rows);
        let mut s = [0.0_f64; LANES];
        for i in 0..rows {
            s[0] += c0[i].abs();
            s[1] += c1[i].abs();
            s[2] += c2[i].abs();
            s[3] += c3[i].abs();
        }
        for v in s {
            best = best.max(v);
        }
    }
    for col in blocks.remainder().chunks_exact(rows.max(1)) {
        best = best.max(col.iter().map(|v| v.abs()).sum::<f64>());
    }
    best
}

/// Largest absolute entry (`0.0` for an empty slice), over four interleaved lanes: the
/// maximum does not depend on the order, so the lanes give the bits of a plain loop
/// without its chain of dependent comparisons. NaN entries are skipped, as by `f64::max`.
pub(crate) fn max_abs(a: &[f64]) -> f64 {
    let mut m = [0.0_f64; 4];
    let mut chunks = a.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            m[k] = m[k].max(c[k].abs());
        }
    }
    let mut best = m[0].max(m[1]).max(m[2].max(m[3]));
    for v in chunks.remainder() {
        best = best.max(v.abs());
    }
    best
}

/// Frobenius norm, scaled to avoid overflow; NaN when an entry is NaN.
pub(crate) fn norm_fro(a: &[f64]) -> f64 {
    let scale = max_abs(a);
    // `max_abs` skips NaNs (f64::max): a matrix of NaNs and zeros has scale 0, and its
    // norm was 0 (stein's residual of an overflowed X came out as 0).
    if scale == 0.0 {
        return if a.iter().any(|v| v.is_nan()) {
            f64::NAN
        } else {
            0.0
        };
    }
    if !scale.is_finite() {
        return scale;
    }
    let s: f64 = a.iter().map(|v| (v / scale) * (v / scale)).sum();
    scale * s.sqrt()
}

/// Whether every entry is finite: eight entries at a time without a branch per entry.
pub(crate) fn all_finite(a: &[f64]) -> bool {
    a.chunks(8)
        .all(|c| c.iter().fold(true, |ok, v| ok & v.is_finite()))
}

/// Frobenius norm as a plain sum of squares over four lanes when that sum neither
/// overflows nor comes near the underflow range (each square is then exact to rounding and
/// no scaling is needed), else [`norm_fro`]. Both are exact to the rounding of their sums
/// (at worst `len * eps` relative, typically a few ulps, in a different order): the
/// relative residuals of `dare/random_n16..n256` moved by 1e-15 to 3e-14 of their value.
/// For `len = 4096` it takes about a quarter of the time of [`norm_fro`], which divides
/// every entry by the scale and sums in one chain (a third of `dare`'s residual
/// evaluation at order 64).
pub(crate) fn norm_fro_fast(a: &[f64]) -> f64 {
    let mut s = [0.0_f64; 4];
    let mut chunks = a.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            s[k] += c[k] * c[k];
        }
    }
    let mut sum = (s[0] + s[1]) + (s[2] + s[3]);
    for v in chunks.remainder() {
        sum += v * v;
    }
    if sum.is_finite() && sum >= 1e-280 {
        sum.sqrt()
    } else {
        norm_fro(a)
    }
}

/// Replaces a square matrix by its symmetric part `(a + a') / 2`.
pub(crate) fn symmetrize_in_place(a: &mut [f64], n: usize) {
    for j in 0..n {
        for i in j + 1..n {
            let v = 0.5 * (a[i + j * n] + a[j + i * n]);
            a[i + j * n] = v;
            a[j + i * n] = v;
        }
    }
}

/// Copies a faer view into a contiguous column-major vector.
pub(crate) fn to_vec(a: MatRef<'_, f64>) -> Vec<f64> {
    let mut v = Vec::new();
    copy_into(&mut v, a);
    v
}

/// [`to_vec`] into `v`, whose storage is reused when large enough.
pub(crate) fn copy_into(v: &mut Vec<f64>, a: MatRef<'_, f64>) {
    v.clear();
    v.reserve(a.nrows() * a.ncols());
    for j in 0..a.ncols() {
        match a.col(j).try_as_col_major() {
            Some(col) => v.extend_from_slice(col.as_slice()),
            None => v.extend((0..a.nrows()).map(|i| a[(i, j)])),
        }
    }
}

/// Builds an owned faer matrix from a contiguous column-major slice.
pub(crate) fn to_mat(a: &[f64], rows: usize, cols: usize) -> faer::Mat<f64> {
    faer::Mat::from_fn(rows, cols, |i, j| a[i + j * rows])
}

/// `dst` becomes a `rows x cols` matrix: kept when it has that shape (its entries are
/// then the caller's to overwrite), else replaced by zeros.
pub(crate) fn fit_mat(dst: &mut faer::Mat<f64>, rows: usize, cols: usize) {
    if dst.nrows() != rows || dst.ncols() != cols {
        *dst = faer::Mat::zeros(rows, cols);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norm_fro_of_nans_is_nan() {
        assert!(norm_fro(&[f64::NAN, 0.0, f64::NAN, f64::NAN]).is_nan());
        assert!(norm_fro(&[f64::NAN, 3.0, 0.0, 4.0, 1.0]).is_nan());
        assert_eq!(norm_fro(&[0.0; 5]), 0.0);
        assert_eq!(norm_fro(&[3.0, 0.0, 4.0]), 5.0);
        assert_eq!(norm_fro(&[f64::INFINITY, 1.0]), f64::INFINITY);
    }

    fn naive(a: &[f64], b: &[f64], m: usize, n: usize, k: usize) -> Vec<f64> {
        let mut c = vec![0.0; m * n];
        for i in 0..m {
            for j in 0..n {
                for p in 0..k {
                    c[i + j * m] += a[i + p * m] * b[p + j * k];
                }
            }
        }
        c
    }

    fn transpose(a: &[f64], rows: usize, cols: usize) -> Vec<f64> {
        let mut t = vec![0.0; a.len()];
        for j in 0..cols {
            for i in 0..rows {
                t[j + i * cols] = a[i + j * rows];
            }
        }
        t
    }

    fn filled(len: usize, seed: f64) -> Vec<f64> {
        (0..len).map(|i| (seed + 1.7 * i as f64).sin()).collect()
    }

    #[test]
    fn gemm_matches_naive_for_all_ops_and_both_paths() {
        // Sizes on both sides of GEMM_FAER_FROM; tolerance: k * eps * |a||b| with room.
        for &(m, n, k) in &[
            (1, 1, 1),
            (4, 1, 4),
            (5, 3, 7),
            (9, 9, 9),
            (10, 3, 4),
            (30, 26, 25),
        ] {
            let a = filled(m * k, 0.3);
            let b = filled(k * n, 1.1);
            let want = naive(&a, &b, m, n, k);
            let at_ = transpose(&a, m, k);
            let bt = transpose(&b, k, n);
            for (op_a, op_b) in [
                (Op::N, Op::N),
                (Op::T, Op::N),
                (Op::N, Op::T),
                (Op::T, Op::T),
            ] {
                let aa = if op_a == Op::N { &a } else { &at_ };
                let bb = if op_b == Op::N { &b } else { &bt };
                let mut c = vec![1.0; m * n];
                gemm(&mut c, true, 2.0, aa, op_a, bb, op_b, m, n, k);
                for (x, w) in c.iter().zip(&want) {
                    assert!(
                        (x - (1.0 + 2.0 * w)).abs() < 1e-12 * k as f64,
                        "{op_a:?}{op_b:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn lu_solves_both_paths() {
        for &n in &[1usize, 3, 8, 9, 10, 30] {
            let mut a = filled(n * n, 0.7);
            for i in 0..n {
                a[i + i * n] += n as f64;
            }
            let x: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
            let mut b = naive(&a, &x, n, 1, n);
            let (lu, ratio) = Lu::factor(&a, n);
            assert!(ratio > 0.0);
            lu.solve_in_place(&mut b, 1);
            for (u, v) in b.iter().zip(&x) {
                assert!((u - v).abs() < 1e-12, "n = {n}");
            }
        }
    }

    #[test]
    fn solve_into_gives_the_bits_of_copy_and_solve() {
        // Orders on both paths, with row exchanges (no diagonal dominance).
        for &n in &[3usize, 30, 64, 100] {
            let a: Vec<f64> = (0..n * n)
                .map(|k| ((k * 7919) % 101) as f64 / 50.0 - 1.0)
                .collect();
            let nrhs = n + 3;
            let b: Vec<f64> = (0..n * nrhs).map(|k| (k as f64 * 0.37).sin()).collect();
            let mut lu = Lu::Small {
                n: 0,
                lu: Vec::new(),
                piv: Vec::new(),
            };
            lu.refactor(&a, n);
            let mut want = b.clone();
            lu.solve_in_place(&mut want, nrhs);
            let mut got = vec![f64::NAN; n * nrhs];
            lu.solve_into(&b, &mut got, nrhs);
            assert!(
                got.iter()
                    .zip(&want)
                    .all(|(u, v)| u.to_bits() == v.to_bits()),
                "n = {n}"
            );
        }
    }

    #[test]
    fn lu_reports_singular_pivot() {
        let a = [1.0, 2.0, 2.0, 4.0];
        let (_, ratio) = Lu::factor(&a, 2);
        assert_eq!(ratio, 0.0);
    }

    #[test]
    fn cholesky_factors_and_rejects() {
        let a = [4.0, 2.0, 2.0, 3.0];
        let mut l = [0.0; 4];
        cholesky(&mut l, &a, 2).unwrap();
        assert_eq!(l, [2.0, 1.0, 0.0, 2.0_f64.sqrt()]);
        let b = [1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky(&mut l, &b, 2).unwrap_err().0, 1);
    }

    #[test]
    fn cholesky_solves_round_trip() {
        // A = L L'; L^{-T} L^{-1} (A x) = x to rounding.
        let a = [4.0, 2.0, 0.4, 2.0, 3.0, 0.1, 0.4, 0.1, 2.0];
        let mut l = [0.0; 9];
        cholesky(&mut l, &a, 3).unwrap();
        let x = [1.0, -2.0, 0.5];
        let mut b = naive(&a, &x, 3, 1, 3);
        solve_lower_in_place(&l, 3, &mut b, 1);
        solve_lower_transpose_in_place(&l, 3, &mut b, 1);
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-14);
        }
    }

    #[test]
    fn norms() {
        let a = [1.0, -2.0, 3.0, 4.0];
        assert_eq!(norm1(&a, 2, 2), 7.0);
        assert!((norm_fro(&a) - 30.0_f64.sqrt()).abs() < 1e-15);
        assert_eq!(norm_fro(&[0.0, 0.0]), 0.0);
    }

    #[test]
    fn fast_frobenius_norm_agrees_with_the_scaled_one() {
        // Closed forms: sqrt(30) for [1, -2, 3, 4, 0]; n copies of v give sqrt(n) |v|, also
        // where the squares overflow or underflow (the scaled fallback). Elsewhere within
        // 4 ulps of norm_fro on these vectors (each sum is exact to len eps at worst).
        assert!((norm_fro_fast(&[1.0, -2.0, 3.0, 4.0, 0.0]) - 30.0_f64.sqrt()).abs() < 1e-15);
        assert_eq!(norm_fro_fast(&[]), 0.0);
        assert_eq!(norm_fro_fast(&[0.0; 7]), 0.0);
        for v in [1e200, 1e-200, 3.0] {
            let got = norm_fro_fast(&[v; 9]);
            assert!(
                (got - 3.0 * v).abs() <= 2.0 * f64::EPSILON * 3.0 * v,
                "{v:e}: {got:e}"
            );
        }
        for len in [1, 5, 64, 4096, 4099] {
            let a = filled(len, 0.11 * len as f64);
            let (fast, scaled) = (norm_fro_fast(&a), norm_fro(&a));
            assert!(
                (fast - scaled).abs() <= 4.0 * f64::EPSILON * scaled,
                "{len}"
            );
        }
    }

    #[test]
    fn blocked_triangular_solves_give_the_bits_of_one_column_at_a_time() {
        // Reference: the plain substitutions, one right-hand side after the other (exact
        // equality), for right-hand-side counts with and without a remainder of four, and
        // with zeros in the right-hand sides (the skipped updates).
        for n in [1, 5, 16, 17] {
            let mut l = filled(n * n, 0.9 + n as f64);
            for j in 0..n {
                for i in 0..j {
                    l[i + j * n] = 0.0;
                }
                l[j + j * n] = 2.0 + l[j + j * n].abs();
            }
            for nrhs in [1, 3, 4, 9, 64] {
                let mut b = filled(n * nrhs, 0.2 + nrhs as f64);
                for k in (0..b.len()).step_by(5) {
                    b[k] = 0.0;
                }
                let (mut lo, mut lo_ref) = (b.clone(), b.clone());
                solve_lower_in_place(&l, n, &mut lo, nrhs);
                let (mut lt, mut lt_ref) = (b.clone(), b);
                solve_lower_transpose_in_place(&l, n, &mut lt, nrhs);
                for c in 0..nrhs {
                    let x = &mut lo_ref[c * n..(c + 1) * n];
                    for j in 0..n {
                        x[j] /= l[j + j * n];
                        let xj = x[j];
                        if xj != 0.0 {
                            for i in j + 1..n {
                                x[i] -= l[i + j * n] * xj;
                            }
                        }
                    }
                    let x = &mut lt_ref[c * n..(c + 1) * n];
                    for j in (0..n).rev() {
                        let mut s = x[j];
                        for i in j + 1..n {
                            s -= l[i + j * n] * x[i];
                        }
                        x[j] = s / l[j + j * n];
                    }
                }
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&lo), bits(&lo_ref), "n = {n}, nrhs = {nrhs}");
                assert_eq!(bits(&lt), bits(&lt_ref), "n = {n}, nrhs = {nrhs}");
            }
        }
    }

    #[test]
    fn interleaved_norms_give_the_bits_of_plain_loops() {
        // Reference: the column-by-column loops they replace (exact equality), on shapes
        // with and without a remainder of the four lanes, with NaN and signed zeros.
        let plain_norm1 = |a: &[f64], rows: usize, cols: usize| {
            let mut best = 0.0_f64;
            for j in 0..cols {
                let s: f64 = a[j * rows..(j + 1) * rows].iter().map(|v| v.abs()).sum();
                best = best.max(s);
            }
            best
        };
        let plain_max = |a: &[f64]| a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for (rows, cols) in [(0, 3), (1, 1), (3, 5), (7, 4), (64, 64), (65, 66), (16, 9)] {
            let mut a = filled(rows * cols, 0.37 + rows as f64);
            for (k, v) in a.iter_mut().enumerate() {
                *v = (*v * 1e3).sin() * 10f64.powi((k % 7) as i32 - 3);
            }
            assert_eq!(
                norm1(&a, rows, cols).to_bits(),
                plain_norm1(&a, rows, cols).to_bits()
            );
            assert_eq!(max_abs(&a).to_bits(), plain_max(&a).to_bits());
            if !a.is_empty() {
                a[rows * cols / 2] = f64::NAN;
                a[0] = -0.0;
                assert_eq!(
                    norm1(&a, rows, cols).to_bits(),
                    plain_norm1(&a, rows, cols).to_bits()
                );
                assert_eq!(max_abs(&a).to_bits(), plain_max(&a).to_bits());
            }
        }
    }
}

//! The discrete algebraic Riccati equation
//! $A^T X A - X - (A^T X B + S)(R + B^T X B)^{-1}(B^T X A + S^T) + Q = 0$.

use crate::dense::{self, FAER_THRESHOLD, Lu, Op};
use crate::stein::{SmithWork, gemm_symmetric, smith_in_place, smith_symmetric_in_place};
use crate::{LinalgError, Obstruction, check, eig};
use faer::{Mat, MatRef, c64};

/// Knobs of [`dare`]. Problem data (weights) are arguments, never defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct DareParams {
    /// Most doubling steps. Each squares the closed-loop decay, so 60 covers closed-loop
    /// spectral radii up to $1 - 10^{-16}$; default 100. A doubling cut short by a bound
    /// below 60 is reported as [`LinalgError::NoConvergence`], without the generalized
    /// Schur fallback (the bound is the caller's on the work); with a bound of 60 or more
    /// the doubling has failed in rounding, and the fallback runs.
    pub max_iterations: usize,
    /// Most Newton (defect-correction) steps after the doubling; default 4.
    pub max_refinement_steps: usize,
    /// Relative residual above which the Newton refinement runs for orders up to
    /// `compensated_up_to`, where the residual is evaluated in compensated arithmetic;
    /// default `0.0` (always try: one step typically removes the doubling's forward error
    /// of a few hundred ulps even when its residual is already at the rounding level).
    pub refine_above: f64,
    /// Orders up to which the Newton refinement evaluates the residual in compensated
    /// (double-double) arithmetic, which makes `X` correct to a few ulps where plain
    /// arithmetic (and SciPy, SLICOT) can lose digits; default `8`. It costs about
    /// $20 n^3$ flops a residual: at $n = 32$ it made the solve about three times slower
    /// than SLICOT SB02OD (`docs/performance.md`), so above order 8 it is opt-in; raise it
    /// to ask for the extra accuracy at any order. (The generalized Schur candidate, see
    /// [`dare`]'s algorithm, is first refined in compensated arithmetic at any order: its
    /// QZ costs far more.)
    pub compensated_up_to: usize,
    /// The same threshold for orders above `compensated_up_to`, where the residual is
    /// evaluated in plain
    /// arithmetic and its rounding noise, amplified by the Newton step, limits what a
    /// step can gain; default `1e-14`. Each step costs about as much as one doubling
    /// step. When it is at most `1e-12` (and refinement is allowed), the doubling hands
    /// over to the refinement about one step before its own convergence for orders
    /// above 64 (see [`dare`]).
    pub refine_uncompensated_above: f64,
    /// Largest relative residual [`dare`] accepts; default `1e-9`. Above it, the solver
    /// reports [`LinalgError::NoConvergence`] rather than return a doubtful `X`.
    pub residual_tolerance: f64,
    /// Closed-loop eigenvalues must have modulus below `1 - stability_margin`; default
    /// `1e-12` (a few hundred ulps: an eigenvalue left on the unit circle by the cost is
    /// computed within rounding of modulus one and is rejected).
    pub stability_margin: f64,
}

impl DareParams {
    /// [`LinalgError::InvalidParameter`] for the first field out of its range: the
    /// tolerances `refine_above`, `refine_uncompensated_above` must not be NaN,
    /// `residual_tolerance` must be finite and nonnegative, and `stability_margin` finite
    /// in `[0, 1)` (a negative margin would accept closed-loop eigenvalues outside the unit
    /// circle; a NaN one would reject every solution). [`dare`] and [`dare_into`] call it
    /// first.
    ///
    /// ```
    /// use lqg_linalg::{DareParams, LinalgError};
    ///
    /// let loose = DareParams { stability_margin: -0.1, ..DareParams::default() };
    /// assert!(matches!(loose.check(), Err(LinalgError::InvalidParameter { name: "stability_margin", .. })));
    /// assert!(DareParams::default().check().is_ok());
    /// ```
    pub fn check(&self) -> Result<(), LinalgError> {
        let invalid = |name, value, expected| {
            Err(LinalgError::InvalidParameter {
                name,
                value,
                expected,
            })
        };
        for (name, value) in [
            ("refine_above", self.refine_above),
            (
                "refine_uncompensated_above",
                self.refine_uncompensated_above,
            ),
        ] {
            if value.is_nan() {
                return invalid(name, value, "a number");
            }
        }
        if !(self.residual_tolerance.is_finite() && self.residual_tolerance >= 0.0) {
            return invalid(
                "residual_tolerance",
                self.residual_tolerance,
                "a finite number >= 0",
            );
        }
        if !(self.stability_margin >= 0.0 && self.stability_margin < 1.0) {
            return invalid("stability_margin", self.stability_margin, "in [0, 1)");
        }
        Ok(())
    }
}

impl Default for DareParams {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            max_refinement_steps: 4,
            refine_above: 0.0,
            compensated_up_to: 8,
            refine_uncompensated_above: 1e-14,
            residual_tolerance: 1e-9,
            stability_margin: 1e-12,
        }
    }
}

/// The algorithm that produced a [`DareSolution`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DareMethod {
    /// Structure-preserving doubling alone.
    Doubling,
    /// Structure-preserving doubling, then Newton defect-correction steps.
    DoublingWithNewtonRefinement,
    /// The ordered complex generalized Schur (QZ) form of the extended symplectic pencil,
    /// as SciPy and SLICOT SB02OD solve: the fallback when the doubling fails in rounding,
    /// or the second opinion that replaced a doubling answer far above rounding (see
    /// [`dare`]'s algorithm).
    GeneralizedSchur,
    /// The generalized Schur form, then Newton defect-correction steps.
    GeneralizedSchurWithNewtonRefinement,
}

/// What [`dare`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct DareInfo {
    /// The algorithm.
    pub method: DareMethod,
    /// Doubling steps taken.
    pub iterations: usize,
    /// Doubling steps of `iterations` that ran in Woodbury form, on a low-rank factor of
    /// $G_k$ (the first steps, while its rank $m 2^k$ is at most $n/2$, from order 9 with
    /// $3m \le n$ and $Q \succ 0$); the others form and factor
    /// $I + G_k H_k$. Zero on the fixed-size path (orders up to 8).
    pub low_rank_steps: usize,
    /// Newton steps that were accepted (each lowered the residual).
    pub refinement_steps: usize,
    /// Smith doubling steps of the Newton refinement, summed over its Stein solves (one
    /// for each step tried, accepted or not; each Smith step is two or three products of
    /// order $n$). Zero when the refinement did not run.
    pub smith_steps: usize,
    /// Residual evaluations (each forms the gain and the residual matrix: $XA$,
    /// $A^T X A$ and the products with $B$, in compensated arithmetic up to
    /// [`DareParams::compensated_up_to`]): one for the doubling's result and one for each
    /// Newton candidate.
    pub residual_evaluations: usize,
    /// The factor $c$ the weights were balanced by: the doubling solved for $X / c$ with
    /// $Q / c$ and $c\,B R^{-1} B^T$.
    pub scaling: f64,
}

/// The verified stabilizing solution of a DARE.
#[derive(Clone, Debug, PartialEq)]
pub struct DareSolution {
    /// $X = X^T$, the stabilizing solution.
    pub x: Mat<f64>,
    /// The gain $K = (R + B^T X B)^{-1}(B^T X A + S^T)$, `m x n`; $u = -K x$ is optimal.
    pub k: Mat<f64>,
    /// Eigenvalues of $A - B K$, sorted by decreasing modulus; all inside the unit circle.
    pub closed_loop_eigenvalues: Vec<c64>,
    /// Relative residual: $\|\mathcal{R}(X)\|_F$ over the sum of the Frobenius norms of
    /// its terms, $\|Q\| + \|A^T X A\| + \|X\| + \|(A^T X B + S) K\|$.
    pub residual: f64,
    /// What the solver did.
    pub info: DareInfo,
    /// Buffers that [`dare_into`] reuses; not part of the solution's value (see
    /// [`DareWorkspace`]).
    pub workspace: DareWorkspace,
}

/// An empty solution, to hand to [`dare_into`] as storage before any solve: `x` and `k`
/// are `0 x 0`, no eigenvalues, a NaN residual. It is not a solution of anything until
/// `dare_into` returns `Ok` into it.
impl Default for DareSolution {
    fn default() -> Self {
        Self {
            x: Mat::new(),
            k: Mat::new(),
            closed_loop_eigenvalues: Vec::new(),
            residual: f64::NAN,
            info: DareInfo {
                method: DareMethod::Doubling,
                iterations: 0,
                low_rank_steps: 0,
                refinement_steps: 0,
                smith_steps: 0,
                residual_evaluations: 0,
                scaling: 1.0,
            },
            workspace: DareWorkspace::default(),
        }
    }
}

/// How far to trust a [`DareSolution`] (in the spirit of SLICOT SB02SD).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DareCondition {
    /// Estimate of $\operatorname{sep}_d = 1/\|\Omega^{-1}\|_1$ with
    /// $\Omega(Z) = Z - A_c^T Z A_c$, $A_c = A - B K$ (1-norm of the vectorized operator).
    /// Small means ill-conditioned.
    pub sep: f64,
    /// First-order relative condition number of $X$ with respect to relative
    /// perturbations of $A$, $G = B R^{-1} B^T$ and $Q$ (after eliminating $S$):
    /// $(\|Q\| + 2\|A\|\,\|X A_c\| + \|G\|\,\|X A_c\|^2) / (\operatorname{sep}_d \|X\|)$,
    /// Frobenius norms.
    pub condition: f64,
    /// Estimated bound on $\|X - X_{\text{true}}\|_1 / \|X\|_1$ (entrywise 1-norms) from
    /// the computed residual plus a bound on the rounding in evaluating it.
    ///
    /// When the estimate of $\|\Omega^{-1}\|_1$ overflows (a closed loop with huge,
    /// strongly non-normal entries), `sep` is 0 and `condition` and this bound are
    /// infinite: no bound is known. Never NaN.
    pub forward_error_bound: f64,
}

/// Solves the discrete algebraic Riccati equation for its stabilizing solution:
///
/// $$A^T X A - X - (A^T X B + S)(R + B^T X B)^{-1}(B^T X A + S^T) + Q = 0,$$
///
/// with `a` `n x n`, `b` `n x m`, `q` `n x n` symmetric, `r` `m x m` symmetric positive
/// definite and the optional cross weight `s` `n x m`. MATLAB: `[X, K, L] = idare(A, B, Q,
/// R, S)`; SciPy: `solve_discrete_are(a, b, q, r, s=s)`. The LQR gain of `dlqr` and the
/// Kalman gain of `dlqe` are built on it (crates `lqg-control`, `lqg-estimation`).
///
/// # Errors
/// - [`LinalgError::InvalidParameter`]: a field of `params` out of its range (see
///   [`DareParams::check`]), reported before the matrices are looked at;
/// - [`LinalgError::Empty`], [`LinalgError::Dimension`]: shapes (`a` square, `b` with the
///   rows of `a`, `q` like `a`, `r` `m x m`, `s` like `b`);
/// - [`LinalgError::NonFinite`]: a NaN or infinite entry;
/// - [`LinalgError::NotSymmetric`]: `q` or `r`;
/// - [`LinalgError::NotPositiveDefinite`]: `r` (the doubling needs $R^{-1}$), or
///   `r + b'xb` at the computed `X` when `r` or $\hat Q$ is indefinite (the problem then
///   has no solution with a minimizing gain);
/// - [`LinalgError::NoStabilizingSolution`]: a mode on or outside the unit circle that no
///   feedback moves inside (not reachable through `b`, or on the unit circle and unseen by
///   `q`), named by its eigenvalue; or, when neither test blames a mode, the computed
///   closed loop's eigenvalue of modulus at least `1 - stability_margin`
///   ([`Obstruction::ClosedLoop`](crate::Obstruction::ClosedLoop)), or
///   [`Obstruction::Rounding`](crate::Obstruction::Rounding) when that eigenvalue is
///   within the rounding of forming $A - BK$ (data too badly scaled to verify a gain);
/// - [`LinalgError::NoConvergence`]: the relative residual stayed above
///   [`DareParams::residual_tolerance`] (whatever the closed loop when the doubling ran
///   out of [`DareParams::max_iterations`]: an unfinished iterate's unstable closed loop
///   does not blame a mode); or, with `r` positive definite and $\hat Q$ semidefinite
///   (where a stabilizing solution is semidefinite), the doubling's `X` has
///   `r + b'xb` indefinite, or, with no mode to blame, a closed loop of modulus above
///   $1 + 10^{-6}$: rounding defeated the solver (its method names which);
/// - [`LinalgError::Singular`]: `i + g h` singular in the doubling with an indefinite `q`
///   or `r` (with a semidefinite cost and definite `r` it is the solver's failure, and
///   reported as [`LinalgError::NoConvergence`]).
///
/// The last four come from the doubling, and are reported only when the generalized
/// Schur fallback (see below) did not find a verified solution either: each describes
/// what the doubling found, whose method string it names.
///
/// # Accuracy
/// The returned `X` is symmetric, every closed-loop eigenvalue has modulus below
/// `1 - stability_margin`, and the relative residual is below `residual_tolerance`
/// (typically a few ulps). A small residual does not mean a small error when the problem
/// is ill-conditioned: ask [`dare_condition`].
///
/// # Algorithm
/// Structure-preserving doubling (Chu, Fan, Lin, Wang 2004, "Structure-preserving
/// algorithms for periodic discrete-time algebraic Riccati equations", Int. J. Control
/// 77(8); Lin & Xu 2006, SIAM J. Matrix Anal. Appl. 28(1)) on the problem with $S$
/// eliminated and the weights balanced, quadratically convergent, needing no inverse of
/// $A$; then, when the residual exceeds [`DareParams::refine_above`], Newton-Hewer defect
/// correction $X \leftarrow X + \Delta$, $\Delta = A_c^T \Delta A_c + \mathcal{R}(X)$
/// (Hewer 1971), each step kept only if it lowers the residual; up to order
/// [`DareParams::compensated_up_to`] (8 by default) the residual is evaluated in
/// compensated arithmetic, which makes `X` correct to a few ulps. Orders up to 8 run on
/// fixed-size stack arrays (the same algorithm). For positive definite
/// $\hat Q$ the doubling stops as soon as a bound on its next increment is below rounding;
/// above order 64 it stops earlier, once that bound is below $10^{-6}$ (a true relative
/// change near $10^{-10}$), and one Newton step, cheaper there than a doubling step,
/// takes the solution to rounding level.
///
/// When the doubling's result fails verification (or the doubling fails: a singular step,
/// no convergence), the stabilizing deflating subspace of the extended symplectic pencil
/// (Van Dooren 1981; SciPy's and SLICOT SB02OD's method) gives two more candidates, refined
/// and verified the same way, of which the one with the smaller residual is kept: the
/// pencil balanced, as it is and Cayley transformed, faer's complex QZ, and our reordering
/// by unitary swaps ([`DareMethod::GeneralizedSchur`]). A complex QZ of order $2n$ costs
/// far more than the doubling, and runs only on problems the doubling fails: where $G H$
/// cancels from far larger entries (on the mixed-mode sweep of `tests/dare_mixed_modes.rs`,
/// 98 of 900 problems were solved only this way, every problem SciPy solved to $10^{-12}$
/// among them). It also gives a second opinion on a verified doubling answer whose relative
/// residual is above $10^{-12}$ (rounding-level answers are near $10^{-16}$), or whose
/// Newton refinement used all of `max_refinement_steps` (the doubling's answer was far off,
/// and the residual where the steps ran out can sit far below the error): its answer,
/// verified the same way, is returned instead when its residual is smaller (on that sweep,
/// answers with errors up to $5 \cdot 10^{-3}$ became correct to $10^{-11}$ and better).
/// The candidate's Newton refinement evaluates the residual in compensated arithmetic at
/// any order (then, if that answer fails verification, in plain arithmetic, then both
/// with damped steps where a full one leaves $R + B^T X B$ indefinite, and then the
/// candidate is verified unrefined): on badly scaled data the plain residual's rounding
/// stopped the refinement early (on that sweep, 43 more of its 900 problems reached
/// $10^{-12}$ with it, errors of $10^{-6}$ to $10^{-3}$ became $10^{-13}$ and better where
/// SciPy's are near $10^{-8}$).
///
/// # Memory
/// Orders up to 8 work on the stack and allocate only the three results. Above, the
/// solver's buffers (see [`DareWorkspace`]) of orders up to 64 stay in a cache of the
/// calling thread between calls, one set a thread (0.85 MB at order 64 with 16
/// inputs), so that repeated solves neither allocate nor free them; larger orders
/// allocate them afresh. [`dare_into`] keeps them in the solution instead.
///
/// ```
/// use faer::mat;
/// use lqg_linalg::{dare, DareParams};
///
/// // Double integrator, h = 1.
/// let a = mat![[1.0, 1.0], [0.0, 1.0]];
/// let b = mat![[0.5], [1.0]];
/// let q = mat![[1.0, 0.0], [0.0, 0.0]];
/// let r = mat![[1.0]];
/// let sol = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &DareParams::default())?;
/// assert!(sol.residual < 1e-14);
/// assert!(sol.closed_loop_eigenvalues.iter().all(|e| e.norm() < 1.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dare(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    params: &DareParams,
) -> Result<DareSolution, LinalgError> {
    params.check()?;
    // Orders up to 8: the same algorithm on stack arrays; `None` falls through to here.
    if let Some(mut solution) = crate::small::dare::dare(a, b, q, r, s, params) {
        if wants_second_opinion(&solution, params) {
            small_second_opinion(a, b, q, r, s, params, &mut solution);
            // `dare` returns solutions without buffers.
            solution.workspace = DareWorkspace::default();
        }
        return Ok(solution);
    }
    general(a, b, q, r, s, params)
}

/// [`dare`] into the storage of an earlier solution: the same verified result (the same
/// bits), written into `out`, whose matrices, eigenvalue vector and workspace are reused
/// when their shapes fit (`x` `n x n`, `k` `m x n`) and replaced otherwise. Any
/// [`DareSolution`] serves, [`DareSolution::default`] too.
///
/// For repeated solves in a loop (parameter sweeps, gain scheduling, a real-time loop that
/// must not allocate): with `out` from an earlier solve of the same shapes, the call makes
/// no heap allocation (tested up to order 400); [`dare`] allocates its three results.
/// - Up to order 8 the fixed-size path needs no buffers.
/// - Above, or when the fixed-size path declines the problem (see [`dare`]'s errors), the
///   general solver keeps its buffers in `out.workspace` (a [`DareWorkspace`], created by
///   the first such solve into `out`, replaced when the shapes change) and reuses them,
///   faer's LU and Cholesky factorizations' (from orders 10 and 24 on) included. A
///   buffer grows when a solve takes a step (a Woodbury step of higher rank, a
///   Newton step) that the earlier solves into `out` did not take.
/// - Above order 160 the closed-loop eigenvalues come from faer, whose buffers (scratch,
///   real and imaginary parts) the workspace keeps too.
/// - The generalized Schur method (see [`dare`]'s algorithm), which runs only when the
///   doubling fails or its answer gets a second opinion, allocates its pencil
///   and Schur form afresh on every call that reaches it (and, for the second opinion, a
///   copy of the doubling's answer).
///
/// # Errors
/// Those of [`dare`]. On error `out` keeps its storage, but its eigenvalue vector may have
/// been overwritten: read `out` only after an `Ok`.
///
/// ```
/// use faer::mat;
/// use lqg_linalg::{dare, dare_into, DareParams};
///
/// // A gain schedule over the weight on the input.
/// let (a, b, q) = (mat![[1.0, 1.0], [0.0, 1.0]], mat![[0.5], [1.0]], mat![[1.0, 0.0], [0.0, 0.0]]);
/// let params = DareParams::default();
/// let mut sol = dare(a.as_ref(), b.as_ref(), q.as_ref(), mat![[1.0]].as_ref(), None, &params)?;
/// for rho in [0.1, 1.0, 10.0] {
///     let r = mat![[rho]];
///     dare_into(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &params, &mut sol)?;
///     let fresh = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &params)?;
///     assert_eq!((&sol.x, &sol.k), (&fresh.x, &fresh.k));
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dare_into(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    params: &DareParams,
    out: &mut DareSolution,
) -> Result<(), LinalgError> {
    params.check()?;
    if crate::small::dare::solve_into(a, b, q, r, s, params, out).is_some() {
        if wants_second_opinion(out, params) {
            small_second_opinion(a, b, q, r, s, params, out);
        }
        return Ok(());
    }
    general_into(a, b, q, r, s, params, out)
}

/// The general solver behind [`dare`] and [`dare_into`] (any order; the input checks and
/// every typed error).
fn general(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    params: &DareParams,
) -> Result<DareSolution, LinalgError> {
    let mut out = DareSolution::default();
    // The thread's spare buffers (when it has them and the order is at most
    // `SPARE_UP_TO`), back into the cache afterwards: a returned solution does not keep
    // them.
    let spare = a.nrows() <= SPARE_UP_TO;
    if spare {
        out.workspace = SPARE
            .try_with(|w| w.try_borrow_mut().map(|mut w| std::mem::take(&mut *w)))
            .ok()
            .and_then(Result::ok)
            .unwrap_or_default();
    }
    let result = general_into(a, b, q, r, s, params, &mut out);
    let workspace = std::mem::take(&mut out.workspace);
    if spare {
        // Fails only while the thread is being torn down: the buffers are then dropped.
        let _ = SPARE.try_with(|w| {
            if let Ok(mut w) = w.try_borrow_mut() {
                *w = workspace;
            }
        });
    }
    result.map(|()| out)
}

/// Largest order whose general-path buffers [`dare`] keeps between calls, one set per
/// thread (0.85 MB at order 64 with 16 inputs; see [`DareWorkspace`]).
///
/// Freeing them after every call cost more than the allocations: at order 64 the freed
/// buffers sat at the top of glibc's heap, which it trimmed and grew back on the next call
/// (two `brk` calls and about 70 page faults a call), and `dare/random_n64` took 1.72-1.79
/// ms against 1.31 ms for the code before the workspace, which freed its buffers in
/// another order and escaped the trimming by luck (interleaved, best of 15 x 100 calls, a
/// busy host). With the cache, 3000 calls make 770 page faults (without it, 210 k).
/// From order 128 on a call takes milliseconds, against which the allocations do not
/// count, and keeping tens of megabytes a thread would.
const SPARE_UP_TO: usize = 64;

thread_local! {
    /// The buffers of this thread's last general-path [`dare`] of order at most
    /// [`SPARE_UP_TO`].
    static SPARE: std::cell::RefCell<DareWorkspace> =
        std::cell::RefCell::new(DareWorkspace::default());
}

/// [`general`] into `out`, with the buffers kept in `out.workspace` (created on first use,
/// reused while the problem's shapes stay the same).
fn general_into(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    params: &DareParams,
    out: &mut DareSolution,
) -> Result<(), LinalgError> {
    with_general_storage(out, |p, t, work, out| {
        p.load(a, b, q, r, s)?;
        p.transform_into(t)?;
        let w = Work::fit(work, p.n, p.m);
        let doubled = doubling(p, t, params, w);
        // A doubling cut short by `max_iterations` below `DOUBLING_STEPS_ENOUGH` is the
        // caller's bound on the work, not a failure to fall back from; one that ran
        // longer without converging failed in rounding.
        let bounded = matches!(
            &doubled,
            Ok(d) if d.exhausted && params.max_iterations < DOUBLING_STEPS_ENOUGH
        );
        match doubled.and_then(|d| finish(p, t, d, params, w, out)) {
            // The doubling's failures in rounding (and the claims about the problem that
            // its iterate led to): the generalized Schur method from the data, verified
            // the same way, and the doubling's error if that fails too. A verified X
            // proves a stabilizing solution exists, so no claim is overruled wrongly.
            Err(
                e @ (LinalgError::NoConvergence { .. }
                | LinalgError::NoStabilizingSolution { .. }
                | LinalgError::Singular { .. }
                | LinalgError::NotPositiveDefinite { .. }),
            ) if !bounded => {
                if schur_fallback(p, t, params, w, out) {
                    Ok(())
                } else {
                    Err(e)
                }
            }
            // A verified answer whose residual is far above rounding (the doubling's
            // rounding may have spoilt it), or whose refinement used all its steps: the
            // generalized Schur candidate replaces it when its residual is smaller.
            Ok(()) if !bounded && wants_second_opinion(out, params) => {
                second_opinion(p, t, params, w, out);
                Ok(())
            }
            other => other,
        }
    })
}

/// Runs `f` on the general path's buffers (problem, transformed problem, work) kept in
/// `out.workspace`, created on first use, and on `out`.
fn with_general_storage<R>(
    out: &mut DareSolution,
    f: impl FnOnce(&mut Problem, &mut Transformed, &mut Option<Work>, &mut DareSolution) -> R,
) -> R {
    let mut storage = std::mem::take(&mut out.workspace);
    let cell = storage.0.get_or_insert_with(Box::default);
    // Never locked (the workspace is reached only through `&mut`): no poisoning.
    let GeneralStorage {
        problem,
        transformed,
        work,
    } = cell.get_mut().unwrap_or_else(|e| e.into_inner());
    let result = f(problem, transformed, work, out);
    out.workspace = storage;
    result
}

/// Doubling steps that suffice for every problem in exact arithmetic: each squares the
/// closed-loop decay, so 60 cover spectral radii up to $1 - 10^{-16}$. A doubling that
/// reaches [`DareParams::max_iterations`] of at least this many without converging has
/// failed in rounding, and the generalized Schur fallback runs (it then solved 13 more
/// problems of the mixed-mode sweep's 3600, seeds 1, 2, 3 and 23, none worse).
const DOUBLING_STEPS_ENOUGH: usize = 60;

/// Relative residual above which a verified doubling answer gets a second opinion from
/// the generalized Schur method ([`second_opinion`]), whose answer replaces it when its
/// residual is smaller.
///
/// Rounding-level answers never pay for it: residuals near $10^{-16}$, at most
/// $2.3 \cdot 10^{-15}$ on the benchmark problems of orders 4 to 400 (`dare/random_n*`).
/// On the mixed-mode sweep of `tests/dare_mixed_modes.rs` (seeds 1, 2, 3 and 23, 900
/// problems each; measured when the second opinion was added), 18 answers improved and
/// none got worse with this threshold: 2 more per seed to $10^{-12}$ relative error
/// against the closed form, the largest gains from $5 \cdot 10^{-3}$ to $3 \cdot 10^{-15}$ (seed 23, trial 796, a
/// doubling answer of residual $1.2 \cdot 10^{-10}$) and from $4 \cdot 10^{-4}$ to
/// $10^{-11}$. At $10^{-13}$ and $10^{-14}$ a few more improved, but one answer went
/// from $2 \cdot 10^{-16}$ to $2.5 \cdot 10^{-13}$ (seed 2, trial 313: the smaller
/// residual is not always the smaller error), and such thresholds are within reach of
/// the rounding of large well-conditioned problems, where a QZ of order $2n + m$ costs
/// many doubling solves.
const SECOND_OPINION_ABOVE: f64 = 1e-12;

/// Whether the verified doubling answer in `out` gets a [`second_opinion`]: its residual
/// is above [`SECOND_OPINION_ABOVE`], or its Newton refinement used all of
/// [`DareParams::max_refinement_steps`] (each step lowered the residual, the last ones
/// still by orders of magnitude: the doubling's answer was far from the solution, and
/// the residual where the steps ran out can sit far below the error). On the mixed-mode
/// sweep (seeds 1, 2, 3 and 23, 900 problems each) the second test lowered the error of
/// 30 problems more than twofold and raised 2 (to at most 3.6e-13), among the gains
/// seed 3, trial 72 (order 2): 4 steps from a residual of 1.1e-8 to 2.3e-15 with an
/// error of 2.4e-7, where the generalized Schur candidate reaches a residual of 1.7e-23
/// and an error of 4.6e-14 (SciPy 1.17.1: 3.0e-11). Allowing 8 steps instead helped
/// more problems but spoilt others (seed 1, trial 737: 1.8e-12 to 8.2e-7; seed 23,
/// trial 796: 1.2e-15 to 5.3e-11): their residuals then fell below the threshold with
/// the error behind.
fn wants_second_opinion(out: &DareSolution, params: &DareParams) -> bool {
    out.residual > SECOND_OPINION_ABOVE
        || (params.max_refinement_steps > 0
            && out.info.refinement_steps >= params.max_refinement_steps)
}

/// For a verified doubling answer in `out` that [`wants_second_opinion`]: the generalized
/// Schur candidate, refined and verified the same way, replaces it when its residual is
/// smaller; otherwise (or when that method fails) `out` is restored to the doubling's
/// answer.
fn second_opinion(
    p: &Problem,
    t: &Transformed,
    params: &DareParams,
    w: &mut Work,
    out: &mut DareSolution,
) {
    let kept = Kept::of(out);
    let better = schur_fallback(p, t, params, w, out) && out.residual < kept.residual;
    if !better {
        kept.restore(out);
    }
}

/// [`second_opinion`] on the fixed-size path's answer in `out`, with the general path's
/// buffers kept in `out.workspace`.
fn small_second_opinion(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    params: &DareParams,
    out: &mut DareSolution,
) {
    with_general_storage(out, |p, t, work, out| {
        if p.load(a, b, q, r, s).is_ok() && p.transform_into(t).is_ok() {
            let w = Work::fit(work, p.n, p.m);
            second_opinion(p, t, params, w, out);
        }
    });
}

/// The generalized Schur (QZ) candidates of [`crate::qz`] from the original data, each
/// refined and verified by [`finish`] as the doubling's result is; whether one verified
/// (then the one with the smaller residual is in `out`; otherwise `out` holds leftovers
/// of the attempts, and the caller reports its own error).
fn schur_fallback(
    p: &Problem,
    t: &Transformed,
    params: &DareParams,
    w: &mut Work,
    out: &mut DareSolution,
) -> bool {
    let data = crate::qz::Riccati {
        n: p.n,
        m: p.m,
        a: &p.a,
        b: &p.b,
        q: &p.q,
        r: &p.r,
        s: p.s.as_deref(),
    };
    // A pencil that cannot be formed (overflow) gives no candidate.
    let Ok(candidates) = crate::qz::stabilizing_solution(&data) else {
        return false;
    };
    // Both candidates (from the pencil directly and Cayley transformed) through the
    // verification; the one with the smaller residual is kept.
    let mut kept: Option<Kept> = None;
    for x in candidates.into_iter().flatten() {
        if verify_candidate(p, t, params, w, out, &x).is_ok()
            && kept.as_ref().is_none_or(|k| out.residual < k.residual)
        {
            kept = Some(Kept::of(out));
        }
    }
    match kept {
        Some(k) => {
            k.restore(out);
            true
        }
        None => false,
    }
}

/// A solution's value (X, K, closed-loop eigenvalues, residual and what the solver did),
/// set aside while another candidate is tried in the same `DareSolution`.
struct Kept {
    x: Mat<f64>,
    k: Mat<f64>,
    eigenvalues: Vec<c64>,
    residual: f64,
    info: DareInfo,
}

impl Kept {
    fn of(out: &DareSolution) -> Self {
        Self {
            x: out.x.clone(),
            k: out.k.clone(),
            eigenvalues: out.closed_loop_eigenvalues.clone(),
            residual: out.residual,
            info: out.info,
        }
    }

    fn restore(self, out: &mut DareSolution) {
        out.x = self.x;
        out.k = self.k;
        out.closed_loop_eigenvalues = self.eigenvalues;
        out.residual = self.residual;
        out.info = self.info;
    }
}

/// One generalized Schur candidate `x`, refined and verified by [`finish`] into `out`.
fn verify_candidate(
    p: &Problem,
    t: &Transformed,
    params: &DareParams,
    w: &mut Work,
    out: &mut DareSolution,
    x: &[f64],
) -> Result<(), LinalgError> {
    let candidate = |compensated, damped| Doubled {
        iterations: 0,
        low_rank_steps: 0,
        scaling: 1.0,
        exhausted: false,
        schur: true,
        compensated,
        damped,
    };
    // The first answer that verifies, of: the candidate refined with the compensated
    // residual at any order (the plain residual's rounding, amplified by badly scaled
    // data, stops the Newton steps short of what the candidate allows, and the QZ costs
    // far more than such residual evaluations); where that fails verification (on the
    // mixed-mode sweep: a few whose refined X left r + b'xb indefinite in plain
    // arithmetic), refined with the plain one; then both again with their steps shortened
    // where a full one leaves R + B'XB indefinite (candidates whose first Newton step
    // overshoots where the solution's R + B'XB is nearly singular); then unrefined.
    // Up to `compensated_up_to` the plain refinement is the compensated one already.
    let plain_differs = p.n > params.compensated_up_to;
    for (compensated, damped) in [(true, false), (false, false), (true, true), (false, true)] {
        if compensated && !plain_differs {
            continue;
        }
        refill(&mut w.x, x);
        if finish(p, t, candidate(compensated, damped), params, w, out).is_ok() {
            return Ok(());
        }
    }
    // And unrefined: on four of the sweep's 3600 problems (seeds 1, 2, 3, 23) both
    // refinements lowered the residual into an X that failed verification, where the
    // candidate itself verifies (seed 1, trial 247: error 3.7e-12, SciPy 1.1e-13).
    refill(&mut w.x, x);
    let unrefined = DareParams {
        max_refinement_steps: 0,
        ..*params
    };
    finish(p, t, candidate(false, false), &unrefined, w, out)
}

/// The buffers of the general path, kept in a [`DareWorkspace`].
#[derive(Default)]
struct GeneralStorage {
    problem: Problem,
    transformed: Transformed,
    work: Option<Work>,
}

/// The buffers [`dare_into`] keeps in a [`DareSolution`] between solves: once the
/// general solver (orders above 8) has run into a solution, the next solve of the same
/// shapes into it allocates nothing of its own (see [`dare_into`]).
///
/// It holds no part of the solution's value: every workspace compares equal, a clone is
/// empty, and `Debug` shows only whether it holds buffers. [`dare`] returns solutions
/// with an empty one; [`DareWorkspace::default`] is empty. At order `n` with `m` inputs
/// the buffers hold about $25 n^2 + 10 n m$ values (0.85 MB at $n = 64$, $m = 16$: the
/// 879 kB that `dare` allocated at order 64 before the workspace, less its results).
///
/// The buffers sit in a `Mutex` that is never locked (`dare_into` reaches them through
/// `&mut`, with `Mutex::get_mut`, which costs nothing): it makes the workspace `Sync`
/// although the LU solver's scratch inside it is a `RefCell`.
#[derive(Default)]
pub struct DareWorkspace(Option<Box<std::sync::Mutex<GeneralStorage>>>);

impl Clone for DareWorkspace {
    fn clone(&self) -> Self {
        Self(None)
    }
}

impl PartialEq for DareWorkspace {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for DareWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "DareWorkspace(general path)"
        } else {
            "DareWorkspace(empty)"
        })
    }
}

/// Condition estimate and forward-error bound for a solution returned by [`dare`] for the
/// same data.
///
/// # Errors
/// The input errors of [`dare`], [`LinalgError::Dimension`] when `solution` does not fit
/// the data, and [`LinalgError::NotStable`] (named `a - b solution.k`) when its gain does
/// not stabilize (a solution from [`dare`] always does).
///
/// # Accuracy
/// `sep` comes from Hager's 1-norm estimator as refined by Higham (LAPACK `dlacn2`),
/// which is almost always exact and never overestimates $\|\Omega^{-1}\|_1$; hence
/// `condition` and `forward_error_bound` are estimates, reliable to a small factor. On the
/// crate's test cases the estimate is exact but on two (DAREX 1.5: 0.82 of the true norm;
/// 2.4: 0.99), and the bound covered every error of perturbed and of unfinished solutions
/// but one built to defeat it, 18 % above the bound (DAREX 1.5, in the direction the
/// estimate misses). The expansion is first order: for an `X` far from the solution (the
/// second-order term comparable to the first) the bound can fall short too
/// (`tests/dare_condition.rs`).
///
/// # Algorithm
/// Each application of $\Omega^{-1}$ or its adjoint is a Stein solve by Smith doubling
/// with $A_c$; the estimator uses at most 6 of them. The perturbation expansion is that of
/// Sun (1998, "Perturbation theory for algebraic Riccati equations", SIAM J. Matrix Anal.
/// Appl. 19(1)) as used by SLICOT SB02SD.
///
/// ```
/// use faer::mat;
/// use lqg_linalg::{dare, dare_condition, DareParams};
///
/// let (a, b, q, r) = (mat![[0.9]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
/// let sol = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &DareParams::default())?;
/// let cond = dare_condition(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &sol)?;
/// assert!(cond.condition < 10.0 && cond.forward_error_bound < 1e-14);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dare_condition(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    s: Option<MatRef<'_, f64>>,
    solution: &DareSolution,
) -> Result<DareCondition, LinalgError> {
    let p = Problem::new(a, b, q, r, s)?;
    let (n, m) = (p.n, p.m);
    check::shape("solution.x", solution.x.as_ref(), n, n, || {
        format!("{n}x{n} (as a)")
    })?;
    check::shape("solution.k", solution.k.as_ref(), m, n, || {
        format!("{m}x{n} (b' by a)")
    })?;
    // Sun's expansion is in the data's own S-free form. The shift that the solver applies
    // to an ill-conditioned R changes the data (Q + alpha (A'A - I), R + alpha B'B), and
    // measured with them this was another problem's number: 7.67 where the formula gives
    // 3.5e5 and the first-order sensitivity is 3.9e4 (R = diag(1e-4, 1e4)). Only a
    // singular R, which has no G = B R^-1 B', keeps the shift (see `condition` below).
    let t = p.transform_unless_definite()?;
    let x = dense::to_vec(solution.x.as_ref());
    let k = dense::to_vec(solution.k.as_ref());
    let mut w = Work::new(n, m);
    // The bound below is tighter with an accurate residual: compensated up to order 32
    // whatever the solver used (this is not a hot path). Only its entries (`w.res`) enter
    // the bound, not its relative norm.
    evaluate(&p, &x, &mut w, n <= COMPENSATED_UP_TO)?;
    let nn = n * n;
    // Closed loop A_c = A - B K.
    let mut ac = p.a.clone();
    dense::gemm(&mut ac, true, -1.0, &p.b, Op::N, &k, Op::N, n, n, m);
    // The expansion needs the Stein operator of a stable closed loop: for an X that does
    // not stabilize, every field was NaN.
    let mut eigs = Vec::with_capacity(n);
    eig::eigenvalues_in_place(&mut eigs, &ac, n, &mut eig::EigWork::default())?;
    if let Some(&top) = eigs.first().filter(|e| !(e.norm() < 1.0)) {
        return Err(LinalgError::NotStable {
            name: "a - b solution.k",
            eigenvalue: top,
        });
    }
    // A - BK loses the closed loop when B K dwarfs it (scalar a = 1e13, b = q = r = 1:
    // the closed loop is 1e-13, a - b k is 0 or an ulp of 1e13, and the condition came
    // out 1e-26 where the formula gives about 3). (I + G Y)^{-1} A_hat, the same
    // matrix in exact arithmetic (the S-free form; Y = X - alpha I when shifted), keeps
    // it; it is used when A - BK is within ten times its own rounding.
    //
    // With the shift (singular R), the data are those of the shifted equation, whose
    // solution is Y = X - alpha I with the same closed loop.
    let mut y = x.clone();
    for i in 0..n {
        y[i + i * n] -= t.shift;
    }
    if dense::norm_fro(&ac) <= 10.0 * closed_loop_resolution(&p, &k) {
        let mut wm = vec![0.0; nn];
        dense::gemm(&mut wm, false, 1.0, &t.g, Op::N, &y, Op::N, n, n, n);
        for i in 0..n {
            wm[i + i * n] += 1.0;
        }
        let (lu, ratio) = Lu::factor(&wm, n);
        if ratio > f64::EPSILON {
            lu.solve_into(&t.a, &mut ac, n);
        }
    }
    // An estimate that overflowed (the Smith squares of a closed loop with huge, strongly
    // non-normal entries pass f64's range: NaN on a 6x6 mixed-mode problem solved by the
    // generalized Schur fallback) is no bound at all: sep 0, the condition and the bound
    // infinite (a NaN there, from inf times 0 or an overflowed residual, too).
    let inv_norm = match inverse_stein_norm1(&ac, n) {
        v if v.is_nan() => f64::INFINITY,
        v => v,
    };
    let sep = 1.0 / inv_norm;
    // Perturbation expansion of Sun (1998) in the S-free form (A_hat, G, Q_hat). With the
    // shift, Y A_c enters, for the sensitivity of X (= that of Y) relative to ||X||.
    let mut xac = vec![0.0; nn];
    dense::gemm(&mut xac, false, 1.0, &y, Op::N, &ac, Op::N, n, n, n);
    let xac_n = dense::norm_fro(&xac);
    let x_n = dense::norm_fro(&x).max(f64::MIN_POSITIVE);
    let condition = inv_norm
        * (dense::norm_fro(&t.q)
            + 2.0 * dense::norm_fro(&t.a) * xac_n
            + dense::norm_fro(&t.g) * xac_n * xac_n)
        / x_n;
    // Rounding bound for evaluating the residual: gamma (|Q| + |A'||X||A| + |X| + |T||K|).
    let abs = |v: &[f64]| v.iter().map(|x| x.abs()).collect::<Vec<_>>();
    let (aa, xa, bb, ka) = (abs(&p.a), abs(&x), abs(&p.b), abs(&k));
    let mut e = vec![0.0; nn];
    let mut tmp = vec![0.0; nn];
    dense::gemm(&mut tmp, false, 1.0, &xa, Op::N, &aa, Op::N, n, n, n);
    dense::gemm(&mut e, false, 1.0, &aa, Op::T, &tmp, Op::N, n, n, n);
    let mut tb = vec![0.0; n * m];
    dense::gemm(&mut tb, false, 1.0, &xa, Op::N, &bb, Op::N, n, m, n);
    let mut tt = vec![0.0; n * m];
    dense::gemm(&mut tt, false, 1.0, &aa, Op::T, &tb, Op::N, n, m, n);
    if let Some(s) = &p.s {
        for (u, v) in tt.iter_mut().zip(s) {
            *u += v.abs();
        }
    }
    dense::gemm(&mut e, true, 1.0, &tt, Op::N, &ka, Op::N, n, n, m);
    let gamma = (2 * n + m + 4) as f64 * f64::EPSILON;
    let mut bound = 0.0;
    for i in 0..nn {
        bound += w.res[i].abs() + gamma * (e[i] + p.q[i].abs() + xa[i]);
    }
    let x1 = xa.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    let unknown_as_infinite = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    Ok(DareCondition {
        sep,
        condition: unknown_as_infinite(condition),
        forward_error_bound: unknown_as_infinite(inv_norm * bound / x1),
    })
}

/// Validated data as contiguous column-major vectors.
#[derive(Default)]
struct Problem {
    n: usize,
    m: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    q: Vec<f64>,
    r: Vec<f64>,
    s: Option<Vec<f64>>,
}

/// The problem with $S$ eliminated (after the shift described at [`Problem::transform`]): $\hat A = A - B R^{-1} S^T$,
/// $\hat Q = Q - S R^{-1} S^T$, $G = B R^{-1} B^T$.
#[derive(Default)]
struct Transformed {
    a: Vec<f64>,
    q: Vec<f64>,
    g: Vec<f64>,
    /// The factor $L^{-1} B^T$ (`m x n`, $R = L L^T$) with $G$ = `bt' bt`.
    bt: Vec<f64>,
    /// $\alpha$ of the shift $X = \alpha I + Y$ (zero when $R$ is well conditioned).
    shift: f64,
    // Scratch of [`Problem::transform_into`]: the Cholesky factor of R (or of the
    // shifted R), B'B, the shifted R and S, and L^{-1} S'.
    l: Vec<f64>,
    btb: Vec<f64>,
    r: Vec<f64>,
    s: Vec<f64>,
    st: Vec<f64>,
}

/// `v` holds a copy of `src` (its storage reused when large enough).
fn refill(v: &mut Vec<f64>, src: &[f64]) {
    v.clear();
    v.extend_from_slice(src);
}

/// `v` holds `len` zeros (its storage reused when large enough).
fn zero_fill(v: &mut Vec<f64>, len: usize) {
    v.clear();
    v.resize(len, 0.0);
}

impl Problem {
    fn new(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        s: Option<MatRef<'_, f64>>,
    ) -> Result<Self, LinalgError> {
        let mut p = Self::default();
        p.load(a, b, q, r, s)?;
        Ok(p)
    }

    /// [`Problem::new`] into this value's storage.
    fn load(
        &mut self,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        s: Option<MatRef<'_, f64>>,
    ) -> Result<(), LinalgError> {
        let n = check::square("a", a)?;
        if b.nrows() != n || b.ncols() == 0 {
            return Err(LinalgError::Dimension {
                name: "b",
                expected: format!("{n} rows (as a) and at least one column"),
                rows: b.nrows(),
                cols: b.ncols(),
            });
        }
        let m = b.ncols();
        check::shape("q", q, n, n, || format!("{n}x{n} (as a)"))?;
        check::shape("r", r, m, m, || format!("{m}x{m} (b has {m} columns)"))?;
        if let Some(s) = s {
            check::shape("s", s, n, m, || format!("{n}x{m} (as b)"))?;
        }
        check::finite("a", a)?;
        check::finite("b", b)?;
        check::finite("q", q)?;
        check::finite("r", r)?;
        if let Some(s) = s {
            check::finite("s", s)?;
        }
        check::symmetric("q", q)?;
        check::symmetric("r", r)?;
        (self.n, self.m) = (n, m);
        dense::copy_into(&mut self.a, a);
        dense::copy_into(&mut self.b, b);
        dense::copy_into(&mut self.q, q);
        dense::copy_into(&mut self.r, r);
        match s {
            Some(s) => dense::copy_into(self.s.get_or_insert_with(Vec::new), s),
            None => self.s = None,
        }
        Ok(())
    }

    /// Eliminates $S$ (and, when $R$ is singular or ill-conditioned, shifts first).
    ///
    /// The shift: with $X = X_0 + Y$, $X_0 = \alpha I$, $Y$ solves the DARE with
    /// $\tilde Q = Q + \alpha (A^T A - I)$, $\tilde R = R + \alpha B^T B$,
    /// $\tilde S = S + \alpha A^T B$ and the same closed loop. This is exact, and makes
    /// $\tilde R$ positive definite whenever $B$ has full column rank, so problems with
    /// singular $R$ but positive definite $R + B^T X B$ (DAREX 1.1) are solved. (DAREX 1.2
    /// and 1.4, whose $R + B^T X B$ is indefinite at the solution, are refused with
    /// [`LinalgError::NotPositiveDefinite`]: the gain is not a minimizer there.)
    #[cfg(test)]
    fn transform(&self) -> Result<Transformed, LinalgError> {
        let mut t = Transformed::default();
        self.transform_into(&mut t)?;
        Ok(t)
    }

    /// [`Problem::transform`] into the storage of `t`.
    fn transform_into(&self, t: &mut Transformed) -> Result<(), LinalgError> {
        self.transform_shifting(t, false)
    }

    /// The S-free form of the data themselves: shifted only when $R$ is singular (where
    /// $G = B R^{-1} B^T$ does not exist), not when it is merely ill-conditioned. For
    /// [`dare_condition`], whose expansion is in the data's own terms.
    fn transform_unless_definite(&self) -> Result<Transformed, LinalgError> {
        let mut t = Transformed::default();
        self.transform_shifting(&mut t, true)?;
        Ok(t)
    }

    /// [`Problem::transform_into`]; with `only_singular`, a positive definite $R$ is never
    /// shifted, however ill-conditioned.
    fn transform_shifting(
        &self,
        t: &mut Transformed,
        only_singular: bool,
    ) -> Result<(), LinalgError> {
        let (n, m) = (self.n, self.m);
        let Transformed {
            a,
            q,
            g,
            bt,
            shift,
            l,
            btb,
            r,
            s,
            st,
        } = t;
        zero_fill(l, m * m);
        let plain = dense::cholesky(l, &self.r, m);
        let well_conditioned = plain.is_ok() && {
            let d = (0..m).map(|i| l[i + i * m]);
            let (lo, hi) = d.fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
            (only_singular && lo > 0.0) || (lo / hi) * (lo / hi) > 1e-8
        };
        if let Err((pivot, value)) = plain {
            // Singular but semidefinite R is handled by the shift; indefinite R is not a
            // Riccati problem with a minimizing gain.
            if !crate::is_positive_semidefinite(MatRef::from_column_major_slice(&self.r, m, m)) {
                return Err(LinalgError::NotPositiveDefinite {
                    name: "r",
                    pivot,
                    value,
                });
            }
        }
        refill(q, &self.q);
        *shift = 0.0;
        if !well_conditioned {
            zero_fill(btb, m * m);
            dense::gemm(btb, false, 1.0, &self.b, Op::T, &self.b, Op::N, m, m, n);
            let bn = dense::norm1(btb, m, m);
            if !(bn > 0.0) {
                let (pivot, value) = plain.err().unwrap_or((0, 0.0));
                return Err(LinalgError::NotPositiveDefinite {
                    name: "r",
                    pivot,
                    value,
                });
            }
            let size = dense::norm1(&self.r, m, m).max(dense::norm1(&self.q, n, n));
            let alpha = if size > 0.0 { size / bn } else { 1.0 / bn };
            dense::gemm(q, true, alpha, &self.a, Op::T, &self.a, Op::N, n, n, n);
            for i in 0..n {
                q[i + i * n] -= alpha;
            }
            dense::symmetrize_in_place(q, n);
            refill(r, &self.r);
            for (ri, bi) in r.iter_mut().zip(btb.iter()) {
                *ri += alpha * bi;
            }
            dense::symmetrize_in_place(r, m);
            match &self.s {
                Some(s0) => refill(s, s0),
                None => zero_fill(s, n * m),
            }
            dense::gemm(s, true, alpha, &self.a, Op::T, &self.b, Op::N, n, m, n);
            *shift = alpha;
        }
        if *shift != 0.0 {
            dense::cholesky(l, r, m).map_err(|(pivot, value)| {
                LinalgError::NotPositiveDefinite {
                    name: "r + alpha b'b (shifted r)",
                    pivot,
                    value,
                }
            })?;
        } else if let Err((pivot, value)) = plain {
            return Err(LinalgError::NotPositiveDefinite {
                name: "r",
                pivot,
                value,
            });
        }
        // bt = L^{-1} B'  (m x n), so G = bt' bt = B R^{-1} B'.
        transpose_into(bt, &self.b, n, m);
        solve_lower(l, m, bt, n);
        zero_fill(g, n * n);
        dense::gemm(g, false, 1.0, bt, Op::T, bt, Op::N, n, n, m);
        dense::symmetrize_in_place(g, n);
        refill(a, &self.a);
        let cross = if *shift != 0.0 {
            Some(&s[..])
        } else {
            self.s.as_deref()
        };
        if let Some(cross) = cross {
            transpose_into(st, cross, n, m);
            solve_lower(l, m, st, n);
            // A - B R^{-1} S' = A - bt' st;  Q - S R^{-1} S' = Q - st' st.
            dense::gemm(a, true, -1.0, bt, Op::T, st, Op::N, n, n, m);
            dense::gemm(q, true, -1.0, st, Op::T, st, Op::N, n, n, m);
            dense::symmetrize_in_place(q, n);
        }
        Ok(())
    }
}

/// Overwrites the `m x nrhs` matrix `b` with $L^{-1} b$ (`l` lower triangular): our loops
/// below [`FAER_THRESHOLD`], faer's blocked solve from it on (at `m = 64`, `nrhs = 256`
/// the loops cost 9 M instructions, callgrind).
fn solve_lower(l: &[f64], m: usize, b: &mut [f64], nrhs: usize) {
    if m < FAER_THRESHOLD {
        dense::solve_lower_in_place(l, m, b, nrhs);
    } else {
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            MatRef::from_column_major_slice(l, m, m),
            faer::MatMut::from_column_major_slice_mut(b, m, nrhs),
            faer::Par::Seq,
        );
        dense::end_faer_simd();
    }
}

/// Overwrites the `m x nrhs` matrix `b` with $L^{-T} b$, as [`solve_lower`].
fn solve_lower_transpose(l: &[f64], m: usize, b: &mut [f64], nrhs: usize) {
    if m < FAER_THRESHOLD {
        dense::solve_lower_transpose_in_place(l, m, b, nrhs);
    } else {
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(
            MatRef::from_column_major_slice(l, m, m).transpose(),
            faer::MatMut::from_column_major_slice_mut(b, m, nrhs),
            faer::Par::Seq,
        );
        dense::end_faer_simd();
    }
}

/// The `cols x rows` transpose of the `rows x cols` matrix `a` into `t`.
fn transpose_into(t: &mut Vec<f64>, a: &[f64], rows: usize, cols: usize) {
    zero_fill(t, rows * cols);
    for j in 0..cols {
        for i in 0..rows {
            t[j + i * cols] = a[i + j * rows];
        }
    }
}

/// Buffers of one solve, allocated once.
struct Work {
    /// The order and inputs the buffers are sized for.
    n: usize,
    m: usize,
    // Doubling iterates and scratch (n x n unless noted).
    ak: Vec<f64>,
    gk: Vec<f64>,
    hk: Vec<f64>,
    w: Vec<f64>,
    rhs: Vec<f64>, // n x 2n
    t1: Vec<f64>,
    t2: Vec<f64>,
    lu: Lu,
    // Evaluation of a candidate X.
    xb: Vec<f64>,   // n x m
    xa: Vec<f64>,   // n x n
    rbxb: Vec<f64>, // m x m
    chol: Vec<f64>, // m x m
    k: Vec<f64>,    // m x n
    tm: Vec<f64>,   // n x m: A'XB + S
    res: Vec<f64>,  // n x n residual
    /// The compensated residual's buffers (sized on first use).
    dot: DotScratch,
    /// The rounding floor of the last compensated residual ([`compensated_floor`]; zero
    /// after a plain one).
    floor: f64,
    smith: SmithWork,
    eig_work: eig::EigWork,
    /// The doubling's result, then the refinement's iterate.
    x: Vec<f64>,
    /// The Woodbury steps: the factor of $G$ (`n x r`), $P = H F$, $M$ and its factor.
    factor: Vec<f64>,
    low_rank_p: Vec<f64>,
    low_rank_m: Vec<f64>,
    low_rank_l: Vec<f64>,
    /// faer's Cholesky factorizations from [`FAER_THRESHOLD`] on: of $\hat Q$ (the
    /// definiteness test of the doubling's early stop) and of $M$ in the Woodbury steps.
    llt: dense::LargeLlt,
    // The refinement and the verification (n x n unless noted).
    ac: Vec<f64>,
    delta: Vec<f64>,
    candidate: Vec<f64>,
    best_k: Vec<f64>, // m x n
    best_res: Vec<f64>,
}

impl Work {
    fn new(n: usize, m: usize) -> Self {
        let nn = n * n;
        Self {
            n,
            m,
            ak: vec![0.0; nn],
            gk: vec![0.0; nn],
            hk: vec![0.0; nn],
            w: vec![0.0; nn],
            rhs: vec![0.0; 2 * nn],
            t1: vec![0.0; nn],
            t2: vec![0.0; nn],
            lu: Lu::Small {
                n: 0,
                lu: Vec::with_capacity(nn),
                piv: Vec::with_capacity(n),
            },
            xb: vec![0.0; n * m],
            xa: vec![0.0; nn],
            rbxb: vec![0.0; m * m],
            chol: vec![0.0; m * m],
            k: vec![0.0; m * n],
            tm: vec![0.0; n * m],
            res: vec![0.0; nn],
            dot: DotScratch::default(),
            floor: 0.0,
            smith: SmithWork::default(),
            eig_work: eig::EigWork::default(),
            x: Vec::with_capacity(nn),
            // Sized on first use: the Woodbury steps and the refinement do not always run.
            factor: Vec::new(),
            low_rank_p: Vec::new(),
            low_rank_m: Vec::new(),
            low_rank_l: Vec::new(),
            llt: dense::LargeLlt::default(),
            ac: vec![0.0; nn],
            delta: Vec::new(),
            candidate: Vec::new(),
            best_k: Vec::new(),
            best_res: Vec::new(),
        }
    }

    /// The buffers for order `n` with `m` inputs: those in `slot` when they have these
    /// sizes, else new ones. Every buffer is written before it is read in a solve, so
    /// what an earlier solve left in them does not matter.
    fn fit(slot: &mut Option<Work>, n: usize, m: usize) -> &mut Work {
        if !matches!(slot, Some(w) if w.n == n && w.m == m) {
            *slot = Some(Work::new(n, m));
        }
        slot.as_mut().expect("set just above")
    }
}

/// Result of the doubling phase (its `X` is left in `Work::x`).
struct Doubled {
    iterations: usize,
    /// Steps of `iterations` in Woodbury form.
    low_rank_steps: usize,
    scaling: f64,
    /// Stopped by `DareParams::max_iterations`, before any of its convergence tests (or a
    /// diverging H) ended it.
    exhausted: bool,
    /// The iterate is the generalized Schur fallback's, not the doubling's.
    schur: bool,
    /// Refine with the compensated residual whatever the order (see [`verify_candidate`]).
    compensated: bool,
    /// Newton steps that leave R + B'XB indefinite are retried shorter
    /// ([`DAMPING`]; see [`verify_candidate`]).
    damped: bool,
}

/// Structure-preserving doubling on the transformed problem; `X = c H_inf`.
fn doubling(
    p: &Problem,
    t: &Transformed,
    params: &DareParams,
    w: &mut Work,
) -> Result<Doubled, LinalgError> {
    let n = p.n;
    let nn = n * n;
    // Balance: with X = c Y, Y solves the DARE with Q / c and c G; choose ||Q/c|| = ||c G||.
    let qn = dense::norm1(&t.q, n, n);
    let gn = dense::norm1(&t.g, n, n);
    let c = if qn > 0.0 && gn > 0.0 {
        (qn / gn).sqrt()
    } else {
        1.0
    };
    w.ak.copy_from_slice(&t.a);
    for ((gk, hk), (g, q)) in w.gk.iter_mut().zip(&mut w.hk).zip(t.g.iter().zip(&t.q)) {
        *gk = c * g;
        *hk = q / c;
    }
    // With Q_hat positive definite every H_k is, and the next increment of H is bounded
    // by the current A_k (see `next_change_bound`). So the doubling can stop when that
    // bound is below an ulp instead of taking one more step to see the increment vanish;
    // and above order HANDOVER_FROM, where a Newton step with the plain residual costs
    // less than the doubling step it replaces and runs anyway because the doubling
    // residual exceeds 1e-14, it stops once the next step would change H by less than
    // `HANDOVER_TO_NEWTON` and leaves the last digits to the quadratically convergent
    // Newton refinement (from a relative error near 1e-11 one step reaches rounding).
    let early_stop = positive_definite(&t.q, n, &mut w.t1, &mut w.llt);
    // Only when the plain residual drives the refinement: with the compensated one the
    // doubling runs to its own convergence (the refinement then starts from there).
    let newton_follows = params.max_refinement_steps > 0
        && n > params.compensated_up_to
        && params.refine_uncompensated_above <= 1e-12;
    let stop_below = if n > HANDOVER_FROM && newton_follows {
        HANDOVER_TO_NEWTON
    } else {
        f64::EPSILON
    };
    let mut iterations = 0;
    let mut low_rank_steps = 0;
    let mut prev_change = f64::INFINITY;
    let mut exhausted = false;
    // G_0 = c B_t' B_t has rank m, G_k at most rank m 2^k: while that rank is small and
    // H_k definite, the step runs in Woodbury form on a factor of G (`LowRankStep`).
    // The rank of the factor in `w.factor`, when it holds one.
    let mut factor = (early_stop && 3 * p.m <= n && n >= LOW_RANK_FROM).then(|| {
        let sc = c.sqrt();
        let f = &mut w.factor;
        f.clear();
        // Room for the second step's factor, of twice the rank.
        f.reserve(2 * n * p.m);
        for j in 0..p.m {
            f.extend((0..n).map(|i| sc * t.bt[j + i * p.m]));
        }
        p.m
    });
    while iterations < params.max_iterations {
        iterations += 1;
        let low_rank = factor.take().and_then(|r| {
            LowRankStep::new(
                &mut w.factor,
                r,
                &w.hk,
                n,
                [&mut w.low_rank_p, &mut w.low_rank_m, &mut w.low_rank_l],
                &mut w.llt,
            )
        });
        // Y1 = (I + G H)^{-1} A. G's update (in the general step with Y2 = W^{-1} G)
        // comes after the convergence tests, so the last step, whose G nobody reads,
        // skips it (a solve with n right-hand sides and two products, a third of the
        // general step).
        let (y1, y2) = w.rhs.split_at_mut(nn);
        if let Some(step) = &low_rank {
            low_rank_steps += 1;
            step.solve_a(&w.ak, y1, &mut w.t2, n);
        } else {
            // W = I + G H.
            dense::gemm(&mut w.w, false, 1.0, &w.gk, Op::N, &w.hk, Op::N, n, n, n);
            for i in 0..n {
                w.w[i + i * n] += 1.0;
            }
            let ratio = w.lu.refactor(&w.w, n);
            // Only an exactly singular W stops the iteration: with G and H semidefinite
            // (Q_hat semidefinite) its eigenvalues are 1 or above, however small the
            // pivot ratio, and the final checks judge the result (a threshold at eps
            // refused problems SciPy solves to 1e-16; see
            // `an_ill_conditioned_doubling_step_is_taken_not_refused`).
            if !(ratio > 0.0) {
                // An overflowed G H (entries of A near 1e80 and up: G and H grow like A^2
                // in the first step) is not a singular matrix: the iteration failed.
                if !dense::all_finite(&w.w) {
                    return Err(LinalgError::NoConvergence {
                        method: "dare (structure-preserving doubling)",
                        iterations,
                        residual: f64::INFINITY,
                    });
                }
                // With a semidefinite cost (and R definite) the problem's stabilizing
                // solution, if any, is semidefinite, and a singular W is the solver's
                // failure: rounding when unshifted (W is then nonsingular in exact
                // arithmetic), else the shift's Q + alpha (A'A - I), which can be
                // indefinite.
                if semidefinite_cost(p, t) {
                    return Err(LinalgError::NoConvergence {
                        method: if t.shift == 0.0 {
                            "dare (structure-preserving doubling: i + g h singular in rounding)"
                        } else {
                            "dare (structure-preserving doubling: i + g h singular, shifted r)"
                        },
                        iterations,
                        residual: f64::NAN,
                    });
                }
                return Err(LinalgError::Singular {
                    name: "i + g h (doubling)",
                    pivot_ratio: ratio,
                });
            }
            w.lu.solve_into(&w.ak, y1, n);
        }
        // H += A' H Y1 (symmetric: H Y1 = H (I + G H)^{-1} A and H (I + G H)^{-1} is
        // symmetric); the increment is kept in t2 to measure it.
        dense::gemm(&mut w.t1, false, 1.0, &w.hk, Op::N, y1, Op::N, n, n, n);
        gemm_symmetric(&mut w.t2, false, 1.0, &w.ak, Op::T, &w.t1, Op::N, n, n);
        for (h, d) in w.hk.iter_mut().zip(&w.t2) {
            *h += d;
        }
        if n < FAER_THRESHOLD {
            dense::symmetrize_in_place(&mut w.hk, n);
        }
        // A = A Y1; the old A stays in t1 for G's update.
        dense::gemm(&mut w.t1, false, 1.0, &w.ak, Op::N, y1, Op::N, n, n, n);
        std::mem::swap(&mut w.ak, &mut w.t1);
        let hn = dense::norm1(&w.hk, n, n);
        let change = if hn > 0.0 {
            dense::norm1(&w.t2, n, n) / hn
        } else {
            dense::norm1(&w.t2, n, n)
        };
        if !change.is_finite() {
            break;
        }
        // Converged at the rounding floor, or stagnating there.
        if change <= 16.0 * f64::EPSILON || (change < 1e-10 && change >= prev_change) {
            break;
        }
        if w.ak.iter().all(|&v| v == 0.0) {
            break;
        }
        if early_stop && change < 1e-3 && next_change_bound(&w.ak, n) <= stop_below {
            break;
        }
        prev_change = change;
        if iterations == params.max_iterations {
            exhausted = true;
            break;
        }
        if let Some(step) = low_rank {
            // G += (A F) M^{-1} (A F)' with the old A; its factor has twice the rank, and
            // serves the next step while that rank is at most n / 2.
            let r = 2 * step.r;
            factor = step
                .update_g(&w.t1, &mut w.gk, &mut w.t2, n, 2 * r <= n)
                .then_some(r);
        } else {
            // G += A Y2 A' with the old A (symmetric: Y2 = (I + G H)^{-1} G = G (I + H G)^{-1}).
            w.lu.solve_into(&w.gk, y2, n);
            dense::gemm(&mut w.t2, false, 1.0, &w.t1, Op::N, y2, Op::N, n, n, n);
            gemm_symmetric(&mut w.gk, true, 1.0, &w.t2, Op::N, &w.t1, Op::T, n, n);
        }
    }
    let x = &mut w.x;
    x.clear();
    x.extend(w.hk.iter().map(|h| c * h));
    for i in 0..n {
        x[i + i * n] += t.shift;
    }
    dense::symmetrize_in_place(x, n);
    Ok(Doubled {
        iterations,
        low_rank_steps,
        scaling: c,
        exhausted,
        schur: false,
        compensated: false,
        damped: false,
    })
}

/// A doubling step by the Sherman-Morrison-Woodbury formula, for $G = F F^T$ with `F`
/// `n x r` of small rank $r$ and $H \succ 0$: with $P = H F$ and $M = I_r + F^T P \succ 0$
/// ($r \times r$, eigenvalues at least one), $(I + G H)^{-1} = I - F M^{-1} P^T$, so
/// $Y_1 = A - F M^{-1} P^T A$ and $A Y_2 A^T = (A F) M^{-1} (A F)^T = U^T U$ with
/// $U = L^{-1} (A F)^T$, $M = L L^T$; the next $G$ is then $[F, U^T] [F, U^T]^T$, of rank
/// $2r$. About $5 n^3 + 9 n^2 r + 5 n r^2$ flops against $14.7 n^3$ for the general step
/// (an $n \times n$ LU and solves with $2n$ right-hand sides): $7.6 n^3$ at $r = n/4$,
/// $10.8 n^3$ at $r = n/2$. The caller runs the rest of the step (the updates of $H$
/// and $A$ from $Y_1$, $5 n^3$ of those flops) as in the general step.
struct LowRankStep<'a> {
    /// `F`, `n x r`.
    f: &'a mut Vec<f64>,
    r: usize,
    /// `P = H F`, `n x r`.
    p: &'a [f64],
    /// The Cholesky factorization of `M`.
    m: SpdSolver<'a>,
}

impl<'a> LowRankStep<'a> {
    /// Forms `P` and factors `M` in the storage `[p, m, l]` (`M`'s factor in `l` below
    /// [`FAER_THRESHOLD`]); `None` if `M` is not numerically positive definite (then the
    /// general step runs).
    fn new(
        f: &'a mut Vec<f64>,
        r: usize,
        h: &[f64],
        n: usize,
        [p, mm, l]: [&'a mut Vec<f64>; 3],
        large: &'a mut dense::LargeLlt,
    ) -> Option<Self> {
        zero_fill(p, n * r);
        dense::gemm(p, false, 1.0, h, Op::N, f, Op::N, n, r, n);
        zero_fill(mm, r * r);
        dense::gemm(mm, false, 1.0, f, Op::T, p, Op::N, r, r, n);
        for i in 0..r {
            mm[i + i * r] += 1.0;
        }
        dense::symmetrize_in_place(mm, r);
        let m = SpdSolver::new(mm, r, l, large)?;
        Some(Self { f, r, p, m })
    }

    /// $Y_1 = A - F M^{-1} P^T A$ into `y1` (`n x n`); `scratch` holds at least `r n`.
    fn solve_a(&self, a: &[f64], y1: &mut [f64], scratch: &mut [f64], n: usize) {
        let r = self.r;
        let pa = &mut scratch[..r * n];
        dense::gemm(pa, false, 1.0, self.p, Op::T, a, Op::N, r, n, n);
        self.m.solve_in_place(pa, n);
        y1.copy_from_slice(a);
        dense::gemm(y1, true, -1.0, self.f, Op::N, pa, Op::N, n, n, r);
    }

    /// $G \mathrel{+}= U^T U$ with the step's old `a` (`scratch` holds at least `r n`);
    /// with `factor`, extends `F` to the factor $[F, U^T]$ of the new $G$ (`n x 2r`) and
    /// returns `true`.
    fn update_g(
        self,
        a: &[f64],
        g: &mut [f64],
        scratch: &mut [f64],
        n: usize,
        factor: bool,
    ) -> bool {
        let r = self.r;
        // U = L^{-1} F' A' (r x n).
        let u = &mut scratch[..r * n];
        dense::gemm(u, false, 1.0, self.f, Op::T, a, Op::T, r, n, n);
        self.m.solve_lower_in_place(u, n);
        gemm_symmetric(g, true, 1.0, u, Op::T, u, Op::N, n, r);
        if factor {
            for j in 0..r {
                self.f.extend((0..n).map(|i| u[j + i * r]));
            }
        }
        factor
    }
}

/// Cholesky solver of a small symmetric positive definite system: our kernels below
/// [`FAER_THRESHOLD`], faer's from it on (in the workspace's [`dense::LargeLlt`]).
enum SpdSolver<'a> {
    Small { l: &'a [f64], m: usize },
    Large(MatRef<'a, f64>),
}

impl<'a> SpdSolver<'a> {
    /// Factors `a`, into `l` below [`FAER_THRESHOLD`], into `large` from it on.
    fn new(
        a: &[f64],
        m: usize,
        l: &'a mut Vec<f64>,
        large: &'a mut dense::LargeLlt,
    ) -> Option<Self> {
        if m < FAER_THRESHOLD {
            zero_fill(l, m * m);
            dense::cholesky(l, a, m).ok()?;
            Some(Self::Small { l, m })
        } else {
            large.factor(a, m).map(Self::Large)
        }
    }

    /// Overwrites the `m x nrhs` matrix `b` with $L^{-1} b$, $A = L L^T$.
    fn solve_lower_in_place(&self, b: &mut [f64], nrhs: usize) {
        match self {
            Self::Small { l, m } => solve_lower(l, *m, b, nrhs),
            Self::Large(l) => dense::llt_solve_in_place(*l, b, nrhs, false),
        }
    }

    /// Overwrites the `m x nrhs` matrix `b` with $A^{-1} b$.
    fn solve_in_place(&self, b: &mut [f64], nrhs: usize) {
        match self {
            Self::Small { l, m } => {
                dense::solve_lower_in_place(l, *m, b, nrhs);
                dense::solve_lower_transpose_in_place(l, *m, b, nrhs);
            }
            Self::Large(l) => dense::llt_solve_in_place(*l, b, nrhs, true),
        }
    }
}

/// Bound on the next relative change of $H$ below which the doubling hands over to the
/// Newton refinement for orders above [`HANDOVER_FROM`] (see [`doubling`]). The bound
/// overestimates the change by about $10^3$ on the benchmark systems (bound $4 \cdot
/// 10^{-8}$, change $10^{-11}$ at $n = 256$), so this hands over at a true change
/// near $10^{-10}$ or below.
const HANDOVER_TO_NEWTON: f64 = 1e-6;

/// Order above which the doubling hands over to Newton (measured on the benchmark
/// systems, best of 400 or 60 runs): at $n = 64$ six doubling steps reach a residual of
/// $4 \cdot 10^{-15}$ and no Newton step is needed, and handing over costs time (1.92 ms
/// against 1.71 ms); at $n = 128$ and $256$ the Newton step runs either way and handing
/// over saves a doubling step (9.4-10.7 ms against 10.2-10.5 ms at $n = 128$). Must be at
/// least the default [`DareParams::compensated_up_to`]: up to that order the refinement
/// always runs, with the compensated residual, from a converged doubling.
const HANDOVER_FROM: usize = 64;

/// Order from which the first doubling steps use the Woodbury form ([`LowRankStep`]):
/// the first when $3m \le n$, the next while the rank of $G$ ($m 2^k$) is at most $n/2$
/// (`DareInfo::low_rank_steps` reports how many ran). Below it the general step, with its
/// kernels specialized for orders 2..=8, is cheaper. Measured (callgrind, instructions a
/// call, the general path forced with `compensated_up_to = 0` at orders up to 8; random
/// systems as `dare/random_n*`, $m = n/4$ or 1), Woodbury against general steps only:
/// n = 4: 72.7 k against 66.2 k; n = 6: 126.9 k against 120.2 k; n = 8: 228.5 k against
/// 216.2 k; n = 9: 485 k against 543 k; n = 16: 1.73 M against 1.93 M; n = 32: 3.09 M
/// against 3.23 M.
const LOW_RANK_FROM: usize = crate::small::MAX_ORDER + 1;

/// Whether the symmetric `n x n` matrix `q` has a Cholesky factorization (is positive
/// definite); `scratch` (`n x n`) is overwritten for small orders, `large` holds faer's
/// factorization from [`FAER_THRESHOLD`] on.
fn positive_definite(
    q: &[f64],
    n: usize,
    scratch: &mut [f64],
    large: &mut dense::LargeLlt,
) -> bool {
    if n < FAER_THRESHOLD {
        dense::cholesky(&mut scratch[..n * n], q, n).is_ok()
    } else {
        large.factor(q, n).is_some()
    }
}

/// Bound on the relative change $\|H' - H\|_1 / \|H'\|_1$ that the next doubling step
/// would make, from the current iterate $A$ alone; valid when $\hat Q \succ 0$.
///
/// The increment is $A^T S A$ with $S = H (I + G H)^{-1} = (H^{-1} + G)^{-1}$. From
/// $\hat Q \succ 0$ and $G_0 \succeq 0$ every $G \succeq 0$ and $H \succ 0$, and the $H$
/// increase, so $0 \prec S \preceq H \preceq H'$. Hence
/// $\|A^T S A\|_1 \le \sqrt n \|A\|_2^2 \|H'\|_2 \le \sqrt n \|A\|_2^2 \|H'\|_1$, with
/// $\|A\|_2^2 \le \min(\|A\|_F^2, \|A\|_1 \|A\|_\infty)$.
#[inline]
pub(crate) fn next_change_bound(a: &[f64], n: usize) -> f64 {
    let norm1 = dense::norm1(a, n, n);
    // Row sums, each over j = 0, 1, ... as a row-by-row loop would (the same bits), but
    // accumulated column by column for up to 64 rows at a time: unit stride, and the
    // rows' additions independent of each other.
    const ROWS: usize = 64;
    let mut row_sums = 0.0_f64;
    let mut acc = [0.0_f64; ROWS];
    for i0 in (0..n).step_by(ROWS) {
        let len = ROWS.min(n - i0);
        let acc = &mut acc[..len];
        acc.fill(0.0);
        for j in 0..n {
            let col = &a[i0 + j * n..i0 + j * n + len];
            for (s, v) in acc.iter_mut().zip(col) {
                *s += v.abs();
            }
        }
        for &s in acc.iter() {
            row_sums = row_sums.max(s);
        }
    }
    // The sum of squares in four lanes (`norm_fro_fast`) rather than the scaled one-chain
    // `norm_fro`: at order 64 the bound takes 2.9 us against 9.1 us (minimum over 2000
    // batches of 20 calls).
    let fro = dense::norm_fro_fast(a);
    (n as f64).sqrt() * (fro * fro).min(norm1 * row_sums)
}

/// Gain and relative residual at a candidate `x`; leaves `k`, `res` in `w`.
/// With `compensated`, the residual is evaluated in compensated arithmetic.
fn evaluate(p: &Problem, x: &[f64], w: &mut Work, compensated: bool) -> Result<f64, LinalgError> {
    let (n, m) = (p.n, p.m);
    w.floor = 0.0;
    if !dense::all_finite(x) {
        return Ok(f64::INFINITY);
    }
    // XB, R + B'XB.
    dense::gemm(&mut w.xb, false, 1.0, x, Op::N, &p.b, Op::N, n, m, n);
    w.rbxb.copy_from_slice(&p.r);
    dense::gemm(&mut w.rbxb, true, 1.0, &p.b, Op::T, &w.xb, Op::N, m, m, n);
    dense::symmetrize_in_place(&mut w.rbxb, m);
    dense::cholesky(&mut w.chol, &w.rbxb, m).map_err(|(pivot, value)| {
        LinalgError::NotPositiveDefinite {
            name: "r + b'xb",
            pivot,
            value,
        }
    })?;
    // T = A'XB + S (n x m); K = (R + B'XB)^{-1} T'.
    dense::gemm(&mut w.tm, false, 1.0, &p.a, Op::T, &w.xb, Op::N, n, m, n);
    if let Some(s) = &p.s {
        for (t, v) in w.tm.iter_mut().zip(s) {
            *t += v;
        }
    }
    for j in 0..n {
        for i in 0..m {
            w.k[i + j * m] = w.tm[j + i * n];
        }
    }
    solve_lower(&w.chol, m, &mut w.k, n);
    solve_lower_transpose(&w.chol, m, &mut w.k, n);
    // Residual Q + A'XA - X - T K.
    // A'XA and T K = T (R + B'XB)^{-1} T' are symmetric.
    dense::gemm(&mut w.xa, false, 1.0, x, Op::N, &p.a, Op::N, n, n, n);
    if n < FAER_THRESHOLD {
        dense::gemm(&mut w.res, false, 1.0, &p.a, Op::T, &w.xa, Op::N, n, n, n);
        dense::gemm(&mut w.t1, false, 1.0, &w.tm, Op::N, &w.k, Op::N, n, n, m);
    } else {
        gemm_symmetric(&mut w.res, false, 1.0, &p.a, Op::T, &w.xa, Op::N, n, n);
        gemm_symmetric(&mut w.t1, false, 1.0, &w.tm, Op::N, &w.k, Op::N, n, m);
    }
    let axa = dense::norm_fro_fast(&w.res);
    let tk = dense::norm_fro_fast(&w.t1);
    for ((r, q), (x, t)) in w.res.iter_mut().zip(&p.q).zip(x.iter().zip(&w.t1)) {
        *r += q - x - t;
    }
    if compensated {
        compensated_residual(&mut w.res, p, x, &w.k, &mut w.dot);
    }
    dense::symmetrize_in_place(&mut w.res, n);
    let scale = dense::norm_fro_fast(&p.q) + axa + dense::norm_fro_fast(x) + tk;
    if compensated {
        w.floor = compensated_floor(n, m, scale, tk);
    }
    Ok(if scale > 0.0 {
        dense::norm_fro_fast(&w.res) / scale
    } else {
        0.0
    })
}

/// The rounding floor of a relative residual evaluated by [`compensated_residual`] (the
/// fixed-size path's too) at order `n` with `m` inputs, whose scale ([`evaluate`]'s
/// denominator) is `scale` and whose $\|T K\|_F$ is `tk`: about
/// $(2n + m + 4)\,\varepsilon^2$ times the norms of its terms
/// ($Q$, $A^T X A$, $X$, $T K$, $K^T T^T$ and $K^T W K$, the last two of the size of $T K$
/// near the solution), relative to `scale`.
///
/// A computed residual at or below it is rounding noise, and so would be the Newton step
/// taken from it: the refinement stops there. Where $\|A^T X A\| \gg \|X\|$ the noise
/// is far above the rounding of $X$ itself, and the steps the refinement took from noise
/// moved an accurate $X$ (scalar $a = 10^{13}$, $b = q = r = 1$: $X = a^2$ to the last
/// bit from the doubling, then $7 \cdot 10^{-7}$ relative after two steps; at
/// $a = 10^{15}$, one percent).
pub(crate) fn compensated_floor(n: usize, m: usize, scale: f64, tk: f64) -> f64 {
    if !(scale > 0.0) {
        return 0.0;
    }
    let gamma2 = (2 * n + m + 4) as f64 * f64::EPSILON * f64::EPSILON;
    gamma2 * (scale + 2.0 * tk) / scale
}

/// Orders up to which [`dare_condition`] evaluates the residual in compensated
/// (double-double) arithmetic; the solver's limit is [`DareParams::compensated_up_to`].
///
/// In plain arithmetic the residual carries rounding noise of about
/// $\varepsilon (\|Q\| + \|A^T X A\| + \dots)$; a Newton step maps it through
/// $\Omega^{-1}$, amplified by up to $1/\operatorname{sep}$, so on a slowly decaying closed
/// loop the step can lower the computed residual while raising the error (DAREX 1.7,
/// closed-loop radius 0.99998: $10^{-15} \to 4 \cdot 10^{-12}$). With the residual exact to
/// about $\varepsilon^2$ the steps are classical iterative refinement with an extra-precise
/// residual and converge to the rounded solution. Above this order the cost (about
/// $20 n^3$ flops) is not worth it for the condition estimate; the plain residual is used.
const COMPENSATED_UP_TO: usize = 32;

/// Error-free product $a b = p + e$ (Dekker's splitting; no FMA needed).
#[cfg(test)]
#[inline(always)]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
    let p = a * b;
    let (ca, cb) = (SPLIT * a, SPLIT * b);
    let (ah, bh) = (ca - (ca - a), cb - (cb - b));
    let (al, bl) = (a - ah, b - bh);
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// Compensated sum of products (Ogita, Rump, Oishi 2005, "Accurate sum and dot product",
/// SIAM J. Sci. Comput. 26(6), algorithm Dot2): as accurate as if computed in twice the
/// working precision. The entry-by-entry reference of [`compensated_residual`] (tests);
/// [`DotColumn`] runs the same steps on a column of sums.
#[cfg(test)]
#[derive(Clone, Copy, Default)]
struct Dot2 {
    s: f64,
    c: f64,
}

#[cfg(test)]
impl Dot2 {
    #[inline(always)]
    fn add(&mut self, v: f64) {
        let s = self.s + v;
        let bb = s - self.s;
        self.c += (self.s - (s - bb)) + (v - bb);
        self.s = s;
    }
    #[inline(always)]
    fn add_prod(&mut self, a: f64, b: f64) {
        let (p, e) = two_prod(a, b);
        self.add(p);
        self.c += e;
    }
    /// The sum as an unevaluated pair `hi + lo`.
    #[inline(always)]
    fn split(self) -> (f64, f64) {
        let hi = self.s + self.c;
        (hi, self.c - (hi - self.s))
    }
}

/// The residual at `x` in the form that is stationary in the gain,
/// $Q + A^T X A - X - T K - K^T T^T + K^T (R + B^T X B) K$ with $T = A^T X B + S$, which
/// equals $\mathcal{R}(X)$ plus $(K - K_*)^T (R + B^T X B)(K - K_*)$: the rounding error of
/// the computed gain enters only squared. Each entry is accurate to about $\varepsilon^2$ of
/// the terms, then rounded.
///
/// Each entry is one compensated sum (Dot2 of Ogita, Rump and Oishi 2005) over its terms
/// in a fixed order; the entries of a column are accumulated together, lane by lane (so
/// that the independent sums overlap and vectorize, on transposed copies where a term runs
/// along a row), and the error of each product comes from one fused multiply-add where the
/// CPU has them, else from Dekker's splitting: both are exact, so every entry gets the bits
/// of the entry-by-entry form (tested against it). On the order-12 `dare/mixed_n12`
/// (twelve evaluations a solve, callgrind): 1.04 M instructions an evaluation entry by
/// entry with Dekker's products, 0.23 M by columns with FMA; the solve's median
/// 1.39 ms -> 0.69 ms (300 calls).
fn compensated_residual(
    out: &mut [f64],
    p: &Problem,
    x: &[f64],
    k: &[f64],
    scratch: &mut DotScratch,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        #[allow(unsafe_code)]
        // SAFETY: the only requirement of `compensated_residual_fma` is the `avx2` and
        // `fma` target features, detected at run time just above.
        return unsafe { compensated_residual_fma(out, p, x, k, scratch) };
    }
    compensated_residual_in::<false>(out, p, x, k, scratch);
}

/// [`compensated_residual_in`] compiled with AVX2 and FMA instructions.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn compensated_residual_fma(
    out: &mut [f64],
    p: &Problem,
    x: &[f64],
    k: &[f64],
    scratch: &mut DotScratch,
) {
    compensated_residual_in::<true>(out, p, x, k, scratch);
}

/// One column of compensated sums (Dot2 of Ogita, Rump and Oishi 2005, "Accurate sum and
/// dot product", SIAM J. Sci. Comput. 26(6): as accurate as if computed in twice the
/// working precision), as two lanes of numbers: sum `i` is `s[i] + c[i]`.
#[derive(Default)]
struct DotColumn {
    s: Vec<f64>,
    c: Vec<f64>,
}

impl DotColumn {
    /// Every sum of the first `len` back to zero (the lanes grown to `len` if shorter).
    #[inline(always)]
    fn reset(&mut self, len: usize) {
        if self.s.len() < len {
            self.s.resize(len, 0.0);
            self.c.resize(len, 0.0);
        }
        self.s[..len].fill(0.0);
        self.c[..len].fill(0.0);
    }

    /// Sum `i` takes `v[i]` (`-v[i]` with `negate`) by Knuth's TwoSum.
    #[inline(always)]
    fn add(&mut self, v: &[f64], negate: bool) {
        let len = v.len();
        for ((s, c), &v) in self.s[..len].iter_mut().zip(&mut self.c[..len]).zip(v) {
            let v = if negate { -v } else { v };
            let t = *s + v;
            let bb = t - *s;
            *c += (*s - (t - bb)) + (v - bb);
            *s = t;
        }
    }

    /// Sum `i` takes the product `lhs[i] y` (`-lhs[i] y` with `negate`) and, separately,
    /// its exact rounding error: by one FMA with `FMA`, else by Dekker's splitting (`y`'s
    /// halves formed once).
    #[inline(always)]
    fn add_prod<const FMA: bool>(&mut self, lhs: &[f64], y: f64, negate: bool) {
        const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
        let cy = SPLIT * y;
        let yh = cy - (cy - y);
        let yl = y - yh;
        let len = lhs.len();
        for ((s, c), &a) in self.s[..len].iter_mut().zip(&mut self.c[..len]).zip(lhs) {
            let a = if negate { -a } else { a };
            let p = a * y;
            let e = if FMA {
                a.mul_add(y, -p)
            } else {
                let ca = SPLIT * a;
                let ah = ca - (ca - a);
                let al = a - ah;
                ((ah * yh - p) + ah * yl + al * yh) + al * yl
            };
            let t = *s + p;
            let bb = t - *s;
            *c += (*s - (t - bb)) + (p - bb);
            *s = t;
            *c += e;
        }
    }

    /// The first `hi.len()` sums as unevaluated pairs `hi + lo`.
    #[inline(always)]
    fn split_into(&self, hi: &mut [f64], lo: &mut [f64]) {
        let len = hi.len();
        for (((h, l), &s), &c) in hi
            .iter_mut()
            .zip(lo.iter_mut())
            .zip(&self.s[..len])
            .zip(&self.c[..len])
        {
            *h = s + c;
            *l = c - (*h - s);
        }
    }
}

/// The buffers of [`compensated_residual`], kept in [`Work`] so that the Newton steps of
/// a refinement do not allocate them again: the transposes of A, B and K, the sums of a
/// column, and the double-double products as `(hi, lo)` pairs.
#[derive(Default)]
struct DotScratch {
    at: Vec<f64>,
    bt: Vec<f64>,
    kt: Vec<f64>,
    acc: DotColumn,
    xa: (Vec<f64>, Vec<f64>),
    xb: (Vec<f64>, Vec<f64>),
    t: (Vec<f64>, Vec<f64>),
    w: (Vec<f64>, Vec<f64>),
    wk: (Vec<f64>, Vec<f64>),
}

/// A `(hi, lo)` pair of [`DotScratch`] sized to `len` (zeros).
fn fit_pair(pair: &mut (Vec<f64>, Vec<f64>), len: usize) {
    zero_fill(&mut pair.0, len);
    zero_fill(&mut pair.1, len);
}

/// The double-double product `lhs * rhs` (`lhs` column-major `rows x inner`, `rhs`
/// `inner x cols`, each entry one compensated sum over `l` in increasing order), into
/// `hi`, `lo`.
#[inline(always)]
fn dd_product<const FMA: bool>(
    acc: &mut DotColumn,
    lhs: &[f64],
    rhs: &[f64],
    (rows, inner, cols): (usize, usize, usize),
    hi: &mut [f64],
    lo: &mut [f64],
) {
    for j in 0..cols {
        acc.reset(rows);
        for l in 0..inner {
            acc.add_prod::<FMA>(&lhs[l * rows..][..rows], rhs[l + j * inner], false);
        }
        acc.split_into(&mut hi[j * rows..][..rows], &mut lo[j * rows..][..rows]);
    }
}

/// The double-double product `lhs * (rhs_hi + rhs_lo)` of [`dd_product`], both parts of
/// each `rhs` entry taken exactly (`hi` first), plus the `rows x cols` matrices of `add`:
/// `add.0` summed before the products, `add.1` after them.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn dd_product2<const FMA: bool>(
    acc: &mut DotColumn,
    lhs: &[f64],
    (rhs_hi, rhs_lo): (&[f64], &[f64]),
    add: (Option<&[f64]>, Option<&[f64]>),
    (rows, inner, cols): (usize, usize, usize),
    hi: &mut [f64],
    lo: &mut [f64],
) {
    for j in 0..cols {
        acc.reset(rows);
        if let Some(first) = add.0 {
            acc.add(&first[j * rows..][..rows], false);
        }
        for l in 0..inner {
            let col = &lhs[l * rows..][..rows];
            acc.add_prod::<FMA>(col, rhs_hi[l + j * inner], false);
            acc.add_prod::<FMA>(col, rhs_lo[l + j * inner], false);
        }
        if let Some(last) = add.1 {
            acc.add(&last[j * rows..][..rows], false);
        }
        acc.split_into(&mut hi[j * rows..][..rows], &mut lo[j * rows..][..rows]);
    }
}

/// [`compensated_residual`]'s arithmetic, the product errors by FMA with `FMA`.
#[inline(always)]
fn compensated_residual_in<const FMA: bool>(
    out: &mut [f64],
    p: &Problem,
    x: &[f64],
    k: &[f64],
    scratch: &mut DotScratch,
) {
    let (n, m) = (p.n, p.m);
    let a = &p.a;
    let DotScratch {
        at,
        bt,
        kt,
        acc,
        xa,
        xb,
        t,
        w,
        wk,
    } = scratch;
    // Rows of A and B, and K' (n x m), as columns.
    transpose_into(at, a, n, n);
    transpose_into(bt, &p.b, n, m);
    transpose_into(kt, k, m, n);
    fit_pair(xa, n * n);
    let (xa_h, xa_l) = (&mut xa.0, &mut xa.1);
    dd_product::<FMA>(acc, x, a, (n, n, n), xa_h, xa_l);
    fit_pair(xb, n * m);
    dd_product::<FMA>(acc, x, &p.b, (n, n, m), &mut xb.0, &mut xb.1);
    // T = A' X B + S (n x m), W = R + B' X B (m x m), W K (m x n).
    fit_pair(t, n * m);
    let (t_h, t_l) = (&mut t.0, &mut t.1);
    let rhs = (xb.0.as_slice(), xb.1.as_slice());
    let add_s = (None, p.s.as_deref());
    dd_product2::<FMA>(acc, at, rhs, add_s, (n, n, m), t_h, t_l);
    fit_pair(w, m * m);
    let (w_h, w_l) = (&mut w.0, &mut w.1);
    let add_r = (Some(p.r.as_slice()), None);
    dd_product2::<FMA>(acc, bt, rhs, add_r, (m, n, m), w_h, w_l);
    fit_pair(wk, m * n);
    let (wk_h, wk_l) = (&mut wk.0, &mut wk.1);
    for j in 0..n {
        acc.reset(m);
        for q in 0..m {
            let y = k[q + j * m];
            acc.add_prod::<FMA>(&w_h[q * m..][..m], y, false);
            acc.add_prod::<FMA>(&w_l[q * m..][..m], y, false);
        }
        acc.split_into(&mut wk_h[j * m..][..m], &mut wk_l[j * m..][..m]);
    }
    for j in 0..n {
        acc.reset(n);
        acc.add(&p.q[j * n..][..n], false);
        acc.add(&x[j * n..][..n], true);
        for l in 0..n {
            let col = &at[l * n..][..n];
            acc.add_prod::<FMA>(col, xa_h[l + j * n], false);
            acc.add_prod::<FMA>(col, xa_l[l + j * n], false);
        }
        for q in 0..m {
            let y = k[q + j * m];
            acc.add_prod::<FMA>(&t_h[q * n..][..n], y, true);
            acc.add_prod::<FMA>(&t_l[q * n..][..n], y, true);
            let kq = &kt[q * n..][..n];
            acc.add_prod::<FMA>(kq, t_h[j + q * n], true);
            acc.add_prod::<FMA>(kq, t_l[j + q * n], true);
            acc.add_prod::<FMA>(kq, wk_h[q + j * m], false);
            acc.add_prod::<FMA>(kq, wk_l[q + j * m], false);
        }
        for (o, (&s, &c)) in out[j * n..][..n].iter_mut().zip(acc.s.iter().zip(&acc.c)) {
            *o = s + c;
        }
    }
}

#[cfg(test)]
/// [`compensated_residual`] entry by entry, as it was written first: the reference its
/// column-wise form must reproduce bit for bit (tests).
///
/// The residual at `x` in the form that is stationary in the gain,
/// $Q + A^T X A - X - T K - K^T T^T + K^T (R + B^T X B) K$ with $T = A^T X B + S$, which
/// equals $\mathcal{R}(X)$ plus $(K - K_*)^T (R + B^T X B)(K - K_*)$: the rounding error of
/// the computed gain enters only squared. Each entry is accurate to about $\varepsilon^2$ of
/// the terms, then rounded.
fn compensated_residual_reference(out: &mut [f64], p: &Problem, x: &[f64], k: &[f64]) {
    let (n, m) = (p.n, p.m);
    let (a, b) = (&p.a, &p.b);
    // Double-double products, column-major: dd(rows, cols, f(i, j, acc)).
    let dd = |rows: usize, cols: usize, f: &dyn Fn(usize, usize, &mut Dot2)| {
        let mut v = vec![(0.0, 0.0); rows * cols];
        for j in 0..cols {
            for i in 0..rows {
                let mut d = Dot2::default();
                f(i, j, &mut d);
                v[i + j * rows] = d.split();
            }
        }
        v
    };
    let xa = dd(n, n, &|i, j, d| {
        for l in 0..n {
            d.add_prod(x[i + l * n], a[l + j * n]);
        }
    });
    let xb = dd(n, m, &|i, j, d| {
        for l in 0..n {
            d.add_prod(x[i + l * n], b[l + j * n]);
        }
    });
    // T = A' X B + S (n x m), W = R + B' X B (m x m).
    let t = dd(n, m, &|i, j, d| {
        for l in 0..n {
            let (h, lo) = xb[l + j * n];
            d.add_prod(a[l + i * n], h);
            d.add_prod(a[l + i * n], lo);
        }
        if let Some(s) = &p.s {
            d.add(s[i + j * n]);
        }
    });
    let w = dd(m, m, &|i, j, d| {
        d.add(p.r[i + j * m]);
        for l in 0..n {
            let (h, lo) = xb[l + j * n];
            d.add_prod(b[l + i * n], h);
            d.add_prod(b[l + i * n], lo);
        }
    });
    // W K (m x n).
    let wk = dd(m, n, &|i, j, d| {
        for q in 0..m {
            let (h, lo) = w[i + q * m];
            d.add_prod(h, k[q + j * m]);
            d.add_prod(lo, k[q + j * m]);
        }
    });
    for j in 0..n {
        for i in 0..n {
            let mut d = Dot2::default();
            d.add(p.q[i + j * n]);
            d.add(-x[i + j * n]);
            for l in 0..n {
                let (h, lo) = xa[l + j * n];
                d.add_prod(a[l + i * n], h);
                d.add_prod(a[l + i * n], lo);
            }
            for q in 0..m {
                let (th, tl) = t[i + q * n];
                d.add_prod(-th, k[q + j * m]);
                d.add_prod(-tl, k[q + j * m]);
                let (sh, sl) = t[j + q * n];
                d.add_prod(-k[q + i * m], sh);
                d.add_prod(-k[q + i * m], sl);
                let (wh, wl) = wk[q + j * m];
                d.add_prod(k[q + i * m], wh);
                d.add_prod(k[q + i * m], wl);
            }
            out[i + j * n] = d.s + d.c;
        }
    }
}

/// Closed-loop matrix `a - b k` into `out`.
fn closed_loop(out: &mut [f64], p: &Problem, k: &[f64]) {
    out.copy_from_slice(&p.a);
    dense::gemm(out, true, -1.0, &p.b, Op::N, k, Op::N, p.n, p.n, p.m);
}

/// Refines and verifies the doubling result (in `w.x`), and writes it into `out`, whose
/// matrices and eigenvalue vector are reused when their shapes fit. On error, `out`'s
/// eigenvalue vector may have been overwritten.
fn finish(
    p: &Problem,
    t: &Transformed,
    d: Doubled,
    params: &DareParams,
    w: &mut Work,
    out: &mut DareSolution,
) -> Result<(), LinalgError> {
    let n = p.n;
    let compensated = n <= params.compensated_up_to || d.compensated;
    let mut x = std::mem::take(&mut w.x);
    let mut candidate = std::mem::take(&mut w.candidate);
    let refined = refine(p, &mut x, &mut candidate, params, w, compensated, d.damped);
    // Back into the storage: `w.x` is now the accepted iterate (the refinement swaps the
    // two when it accepts a step).
    (w.x, w.candidate) = (x, candidate);
    let (residual, refinement_steps, smith_steps, residual_evaluations) = match refined {
        // With R positive definite and Q_hat semidefinite a stabilizing X is semidefinite,
        // so R + B'XB is positive definite there: an indefinite one at the doubling's X
        // is the solver's failure. (`diagnose` is not asked: its PBH tolerance calls a
        // mode reached through an input 1e8 times weaker than another unreachable, which
        // on a sweep of such problems that SciPy solves would have been a false claim.)
        Err(LinalgError::NotPositiveDefinite {
            name: "r + b'xb", ..
        }) if semidefinite_cost(p, t) => {
            return Err(LinalgError::NoConvergence {
                method: "dare (structure-preserving doubling: r + b'xb indefinite at its x)",
                iterations: d.iterations,
                residual: f64::NAN,
            });
        }
        other => other?,
    };
    let mut eigs = std::mem::take(&mut out.closed_loop_eigenvalues);
    eigs.clear();
    eigs.reserve(n);
    closed_loop(&mut w.ac, p, &w.k);
    let verified = eig::eigenvalues_in_place(&mut eigs, &w.ac, n, &mut w.eig_work);
    let outcome = verified.and_then(|()| {
        let limit = 1.0 - params.stability_margin;
        let radius = eigs.first().map_or(0.0, |e| e.norm());
        let no_convergence = LinalgError::NoConvergence {
            method: "dare (structure-preserving doubling)",
            iterations: d.iterations,
            residual,
        };
        let converged = residual <= params.residual_tolerance;
        // The fallback's candidate must be stable beyond the rounding of forming A - BK:
        // on data that badly scaled (a = 1e20, b = q = r = 1) a wrong X can have both a
        // rounding-level residual and a computed closed loop inside the circle.
        if d.schur && !(radius + closed_loop_resolution(p, &w.k) < limit) {
            return Err(LinalgError::NoConvergence {
                method: "dare (generalized schur: closed loop within rounding of the unit circle)",
                iterations: 0,
                residual,
            });
        }
        if !(radius < limit) {
            // A doubling cut short by `max_iterations` that left the residual above the
            // tolerance says nothing about the problem: its unstable closed loop is that
            // of an unfinished iterate, which `diagnose` could misread (a weakly observed
            // mode, for one, looks unobserved to its tolerance).
            if d.exhausted && !converged {
                return Err(no_convergence);
            }
            return Err(match diagnose(p, t, eigs[0]) {
                // No mode to blame, and the iterate overflowed: the solver failed (the
                // solution itself may be beyond f64, as for a = 1e200, b = q = r = 1).
                LinalgError::NoStabilizingSolution {
                    reason: Obstruction::ClosedLoop,
                    ..
                } if !residual.is_finite() => no_convergence,
                // No mode to blame, the cost semidefinite: a stabilizing solution exists
                // (to the PBH tests' tolerance), and a closed loop well outside the unit
                // circle is a failure of the solver (rounding in the doubling, e.g. a
                // G H that cancels from far larger entries), not at the edge of
                // stabilizability.
                LinalgError::NoStabilizingSolution {
                    eigenvalue,
                    reason: Obstruction::ClosedLoop,
                } if eigenvalue.norm() > 1.0 + 1e-6
                    && eigenvalue.norm() > closed_loop_resolution(p, &w.k)
                    && semidefinite_cost(p, t) =>
                {
                    LinalgError::NoConvergence {
                        method: "dare (structure-preserving doubling: its x does not stabilize)",
                        iterations: d.iterations,
                        residual,
                    }
                }
                LinalgError::NoStabilizingSolution {
                    eigenvalue,
                    reason: Obstruction::ClosedLoop,
                } if eigenvalue.norm() <= closed_loop_resolution(p, &w.k) => {
                    LinalgError::NoStabilizingSolution {
                        eigenvalue,
                        reason: Obstruction::Rounding,
                    }
                }
                blamed => blamed,
            });
        }
        if !converged {
            return Err(no_convergence);
        }
        Ok(())
    });
    out.closed_loop_eigenvalues = eigs;
    outcome?;
    let method = match (d.schur, refinement_steps > 0) {
        (false, false) => DareMethod::Doubling,
        (false, true) => DareMethod::DoublingWithNewtonRefinement,
        (true, false) => DareMethod::GeneralizedSchur,
        (true, true) => DareMethod::GeneralizedSchurWithNewtonRefinement,
    };
    copy_to_mat(&mut out.x, &w.x, n, n);
    copy_to_mat(&mut out.k, &w.k, p.m, n);
    out.residual = residual;
    out.info = DareInfo {
        method,
        iterations: d.iterations,
        low_rank_steps: d.low_rank_steps,
        refinement_steps,
        smith_steps,
        residual_evaluations,
        scaling: d.scaling,
    };
    Ok(())
}

/// Whether the data make every stabilizing solution positive semidefinite, with
/// $R + B^T X B$ positive definite: $R$ positive definite and
/// $\hat Q = Q - S R^{-1} S^T$ positive semidefinite ($Q$ itself without $S$; with $S$,
/// the transformed one when no shift altered it).
fn semidefinite_cost(p: &Problem, t: &Transformed) -> bool {
    let (n, m) = (p.n, p.m);
    let psd = |v: &[f64]| crate::is_positive_semidefinite(MatRef::from_column_major_slice(v, n, n));
    crate::is_positive_definite(MatRef::from_column_major_slice(&p.r, m, m))
        && match &p.s {
            None => psd(&p.q),
            Some(_) => t.shift == 0.0 && psd(&t.q),
        }
}

/// How far rounding can move the eigenvalues of the closed loop $A - BK$ formed in
/// floating point from those of the exact one (normal case): the rounding of forming it,
/// $(m + 1)\,\varepsilon\,(|A| + |B||K|)$, and that of the gain itself,
/// $\varepsilon \|B\| \|K\|$, in Frobenius norms.
fn closed_loop_resolution(p: &Problem, k: &[f64]) -> f64 {
    (p.m + 2) as f64
        * f64::EPSILON
        * (dense::norm_fro(&p.a) + dense::norm_fro(&p.b) * dense::norm_fro(k))
}

/// `dst` holds the `rows x cols` column-major `src`, its storage reused when it has that
/// shape.
fn copy_to_mat(dst: &mut Mat<f64>, src: &[f64], rows: usize, cols: usize) {
    dense::fit_mat(dst, rows, cols);
    for j in 0..cols {
        dst.col_as_slice_mut(j)
            .copy_from_slice(&src[j * rows..(j + 1) * rows]);
    }
}

/// Fractions of a Newton correction tried in turn by a damped refinement, the full step
/// first (an exact `1.0 * d`, so the undamped steps keep their bits).
const DAMPING: [f64; 3] = [1.0, 0.5, 0.25];

/// The residual at the doubling's `x` and the Newton-Hewer refinement of `x` (with
/// `candidate` as the trial iterate): the residual reached, and the refinement steps,
/// Smith steps and residual evaluations taken. Leaves the gain of the returned `x` in
/// `w.k`.
fn refine(
    p: &Problem,
    x: &mut Vec<f64>,
    candidate: &mut Vec<f64>,
    params: &DareParams,
    w: &mut Work,
    compensated: bool,
    damped: bool,
) -> Result<(f64, usize, usize, usize), LinalgError> {
    let n = p.n;
    let nn = n * n;
    let mut residual = evaluate(p, x, w, compensated)?;
    let mut residual_evaluations = 1;
    let mut smith_steps = 0;
    let mut refinement_steps = 0;
    let refine_above = if compensated {
        params.refine_above
    } else {
        params.refine_uncompensated_above
    };
    if residual > refine_above.max(w.floor) && params.max_refinement_steps > 0 {
        // Newton-Hewer steps in defect-correction form, Delta = Ac' Delta Ac + R(X), each
        // kept only if it lowers the residual. Stability is checked once, at the end: a
        // step from a non-stabilizing X diverges to non-finite values and is rejected.
        let (mut delta, mut best_k, mut best_res) = (
            std::mem::take(&mut w.delta),
            std::mem::take(&mut w.best_k),
            std::mem::take(&mut w.best_res),
        );
        zero_fill(&mut delta, nn);
        zero_fill(candidate, nn);
        refill(&mut best_k, &w.k);
        refill(&mut best_res, &w.res);
        for _ in 0..params.max_refinement_steps {
            closed_loop(&mut w.ac, p, &best_k);
            delta.copy_from_slice(&best_res);
            if compensated {
                // The correction is tiny next to X: six correct digits of it are plenty.
                smith_steps += smith_in_place(&mut delta, &w.ac, Op::T, n, 1e-6, &mut w.smith);
            } else {
                // Only its part above rounding in X matters: stop when the neglected
                // tail is below a tenth of an ulp of X (in norm).
                let abs_tol = f64::EPSILON * dense::norm1(x, n, n);
                smith_steps +=
                    smith_symmetric_in_place(&mut delta, &w.ac, Op::T, n, abs_tol, &mut w.smith);
            }
            // A correction below a quarter ulp of X changes nothing once added.
            if dense::norm1(&delta, n, n) <= 0.25 * f64::EPSILON * dense::norm1(x, n, n) {
                break;
            }
            // The full step; damped, shorter ones while R + B'XB is indefinite at it.
            let mut evaluated = Err(());
            for &f in if damped { &DAMPING[..] } else { &DAMPING[..1] } {
                for (c, (x, d)) in candidate.iter_mut().zip(x.iter().zip(&delta)) {
                    *c = x + f * d;
                }
                dense::symmetrize_in_place(candidate, n);
                residual_evaluations += 1;
                evaluated = evaluate(p, candidate, w, compensated).map_err(drop);
                if evaluated.is_ok() {
                    break;
                }
            }
            let Ok(r_new) = evaluated else {
                break;
            };
            if !(r_new < residual) {
                break;
            }
            std::mem::swap(x, candidate);
            best_k.copy_from_slice(&w.k);
            best_res.copy_from_slice(&w.res);
            residual = r_new;
            refinement_steps += 1;
            if residual <= refine_above.max(w.floor) {
                break;
            }
        }
        // Restore the best state (evaluate may have overwritten w.k with a rejected step).
        w.k.copy_from_slice(&best_k);
        (w.delta, w.best_k, w.best_res) = (delta, best_k, best_res);
    }
    Ok((
        residual,
        refinement_steps,
        smith_steps,
        residual_evaluations,
    ))
}

/// Names the mode that prevents a stabilizing solution.
///
/// A stabilizing solution exists when $(\hat A, B)$ is stabilizable and the symplectic
/// pencil has no eigenvalue on the unit circle; for $\hat Q \succeq 0$ the latter fails
/// exactly when a unit-circle mode of $\hat A$ is unobservable from $\hat Q$. Both are
/// checked by the PBH test (smallest singular value of $[\hat A - \lambda I,\ B]$ and of
/// $[\hat A - \lambda I;\ \hat Q]$).
fn diagnose(p: &Problem, t: &Transformed, closed_loop_top: c64) -> LinalgError {
    let (n, m) = (p.n, p.m);
    // Stabilizability is invariant under the feedback transformations; observability on
    // the unit circle is tested on the S-free pair when no shift was made, else on (A, Q).
    let (ta, tq) = if t.shift == 0.0 {
        (&t.a, &t.q)
    } else {
        (&p.a, &p.q)
    };
    let mut eigs = Vec::new();
    let mut work = eig::EigWork::default();
    if eig::eigenvalues_in_place(&mut eigs, ta, n, &mut work).is_err() {
        eigs.clear();
    }
    // The PBH tests on blocks normalized to unit norm: with one tolerance on the sum of
    // the norms, A's scale swamped B's (a = 1e200, b = 1 was "unreachable").
    let unit = |norm: f64| if norm > 0.0 { 1.0 / norm } else { 1.0 };
    let (sa, sb, sq) = (
        unit(dense::norm_fro(ta)),
        unit(dense::norm_fro(&p.b)),
        unit(dense::norm_fro(tq)),
    );
    let tol = 1e-8;
    // Eigenvalues below the QR's resolution (backward error about eps ||A||) are rounding
    // noise of a smaller, possibly stable, eigenvalue: they blame nothing. (At entries of
    // 1e200, the ten zero eigenvalues of a rank-2 A came out near 1e185.)
    let resolution = 64.0 * n as f64 * f64::EPSILON * dense::norm_fro(ta);
    for &lambda in &eigs {
        let modulus = lambda.norm();
        if modulus < 1.0 - 1e-8 || modulus <= resolution {
            break;
        }
        let ctrb = Mat::<c64>::from_fn(n, n + m, |i, j| {
            if j < n {
                let v = c64::new(ta[i + j * n], 0.0);
                (if i == j { v - lambda } else { v }) * sa
            } else {
                c64::new(p.b[i + (j - n) * n] * sb, 0.0)
            }
        });
        if min_singular_value(ctrb) <= tol {
            return LinalgError::NoStabilizingSolution {
                eigenvalue: lambda,
                reason: Obstruction::Unreachable,
            };
        }
        if (modulus - 1.0).abs() <= 1e-8 {
            let obsv = Mat::<c64>::from_fn(2 * n, n, |i, j| {
                if i < n {
                    let v = c64::new(ta[i + j * n], 0.0);
                    (if i == j { v - lambda } else { v }) * sa
                } else {
                    c64::new(tq[(i - n) + j * n] * sq, 0.0)
                }
            });
            if min_singular_value(obsv) <= tol {
                return LinalgError::NoStabilizingSolution {
                    eigenvalue: lambda,
                    reason: Obstruction::UnobservedOnUnitCircle,
                };
            }
        }
    }
    LinalgError::NoStabilizingSolution {
        eigenvalue: closed_loop_top,
        reason: Obstruction::ClosedLoop,
    }
}

/// The smallest singular value of `a` (infinite when the SVD fails).
fn min_singular_value(a: Mat<c64>) -> f64 {
    crate::seq::singular_values(a.as_ref()).map_or(f64::INFINITY, |s| {
        s.iter().copied().fold(f64::INFINITY, f64::min)
    })
}

/// Estimate of $\|\Omega^{-1}\|_1$, $\Omega(Z) = Z - A_c^T Z A_c$ on $n^2$-vectors, by
/// Hager's method with Higham's refinements (LAPACK `dlacn2`).
fn inverse_stein_norm1(ac: &[f64], n: usize) -> f64 {
    let nn = n * n;
    let mut ws = SmithWork::default();
    let apply = |v: &mut Vec<f64>, op: Op, ws: &mut SmithWork| {
        smith_in_place(v, ac, op, n, f64::EPSILON, ws);
    };
    let norm1 = |v: &[f64]| v.iter().map(|x| x.abs()).sum::<f64>();
    let mut y = vec![1.0 / nn as f64; nn];
    apply(&mut y, Op::T, &mut ws);
    let mut est = norm1(&y);
    let mut x = vec![0.0; nn];
    let mut z = vec![0.0; nn];
    let mut last_j = usize::MAX;
    for iter in 0..5 {
        for i in 0..nn {
            z[i] = if y[i] >= 0.0 { 1.0 } else { -1.0 };
        }
        apply(&mut z, Op::N, &mut ws);
        let (j, zj) = z.iter().enumerate().fold((0, -1.0), |(bj, bv), (i, v)| {
            if v.abs() > bv { (i, v.abs()) } else { (bj, bv) }
        });
        let ztx: f64 = if iter == 0 {
            z.iter().sum::<f64>() / nn as f64
        } else {
            z.iter().zip(&x).map(|(a, b)| a * b).sum()
        };
        if iter > 0 && (zj <= ztx || j == last_j) {
            break;
        }
        last_j = j;
        x.fill(0.0);
        x[j] = 1.0;
        y.copy_from_slice(&x);
        apply(&mut y, Op::T, &mut ws);
        let new = norm1(&y);
        if new <= est {
            break;
        }
        est = new;
    }
    // Higham's alternative vector guards against the estimator's rare failures.
    let denom = if nn > 1 { (nn - 1) as f64 } else { 1.0 };
    for (i, v) in y.iter_mut().enumerate() {
        let s = if i % 2 == 0 { 1.0 } else { -1.0 };
        *v = s * (1.0 + i as f64 / denom);
    }
    apply(&mut y, Op::T, &mut ws);
    let alt = 2.0 * norm1(&y) / (3.0 * nn as f64);
    est.max(alt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    fn solve(
        a: Mat<f64>,
        b: Mat<f64>,
        q: Mat<f64>,
        r: Mat<f64>,
    ) -> Result<DareSolution, LinalgError> {
        dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &DareParams::default(),
        )
    }

    #[test]
    fn next_change_bound_gives_the_bits_of_the_row_by_row_loop() {
        // Reference: the plain row-by-row formula (exact equality), for orders below, at
        // and above the 64-row blocks of the column-wise accumulation.
        let plain = |a: &[f64], n: usize| {
            let mut row_sums = 0.0_f64;
            for i in 0..n {
                let mut s = 0.0;
                for j in 0..n {
                    s += a[i + j * n].abs();
                }
                row_sums = row_sums.max(s);
            }
            let fro = dense::norm_fro_fast(a);
            (n as f64).sqrt() * (fro * fro).min(dense::norm1(a, n, n) * row_sums)
        };
        for n in [1, 3, 8, 63, 64, 65, 130] {
            let a: Vec<f64> = (0..n * n)
                .map(|k| (0.3 + 1.1 * k as f64).sin() * 10f64.powi((k % 5) as i32 - 2))
                .collect();
            assert_eq!(
                next_change_bound(&a, n).to_bits(),
                plain(&a, n).to_bits(),
                "n = {n}"
            );
        }
    }

    #[test]
    fn compensated_residual_by_columns_gives_the_bits_of_the_entry_by_entry_sums() {
        // Orders and input counts around the vector widths, with and without S, entries
        // over 16 orders of magnitude and of both signs (so that sums cancel), on both
        // instruction paths: the dispatched one (FMA where the CPU has it) and the
        // baseline (Dekker's splitting).
        let entry = |k: usize, scale: i32| {
            let t = (0.7 + 1.3 * k as f64).sin();
            t * 10f64.powi(((k * 7) % 17) as i32 - 8 + scale)
        };
        let mut cases = 0;
        // One scratch for every case, grown and shrunk between them, as `Work` keeps it.
        let mut scratch = DotScratch::default();
        for (n, m) in [
            (1, 1),
            (2, 1),
            (3, 2),
            (5, 5),
            (8, 3),
            (9, 4),
            (12, 12),
            (17, 6),
        ] {
            for cross in [false, true] {
                let a = Mat::from_fn(n, n, |i, j| entry(i + 3 * j, 0));
                let b = Mat::from_fn(n, m, |i, j| entry(5 + i * 11 + j, 1));
                let q = Mat::from_fn(n, n, |i, j| entry(i.min(j) * 13 + i.max(j), -1));
                let r = Mat::from_fn(
                    m,
                    m,
                    |i, j| {
                        if i == j { 1.0 + entry(i, 0).abs() } else { 0.0 }
                    },
                );
                let s = cross.then(|| Mat::from_fn(n, m, |i, j| 1e-3 * entry(2 * i + 7 * j, 0)));
                let p = Problem::new(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    s.as_ref().map(Mat::as_ref),
                )
                .unwrap();
                let x: Vec<f64> = (0..n * n)
                    .map(|e| entry((e % n).min(e / n) * 17 + (e % n).max(e / n), 2))
                    .collect();
                let k: Vec<f64> = (0..m * n).map(|e| entry(3 * e + 1, -2)).collect();
                // And at the solution of a stable problem, where the residual cancels to
                // rounding and its value rests on the sums' low parts.
                let stable = Mat::from_fn(n, n, |i, j| (0.3 + (i + 3 * j) as f64).sin() / n as f64);
                let bs = Mat::from_fn(n, m, |i, j| (1.1 + (2 * i + 5 * j) as f64).cos());
                let (qs, rs) = (Mat::<f64>::identity(n, n), Mat::<f64>::identity(m, m));
                let (a2, b2, q2, r2) = (stable.as_ref(), bs.as_ref(), qs.as_ref(), rs.as_ref());
                let sol = dare(a2, b2, q2, r2, None, &DareParams::default()).unwrap();
                let ps = Problem::new(a2, b2, q2, r2, None).unwrap();
                let at_solution = (dense::to_vec(sol.x.as_ref()), dense::to_vec(sol.k.as_ref()));
                for (p, x, k) in [(&p, &x, &k), (&ps, &at_solution.0, &at_solution.1)] {
                    let mut want = vec![0.0; n * n];
                    compensated_residual_reference(&mut want, p, x, k);
                    let mut got = vec![0.0; n * n];
                    compensated_residual(&mut got, p, x, k, &mut scratch);
                    let mut baseline = vec![0.0; n * n];
                    compensated_residual_in::<false>(&mut baseline, p, x, k, &mut scratch);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&got), bits(&want), "n {n}, m {m}, cross {cross}");
                    assert_eq!(bits(&baseline), bits(&want), "n {n}, m {m}, cross {cross}");
                    assert!(want.iter().all(|v| v.is_finite()));
                    cases += 1;
                }
            }
        }
        assert_eq!(cases, 32);
    }

    /// Above order 160 the eigenvalues come from faer, whose solver failed an internal
    /// assertion on entries near 1e307: the spectral radius, the Stein solver and the DARE
    /// panicked. Scaled into range first (`eig::range_exponent`), they answer.
    #[test]
    fn entries_near_f64_max_above_order_160_are_answered() {
        let n = 161;
        let a = Mat::from_fn(n, n, |i, j| 1e308 * ((7 * i + 3 * j) as f64).sin());
        let b = Mat::from_fn(n, 2, |i, j| ((i + 5 * j) as f64).cos());
        let (q, r) = (Mat::<f64>::identity(n, n), Mat::<f64>::identity(2, 2));
        let rho = crate::spectral_radius(a.as_ref()).unwrap();
        assert!(rho > 1e307 && rho.is_finite(), "{rho:e}");
        assert!(matches!(
            crate::stein(a.as_ref(), q.as_ref()),
            Err(LinalgError::NotStable { name: "a", .. })
        ));
        // Its solution is beyond f64 (see the test below).
        let p = DareParams::default();
        let e = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &p);
        assert!(
            matches!(e, Err(LinalgError::NoConvergence { residual, .. }) if !residual.is_finite()),
            "{e:?}"
        );
    }

    #[test]
    fn scalar_closed_form() {
        // x = a^2 x - a^2 b^2 x^2 / (r + b^2 x) + q  <=>  b^2 x^2 + (r - a^2 r - q b^2) x - q r = 0.
        for &(a, b, q, r) in &[
            (2.0, 1.0, 1.0, 1.0),
            (0.5, 2.0, 3.0, 0.1),
            (-1.5, 0.3, 1e-4, 1e4),
            (0.0, 1.0, 1.0, 1.0),
        ] {
            let s = solve(mat![[a]], mat![[b]], mat![[q]], mat![[r]]).unwrap();
            let (qa, qb, qc) = (b * b, r - a * a * r - q * b * b, -q * r);
            let root = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
            let want = if qb > 0.0 {
                2.0 * qc / (-qb - (qb * qb - 4.0 * qa * qc).sqrt())
            } else {
                root
            };
            assert!(
                (s.x[(0, 0)] - want).abs() <= 1e-14 * want.abs(),
                "a={a}: {} vs {want}",
                s.x[(0, 0)]
            );
        }
    }

    #[test]
    fn cross_term_matches_transformed_problem() {
        // With S, the solution equals that of (A - B R^-1 S', Q - S R^-1 S') without S.
        let a = mat![[0.9, 0.3], [-0.2, 1.1]];
        let b = mat![[0.0], [1.0]];
        let q = mat![[2.0, 0.1], [0.1, 1.0]];
        let r = mat![[0.5]];
        let s = mat![[0.2], [0.1]];
        let with = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            Some(s.as_ref()),
            &DareParams::default(),
        )
        .unwrap();
        let at = &a - &b * (s.transpose() * 2.0);
        let qt = &q - &s * (s.transpose() * 2.0);
        let without = solve(at, b.clone(), qt, r.clone()).unwrap();
        for i in 0..2 {
            for j in 0..2 {
                assert!((with.x[(i, j)] - without.x[(i, j)]).abs() < 1e-13 * with.x.norm_max());
            }
        }
        assert!(with.residual < 1e-14);
    }

    #[test]
    fn unobserved_marginal_mode_has_no_stabilizing_solution() {
        // SciPy returns an X here whose closed loop keeps the eigenvalue 1.
        let e = solve(
            mat![[1.0, 0.0], [0.0, 0.5]],
            mat![[1.0], [1.0]],
            mat![[0.0, 0.0], [0.0, 1.0]],
            mat![[1.0]],
        );
        match e {
            Err(ref err @ LinalgError::NoStabilizingSolution { eigenvalue, reason }) => {
                assert!((eigenvalue.re - 1.0).abs() < 1e-12 && eigenvalue.im == 0.0);
                assert_eq!(reason, Obstruction::UnobservedOnUnitCircle);
                let msg = err.to_string();
                assert!(msg.starts_with("no stabilizing solution: the mode at eigenvalue 1"));
                assert!(
                    msg.ends_with("lies on the unit circle and is not seen by the cost q"),
                    "{msg}"
                );
            }
            other => panic!("expected NoStabilizingSolution, got {other:?}"),
        }
    }

    #[test]
    fn unreachable_unstable_mode_is_named() {
        let e = solve(
            mat![[1.2, 0.0], [0.0, 0.5]],
            mat![[0.0], [1.0]],
            Mat::identity(2, 2),
            mat![[1.0]],
        );
        match e {
            Err(ref err @ LinalgError::NoStabilizingSolution { eigenvalue, reason }) => {
                assert!((eigenvalue.re - 1.2).abs() < 1e-12);
                assert_eq!(reason, Obstruction::Unreachable);
                let msg = err.to_string();
                assert!(
                    msg.ends_with("is not reachable through b: (a, b) is not stabilizable"),
                    "{msg}"
                );
            }
            other => panic!("expected NoStabilizingSolution, got {other:?}"),
        }
    }

    /// A wide stability margin that the stable closed loop does not meet: no mode of `a`
    /// is to blame, so the obstruction is the computed closed loop, whose eigenvalue the
    /// error names; on the fixed-size path and on the general one (`compensated_up_to =
    /// 0` sends order 1 there).
    #[test]
    fn closed_loop_obstruction_names_the_closed_loop_eigenvalue() {
        // a = 0.9, b = 1, q = 1e-6, r = 1: x^2 + (r (1 - a^2) - q) x - q r = 0, and the
        // closed loop a r / (r + x) is just below 0.9.
        let (a, q, r) = (0.9_f64, 1e-6_f64, 1.0_f64);
        let lin = r * (1.0 - a * a) - q;
        let x = 2.0 * q * r / (lin + (lin * lin + 4.0 * q * r).sqrt());
        let closed = a * r / (r + x);
        let run = |stability_margin, compensated_up_to| {
            let params = DareParams {
                stability_margin,
                compensated_up_to,
                ..DareParams::default()
            };
            let (a, b, q, r) = (mat![[a]], mat![[1.0]], mat![[q]], mat![[r]]);
            dare(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &params,
            )
        };
        for compensated_up_to in [8, 0] {
            match run(0.5, compensated_up_to) {
                Err(ref err @ LinalgError::NoStabilizingSolution { eigenvalue, reason }) => {
                    assert_eq!(reason, Obstruction::ClosedLoop);
                    assert!((eigenvalue.re - closed).abs() < 1e-14, "{eigenvalue}");
                    assert_eq!(eigenvalue.im, 0.0);
                    let msg = err.to_string();
                    assert!(msg.contains("eigenvalue 0.89999"), "{msg}");
                    assert!(
                        msg.ends_with("at modulus 1 - stability_margin or above"),
                        "{msg}"
                    );
                }
                other => panic!("expected NoStabilizingSolution, got {other:?}"),
            }
            // The default margin accepts the same closed loop.
            let sol = run(DareParams::default().stability_margin, compensated_up_to).unwrap();
            assert!((sol.closed_loop_eigenvalues[0].re - closed).abs() < 1e-14);
        }
    }

    /// Parameters out of range are refused, naming the field, by `dare` and `dare_into`
    /// alike, before any matrix is looked at (here `a` is not even square); the ends of
    /// the ranges are accepted.
    #[test]
    fn parameters_out_of_range_are_refused() {
        let base = DareParams::default();
        let bad = [
            (
                DareParams {
                    stability_margin: -0.1,
                    ..base.clone()
                },
                "params.stability_margin: -0.1 is not in [0, 1)",
            ),
            (
                DareParams {
                    stability_margin: 1.0,
                    ..base.clone()
                },
                "params.stability_margin: 1 is not in [0, 1)",
            ),
            (
                DareParams {
                    stability_margin: f64::NAN,
                    ..base.clone()
                },
                "params.stability_margin: NaN is not in [0, 1)",
            ),
            (
                DareParams {
                    residual_tolerance: -1e-9,
                    ..base.clone()
                },
                "params.residual_tolerance: -0.000000001 is not a finite number >= 0",
            ),
            (
                DareParams {
                    residual_tolerance: f64::INFINITY,
                    ..base.clone()
                },
                "params.residual_tolerance: inf is not a finite number >= 0",
            ),
            (
                DareParams {
                    refine_above: f64::NAN,
                    ..base.clone()
                },
                "params.refine_above: NaN is not a number",
            ),
            (
                DareParams {
                    refine_uncompensated_above: f64::NAN,
                    ..base.clone()
                },
                "params.refine_uncompensated_above: NaN is not a number",
            ),
        ];
        let (a, b, q, r) = (mat![[1.0, 2.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
        let mut out = solve(mat![[0.5]], mat![[1.0]], mat![[1.0]], mat![[1.0]]).unwrap();
        for (params, msg) in &bad {
            let e = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, params);
            let e = e.unwrap_err();
            assert!(matches!(e, LinalgError::InvalidParameter { .. }), "{e:?}");
            assert_eq!(e.to_string(), *msg);
            let e_into = dare_into(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                params,
                &mut out,
            );
            // Compared as messages: a NaN value is not equal to itself.
            assert_eq!(e_into.unwrap_err().to_string(), *msg);
        }
        for params in [
            DareParams {
                stability_margin: 0.0,
                residual_tolerance: 0.0,
                ..base.clone()
            },
            DareParams {
                stability_margin: 0.999,
                refine_above: f64::INFINITY,
                refine_uncompensated_above: -1.0,
                ..base
            },
        ] {
            assert_eq!(params.check(), Ok(()));
        }
    }

    #[test]
    fn indefinite_cost_makes_r_plus_bxb_indefinite() {
        // a = 0.5, b = 1, q = -10, r = 1: both roots of x^2 + 10.75 x + 10 = 0 give 1 + x < 0.
        // The stabilizing root is x = (-10.75 - sqrt(75.5625)) / 2 = -9.7213 (closed loop
        // 0.5 / (1 + x) = -0.057), where r + b'xb = -8.7213: the gain is no minimizer.
        let e = solve(mat![[0.5]], mat![[1.0]], mat![[-10.0]], mat![[1.0]]);
        assert!(
            matches!(
                e,
                Err(LinalgError::NotPositiveDefinite {
                    name: "r + b'xb",
                    pivot: 0,
                    value,
                }) if (value + 8.7213).abs() < 1e-4
            ),
            "{e:?}"
        );
    }

    /// The Newton refinement stops at the rounding floor of its compensated residual
    /// (`compensated_floor`). Where A'XA dwarfs X (a diagonal A of entries near a, B = Q =
    /// R = I: x_i = (a_i^2 + sqrt(a_i^4 + 4)) / 2, about a_i^2), that floor is far above
    /// X's own rounding, and the steps taken from noise moved the doubling's accurate X:
    /// at a = 1e10 by 7.5e-12 (order 4), at 1e13 by 7.4e-7 (scalar), at 1e15 by 9.9e-3
    /// (scalar and order 4). Both paths, and the general one with the compensated
    /// residual at order 12, must now be within 2 ulps of the closed form.
    #[test]
    fn refinement_does_not_move_x_by_the_noise_of_its_residual() {
        let closed_form = |a: f64| {
            let c = a * a;
            (c + (c * c + 4.0).sqrt()) / 2.0
        };
        let params = DareParams {
            compensated_up_to: 12,
            ..DareParams::default()
        };
        for n in [1, 4, 12] {
            for general in [false, true] {
                if n > crate::small::MAX_ORDER && !general {
                    continue;
                }
                for e in [8, 10, 12, 13, 14, 15] {
                    let scale = 10f64.powi(e);
                    let a = Mat::from_fn(n, n, |i, j| {
                        if i == j {
                            scale * (1.0 + i as f64 / 10.0)
                        } else {
                            0.0
                        }
                    });
                    let id = Mat::<f64>::identity(n, n);
                    crate::small::dare::tests::GENERAL_ONLY.with(|g| g.set(general));
                    let sol = dare(
                        a.as_ref(),
                        id.as_ref(),
                        id.as_ref(),
                        id.as_ref(),
                        None,
                        &params,
                    );
                    crate::small::dare::tests::GENERAL_ONLY.with(|g| g.set(false));
                    let sol = sol.unwrap_or_else(|e| panic!("n {n}, a 1e{e}: {e}"));
                    for i in 0..n {
                        for j in 0..n {
                            let want = if i == j { closed_form(a[(i, i)]) } else { 0.0 };
                            let err = (sol.x[(i, j)] - want).abs();
                            assert!(
                                err <= 2.0 * f64::EPSILON * closed_form(a[(i, i)]),
                                "n {n}, general {general}, a 1e{e}, x[{i},{j}] = {:e}, want {want:e}",
                                sol.x[(i, j)]
                            );
                        }
                    }
                }
            }
        }
    }

    /// A closed loop whose computed eigenvalue is rounding noise of forming A - BK is
    /// `Rounding`, not a mode stuck in the closed loop. Scalar a = 1e20, b = q = r = 1:
    /// x = 1e40, the exact closed loop a / (1 + x) = 1e-20, but a - bk has the rounding of
    /// a (an ulp of 1e20 is 16384); it was `ClosedLoop` at eigenvalue 16384, which read
    /// as if no stabilizing solution existed. The same for a diagonal order-12 A of
    /// entries from 1e16 up (the general path). At a = 1e15 the rounding of a - bk (0.125)
    /// is below 1, and the solve succeeds.
    #[test]
    fn a_closed_loop_lost_in_rounding_is_reported_as_such() {
        let p = DareParams::default();
        let diag = |n: usize, scale: f64| {
            Mat::from_fn(n, n, |i, j| {
                if i == j {
                    scale * (1.0 + i as f64 / 10.0)
                } else {
                    0.0
                }
            })
        };
        for (n, scale) in [(1, 1e20), (1, 1e24), (12, 1e16), (12, 1e20)] {
            let (a, id) = (diag(n, scale), Mat::<f64>::identity(n, n));
            let e = dare(a.as_ref(), id.as_ref(), id.as_ref(), id.as_ref(), None, &p);
            match e {
                Err(ref err @ LinalgError::NoStabilizingSolution { eigenvalue, reason }) => {
                    assert_eq!(reason, Obstruction::Rounding, "n {n}, a {scale:e}: {err}");
                    // Below the resolution (m + 2) eps (||A|| + ||B|| ||K||), K about A.
                    let fro = a.norm_l2();
                    let resolution =
                        (n + 2) as f64 * f64::EPSILON * (fro + (n as f64).sqrt() * fro);
                    assert!(
                        eigenvalue.norm() >= 1.0 && eigenvalue.norm() <= 1.01 * resolution,
                        "{err}"
                    );
                    assert!(err.to_string().contains("too badly scaled"), "{err}");
                }
                other => panic!("n {n}, a {scale:e}: {other:?}"),
            }
        }
        for n in [1, 12] {
            let (a, id) = (diag(n, 1e15), Mat::<f64>::identity(n, n));
            let sol = dare(a.as_ref(), id.as_ref(), id.as_ref(), id.as_ref(), None, &p).unwrap();
            assert!(sol.closed_loop_eigenvalues[0].norm() < 1.0);
        }
    }

    type Modes = [f64; 2];

    /// Two decoupled scalar problems (a_i, b_i, q_i, r_i) mixed by the reflection
    /// U = [c s; s -c]: A = U diag(a) U', B = U diag(b), Q = U diag(q) U' (symmetrized),
    /// R = diag(r), and the closed-form solution X = U diag(x_i) U', x_i the stabilizing
    /// root of b^2 x^2 + (r (1 - a^2) - q b^2) x - q r = 0.
    fn mixed_modes(c: f64, s: f64, a: Modes, b: Modes, q: Modes, r: Modes) -> [Mat<f64>; 5] {
        let root = |a: f64, b: f64, q: f64, r: f64| {
            let lin = r * ((1.0 - a) * (1.0 + a)) - q * b * b;
            let disc = (lin * lin + 4.0 * b * b * q * r).sqrt();
            if lin > 0.0 {
                2.0 * q * r / (lin + disc)
            } else {
                (-lin + disc) / (2.0 * b * b)
            }
        };
        let u = mat![[c, s], [s, -c]];
        let diag = |v: Modes| mat![[v[0], 0.0], [0.0, v[1]]];
        let qm = &u * diag(q) * u.transpose();
        let x = [0, 1].map(|i| root(a[i], b[i], q[i], r[i]));
        [
            &u * diag(a) * u.transpose(),
            &u * diag(b),
            Mat::from_fn(2, 2, |i, j| 0.5 * (qm[(i, j)] + qm[(j, i)])),
            diag(r),
            &u * diag(x) * u.transpose(),
        ]
    }

    /// With Q_hat and G positive semidefinite, every doubling iterate keeps G_k, H_k
    /// semidefinite, so W = I + G_k H_k has its eigenvalues at 1 or above: it is never
    /// singular, however small the LU's pivot ratio. The doubling refused such a W below a
    /// pivot ratio of eps (`Singular`, ratios 3e-17 to 2e-16) on these 2 x 2 problems,
    /// two decoupled modes (a_i, b_i, q_i, r_i) mixed by a reflection U = [c s; s -c]
    /// (A = U diag(a) U', B = U diag(b), Q = U diag(q) U', R = diag(r)), whose G H
    /// cancels from entries near 1e24; SciPy 1.17.1 solves them to 2e-17 to 4e-16
    /// relative. Now only an exactly singular (or overflowed) W stops it, the final
    /// checks judge the result, and the error is at most 2e-16 against the closed form
    /// X = U diag(x_i) U' (from a 900-problem sweep of this family, where 31 refusals
    /// became solutions to 1e-12 and none of the 900 got worse).
    #[test]
    fn an_ill_conditioned_doubling_step_is_taken_not_refused() {
        let cases: [(f64, f64, Modes, Modes, Modes, Modes); 4] = [
            (
                -0.9357206307193575,
                -0.3527419754525509,
                [1.01, 0.5],
                [1.0, 1e-4],
                [1e8, 1e-8],
                [1e-8, 1e-8],
            ),
            (
                -0.0886975402618233,
                0.9960586058819543,
                [-3.0, 0.5],
                [1.0, 1.0],
                [1e-8, 1e8],
                [1e-8, 1e-8],
            ),
            (
                -0.7853681494682117,
                0.6190289733129434,
                [0.99, 0.99],
                [1e4, 1.0],
                [1e8, 1e-8],
                [1e-8, 1e-8],
            ),
            (
                -0.8896326278970641,
                0.4566768960446371,
                [-3.0, 2.0],
                [1e4, 1.0],
                [1e8, 1.0],
                [1e-8, 1e-8],
            ),
        ];
        for (c, s, av, bv, qv, rv) in cases {
            let [a, b, q, r, want] = mixed_modes(c, s, av, bv, qv, rv);
            for general in [false, true] {
                crate::small::dare::tests::GENERAL_ONLY.with(|g| g.set(general));
                let sol = solve(a.clone(), b.clone(), q.clone(), r.clone());
                crate::small::dare::tests::GENERAL_ONLY.with(|g| g.set(false));
                let sol = sol.unwrap_or_else(|e| panic!("a {av:?}, b {bv:?}: {e}"));
                let err = (&sol.x - &want).norm_l2() / want.norm_l2();
                assert!(
                    err <= 2e-16,
                    "a {av:?}, b {bv:?}, general {general}: {err:e}"
                );
            }
        }
    }

    /// Where rounding defeats the doubling on a problem that has a stabilizing solution
    /// (R positive definite, Q semidefinite, every mode reached), the error says that the
    /// solver failed, not that the problem lacks a solution. The same mixed 2 x 2 family
    /// as `an_ill_conditioned_doubling_step_is_taken_not_refused` (every b_i nonzero, so
    /// stabilizable, and every q_i positive); SciPy 1.17.1 solves them to 5e-12, 2e-10,
    /// 5e-16, 3e-16 and 1e-15. They were `Singular` for an I + G H with a zero pivot
    /// (documented as possible only for an indefinite q), `NotPositiveDefinite` for
    /// r + b'xb ("no solution with a minimizing gain") and `NoStabilizingSolution` with a
    /// closed-loop eigenvalue near 1000, -3 and 2; now `NoConvergence` naming the failure
    /// (or, should the solver improve, a solution within 1e-12 of the closed form).
    #[test]
    fn rounding_failures_of_the_doubling_are_not_claims_about_the_problem() {
        let cases: [(f64, f64, Modes, Modes, Modes, &str); 5] = [
            (
                0.5157822256526985,
                0.8567197299588406,
                [1e-8, 1000.0],
                [1e-4, 1e-4],
                [1e8, 1.0],
                "i + g h singular in rounding",
            ),
            (
                -0.7254457522410203,
                -0.6882793477618374,
                [0.99, 0.5],
                [1e4, 1e-4],
                [1e-8, 1e8],
                "r + b'xb indefinite",
            ),
            (
                -0.6189374760177493,
                -0.7854402592054842,
                [1000.0, 2.0],
                [1.0, 1.0],
                [1e8, 1e-8],
                "does not stabilize",
            ),
            (
                -0.2951839070216338,
                -0.9554404539454269,
                [1e-8, -3.0],
                [1e4, 1.0],
                [1e8, 1e-8],
                "does not stabilize",
            ),
            (
                0.5523623015260111,
                -0.8336041553716537,
                [1000.0, 2.0],
                [1.0, 1.0],
                [1e8, 1e-8],
                "does not stabilize",
            ),
        ];
        for (c, s, av, bv, qv, why) in cases {
            let [a, b, q, r, want] = mixed_modes(c, s, av, bv, qv, [1.0, 1.0]);
            match solve(a, b, q, r) {
                Ok(sol) => {
                    let err = (&sol.x - &want).norm_l2() / want.norm_l2();
                    assert!(err <= 1e-12, "a {av:?}: solved, but to {err:e}");
                }
                Err(LinalgError::NoConvergence { method, .. }) => {
                    assert!(method.contains(why), "a {av:?}: {method}");
                }
                Err(other) => panic!("a {av:?}: {other}"),
            }
        }
    }

    /// `dare_condition` never reports a NaN: where the Stein estimate of
    /// $\|\Omega^{-1}\|_1$ overflows (here a closed loop `[[0.5, 1e200], [0, 0.5]]`,
    /// `k = 0`, whose Smith squares pass 1e400) there is no bound, said as sep 0 and an
    /// infinite condition and bound.
    #[test]
    fn an_overflowing_condition_estimate_is_no_bound_not_nan() {
        let a = mat![[0.5, 1e200], [0.0, 0.5]];
        let (b, q, r) = (mat![[1.0], [1.0]], Mat::<f64>::identity(2, 2), mat![[1.0]]);
        let sol = DareSolution {
            x: Mat::identity(2, 2),
            k: Mat::zeros(1, 2),
            ..DareSolution::default()
        };
        let c = dare_condition(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &sol).unwrap();
        assert_eq!(c.sep, 0.0, "{c:?}");
        assert_eq!(c.condition, f64::INFINITY, "{c:?}");
        assert_eq!(c.forward_error_bound, f64::INFINITY, "{c:?}");
    }

    /// Problems the doubling fails on in rounding (three of
    /// `rounding_failures_of_the_doubling_are_not_claims_about_the_problem`: mixed scalar
    /// modes with a closed form), solved by the generalized Schur fallback at least as
    /// accurately as SciPy 1.17.1's `solve_discrete_are`, whose relative Frobenius errors
    /// on them are 4.6e-12, 4.9e-16 and 1.1e-15 (ours 8.7e-17, 1.0e-16, 8.2e-17 when the
    /// fallback was added).
    #[test]
    fn the_generalized_schur_fallback_solves_what_the_doubling_cannot() {
        let scipy = [4.6e-12, 4.9e-16, 1.1e-15];
        let cases: [(f64, f64, Modes, Modes, Modes, Modes); 3] = [
            (
                0.5157822256526985,
                0.8567197299588406,
                [1e-8, 1000.0],
                [1e-4, 1e-4],
                [1e8, 1.0],
                [1.0, 1.0],
            ),
            (
                -0.6189374760177493,
                -0.7854402592054842,
                [1000.0, 2.0],
                [1.0, 1.0],
                [1e8, 1e-8],
                [1.0, 1.0],
            ),
            (
                0.5523623015260111,
                -0.8336041553716537,
                [1000.0, 2.0],
                [1.0, 1.0],
                [1e8, 1e-8],
                [1.0, 1.0],
            ),
        ];
        for ((c, s, av, bv, qv, rv), scipy) in cases.into_iter().zip(scipy) {
            let [a, b, q, r, want] = mixed_modes(c, s, av, bv, qv, rv);
            let sol = solve(a, b, q, r).unwrap_or_else(|e| panic!("a {av:?}: {e}"));
            let err = (&sol.x - &want).norm_l2() / want.norm_l2();
            assert!(err <= scipy, "a {av:?}: {err:e} against SciPy's {scipy:e}");
            assert!(
                matches!(
                    sol.info.method,
                    DareMethod::GeneralizedSchur | DareMethod::GeneralizedSchurWithNewtonRefinement
                ),
                "a {av:?}: {:?}",
                sol.info
            );
            assert_eq!(sol.info.iterations, 0);
        }
    }

    /// `dare_condition` on a closed loop that A - BK loses in rounding: scalar a, b = q =
    /// r = 1, x = (a^2 + sqrt(a^4 + 4)) / 2, closed loop a_c = a / (1 + x) (about 1 / a),
    /// sep = 1 - a_c^2 and the formula's condition
    /// (q + 2 a x a_c + g (x a_c)^2) / (sep x), about 3. From a = 1e8 up, a - b k is 0 or
    /// an ulp of a, and the condition came out 1 / x (1e-26 at a = 1e13). To 1e-9: at
    /// a = 1e2, on the A - BK path, a_c carries 2e-10 of rounding (the condition 1.5e-11).
    #[test]
    fn condition_of_a_closed_loop_lost_in_a_minus_bk() {
        for a in [1e2, 1e8, 1e10, 1e13, 1e15] {
            let (am, one) = (mat![[a]], mat![[1.0]]);
            let sol = solve(am.clone(), one.clone(), one.clone(), one.clone()).unwrap();
            let c = dare_condition(
                am.as_ref(),
                one.as_ref(),
                one.as_ref(),
                one.as_ref(),
                None,
                &sol,
            )
            .unwrap();
            let x = (a * a + (a.powi(4) + 4.0).sqrt()) / 2.0;
            let ac = a / (1.0 + x);
            let sep = 1.0 - ac * ac;
            let want = (1.0 + 2.0 * a * x * ac + (x * ac).powi(2)) / (sep * x);
            assert!(
                (c.condition - want).abs() <= 1e-9 * want,
                "a {a:e}: {} against {want}",
                c.condition
            );
            assert!((c.sep - sep).abs() <= 1e-12, "a {a:e}: sep {}", c.sep);
        }
    }

    /// Data whose solution is beyond f64 (a = 1e200: x near a^2) are a failure of the
    /// solver, not a missing solution. `diagnose` blamed them: its reachability test added
    /// the norms of A and B into one tolerance, so b = 1 could not reach a mode of 1e200
    /// (Unreachable); and at order 12 (a rank-2 A of entries 1e200, two inputs) it blamed
    /// the rounding noise (about 1e185) of the ten zero eigenvalues. Now the blocks are
    /// normalized, eigenvalues below the QR's resolution are skipped, and an overflowed
    /// iterate with no mode to blame is NoConvergence. Smaller entries still solve.
    #[test]
    fn solutions_beyond_f64_are_no_convergence_not_unreachable() {
        let p = DareParams::default();
        let n = 12;
        let big = Mat::from_fn(n, n, |i, j| 1e200 * ((7 * i + 3 * j) as f64).sin());
        let b12 = Mat::from_fn(n, 2, |i, j| ((i + 5 * j) as f64).cos());
        for (a, b, q, r) in [
            (mat![[1e200]], mat![[1.0]], mat![[1.0]], mat![[1.0]]),
            (big, b12, Mat::identity(n, n), Mat::identity(2, 2)),
        ] {
            let e = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &p);
            assert!(
                matches!(e, Err(LinalgError::NoConvergence { residual, .. }) if !residual.is_finite()),
                "{e:?}"
            );
        }
        let sol = solve(mat![[1e10]], mat![[1.0]], mat![[1.0]], mat![[1.0]]).unwrap();
        // x^2 - (a^2 - 1) x - 1 = 0 (b = q = r = 1): x = a^2 to 1e-20 relative.
        assert_eq!(sol.x[(0, 0)], 1e20);
    }

    /// The doubling's first `W = I + G H` is singular when `q = -r / b^2` in a scalar
    /// problem (`G = b^2 / r`, `H = q`, balanced by the same factor): `Singular`, with the
    /// pivot ratio 0. Also as one mode of a 2x2 whose other mode is fine.
    #[test]
    fn singular_doubling_step_is_reported() {
        for (a, b, q) in [
            (mat![[0.5]], mat![[1.0]], mat![[-1.0]]),
            (
                mat![[0.5, 0.0], [0.0, 0.2]],
                mat![[1.0], [0.0]],
                mat![[-1.0, 0.0], [0.0, 1.0]],
            ),
        ] {
            let e = solve(a, b, q, mat![[1.0]]);
            assert_eq!(
                e.unwrap_err(),
                LinalgError::Singular {
                    name: "i + g h (doubling)",
                    pivot_ratio: 0.0
                }
            );
        }
        // An I + G H that overflowed is a failed iteration, not a singular matrix (it was
        // Singular with pivot ratio 0 for a = 1e80 to 1e154, b = q = r = 1).
        for a in [1e80, 1e120, 1e154] {
            let e = solve(mat![[a]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
            assert!(
                matches!(e, Err(LinalgError::NoConvergence { residual, .. }) if residual == f64::INFINITY),
                "a = {a:e}: {e:?}"
            );
        }
    }

    #[test]
    fn input_errors_name_the_argument() {
        let i2 = Mat::<f64>::identity(2, 2);
        let p = DareParams::default();
        let col = mat![[0.0], [1.0]];
        let one = mat![[1.0]];
        let check = |res: Result<DareSolution, LinalgError>, want: &str| {
            let msg = res.unwrap_err().to_string();
            assert!(msg.starts_with(want), "{msg}");
        };
        check(
            dare(
                Mat::<f64>::zeros(0, 0).as_ref(),
                col.as_ref(),
                i2.as_ref(),
                one.as_ref(),
                None,
                &p,
            ),
            "a: empty",
        );
        check(
            dare(
                mat![[1.0, 2.0]].as_ref(),
                col.as_ref(),
                i2.as_ref(),
                one.as_ref(),
                None,
                &p,
            ),
            "a: expected a square matrix",
        );
        check(
            dare(
                i2.as_ref(),
                one.as_ref(),
                i2.as_ref(),
                one.as_ref(),
                None,
                &p,
            ),
            "b: expected 2 rows",
        );
        check(
            dare(
                i2.as_ref(),
                col.as_ref(),
                one.as_ref(),
                one.as_ref(),
                None,
                &p,
            ),
            "q: expected 2x2",
        );
        check(
            dare(
                i2.as_ref(),
                col.as_ref(),
                i2.as_ref(),
                i2.as_ref(),
                None,
                &p,
            ),
            "r: expected 1x1",
        );
        check(
            dare(
                i2.as_ref(),
                col.as_ref(),
                i2.as_ref(),
                one.as_ref(),
                Some(one.as_ref()),
                &p,
            ),
            "s: expected 2x1",
        );
        check(
            dare(
                mat![[1.0, f64::INFINITY], [0.0, 1.0]].as_ref(),
                col.as_ref(),
                i2.as_ref(),
                one.as_ref(),
                None,
                &p,
            ),
            "a: entry (0, 1) is inf",
        );
        check(
            dare(
                i2.as_ref(),
                mat![[f64::NAN], [0.0]].as_ref(),
                i2.as_ref(),
                one.as_ref(),
                None,
                &p,
            ),
            "b: entry (0, 0) is NaN",
        );
        check(
            dare(
                i2.as_ref(),
                col.as_ref(),
                mat![[1.0, 0.5], [0.0, 1.0]].as_ref(),
                one.as_ref(),
                None,
                &p,
            ),
            "q: not symmetric",
        );
        check(
            dare(
                i2.as_ref(),
                mat![[1.0, 0.0], [0.0, 1.0]].as_ref(),
                i2.as_ref(),
                mat![[1.0, 1.0], [0.0, 1.0]].as_ref(),
                None,
                &p,
            ),
            "r: not symmetric",
        );
        check(
            dare(
                i2.as_ref(),
                col.as_ref(),
                i2.as_ref(),
                mat![[-1.0]].as_ref(),
                None,
                &p,
            ),
            "r: not positive definite",
        );
    }

    #[test]
    fn no_convergence_is_reported_with_iterations() {
        // Closed-loop eigenvalues near 1 - 1e-6 need about 25 doublings; allow 3.
        let params = DareParams {
            max_iterations: 3,
            max_refinement_steps: 0,
            ..DareParams::default()
        };
        let e = dare(
            mat![[1.0]].as_ref(),
            mat![[1.0]].as_ref(),
            mat![[1e-12]].as_ref(),
            mat![[1.0]].as_ref(),
            None,
            &params,
        );
        match e {
            Err(LinalgError::NoConvergence {
                iterations,
                residual,
                ..
            }) => {
                assert_eq!(iterations, 3);
                assert!(residual > params.residual_tolerance, "{residual:e}");
            }
            other => panic!("expected NoConvergence, got {other:?}"),
        }
    }

    /// A doubling cut short by `max_iterations` is `NoConvergence` even when the closed
    /// loop of its unfinished iterate is unstable. Here `q = 1e-14` weights the mode at 1
    /// (solution `x = (q + sqrt(q^2 + 4q)) / 2`, about 1e-7): after one doubling that
    /// mode looked unobserved to `diagnose`, which reported no stabilizing solution.
    #[test]
    fn a_doubling_cut_short_is_no_convergence_not_a_missing_solution() {
        let (a, b, q, r) = (mat![[1.0]], mat![[1.0]], mat![[1e-14]], mat![[1.0]]);
        let params = DareParams {
            max_iterations: 1,
            max_refinement_steps: 0,
            ..DareParams::default()
        };
        match dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &params,
        ) {
            Err(LinalgError::NoConvergence {
                iterations,
                residual,
                ..
            }) => {
                assert_eq!(iterations, 1);
                assert!(residual > params.residual_tolerance, "{residual:e}");
            }
            other => panic!("expected NoConvergence, got {other:?}"),
        }
        let sol = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &DareParams::default(),
        )
        .unwrap();
        let want = 0.5 * (1e-14 + (1e-28_f64 + 4e-14).sqrt());
        assert!(
            (sol.x[(0, 0)] - want).abs() <= 1e-13 * want,
            "{:e}",
            sol.x[(0, 0)]
        );
    }

    /// `dare_into` gives `dare`'s result whatever storage it is handed: of other shapes
    /// (resized), from the fixed-size path for a general-path problem and back, with and
    /// without a cross weight; on error it reports `dare`'s error, and the storage serves
    /// the next call.
    #[test]
    fn dare_into_matches_dare_and_resizes() {
        type Data = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>, Option<Mat<f64>>);
        let params = DareParams::default();
        let both = |(a, b, q, r, s): &Data, out: &mut DareSolution| {
            let (a, b, q, r, s) = (a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s.as_ref());
            let s = s.map(|s| s.as_ref());
            (
                dare_into(a, b, q, r, s, &params, out),
                dare(a, b, q, r, s, &params),
            )
        };
        let problem = |n: usize, cross: bool| -> Data {
            let (a, b) = benchmark_system(n);
            let m = b.ncols();
            let s = cross.then(|| Mat::from_fn(n, m, |i, j| 0.01 * ((i + 2 * j) as f64).cos()));
            (a, b, Mat::identity(n, n), Mat::identity(m, m), s)
        };
        let (a, b, q, r, _) = problem(3, false);
        let mut out = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &params,
        )
        .unwrap();
        for n in [5, 12, 2, 16, 4] {
            for cross in [false, true] {
                let (into, fresh) = both(&problem(n, cross), &mut out);
                into.unwrap();
                assert_eq!(out, fresh.unwrap(), "n = {n}, cross weight {cross}");
            }
        }
        // The unreachable unstable mode of `unreachable_unstable_mode_is_named`.
        let unreachable = (
            mat![[1.2, 0.0], [0.0, 0.5]],
            mat![[0.0], [1.0]],
            Mat::identity(2, 2),
            mat![[1.0]],
            None,
        );
        let (into, fresh) = both(&unreachable, &mut out);
        assert_eq!(into.unwrap_err(), fresh.unwrap_err());
        let (into, fresh) = both(&problem(4, false), &mut out);
        into.unwrap();
        assert_eq!(out, fresh.unwrap());
        // Bad input is refused with the argument named, as by `dare`.
        let (a, _, q, r, _) = problem(4, false);
        let (into, _) = both(&(a, Mat::zeros(3, 1), q, r, None), &mut out);
        assert!(
            matches!(into, Err(LinalgError::Dimension { name: "b", .. })),
            "{into:?}"
        );
    }

    /// The workspace is no part of a solution's value: solutions compare equal whatever
    /// buffers they hold, a clone and `dare`'s result hold none, `dare_into` keeps them;
    /// and solutions stay `Send + Sync` (the simulation shares designs across threads).
    #[test]
    fn the_workspace_is_not_part_of_the_value() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<DareSolution>();
        send_sync::<DareWorkspace>();
        let (a, b) = benchmark_system(12);
        let (q, r) = (Mat::<f64>::identity(12, 12), Mat::<f64>::identity(3, 3));
        let params = DareParams::default();
        let solve = || {
            dare(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &params,
            )
        };
        let fresh = solve().unwrap();
        assert_eq!(format!("{:?}", fresh.workspace), "DareWorkspace(empty)");
        let mut out = DareSolution::default();
        dare_into(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &params,
            &mut out,
        )
        .unwrap();
        assert_eq!(
            format!("{:?}", out.workspace),
            "DareWorkspace(general path)"
        );
        assert_eq!(out, fresh);
        let copy = out.clone();
        assert_eq!(format!("{:?}", copy.workspace), "DareWorkspace(empty)");
        assert_eq!(copy, out);
        // The fixed-size path leaves the workspace as it is.
        let small = |n: usize| {
            let (a, b) = benchmark_system(n);
            let q = Mat::<f64>::identity(n, n);
            let r = Mat::<f64>::identity(b.ncols(), b.ncols());
            (a, b, q, r)
        };
        let (a4, b4, q4, r4) = small(4);
        dare_into(
            a4.as_ref(),
            b4.as_ref(),
            q4.as_ref(),
            r4.as_ref(),
            None,
            &params,
            &mut out,
        )
        .unwrap();
        assert_eq!(
            format!("{:?}", out.workspace),
            "DareWorkspace(general path)"
        );
    }

    #[test]
    fn info_counts_the_refinement_work() {
        // Orders 4 (the fixed-size path), 16 (converged by the doubling, so the plain
        // residual needs no Newton step) and 96 (the doubling hands over to Newton); also
        // the doubling steps in Woodbury form.
        // Without refinement: one residual evaluation (the doubling's result) and no
        // Smith step. With it: one evaluation more for each candidate, at least one Smith
        // step for each Stein solve, and each accepted step had its candidate evaluated.
        for n in [4, 16, 96] {
            let (a, b) = benchmark_system(n);
            let m = b.ncols();
            let (q, r) = (Mat::<f64>::identity(n, n), Mat::<f64>::identity(m, m));
            let run = |params: &DareParams| {
                dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, params)
                    .unwrap()
                    .info
            };
            let none = run(&DareParams {
                max_refinement_steps: 0,
                ..DareParams::default()
            });
            assert_eq!(
                (none.smith_steps, none.residual_evaluations),
                (0, 1),
                "n={n}"
            );
            assert_eq!(none.refinement_steps, 0, "n={n}");
            let info = run(&DareParams::default());
            let candidates = info.residual_evaluations - 1;
            assert!(candidates >= info.refinement_steps, "n={n}: {info:?}");
            assert!(
                candidates <= DareParams::default().max_refinement_steps,
                "n={n}"
            );
            assert!(info.smith_steps >= candidates, "n={n}: {info:?}");
            match n {
                16 => assert_eq!((info.smith_steps, candidates), (0, 0), "{info:?}"),
                _ => assert!(info.refinement_steps >= 1, "n={n}: {info:?}"),
            }
            // m = n / 4: two Woodbury steps (ranks m and 2m <= n / 2) on the general path,
            // none on the fixed-size one; either way within the steps taken.
            let woodbury = if n > crate::small::MAX_ORDER { 2 } else { 0 };
            for i in [none, info] {
                assert_eq!(i.low_rank_steps, woodbury, "n={n}: {i:?}");
                assert!(i.low_rank_steps < i.iterations, "n={n}: {i:?}");
            }
        }
    }

    /// The `dare/random_n64` benchmark system (`benches/linalg.rs`: seed 20261212 + n,
    /// entries of A N(0, 1.44 / n), B N(0, 1), m = n / 4, Q = I, R = I).
    fn benchmark_system(n: usize) -> (Mat<f64>, Mat<f64>) {
        benchmark_system_with_inputs(n, (n / 4).max(1))
    }

    /// [`benchmark_system`] with `m` inputs (the same A; B drawn after it).
    fn benchmark_system_with_inputs(n: usize, m: usize) -> (Mat<f64>, Mat<f64>) {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(20261212 + n as u64);
        let mut draw = || -> f64 { StandardNormal.sample(&mut rng) };
        let scale = 1.2 / (n as f64).sqrt();
        let a = Mat::from_fn(n, n, |_, _| scale * draw());
        let b = Mat::from_fn(n, m, |_, _| draw());
        (a, b)
    }

    #[test]
    fn woodbury_steps_match_the_dense_doubling() {
        // The first k doubling steps against the recurrences evaluated with faer's dense
        // inverse of I + G H, at orders below and above FAER_THRESHOLD, with the factor's
        // Cholesky on both paths. With m = n / 4, k = 1, 2, 3: two steps in Woodbury form,
        // G of rank m and 2m, then a general step. With m = n / 8 (n = 40, m = 5),
        // k = 1..=4: three Woodbury steps (rank 4m = n / 2 at the third), then a general
        // one. Checked: A and X after k steps, and G after k - 1 (the last step skips its
        // update). Tolerance, relative (Frobenius): 1e-13 up to n = 40 and k = 3;
        // 1e-12 at n = 128 and 5e-13 at k = 4, where the rounding of either side has
        // grown and the general steps alone are as far from this reference (measured,
        // A with the general steps only against the Woodbury steps: at n = 128, k = 3,
        // 5.1e-13 and 4.8e-13; at n = 40, m = 10, k = 3, 6.8e-14 and 6.6e-14; at
        // n = 40, m = 5, k = 4, 1.5e-13 and 1.8e-13). A wrong factor or update is off
        // by O(1).
        for (n, m, steps, tol) in [
            (12, 3, 3, 1e-13),
            (40, 10, 3, 1e-13),
            (128, 32, 3, 1e-12),
            (40, 5, 4, 5e-13),
        ] {
            let (a, b) = benchmark_system_with_inputs(n, m);
            let q = Mat::from_fn(n, n, |i, j| {
                if i == j {
                    2.0
                } else {
                    0.1 / (1 + i + j) as f64
                }
            });
            let r = Mat::from_fn(m, m, |i, j| if i == j { 1.5 } else { 0.2 });
            let p = Problem::new(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None).unwrap();
            let t = p.transform().unwrap();
            let mut w = Work::new(n, m);
            let c = doubling(&p, &t, &DareParams::default(), &mut w)
                .unwrap()
                .scaling;
            let mut ak = dense::to_mat(&t.a, n, n);
            let mut gk = dense::to_mat(&t.g, n, n) * c;
            let mut hk = dense::to_mat(&t.q, n, n) / c;
            for k in 1..=steps {
                let params = DareParams {
                    max_iterations: k,
                    ..DareParams::default()
                };
                let mut w = Work::new(n, m);
                let d = doubling(&p, &t, &params, &mut w).unwrap();
                assert_eq!(d.iterations, k);
                // The step form the comment above describes: Woodbury while the rank of
                // G, m 2^(k-1), is at most n / 2.
                let woodbury = (1..=k).filter(|&j| m << (j - 1) <= n / 2).count();
                assert_eq!(d.low_rank_steps, woodbury, "n={n} m={m} k={k}");
                let mut winv = Mat::<f64>::identity(n, n);
                faer::linalg::solvers::Solve::solve_in_place(
                    &(Mat::<f64>::identity(n, n) + &gk * &hk).partial_piv_lu(),
                    winv.as_mut(),
                );
                let next_a = &ak * &winv * &ak;
                let next_g = &gk + &ak * &winv * &gk * ak.transpose();
                let next_h = &hk + ak.transpose() * &hk * &winv * &ak;
                let prev_g = std::mem::replace(&mut gk, next_g);
                (ak, hk) = (next_a, next_h);
                let want_x = &hk * c;
                for (name, got, want) in [
                    ("a", dense::to_mat(&w.ak, n, n), &ak),
                    ("x", dense::to_mat(&w.x, n, n), &want_x),
                    ("g", dense::to_mat(&w.gk, n, n), &prev_g),
                ] {
                    let err = (&got - want).norm_l2() / want.norm_l2();
                    assert!(err <= tol, "n={n} k={k} {name}: {err:e}");
                }
            }
        }
    }

    #[test]
    fn benchmark_system_n64_agrees_with_the_previous_algorithm() {
        // Checksums of X as returned before the symmetric products, the bound-based stop
        // and the Woodbury first step (commit 3661158: 7 doubling steps, no refinement,
        // relative residual 6.9e-15), printed to 17 digits. That X was 2.4e-14 (relative,
        // Frobenius) from a reference refined with the compensated residual, whose
        // checksums differ from these by at most 3e-15 of their scale; the new X is
        // 1.3e-14 from it (6 steps, residual 4.3e-15). Tolerance: 2e-14 of each
        // checksum's scale (the sum of the absolute values it adds up), and the residual
        // no larger than before.
        let n = 64;
        let (a, b) = benchmark_system(n);
        let q = Mat::<f64>::identity(n, n);
        let r = Mat::<f64>::identity(n / 4, n / 4);
        let sol = solve(a, b, q, r).unwrap();
        let x = &sol.x;
        let weight = |i: usize, j: usize| (1.0 + i as f64 + 2.0 * j as f64).sin();
        let diag = |f: &dyn Fn(f64) -> f64| (0..n).map(|i| f(x[(i, i)])).sum::<f64>();
        let all = |f: &dyn Fn(usize, usize) -> f64| {
            (0..n)
                .flat_map(|j| (0..n).map(move |i| (i, j)))
                .map(|(i, j)| f(i, j))
                .sum::<f64>()
        };
        let checks = [
            (
                "trace",
                diag(&|v| v),
                diag(&|v| v.abs()),
                301.86480032405166,
            ),
            ("frobenius", x.norm_l2(), x.norm_l2(), 59.986304784289466),
            (
                "weighted sum",
                all(&|i, j| weight(i, j) * x[(i, j)]),
                all(&|i, j| (weight(i, j) * x[(i, j)]).abs()),
                39.66109436602282,
            ),
            ("x[0, 0]", x[(0, 0)], x[(0, 0)].abs(), 6.6473911889688315),
            (
                "x[63, 63]",
                x[(63, 63)],
                x[(63, 63)].abs(),
                4.339434700691648,
            ),
            ("x[0, 1]", x[(0, 1)], x.norm_max(), 0.4760771314088029),
        ];
        for (name, got, scale, previous) in checks {
            assert!(
                (got - previous).abs() <= 2e-14 * scale,
                "{name}: {got:e} vs previous {previous:e}"
            );
        }
        assert!(sol.residual <= 6.91e-15, "residual {:e}", sol.residual);
        let rho = sol.closed_loop_eigenvalues[0].norm();
        assert!((rho - 0.666_737_228_625_636_7).abs() <= 1e-13, "rho {rho}");
    }

    #[test]
    fn condition_estimate_matches_kronecker_sep() {
        // Exact ||Omega^-1||_1 from the n^2 x n^2 Kronecker matrix I - Ac' (x) Ac'.
        let a = mat![[0.95, 0.5, 0.0], [0.0, 0.9, 0.4], [0.1, 0.0, 1.05]];
        let b = mat![[0.0], [0.0], [1.0]];
        let q = Mat::<f64>::identity(3, 3);
        let r = mat![[1.0]];
        let sol = solve(a.clone(), b.clone(), q.clone(), r.clone()).unwrap();
        let cond =
            dare_condition(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &sol).unwrap();
        let ac = &a - &b * &sol.k;
        let n = 3;
        // vec(Ac' Z Ac) = (Ac' (x) Ac') vec(Z) for column-major vec.
        let kron = Mat::from_fn(n * n, n * n, |row, col| {
            let (i, j) = (row % n, row / n);
            let (k, l) = (col % n, col / n);
            let v = ac[(l, j)] * ac[(k, i)];
            if row == col { 1.0 - v } else { -v }
        });
        let mut inv = Mat::<f64>::identity(n * n, n * n);
        faer::linalg::solvers::Solve::solve_in_place(&kron.partial_piv_lu(), inv.as_mut());
        let exact = (0..n * n)
            .map(|j| (0..n * n).map(|i| inv[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let est = 1.0 / cond.sep;
        assert!(
            est <= exact * (1.0 + 1e-10) && est >= exact / 3.0,
            "est {est} exact {exact}"
        );
    }
}

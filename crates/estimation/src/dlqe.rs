//! The steady-state Kalman filter of a discrete model, MATLAB's `dlqe`: the stabilizing
//! solution $P$ of $P = A P A^T - (A P C^T + G N)(C P C^T + R)^{-1}(C P A^T + N^T G^T) + G Q G^T$
//! and the gains built on it.

use crate::dense::{backward_solve_t, cholesky, forward_solve};
use crate::{EstimationError, check};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par, c64};
use lqg_linalg::{
    DareInfo, DareParams, DareSolution, DareWorkspace, LinalgError, Obstruction, dare, dare_into,
};

/// The steady-state Kalman filter returned by [`dlqe`].
///
/// For $x(k+1) = A x(k) + B u(k) + G w(k)$, $y(k) = C x(k) + v(k)$ with
/// $E[w w^T] = Q$, $E[v v^T] = R$, $E[w v^T] = N$, write
/// $S = C P C^T + R$ for the innovation covariance. The fields, and what other tools call
/// them:
///
/// | field | formula | MATLAB `dlqe` / `kalman` | python-control `dlqe` | Octave `dlqe` |
/// |---|---|---|---|---|
/// | [`filter_gain`](Self::filter_gain) | $M = P C^T S^{-1}$ | `M` (1st output) / `M` | not returned | `l` (1st output) |
/// | [`predictor_gain`](Self::predictor_gain) | $L = A M + G N S^{-1}$ | not returned / `L` | `L` (1st output) | not returned |
/// | [`a_priori_covariance`](Self::a_priori_covariance) | $P = E[\tilde x(k\|k-1) \tilde x(k\|k-1)^T]$ | `P` / `P` | `P` | `m` |
/// | [`a_posteriori_covariance`](Self::a_posteriori_covariance) | $Z = P - M C P$ | `Z` / `Z` | not returned | `p` |
/// | [`estimator_eigenvalues`](Self::estimator_eigenvalues) | $\operatorname{eig}(A - L C)$ | `E` / — | `E` | `e` |
///
/// The trap: MATLAB's `[M, P, Z, E] = dlqe(...)` and python-control's
/// `L, P, E = dlqe(...)` both return "the gain" first, but MATLAB's is the filter
/// (innovation) gain $M$ of the measurement update $\hat x(k) = \bar x(k) + M(y(k) - C \bar x(k))$
/// (paper eq. 12, whose gain eq. 17 prints), while python-control's is the predictor gain
/// $L = A M$ of $\hat x(k+1) = A \hat x(k) + B u(k) + L(y(k) - C \hat x(k))$.
#[derive(Clone, Debug, PartialEq)]
pub struct Dlqe {
    /// $M = P C^T (C P C^T + R)^{-1}$, `n x p`: the filter (innovation) gain of the
    /// measurement update, MATLAB's `M`, the $K$ of paper eqs. (12) and (17). Use it with
    /// [`FilteringObserver`](crate::FilteringObserver).
    pub filter_gain: Mat<f64>,
    /// $L = A M + G N (C P C^T + R)^{-1}$, `n x p` ($L = A M$ without `n`): the predictor
    /// gain, python-control's `L`, MATLAB `kalman`'s `L`. Use it with
    /// [`PredictiveObserver`](crate::PredictiveObserver).
    pub predictor_gain: Mat<f64>,
    /// $P$, `n x n`: the steady-state a priori error covariance
    /// $E[(x(k) - \bar x(k))(x(k) - \bar x(k))^T]$, the stabilizing solution of the filter
    /// Riccati equation. MATLAB's `P`.
    pub a_priori_covariance: Mat<f64>,
    /// $Z = P - M C P$ $(= (I - M C) P (I - M C)^T + M R M^T)$, `n x n`: the steady-state a
    /// posteriori error covariance $E[(x(k) - \hat x(k))(x(k) - \hat x(k))^T]$, symmetric.
    /// MATLAB's `Z`.
    pub a_posteriori_covariance: Mat<f64>,
    /// $S = C P C^T + R$, `p x p`: the steady-state innovation covariance.
    pub innovation_covariance: Mat<f64>,
    /// The eigenvalues of $A - L C$ (equal to MATLAB's $\operatorname{eig}(A - A M C)$ when
    /// `n` is absent), sorted by decreasing modulus; all inside the unit circle.
    pub estimator_eigenvalues: Vec<c64>,
    /// Relative residual of the filter Riccati equation as reported by
    /// [`lqg_linalg::dare`].
    pub riccati_residual: f64,
    /// What the Riccati solver did (method, doubling and Newton steps), as reported by
    /// [`lqg_linalg::dare`].
    pub riccati_info: DareInfo,
    /// The gain of the dual control DARE, $(C P C^T + R)^{-1} (C P A^T + N^T G^T)$, `p x n`
    /// ($L^T$ in exact arithmetic; [`predictor_gain`](Self::predictor_gain) is formed
    /// from $M$ instead): kept so that [`dlqe_into`] can solve into its storage.
    dual_gain: Mat<f64>,
    /// Storage for the dual DARE's weights, for [`dlqe_into`].
    dual: DualWeights,
    /// The Riccati solver's buffers, for [`dlqe_into`] (compares equal whatever it holds).
    workspace: DareWorkspace,
}

/// Designs the steady-state Kalman filter of a discrete model, MATLAB
/// `[M, P, Z, E] = dlqe(A, G, C, Q, R, N)` (paper eq. 15).
///
/// For $x(k+1) = A x(k) + B u(k) + G w(k)$, $y(k) = C x(k) + v(k)$, with white noises of
/// covariances $E[w w^T] = Q$, $E[v v^T] = R$, $E[w v^T] = N$, returns the stabilizing
/// solution $P$ of the filter Riccati equation
///
/// $$P = A P A^T - (A P C^T + G N)(C P C^T + R)^{-1}(C P A^T + N^T G^T) + G Q G^T$$
///
/// and the gains, covariances and eigenvalues of [`Dlqe`] (see its table for the names
/// MATLAB, python-control and Octave use). `a` is `n x n`, `g` `n x nw` (`None`: the
/// identity, `nw = n`), `c` `p x n`, `q` `nw x nw` symmetric positive semidefinite, `r`
/// `p x p` symmetric positive definite, `n` `nw x p` (`None`: zero). $B$ does not enter.
///
/// The paper's `dlqe(F, I4, C, 0.01 I4, 0.01 I2)` gives eq. (17):
/// $M \approx [0.6736, 0.0500; 0.3132, -0.0052; 0.0500, 0.8489; 0.8913, 1.3976]$.
///
/// # Errors
/// - [`EstimationError::Dimension`] for `a` not square or empty, `g` without the rows of
///   `a`, `c` without its columns, `q`, `r`, `n` not matching `g` and `c`;
/// - [`EstimationError::NonFinite`] for any NaN or infinite entry;
/// - [`EstimationError::NotSymmetric`] for `q` or `r`;
/// - [`EstimationError::NotPositiveSemidefinite`] for `q`;
/// - [`EstimationError::NotPositiveDefinite`] for `r`;
/// - [`EstimationError::NotDetectable`] for any mode of `a` on or outside the unit circle that
///   `c` does not observe;
/// - [`EstimationError::UnexcitedUnitCircleMode`] for any mode on the unit circle that the
///   process noise $G Q G^T$ (with `n`: $G (Q - N R^{-1} N^T) G^T$) does not reach;
/// - [`EstimationError::Linalg`] for any other failure of the Riccati solver.
///
/// # Accuracy
/// $P$ is verified by [`lqg_linalg::dare`]: symmetric, relative residual below `1e-9`
/// (typically a few ulps) and every eigenvalue of $A - L C$ of modulus below
/// $1 - 10^{-12}$. On the paper's model $M$ and $P$ agree with 50-digit references to a few
/// ulps (tests: `1e-12` relative against SciPy, SLICOT, Octave and mpmath).
///
/// # Algorithm
/// Duality: $P$ is the stabilizing solution of the control DARE with
/// $(A^T, C^T, G Q G^T, R, G N)$, solved by [`lqg_linalg::dare`] (structure-preserving
/// doubling, Newton refinement). Then $S = C P C^T + R$ is factored by Cholesky and
/// $M = P C^T S^{-1}$, $L = A M + G N S^{-1}$, $Z = P - M (C P)$ (symmetrized). The
/// eigenvalues are those the DARE solver verified for $(A - L C)^T$. A failure of the
/// solver's diagnosis is translated to the filtering vocabulary: a mode not reachable
/// through $C^T$ is a mode not observable through $C$.
///
/// ```
/// use faer::mat;
/// use lqg_estimation::dlqe;
///
/// // Random walk observed in noise: x(k+1) = x(k) + w, y = x + v, Q = 1, R = 1.
/// // P solves P^2 - P - 1 = 0: P = (1 + sqrt 5) / 2, M = P / (P + 1) = L.
/// let one = mat![[1.0]];
/// let k = dlqe(one.as_ref(), None, one.as_ref(), one.as_ref(), one.as_ref(), None)?;
/// let p = (1.0 + 5f64.sqrt()) / 2.0;
/// assert!((k.a_priori_covariance[(0, 0)] - p).abs() < 1e-14);
/// assert!((k.filter_gain[(0, 0)] - p / (p + 1.0)).abs() < 1e-14);
/// assert!((k.a_posteriori_covariance[(0, 0)] - p / (p + 1.0)).abs() < 1e-14);
/// assert!(k.estimator_eigenvalues[0].norm() < 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dlqe(
    a: MatRef<'_, f64>,
    g: Option<MatRef<'_, f64>>,
    c: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
) -> Result<Dlqe, EstimationError> {
    check_data(a, g, c, q, r, n)?;
    let mut dual = DualWeights::default();
    dual.form(g, q, n)?;
    let sol = dare(
        a.transpose(),
        c.transpose(),
        dual.q(q),
        r,
        dual.s(n),
        &DareParams::default(),
    )
    .map_err(translate)?;
    let mut out = Dlqe {
        filter_gain: Mat::new(),
        predictor_gain: Mat::new(),
        a_priori_covariance: sol.x,
        a_posteriori_covariance: Mat::new(),
        innovation_covariance: Mat::new(),
        estimator_eigenvalues: sol.closed_loop_eigenvalues,
        riccati_residual: sol.residual,
        riccati_info: sol.info,
        dual_gain: sol.k,
        dual: DualWeights::default(),
        workspace: DareWorkspace::default(),
    };
    gains(a, c, r, dual.s(n), &mut out)?;
    out.dual = dual;
    Ok(out)
}

/// [`dlqe`] into the storage of an earlier design: the same result (the same bits),
/// written into `out`, whose matrices and eigenvalue vector are reused when their shapes
/// fit and resized otherwise.
///
/// For repeated designs in a loop (noise-covariance sweeps, gain scheduling, an adaptive
/// filter that must not allocate): on a model of order up to 8, with `out` from a design
/// of the same shapes (the same `g`, `n` present or not), the call makes no heap
/// allocation ([`dlqe`] allocates its results). Above order 8 the Riccati solver keeps
/// its buffers in `out` and allocates as [`lqg_linalg::dare_into`] does (nothing up to
/// order 160), and so do the input checks of `q` and `r`
/// ([`lqg_linalg::is_positive_definite`] and, for a `q` that is only semidefinite,
/// [`lqg_linalg::is_positive_semidefinite`] keep their buffers per thread).
///
/// # Errors
/// Those of [`dlqe`]. On error `out` keeps its storage but not necessarily its values:
/// read it only after an `Ok`.
///
/// ```
/// use faer::mat;
/// use lqg_estimation::{dlqe, dlqe_into};
///
/// // The filter gain of a random walk against the measurement noise.
/// let (a, c, q) = (mat![[1.0]], mat![[1.0]], mat![[1.0]]);
/// let mut design = dlqe(a.as_ref(), None, c.as_ref(), q.as_ref(), mat![[1.0]].as_ref(), None)?;
/// for rv in [0.1, 1.0, 10.0] {
///     let r = mat![[rv]];
///     dlqe_into(a.as_ref(), None, c.as_ref(), q.as_ref(), r.as_ref(), None, &mut design)?;
///     let fresh = dlqe(a.as_ref(), None, c.as_ref(), q.as_ref(), r.as_ref(), None)?;
///     assert_eq!(design, fresh);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dlqe_into(
    a: MatRef<'_, f64>,
    g: Option<MatRef<'_, f64>>,
    c: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
    out: &mut Dlqe,
) -> Result<(), EstimationError> {
    check_data(a, g, c, q, r, n)?;
    // The weights' storage, out of `out` while `gains` writes into it.
    let mut dual = std::mem::take(&mut out.dual);
    let result = design_into(a, g, c, q, r, n, &mut dual, out);
    out.dual = dual;
    result
}

/// [`dlqe_into`] after its input checks, with the weights' storage `dual` taken out of
/// `out`.
#[allow(clippy::too_many_arguments)]
fn design_into(
    a: MatRef<'_, f64>,
    g: Option<MatRef<'_, f64>>,
    c: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
    dual: &mut DualWeights,
    out: &mut Dlqe,
) -> Result<(), EstimationError> {
    dual.form(g, q, n)?;
    // The solver's view of `out`'s storage (empty faer matrices do not allocate).
    let mut sol = DareSolution {
        x: std::mem::replace(&mut out.a_priori_covariance, Mat::new()),
        k: std::mem::replace(&mut out.dual_gain, Mat::new()),
        closed_loop_eigenvalues: std::mem::take(&mut out.estimator_eigenvalues),
        residual: out.riccati_residual,
        info: out.riccati_info,
        workspace: std::mem::take(&mut out.workspace),
    };
    let result = dare_into(
        a.transpose(),
        c.transpose(),
        dual.q(q),
        r,
        dual.s(n),
        &DareParams::default(),
        &mut sol,
    );
    out.a_priori_covariance = sol.x;
    out.dual_gain = sol.k;
    out.estimator_eigenvalues = sol.closed_loop_eigenvalues;
    out.workspace = sol.workspace;
    result.map_err(translate)?;
    out.riccati_residual = sol.residual;
    out.riccati_info = sol.info;
    gains(a, c, r, dual.s(n), out)
}

/// The input checks of [`dlqe`], in argument order.
fn check_data(
    a: MatRef<'_, f64>,
    g: Option<MatRef<'_, f64>>,
    c: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
) -> Result<(), EstimationError> {
    let nx = check::square("a", a)?;
    check::finite("a", a)?;
    let nw = match g {
        Some(g) => {
            let nw = check::rows("g", g, nx, "rows: the states of a")?;
            check::finite("g", g)?;
            nw
        }
        None => nx,
    };
    let p = check::columns("c", c, nx, "outputs x states of a")?;
    check::finite("c", c)?;
    check::covariance("q", q, nw, "the columns of g", check::positive_semidefinite)?;
    check::covariance("r", r, p, "the outputs of c", check::positive_definite)?;
    if let Some(n) = n {
        check::shape("n", n, nw, p, "columns of g x outputs of c")?;
        check::finite("n", n)?;
    }
    Ok(())
}

/// The weights of the dual DARE $(A^T, C^T, G Q G^T, R, G N)$ that have to be formed, in
/// storage that [`dlqe_into`] reuses; where the caller's own matrix serves as it is, the
/// flag is off.
#[derive(Clone, Debug)]
struct DualWeights {
    /// $G Q$, the first product of $G Q G^T$.
    gq: Mat<f64>,
    /// $G Q G^T$, symmetrized; not formed (`has_gqg` off) for an identity `g` (the paper's
    /// eq. 15), which gives $Q$ exactly without the two products, and a `q` that
    /// symmetrizing would not change.
    gqg: Mat<f64>,
    has_gqg: bool,
    /// $G N$; not formed without `n` or without `g` (then $N$ itself).
    gn: Mat<f64>,
    has_gn: bool,
}

/// Empty: faer's empty matrices do not allocate.
impl Default for DualWeights {
    fn default() -> Self {
        Self {
            gq: Mat::new(),
            gqg: Mat::new(),
            has_gqg: false,
            gn: Mat::new(),
            has_gn: false,
        }
    }
}

/// Storage only: two designs with the same values are equal whatever their scratch holds.
impl PartialEq for DualWeights {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl DualWeights {
    /// Forms the weights for `g`, `q`, `n` (the products that faer's operators ran:
    /// `g * q * g'` as `(g q) g'`, and `g * n`).
    fn form(
        &mut self,
        g: Option<MatRef<'_, f64>>,
        q: MatRef<'_, f64>,
        n: Option<MatRef<'_, f64>>,
    ) -> Result<(), EstimationError> {
        let par = Par::Seq;
        self.has_gqg = match g {
            Some(g) if !is_identity(g) => {
                fit(&mut self.gq, g.nrows(), q.ncols());
                matmul(self.gq.as_mut(), Accum::Replace, g, q, 1.0, par);
                fit(&mut self.gqg, g.nrows(), g.nrows());
                let gq = self.gq.as_ref();
                matmul(
                    self.gqg.as_mut(),
                    Accum::Replace,
                    gq,
                    g.transpose(),
                    1.0,
                    par,
                );
                true
            }
            _ if !symmetrize_keeps(q) => {
                fit(&mut self.gqg, q.nrows(), q.ncols());
                self.gqg.copy_from(q);
                true
            }
            _ => false,
        };
        if self.has_gqg {
            lqg_linalg::symmetrize(self.gqg.as_mut())?;
        }
        self.has_gn = match (g, n) {
            (Some(g), Some(n)) => {
                fit(&mut self.gn, g.nrows(), n.ncols());
                matmul(self.gn.as_mut(), Accum::Replace, g, n, 1.0, par);
                true
            }
            _ => false,
        };
        Ok(())
    }

    /// The dual DARE's state weight.
    fn q<'a>(&'a self, q: MatRef<'a, f64>) -> MatRef<'a, f64> {
        if self.has_gqg { self.gqg.as_ref() } else { q }
    }

    /// The dual DARE's cross weight.
    fn s<'a>(&'a self, n: Option<MatRef<'a, f64>>) -> Option<MatRef<'a, f64>> {
        if self.has_gn {
            Some(self.gn.as_ref())
        } else {
            n
        }
    }
}

/// Largest number of outputs whose Cholesky scratch [`gains`] keeps on the stack.
const STACK_OUTPUTS: usize = 8;

/// The gains, covariances and innovation covariance of `out` from its a priori covariance
/// $P$, into `out`'s storage: $S = C P C^T + R$ (factored by Cholesky),
/// $M = P C^T S^{-1}$, $Z = P - M (P C^T)^T$ (symmetrized), $L = A M + G N S^{-1}$ (`gn`:
/// $G N$). $P C^T$ lives in the predictor gain's storage until $L$ replaces it.
fn gains(
    a: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    gn: Option<MatRef<'_, f64>>,
    out: &mut Dlqe,
) -> Result<(), EstimationError> {
    let (nx, p) = (a.nrows(), c.nrows());
    let par = Par::Seq;
    let pm = out.a_priori_covariance.as_ref();
    fit(&mut out.predictor_gain, nx, p);
    matmul(
        out.predictor_gain.as_mut(),
        Accum::Replace,
        pm,
        c.transpose(),
        1.0,
        par,
    );
    let pct = out.predictor_gain.as_ref();
    fit(&mut out.innovation_covariance, p, p);
    matmul(
        out.innovation_covariance.as_mut(),
        Accum::Replace,
        c,
        pct,
        1.0,
        par,
    );
    out.innovation_covariance += r;
    lqg_linalg::symmetrize(out.innovation_covariance.as_mut())?;
    let s = out.innovation_covariance.as_ref();
    // One scratch slice: S column-major, its Cholesky factor, and a row of the divisions.
    let len = 2 * p * p + p;
    let mut stack = [0.0; 2 * STACK_OUTPUTS * STACK_OUTPUTS + STACK_OUTPUTS];
    let mut heap = Vec::new();
    let scratch = if p <= STACK_OUTPUTS {
        &mut stack[..len]
    } else {
        heap.resize(len, 0.0);
        &mut heap[..]
    };
    let (sv, rest) = scratch.split_at_mut(p * p);
    let (l_chol, w) = rest.split_at_mut(p * p);
    for (k, x) in sv.iter_mut().enumerate() {
        *x = s[(k % p, k / p)];
    }
    if cholesky(l_chol, sv, p).is_err() {
        return Err(EstimationError::NotPositiveDefinite {
            name: "c p c' + r",
            min_eigenvalue: lqg_linalg::eigenvalues(s).map_or(f64::NAN, |e| {
                e.iter().map(|z| z.re).fold(f64::INFINITY, f64::min)
            }),
        });
    }
    fit(&mut out.filter_gain, nx, p);
    right_divide(pct, l_chol, w, out.filter_gain.as_mut(), Accum::Replace);
    // Z = P - M (P C')', the difference formed in the product's storage.
    fit(&mut out.a_posteriori_covariance, nx, nx);
    matmul(
        out.a_posteriori_covariance.as_mut(),
        Accum::Replace,
        out.filter_gain.as_ref(),
        pct.transpose(),
        1.0,
        par,
    );
    let z = &mut out.a_posteriori_covariance;
    for j in 0..nx {
        for i in 0..nx {
            z[(i, j)] = pm[(i, j)] - z[(i, j)];
        }
    }
    lqg_linalg::symmetrize(z.as_mut())?;
    // L = A M (+ G N S^{-1}), over P C', which is no longer needed.
    matmul(
        out.predictor_gain.as_mut(),
        Accum::Replace,
        a,
        out.filter_gain.as_ref(),
        1.0,
        par,
    );
    if let Some(gn) = gn {
        right_divide(gn, l_chol, w, out.predictor_gain.as_mut(), Accum::Add);
    }
    Ok(())
}

/// `out = x S^{-1}` (or `out += x S^{-1}` with [`Accum::Add`]) row by row, $S = L L^T$
/// symmetric: $S y_i^T = x_i^T$; `w` holds a row.
fn right_divide(
    x: MatRef<'_, f64>,
    l_chol: &[f64],
    w: &mut [f64],
    mut out: MatMut<'_, f64>,
    accum: Accum,
) {
    let p = w.len();
    for i in 0..x.nrows() {
        for (j, wj) in w.iter_mut().enumerate() {
            *wj = x[(i, j)];
        }
        forward_solve(l_chol, w, p);
        backward_solve_t(l_chol, w, p);
        for (j, wj) in w.iter().enumerate() {
            match accum {
                Accum::Replace => out[(i, j)] = *wj,
                Accum::Add => out[(i, j)] += *wj,
            }
        }
    }
}

/// Gives `m` the shape `rows x cols`, keeping its storage when the shape already fits.
fn fit(m: &mut Mat<f64>, rows: usize, cols: usize) {
    if m.nrows() != rows || m.ncols() != cols {
        m.resize_with(rows, cols, |_, _| 0.0);
    }
}

/// Whether `g` is the identity matrix, exactly.
fn is_identity(g: MatRef<'_, f64>) -> bool {
    g.nrows() == g.ncols()
        && (0..g.ncols())
            .all(|j| (0..g.nrows()).all(|i| g[(i, j)] == if i == j { 1.0 } else { 0.0 }))
}

/// Whether [`lqg_linalg::symmetrize`] leaves the square `a` as it is: every
/// $(a_{ij} + a_{ji}) / 2$ equals $a_{ij}$ and $a_{ji}$.
fn symmetrize_keeps(a: MatRef<'_, f64>) -> bool {
    (0..a.ncols()).all(|j| {
        (j + 1..a.nrows()).all(|i| {
            let v = 0.5 * (a[(i, j)] + a[(j, i)]);
            v.to_bits() == a[(i, j)].to_bits() && v.to_bits() == a[(j, i)].to_bits()
        })
    })
}

/// Translates the control-side diagnosis of the dual DARE into filtering terms.
fn translate(e: LinalgError) -> EstimationError {
    match e {
        LinalgError::NoStabilizingSolution {
            eigenvalue,
            reason: Obstruction::Unreachable,
        } => EstimationError::NotDetectable { eigenvalue },
        LinalgError::NoStabilizingSolution {
            eigenvalue,
            reason: Obstruction::UnobservedOnUnitCircle,
        } => EstimationError::UnexcitedUnitCircleMode { eigenvalue },
        other => EstimationError::Linalg(other),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weights formed into storage are, bit for bit, the products faer's operators
    /// give (what `dlqe` computed before it formed them in place), also when the storage
    /// held another design's weights.
    #[test]
    fn dual_weights_are_the_operators_products() {
        let g = Mat::from_fn(5, 3, |i, j| ((i * 7 + j * 3) % 11) as f64 / 7.0 - 0.6);
        let q = Mat::from_fn(3, 3, |i, j| if i == j { 0.3 + i as f64 } else { 0.1 / 3.0 });
        let n = Mat::from_fn(3, 2, |i, j| (i as f64 - j as f64) / 9.0);
        let mut want = &g * &q * g.transpose();
        lqg_linalg::symmetrize(want.as_mut()).unwrap();
        let want_gn = &g * &n;
        let mut dual = DualWeights::default();
        // First a design of other shapes in the same storage.
        let g2 = Mat::from_fn(2, 2, |i, j| (i + 2 * j) as f64);
        dual.form(Some(g2.as_ref()), Mat::identity(2, 2).as_ref(), None)
            .unwrap();
        dual.form(Some(g.as_ref()), q.as_ref(), Some(n.as_ref()))
            .unwrap();
        let bits = |m: MatRef<'_, f64>| -> Vec<u64> {
            (0..m.ncols())
                .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)].to_bits()))
                .collect()
        };
        assert_eq!(bits(dual.q(q.as_ref())), bits(want.as_ref()));
        assert_eq!(
            bits(dual.s(Some(n.as_ref())).unwrap()),
            bits(want_gn.as_ref())
        );
        // The identity and no cross covariance: the caller's own matrices.
        dual.form(None, q.as_ref(), None).unwrap();
        assert_eq!(dual.q(q.as_ref()).as_ptr(), q.as_ptr());
        assert!(dual.s(None).is_none());
    }
}

//! Finite-horizon LQR and exact finite-horizon tracking (paper eq. 20): the backward
//! Riccati recursion $S(k) = Q + A^T S(k+1) (A - B L(k))$, $S(N) = Q_f$.

use crate::{ControlError, check};
use faer::{Mat, MatRef};
use lqg_linalg::{LinalgError, seq, symmetrize};

/// Time-varying gains and cost-to-go matrices of the finite-horizon LQR
/// ([`finite_horizon_lqr`]).
#[derive(Clone, Debug)]
pub struct FiniteHorizonLqr {
    /// $L(k)$, `m x n`, for $k = 0, \dots, N - 1$: the optimal input is
    /// $u(k) = -L(k) x(k)$.
    pub gains: Vec<Mat<f64>>,
    /// $S(k) = S(k)^T$, `n x n`, for $k = 0, \dots, N$: the optimal cost from sample $k$
    /// on is $x(k)^T S(k) x(k)$; $S(N) = Q_f$.
    pub cost_to_go: Vec<Mat<f64>>,
}

impl FiniteHorizonLqr {
    /// The horizon $N$ (number of gains).
    pub fn horizon(&self) -> usize {
        self.gains.len()
    }
}

/// The exact finite-horizon tracking law of [`finite_horizon_tracking`]:
/// $u(k) = u_{ref}(k) - L(k)(x(k) - x_{ref}(k)) + v(k)$.
#[derive(Clone, Debug)]
pub struct FiniteHorizonTracking {
    /// The feedback part: gains $L(k)$ and quadratic cost-to-go $S(k)$, which do not
    /// depend on the reference.
    pub lqr: FiniteHorizonLqr,
    /// $v(k)$, column $k$ of an `m x N` matrix: the feedforward correction for a
    /// reference that is not itself a trajectory of the plant.
    pub feedforward: Mat<f64>,
    /// $p(k)$, column $k$ of an `n x (N + 1)` matrix: the linear term of the cost-to-go
    /// $V_k(x) = e^T S(k) e + 2 p(k)^T e + c(k)$, $e = x - x_{ref}(k)$; $p(N) = 0$.
    pub cost_to_go_linear: Mat<f64>,
    /// $x_{ref}(k)$, `n x (N + 1)`.
    pub x_ref: Mat<f64>,
    /// $u_{ref}(k)$, `m x N`.
    pub u_ref: Mat<f64>,
}

impl FiniteHorizonTracking {
    /// The horizon $N$.
    pub fn horizon(&self) -> usize {
        self.lqr.horizon()
    }

    /// Writes the optimal input $u(k) = u_{ref}(k) - L(k)(x - x_{ref}(k)) + v(k)$ for the
    /// state `x` at sample `k` into `u`. Does not allocate.
    ///
    /// # Panics
    /// When `k >= N`, `x.len() != n` or `u.len() != m`.
    pub fn input(&self, k: usize, x: &[f64], u: &mut [f64]) {
        let l = &self.lqr.gains[k];
        let (m, n) = (l.nrows(), l.ncols());
        assert_eq!(x.len(), n, "x: expected length {n}");
        assert_eq!(u.len(), m, "u: expected length {m}");
        for (i, ui) in u.iter_mut().enumerate() {
            let mut acc = self.u_ref[(i, k)] + self.feedforward[(i, k)];
            for j in 0..n {
                acc -= l[(i, j)] * (x[j] - self.x_ref[(j, k)]);
            }
            *ui = acc;
        }
    }
}

/// Finite-horizon discrete LQR: the gains $L(k)$ of $u(k) = -L(k) x(k)$ minimizing
///
/// $$V = \sum_{k=0}^{N-1} \big( x(k)^T Q x(k) + u(k)^T R u(k) \big) + x(N)^T Q_f x(N)$$
///
/// subject to $x(k+1) = A x(k) + B u(k)$: the regulator form of the paper's criterion,
/// eq. (20) ($Q = Q_1$, $R = Q_2$; the paper states no terminal weight, i.e. $Q_f = 0$),
/// whose time-varying gain $L(k)$ is that of eq. (19). MATLAB has no direct equivalent
/// (`dlqr` is the limit $N \to \infty$, which [`dlqr`](crate::dlqr) computes).
///
/// # Errors
/// - [`ControlError::Dimension`]: `a` not square or empty, `b`, `q`, `r`, `qf` of the
///   wrong shape;
/// - [`ControlError::NonFinite`]: a NaN or infinite entry;
/// - [`ControlError::NotSymmetric`]: `q`, `r` or `qf`;
/// - [`ControlError::NotPositiveDefinite`]: `r`, or `r + b's(k+1)b` (possible only for
///   indefinite `q` or `qf`).
///
/// # Accuracy
/// Every $S(k)$ is exactly symmetric (symmetrized each step). The recursion is backward
/// stable for $Q, Q_f \succeq 0$; for a stabilizable and detectable problem $L(0)$
/// converges to the [`dlqr`](crate::dlqr) gain as $N$ grows (on the paper's model to
/// `1e-10` relative by $N = 200$, tested).
///
/// # Algorithm
/// The backward Riccati recursion (Bertsekas, *Dynamic Programming and Optimal Control*,
/// vol. I, sec. 4.1): $S(N) = Q_f$ and, for $k = N-1, \dots, 0$,
/// $L(k) = (R + B^T S(k+1) B)^{-1} B^T S(k+1) A$ (Cholesky solve),
/// $S(k) = Q + A^T S(k+1) (A - B L(k))$.
///
/// ```
/// use faer::mat;
/// use lqg_control::{dlqr, finite_horizon_lqr};
///
/// let (a, b) = (mat![[1.0, 1.0], [0.0, 1.0]], mat![[0.5], [1.0]]);
/// let (q, r) = (mat![[1.0, 0.0], [0.0, 1.0]], mat![[1.0]]);
/// let qf = faer::Mat::<f64>::zeros(2, 2);
/// let fh = finite_horizon_lqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), qf.as_ref(), 100)?;
/// let k = dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None)?.k;
/// assert!((&fh.gains[0] - &k).norm_max() < 1e-10);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn finite_horizon_lqr(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    qf: MatRef<'_, f64>,
    horizon: usize,
) -> Result<FiniteHorizonLqr, ControlError> {
    check_finite_data(a, b, q, r, qf)?;
    Ok(backward(a, b, q, r, qf, horizon, None)?.0)
}

/// Exact finite-horizon tracking: the inputs minimizing the servo criterion of the
/// paper's eq. (20) with a terminal weight,
///
/// $$V = \sum_{k=0}^{N-1} \big( e(k)^T Q e(k) + w(k)^T R w(k) \big) + e(N)^T Q_f e(N),
/// \quad e = x - x_{ref},\ w = u - u_{ref},$$
///
/// subject to $x(k+1) = A x(k) + B u(k)$, for any reference trajectory (it need not
/// satisfy the plant equation). The optimal law is
/// $u(k) = u_{ref}(k) - L(k)(x(k) - x_{ref}(k)) + v(k)$ with the gains of
/// [`finite_horizon_lqr`] and a feedforward $v(k)$ that vanishes when the reference is a
/// plant trajectory ($x_{ref}(k+1) = A x_{ref}(k) + B u_{ref}(k)$) and $Q_f$ makes no
/// demand beyond it. MATLAB has no direct equivalent.
///
/// `x_ref` is `n x (N + 1)` (columns $k = 0, \dots, N$, which fixes the horizon $N$);
/// `u_ref` is `m x N`, or `m x (N + 1)` with the last column ignored ($u(N)$ does not
/// enter the cost).
///
/// # Errors
/// Those of [`finite_horizon_lqr`], and [`ControlError::Dimension`] for `x_ref` (wrong
/// rows, no column) or `u_ref` (wrong shape), [`ControlError::NonFinite`] for either.
///
/// # Accuracy
/// The law is exact (no steady-state shortcut): a test checks the inputs it produces
/// against a brute-force least-squares minimization of $V$ over the stacked inputs to
/// `1e-9` relative.
///
/// # Algorithm
/// Dynamic programming on the error $e$, whose dynamics are
/// $e(k+1) = A e(k) + B w(k) + d(k)$ with the reference defect
/// $d(k) = A x_{ref}(k) + B u_{ref}(k) - x_{ref}(k+1)$. With the cost-to-go
/// $V_k(e) = e^T S(k) e + 2 p(k)^T e + c(k)$, $p(N) = 0$, minimizing over $w$ gives
/// $w = -L(k) e + v(k)$ where, with $H = R + B^T S(k+1) B$ and
/// $z = S(k+1) d(k) + p(k+1)$,
/// $v(k) = -H^{-1} B^T z$ and $p(k) = (A - B L(k))^T z$; $S(k)$ and $L(k)$ follow the
/// Riccati recursion of [`finite_horizon_lqr`].
///
/// ```
/// use faer::{mat, Mat};
/// use lqg_control::finite_horizon_tracking;
///
/// // Scalar integrator x+ = x + u asked to follow x_ref = 1 with u_ref = 0 over 50 steps.
/// let (a, b, q, r) = (mat![[1.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
/// let qf = mat![[1.0]];
/// let x_ref = Mat::from_fn(1, 51, |_, _| 1.0);
/// let u_ref = Mat::zeros(1, 50);
/// let law = finite_horizon_tracking(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(),
///                                   qf.as_ref(), x_ref.as_ref(), u_ref.as_ref())?;
/// let (mut x, mut u) = ([0.0], [0.0]);
/// for k in 0..50 {
///     law.input(k, &x, &mut u);
///     x[0] += u[0];
/// }
/// assert!((x[0] - 1.0).abs() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn finite_horizon_tracking(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    qf: MatRef<'_, f64>,
    x_ref: MatRef<'_, f64>,
    u_ref: MatRef<'_, f64>,
) -> Result<FiniteHorizonTracking, ControlError> {
    let (n, m) = check_finite_data(a, b, q, r, qf)?;
    if x_ref.nrows() != n || x_ref.ncols() == 0 {
        return Err(ControlError::Dimension {
            name: "x_ref",
            expected: format!("{n} rows (as a) and N + 1 >= 1 columns"),
            rows: x_ref.nrows(),
            cols: x_ref.ncols(),
        });
    }
    let horizon = x_ref.ncols() - 1;
    if u_ref.nrows() != m || (u_ref.ncols() != horizon && u_ref.ncols() != horizon + 1) {
        return Err(ControlError::Dimension {
            name: "u_ref",
            expected: format!(
                "{m}x{horizon} or {m}x{} (x_ref has N + 1 = {} columns)",
                horizon + 1,
                horizon + 1
            ),
            rows: u_ref.nrows(),
            cols: u_ref.ncols(),
        });
    }
    check::finite("x_ref", x_ref)?;
    check::finite("u_ref", u_ref)?;
    let u_ref = u_ref.subcols(0, horizon);
    let (lqr, tracking) = backward(a, b, q, r, qf, horizon, Some((x_ref, u_ref)))?;
    let (feedforward, cost_to_go_linear) = tracking.expect("references given");
    Ok(FiniteHorizonTracking {
        lqr,
        feedforward,
        cost_to_go_linear,
        x_ref: x_ref.to_owned(),
        u_ref: u_ref.to_owned(),
    })
}

fn check_finite_data(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    qf: MatRef<'_, f64>,
) -> Result<(usize, usize), ControlError> {
    let (n, m) = check::lqr_data(a, b, q, r)?;
    check::shape("qf", qf, n, n, || format!("{n}x{n} (as a)"))?;
    check::finite("qf", qf)?;
    check::symmetric("qf", qf)?;
    Ok((n, m))
}

type Tracking = Option<(Mat<f64>, Mat<f64>)>;

/// The backward recursion; with references also the feedforward `v` and linear term `p`.
fn backward(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    qf: MatRef<'_, f64>,
    horizon: usize,
    refs: Option<(MatRef<'_, f64>, MatRef<'_, f64>)>,
) -> Result<(FiniteHorizonLqr, Tracking), ControlError> {
    let (n, m) = (a.nrows(), b.ncols());
    let mut gains = vec![Mat::zeros(m, n); horizon];
    let mut cost_to_go = vec![Mat::zeros(n, n); horizon + 1];
    let mut s = qf.to_owned();
    symmetrize(s.as_mut())?;
    cost_to_go[horizon] = s.clone();
    let mut v = Mat::zeros(m, horizon);
    let mut p = Mat::zeros(n, horizon + 1);
    for k in (0..horizon).rev() {
        let sb = seq::matmul(s.as_ref(), b)?;
        let mut h = r.to_owned() + seq::matmul(b.transpose(), sb.as_ref())?;
        symmetrize(h.as_mut())?;
        let llt = seq::Cholesky::new(h.as_ref()).map_err(|e| match e {
            LinalgError::NotPositiveDefinite { .. } => ControlError::NotPositiveDefinite {
                name: "r + b's(k+1)b",
            },
            e => e.into(),
        })?;
        let l = llt.solve(seq::matmul(sb.transpose(), a)?.as_ref())?;
        let ac = a.to_owned() - seq::matmul(b, l.as_ref())?;
        if let Some((x_ref, u_ref)) = refs {
            // d = A x_ref(k) + B u_ref(k) - x_ref(k+1); z = S(k+1) d + p(k+1).
            let d = seq::matmul(a, x_ref.subcols(k, 1))? + seq::matmul(b, u_ref.subcols(k, 1))?
                - x_ref.subcols(k + 1, 1);
            let z = seq::matmul(s.as_ref(), d.as_ref())? + p.as_ref().subcols(k + 1, 1);
            let vk = -llt.solve(seq::matmul(b.transpose(), z.as_ref())?.as_ref())?;
            let pk = seq::matmul(ac.transpose(), z.as_ref())?;
            v.as_mut().subcols_mut(k, 1).copy_from(&vk);
            p.as_mut().subcols_mut(k, 1).copy_from(&pk);
        }
        let mut next = q.to_owned()
            + seq::matmul(
                seq::matmul(a.transpose(), s.as_ref())?.as_ref(),
                ac.as_ref(),
            )?;
        symmetrize(next.as_mut())?;
        s = next;
        cost_to_go[k] = s.clone();
        gains[k] = l;
    }
    let tracking = refs.map(|_| (v, p));
    Ok((FiniteHorizonLqr { gains, cost_to_go }, tracking))
}

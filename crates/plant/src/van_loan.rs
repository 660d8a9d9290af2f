//! Van Loan discretization of continuous process noise and of a continuous quadratic cost:
//! $Q_d = \int_0^h e^{A\tau} G Q_c G^T e^{A^T\tau}\,d\tau$ (MATLAB `kalmd`) and
//! $\begin{bmatrix} Q_d & N_d \\ N_d^T & R_d \end{bmatrix} = \int_0^h \Phi(\tau)^T
//! \begin{bmatrix} Q & N \\ N^T & R \end{bmatrix} \Phi(\tau)\,d\tau$ (MATLAB `lqrd`).

use crate::{PlantError, check};
use faer::{Mat, MatRef};
use lqg_linalg::{expm, seq};

/// The relative asymmetry above which a weight or covariance is rejected.
const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// Checks that `q` is symmetric: $|q_{ij} - q_{ji}| \le 10^{-12} \max_{kl} |q_{kl}|$.
fn symmetric(name: &'static str, q: MatRef<'_, f64>) -> Result<(), PlantError> {
    let n = q.nrows();
    let scale = (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .fold(0.0_f64, |s, (i, j)| s.max(q[(i, j)].abs()));
    let mut worst = (0, 0, 0.0_f64);
    for j in 0..n {
        for i in j + 1..n {
            let diff = (q[(i, j)] - q[(j, i)]).abs();
            if diff > worst.2 {
                worst = (i, j, diff);
            }
        }
    }
    if worst.2 > SYMMETRY_TOLERANCE * scale {
        return Err(PlantError::NotSymmetric {
            name,
            row: worst.0,
            col: worst.1,
            difference: worst.2,
        });
    }
    Ok(())
}

/// $(X + X^T)/2$.
fn symmetrized(x: MatRef<'_, f64>) -> Mat<f64> {
    Mat::from_fn(x.nrows(), x.ncols(), |i, j| 0.5 * (x[(i, j)] + x[(j, i)]))
}

/// The covariance of the sampled process noise,
/// $Q_d = \int_0^h e^{A\tau} G Q_c G^T e^{A^T\tau}\,d\tau$, for
/// $\dot x = A x + B u + G w$ with white noise $w$ of intensity $Q_c$ sampled every
/// $h$ = `dt` (MATLAB `kalmd`'s $Q_d$; `g = None` means $G = I$).
///
/// With $F = e^{Ah}$ the sampled model is $x(k+1) = F x(k) + G_d u(k) + v(k)$ with
/// $\operatorname{cov} v(k) = Q_d$: this is the $v(k)$ of the paper's eq. (9) when the
/// disturbance is modelled in continuous time. (MATLAB `kalmd` also uses $R_d = R/h$ for
/// the measurement noise; that division is left to the caller.)
///
/// # Errors
///
/// - [`PlantError::Empty`] / [`PlantError::Dimension`] if `a` is not square and non-empty,
///   `g` is not `n x q`, or `qc` is not `q x q` (`q = n` when `g` is `None`).
/// - [`PlantError::NonFinite`] naming the first of `a`, `g`, `qc` with a NaN or infinite
///   entry; [`PlantError::SampleTime`] (named `dt`) if `dt` is not positive and finite.
/// - [`PlantError::NotSymmetric`] (named `qc`) if `qc` is not symmetric to a relative
///   $10^{-12}$ of its largest entry.
/// - [`PlantError::Linalg`] if the exponential overflows.
///
/// # Accuracy
///
/// The result is symmetric by construction. Its relative error is that of
/// [`lqg_linalg::expm`] on the $2n \times 2n$ block matrix times the growth
/// $\|e^{-Ah}\| \|e^{Ah}\|$ of the product $E_{22}^T E_{12}$, so it degrades when $Ah$ has
/// eigenvalues of large modulus (stiff models sampled slowly). On the crate's fixtures
/// ($\|Ah\| \le 4$) it agrees with 40-digit Gauss–Legendre quadrature to $10^{-13}$.
/// Positive semidefinite $Q_c$ gives positive semidefinite $Q_d$ in exact arithmetic;
/// no definiteness is checked.
///
/// # Algorithm
///
/// C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE Trans.
/// Automat. Control 23(3):395–404, 1978, Theorem 1: with
/// $E = \exp\left(\begin{bmatrix} -A & G Q_c G^T \\ 0 & A^T \end{bmatrix} h\right)$,
/// $Q_d = E_{22}^T E_{12}$, then symmetrized. One exponential of order $2n$.
///
/// # Example
///
/// For a scalar $\dot x = a x + w$, $Q_d = q_c (e^{2ah} - 1) / (2a)$:
///
/// ```
/// use faer::mat;
/// use lqg_plant::discretize_noise;
///
/// let (a, qc, h) = (-0.7_f64, 0.3_f64, 0.4_f64);
/// let qd = discretize_noise(mat![[a]].as_ref(), None, mat![[qc]].as_ref(), h)?;
/// let want = qc * (2.0 * a * h).exp_m1() / (2.0 * a);
/// assert!((qd[(0, 0)] - want).abs() < 1e-15 * want);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn discretize_noise(
    a: MatRef<'_, f64>,
    g: Option<MatRef<'_, f64>>,
    qc: MatRef<'_, f64>,
    dt: f64,
) -> Result<Mat<f64>, PlantError> {
    let n = check::square("a", a)?;
    let q = match g {
        Some(g) => {
            check::shape("g", g, n, g.ncols(), || format!("{n} rows (as a)"))?;
            g.ncols()
        }
        None => n,
    };
    let qc_expected = || {
        if g.is_some() {
            format!("{q}x{q} (g has {q} columns)")
        } else {
            format!("{q}x{q} (as a, g = i)")
        }
    };
    check::shape("qc", qc, q, q, qc_expected)?;
    check::finite("a", a)?;
    if let Some(g) = g {
        check::finite("g", g)?;
    }
    check::finite("qc", qc)?;
    check::sample_time("dt", dt)?;
    symmetric("qc", qc)?;

    let gqg = match g {
        Some(g) => seq::matmul(seq::matmul(g, qc)?.as_ref(), g.transpose())?,
        None => qc.to_owned(),
    };
    let m = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => -a[(i, j)] * dt,
        (true, false) => gqg[(i, j - n)] * dt,
        (false, false) => a[(j - n, i - n)] * dt,
        (false, true) => 0.0,
    });
    let e = expm(m.as_ref())?;
    let qd = seq::matmul(e.submatrix(n, n, n, n).transpose(), e.submatrix(0, n, n, n))?;
    Ok(symmetrized(qd.as_ref()))
}

/// The weights of the sampled-data cost
/// $\sum_k (x_k^T Q_d x_k + u_k^T R_d u_k + 2 x_k^T N_d u_k)$, which equals
/// $\int_0^\infty (x^T Q x + u^T R u + 2 x^T N u)\,dt$ exactly when $u$ is held constant
/// between samples (see [`discretize_cost`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteCost {
    /// $Q_d$, the state weight, `states x states`, symmetric.
    pub q: Mat<f64>,
    /// $R_d$, the input weight, `inputs x inputs`, symmetric.
    pub r: Mat<f64>,
    /// $N_d$, the cross weight, `states x inputs`.
    pub n: Mat<f64>,
}

/// The exact discrete equivalent of the continuous cost
/// $J = \int_0^\infty x^T Q x + u^T R u + 2 x^T N u\,dt$ for $\dot x = A x + B u$ under a
/// zero-order hold with sample time $h$ = `dt` (MATLAB `lqrd`'s $Q_d$, $R_d$, $N_d$;
/// `n = None` means $N = 0$):
///
/// $$\begin{bmatrix} Q_d & N_d \\ N_d^T & R_d \end{bmatrix} = \int_0^h \Phi(\tau)^T
/// \begin{bmatrix} Q & N \\ N^T & R \end{bmatrix} \Phi(\tau)\,d\tau, \qquad
/// \Phi(\tau) = \exp\left(\begin{bmatrix} A & B \\ 0 & 0 \end{bmatrix}\tau\right).$$
///
/// MATLAB `lqrd(A, B, Q, R, N, Ts)` then returns the `dlqr` gain of
/// ($e^{Ah}$, $\Gamma_1$, $Q_d$, $R_d$, $N_d$); with this crate that is [`c2d`](crate::c2d)
/// with [`Discretization::ZeroOrderHold`](crate::Discretization::ZeroOrderHold) followed by
/// a discrete LQR design on the returned weights.
///
/// # Errors
///
/// - [`PlantError::Empty`] / [`PlantError::Dimension`] if `a` is not square and non-empty,
///   `b` is not `n x m` with `m >= 1`, `q` not `n x n`, `r` not `m x m`, `n` not `n x m`.
/// - [`PlantError::NonFinite`] naming the first of `a`, `b`, `q`, `r`, `n` with a NaN or
///   infinite entry; [`PlantError::SampleTime`] (named `dt`) if `dt` is not positive and
///   finite.
/// - [`PlantError::NotSymmetric`] (named `q` or `r`) if a weight is not symmetric to a
///   relative $10^{-12}$ of its largest entry.
/// - [`PlantError::Linalg`] if the exponential overflows.
///
/// # Accuracy
///
/// As [`discretize_noise`]: the relative error of one exponential of order $2(n + m)$,
/// amplified by $\|e^{-\tilde A h}\|\|e^{\tilde A h}\|$; $Q_d$ and $R_d$ are symmetric by
/// construction. On the crate's fixtures it agrees with 40-digit Gauss–Legendre
/// quadrature to $10^{-13}$. No definiteness is checked: $R > 0$ gives $R_d > 0$ in exact
/// arithmetic, but the design routine must check what it needs.
///
/// # Algorithm
///
/// C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE Trans.
/// Automat. Control 23(3):395–404, 1978, Theorem 1, applied to
/// $\tilde A = \begin{bmatrix} A & B \\ 0 & 0 \end{bmatrix}$ and
/// $\tilde Q = \begin{bmatrix} Q & N \\ N^T & R \end{bmatrix}$: with
/// $E = \exp\left(\begin{bmatrix} -\tilde A^T & \tilde Q \\ 0 & \tilde A \end{bmatrix} h\right)$
/// the weight matrix is $E_{22}^T E_{12}$, symmetrized, as in MATLAB `lqrd`. One
/// exponential of order $2(n + m)$.
///
/// # Example
///
/// For $A = 0$, $B = 1$ (an integrator), $Q = 1$, $R = 0$: $Q_d = h$, $N_d = h^2/2$,
/// $R_d = h^3/3$.
///
/// ```
/// use faer::mat;
/// use lqg_plant::discretize_cost;
///
/// let h = 0.4_f64;
/// let (zero, one) = (mat![[0.0]], mat![[1.0]]);
/// let w = discretize_cost(zero.as_ref(), one.as_ref(), one.as_ref(), zero.as_ref(), None, h)?;
/// assert!((w.q[(0, 0)] - h).abs() < 1e-15);
/// assert!((w.n[(0, 0)] - h * h / 2.0).abs() < 1e-15);
/// assert!((w.r[(0, 0)] - h * h * h / 3.0).abs() < 1e-15);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn discretize_cost(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    n: Option<MatRef<'_, f64>>,
    dt: f64,
) -> Result<DiscreteCost, PlantError> {
    let ns = check::square("a", a)?;
    check::shape("b", b, ns, b.ncols(), || format!("{ns} rows (as a)"))?;
    let m = b.ncols();
    if m == 0 {
        return Err(PlantError::Empty {
            name: "b",
            what: "input",
            rows: b.nrows(),
            cols: 0,
        });
    }
    check::shape("q", q, ns, ns, || format!("{ns}x{ns} (as a)"))?;
    check::shape("r", r, m, m, || format!("{m}x{m} (b has {m} columns)"))?;
    if let Some(nn) = n {
        check::shape("n", nn, ns, m, || format!("{ns}x{m} (as b)"))?;
    }
    check::finite("a", a)?;
    check::finite("b", b)?;
    check::finite("q", q)?;
    check::finite("r", r)?;
    if let Some(nn) = n {
        check::finite("n", nn)?;
    }
    check::sample_time("dt", dt)?;
    symmetric("q", q)?;
    symmetric("r", r)?;

    let k = ns + m;
    // Ã = [[A, B], [0, 0]], Q̃ = [[Q, N], [N', R]].
    let at = |i: usize, j: usize| match (i < ns, j < ns) {
        (true, true) => a[(i, j)],
        (true, false) => b[(i, j - ns)],
        _ => 0.0,
    };
    let qt = |i: usize, j: usize| match (i < ns, j < ns) {
        (true, true) => q[(i, j)],
        (false, false) => r[(i - ns, j - ns)],
        (true, false) => n.map_or(0.0, |nn| nn[(i, j - ns)]),
        (false, true) => n.map_or(0.0, |nn| nn[(j, i - ns)]),
    };
    let big = Mat::from_fn(2 * k, 2 * k, |i, j| match (i < k, j < k) {
        (true, true) => -at(j, i) * dt,
        (true, false) => qt(i, j - k) * dt,
        (false, false) => at(i - k, j - k) * dt,
        (false, true) => 0.0,
    });
    let e = expm(big.as_ref())?;
    let w = seq::matmul(e.submatrix(k, k, k, k).transpose(), e.submatrix(0, k, k, k))?;
    let w = symmetrized(w.as_ref());
    Ok(DiscreteCost {
        q: w.submatrix(0, 0, ns, ns).to_owned(),
        r: w.submatrix(ns, ns, m, m).to_owned(),
        n: w.submatrix(0, ns, ns, m).to_owned(),
    })
}

//! Discretization of a continuous model, $x(k+1) = A_d x(k) + B_d u(k)$ from
//! $\dot x = A x + B u$ (MATLAB `c2d`).

use crate::{ContinuousStateSpace, DiscreteStateSpace, PlantError, check};
use faer::{Mat, MatMut, MatRef};
use lqg_linalg::{LinalgError, expm_into, seq};

/// How the input is held between samples (MATLAB `c2d` methods `'zoh'`, `'foh'`,
/// `'tustin'`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Discretization {
    /// Zero-order hold, $u(t) = u(k)$ on $[kh, (k+1)h)$: exact for piecewise-constant
    /// input. The method of the paper (MATLAB's default), eq. (10).
    ZeroOrderHold,
    /// First-order (triangle) hold: $u$ interpolated linearly between samples, exact for
    /// piecewise-linear input. The state is shifted, $\xi(k) = x(k) - \Gamma_2 u(k)$.
    FirstOrderHold,
    /// The bilinear (Tustin) transform $s \leftarrow \frac{2}{h}\frac{z - 1}{z + 1}$,
    /// without frequency prewarping.
    Tustin,
}

/// Discretizes a continuous model with sample time `dt` (MATLAB `c2d(sys, dt, method)`).
///
/// With $h$ = `dt`, $\Phi = e^{Ah}$, $\Gamma_1 = \int_0^h e^{A s}\,ds\,B$ and
/// $\Gamma_2 = \frac{1}{h}\int_0^h e^{A(h - s)} s\,ds\,B$:
///
/// - [`Discretization::ZeroOrderHold`]: $A_d = \Phi$, $B_d = \Gamma_1$, $C_d = C$,
///   $D_d = D$. For the helicopter, eq. (7) at $h = 0.4$ gives the paper's eq. (10)
///   ($F = A_d$, $G = B_d$).
/// - [`Discretization::FirstOrderHold`] (triangle hold, Franklin, Powell & Workman,
///   *Digital Control of Dynamic Systems*, 3rd ed., sec. 6.3.2): $A_d = \Phi$,
///   $B_d = \Gamma_1 + \Phi\Gamma_2 - \Gamma_2$, $C_d = C$, $D_d = D + C\Gamma_2$; the
///   discrete state is $x(k) - \Gamma_2 u(k)$. Same matrices as MATLAB and Octave.
/// - [`Discretization::Tustin`]: with $M = I - A h/2$,
///   $A_d = M^{-1}(I + A h/2)$, $B_d = \sqrt{h}\,M^{-1}B$, $C_d = \sqrt{h}\,C M^{-1}$,
///   $D_d = D + \frac{h}{2} C M^{-1} B$. This is the balanced split of MATLAB and Octave
///   (SLICOT `AB04MD`); scipy's `cont2discrete(..., 'bilinear')` puts the whole factor $h$
///   in $B_d$ and none in $C_d$, a different state basis of the same transfer function.
///
/// # Errors
///
/// - [`PlantError::SampleTime`] (named `dt`) if `dt` is not positive and finite.
/// - [`PlantError::Singular`] (named `i - a dt/2`) for [`Discretization::Tustin`] if
///   $A$ has an eigenvalue at (or numerically near) $2/h$, so that $M$ is singular:
///   reciprocal condition number of $M$ at most $n u$, $u = 2^{-53}$.
/// - [`PlantError::Linalg`] if the exponential overflows ($\|A h\|$ far too large).
///
/// # Accuracy
///
/// ZOH and FOH inherit the accuracy of [`lqg_linalg::expm`] on the augmented matrix: a
/// relative error of a small multiple of $\kappa_{\exp} u$; on the paper's helicopter the
/// ZOH matrices match a 50-digit mpmath reference to $10^{-15}$ and the tests require
/// $10^{-12}$. Tustin is a linear solve with $M$: relative error of order $\kappa(M) u$.
///
/// # Algorithm
///
/// ZOH: one exponential of $\begin{bmatrix} A & B \\ 0 & 0 \end{bmatrix} h$, whose top
/// blocks are $[\Phi, \Gamma_1]$. FOH: one exponential of
/// $\begin{bmatrix} A & B & 0 \\ 0 & 0 & I/h \\ 0 & 0 & 0 \end{bmatrix} h$, whose top blocks
/// are $[\Phi, \Gamma_1, \Gamma_2]$ (C. F. Van Loan, "Computing integrals involving the
/// matrix exponential", IEEE Trans. Automat. Control 23(3):395–404, 1978). Tustin: the
/// singular values of $M$ (conditioning check), then one LU factorization of $M$
/// and the solves $M X = I + A h/2$, $M X = B$, $X M = C$.
///
/// # Example
///
/// A scalar plant $\dot x = a x + b u$ under ZOH gives $a_d = e^{ah}$,
/// $b_d = (e^{ah} - 1) b / a$:
///
/// ```
/// use faer::mat;
/// use lqg_plant::{c2d, ContinuousStateSpace, Discretization};
///
/// let (a, b, h) = (-0.5_f64, 2.0_f64, 0.1_f64);
/// let sys = ContinuousStateSpace::new(mat![[a]], mat![[b]], mat![[1.0]], None)?;
/// let d = c2d(&sys, h, Discretization::ZeroOrderHold)?;
/// assert!((d.a()[(0, 0)] - (a * h).exp()).abs() < 1e-15);
/// assert!((d.b()[(0, 0)] - (a * h).exp_m1() / a * b).abs() < 1e-15);
/// assert_eq!(d.dt(), h);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn c2d(
    sys: &ContinuousStateSpace,
    dt: f64,
    method: Discretization,
) -> Result<DiscreteStateSpace, PlantError> {
    check::sample_time("dt", dt)?;
    let (n, m) = (sys.states(), sys.inputs());
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    match method {
        Discretization::ZeroOrderHold => {
            let aug = |i: usize, j: usize| match (i < n, j < n) {
                (true, true) => a[(i, j)] * dt,
                (true, false) => b[(i, j - n)] * dt,
                _ => 0.0,
            };
            let (ad, bd) = with_exponential(n + m, aug, |e| {
                (
                    e.submatrix(0, 0, n, n).to_owned(),
                    e.submatrix(0, n, n, m).to_owned(),
                )
            })?;
            DiscreteStateSpace::new(ad, bd, c.to_owned(), Some(d.to_owned()), dt)
        }
        Discretization::FirstOrderHold => {
            let k = n + 2 * m;
            let aug = |i: usize, j: usize| {
                if i < n && j < n {
                    a[(i, j)] * dt
                } else if i < n && j < n + m {
                    b[(i, j - n)] * dt
                } else if (n..n + m).contains(&i) && j == i + m {
                    // (I / dt) * dt
                    1.0
                } else {
                    0.0
                }
            };
            let (phi, bd, dd) = with_exponential(k, aug, |e| {
                let phi = e.submatrix(0, 0, n, n);
                let gamma1 = e.submatrix(0, n, n, m);
                let gamma2 = e.submatrix(0, n + m, n, m);
                Ok::<_, LinalgError>((
                    phi.to_owned(),
                    gamma1 + seq::matmul(phi, gamma2)? - gamma2,
                    d + seq::matmul(c, gamma2)?,
                ))
            })??;
            DiscreteStateSpace::new(phi, bd, c.to_owned(), Some(dd), dt)
        }
        Discretization::Tustin => tustin(a, b, c, d, dt),
    }
}

/// Orders up to which [`with_exponential`] keeps the augmented matrix and its exponential
/// on the stack (`lqg_linalg::expm_into` allocates nothing up to order 8).
const STACK_ORDER: usize = 8;

/// `f(e^M)` for the `k x k` matrix `M` with entries `entry(i, j)`. Up to order
/// [`STACK_ORDER`] both matrices live in arrays on the stack, so that the exponential
/// costs no allocation (the paper's ZOH: 5 x 5); above it, in two vectors.
fn with_exponential<T>(
    k: usize,
    entry: impl Fn(usize, usize) -> f64,
    f: impl FnOnce(MatRef<'_, f64>) -> T,
) -> Result<T, PlantError> {
    let mut stack = [0.0; 2 * STACK_ORDER * STACK_ORDER];
    let mut heap = Vec::new();
    let buf = if k <= STACK_ORDER {
        &mut stack[..2 * k * k]
    } else {
        heap.resize(2 * k * k, 0.0);
        &mut heap[..]
    };
    let (m, e) = buf.split_at_mut(k * k);
    for (j, col) in m.chunks_exact_mut(k.max(1)).enumerate() {
        for (i, x) in col.iter_mut().enumerate() {
            *x = entry(i, j);
        }
    }
    let mut e = MatMut::from_column_major_slice_mut(e, k, k);
    expm_into(MatRef::from_column_major_slice(m, k, k), e.as_mut())?;
    Ok(f(e.as_ref()))
}

/// The Tustin transform, balanced as in MATLAB / Octave (see [`c2d`]).
fn tustin(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    d: MatRef<'_, f64>,
    dt: f64,
) -> Result<DiscreteStateSpace, PlantError> {
    let n = a.nrows();
    let half = 0.5 * dt;
    let eye = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
    let minus = Mat::from_fn(n, n, |i, j| eye(i, j) - half * a[(i, j)]);
    let plus = Mat::from_fn(n, n, |i, j| eye(i, j) + half * a[(i, j)]);
    let name = "i - a dt/2";
    let sv = seq::singular_values(minus.as_ref()).map_err(|_| PlantError::Svd { name })?;
    let (smax, smin) = (sv[0], sv[n - 1]);
    let reciprocal_condition = if smax > 0.0 { smin / smax } else { 0.0 };
    if !(reciprocal_condition > n as f64 * f64::EPSILON) {
        return Err(PlantError::Singular {
            name,
            reciprocal_condition,
            hint: "a has an eigenvalue at or near 2/dt; choose another dt or method",
        });
    }
    let lu = seq::Lu::new(minus.as_ref())?;
    let ad = lu.solve(plus.as_ref())?;
    let minv_b = lu.solve(b)?;
    let c_minv = lu.rsolve(c)?;
    let sqrt_dt = dt.sqrt();
    let bd = &minv_b * sqrt_dt;
    let cd = &c_minv * sqrt_dt;
    let dd = d + seq::matmul(c, minv_b.as_ref())? * half;
    DiscreteStateSpace::new(ad, bd, cd, Some(dd), dt)
}

//! The steady-state filtering observer of paper eqs. (12)-(13):
//! $\hat x(k) = \bar x(k) + M (y(k) - C \bar x(k))$, $\bar x(k+1) = F \hat x(k) + G u(k)$.

use crate::dense::{
    Start, feedback_law, feedback_law_general, gemv_acc, gemv_fixed, gemv_slice, load, to_vec,
};
use crate::{Dlqe, EstimationError, Observer, check};
use faer::MatRef;

/// Model and gain shapes shared by the steady-state observers, validated once.
pub(crate) struct Shapes {
    pub n: usize,
    pub m: usize,
    pub p: usize,
}

/// Validates `f` (`n x n`), `g` (`n x m`, `m` may be 0), `c` (`p x n`), the gain (`n x p`,
/// named `gain_name`) and `x0` (length `n`).
pub(crate) fn validate(
    f: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    gain_name: &'static str,
    gain: MatRef<'_, f64>,
    x0: &[f64],
) -> Result<Shapes, EstimationError> {
    let n = check::square("f", f)?;
    check::finite("f", f)?;
    let m = check::rows("g", g, n, "rows: the states of f")?;
    check::finite("g", g)?;
    let p = check::columns("c", c, n, "outputs x states of f")?;
    check::finite("c", c)?;
    check::shape(gain_name, gain, n, p, "states of f x outputs of c")?;
    check::finite(gain_name, gain)?;
    check::vector("x0", x0, n, "states of f")?;
    Ok(Shapes { n, m, p })
}

/// A per-step kernel of an observer, chosen once at construction: a copy specialized for
/// the model's orders when they are small, the general loops otherwise.
pub(crate) type Kernel<T> = fn(&mut T, &[f64]);

/// The fused kernel of [`Observer::step_feedback`]: `(observer, y, u0, k, u)`.
pub(crate) type FeedbackKernel<T> = fn(&mut T, &[f64], &[f64], &[f64], &mut [f64]);

/// The panic of a `step_feedback` with a wrong length (out of line: the check is on every
/// step).
#[cold]
#[inline(never)]
pub(crate) fn feedback_lengths(
    p: usize,
    m: usize,
    mn: usize,
    y: &[f64],
    u0: &[f64],
    k: &[f64],
    u: &[f64],
) -> ! {
    panic!(
        "step_feedback: expected lengths y {p}, u0 {m}, k {mn}, u {m}; found {}, {}, {}, {}",
        y.len(),
        u0.len(),
        k.len(),
        u.len()
    )
}

/// Panics unless `v` has length `expected`: the per-step contract of [`Observer`].
#[inline]
pub(crate) fn expect_len(name: &str, v: &[f64], expected: usize) {
    assert!(
        v.len() == expected,
        "{name}: expected length {expected}, found {}",
        v.len()
    );
}

/// The [`Observer`] implementation the two steady-state observers share: the same
/// fields (`n`, `m`, `p`, `mn`, `estimate`, `innovation` and the three kernels picked in
/// `new`), the same length checks, the same dispatch. `prediction` names the field that
/// holds $\bar x$ (the predictive observer's estimate is its prediction); `reset` runs
/// before `estimate` is set and the innovation cleared.
macro_rules! steady_state_observer {
    ($ty:ty, prediction: $pred:ident, reset: |$s:ident, $x0:ident| $reset:block) => {
        impl Observer for $ty {
            fn states(&self) -> usize {
                self.n
            }
            fn outputs(&self) -> usize {
                self.p
            }
            fn inputs(&self) -> usize {
                self.m
            }
            /// # Panics
            /// When `y` does not have length [`outputs`](Observer::outputs).
            #[inline]
            fn correct(&mut self, y: &[f64]) {
                $crate::filtering::expect_len("y", y, self.p);
                let kernel = self.correct_kernel;
                kernel(self, y);
            }
            /// # Panics
            /// When `u` does not have length [`inputs`](Observer::inputs).
            #[inline]
            fn predict(&mut self, u: &[f64]) {
                $crate::filtering::expect_len("u", u, self.m);
                let kernel = self.predict_kernel;
                kernel(self, u);
            }
            /// Correction, $u = u_0 - K \hat x$ and prediction in one kernel (the same
            /// bits as the three calls).
            ///
            /// # Panics
            /// When `y`, `u0`, `k` or `u` has the wrong length.
            #[inline]
            fn step_feedback(&mut self, y: &[f64], u0: &[f64], k: &[f64], u: &mut [f64]) {
                // One test for the four lengths (nonzero when any differs).
                let wrong = (y.len() ^ self.p)
                    | (u.len() ^ self.m)
                    | (u0.len() ^ self.m)
                    | (k.len() ^ self.mn);
                if wrong != 0 {
                    $crate::filtering::feedback_lengths(self.p, self.m, self.mn, y, u0, k, u);
                }
                let kernel = self.feedback_kernel;
                kernel(self, y, u0, k, u);
            }
            fn estimate(&self) -> &[f64] {
                &self.estimate
            }
            fn prediction(&self) -> &[f64] {
                &self.$pred
            }
            fn innovation(&self) -> &[f64] {
                &self.innovation
            }
            /// Sets the estimate (and prediction) to `x0` and the innovation to zero.
            ///
            /// # Panics
            /// When `x0` does not have length [`states`](Observer::states).
            fn reset(&mut self, x0: &[f64]) {
                $crate::filtering::expect_len("x0", x0, self.n);
                {
                    let $s = &mut *self;
                    let $x0 = x0;
                    $reset
                }
                self.estimate.copy_from_slice(x0);
                self.innovation.fill(0.0);
            }
        }
    };
}
pub(crate) use steady_state_observer;

/// The steady-state Kalman filtering observer of paper eqs. (12)-(13) (MATLAB: the
/// "current" estimator of `kalman`, `estim(sys, L, 'current')` form):
///
/// $$\hat x(k) = \bar x(k) + M\,(y(k) - C \bar x(k)), \qquad
///   \bar x(k+1) = F \hat x(k) + G u(k),$$
///
/// with the filter gain $M$ of [`dlqe`](crate::dlqe) ([`Dlqe::filter_gain`], paper
/// eq. 17). [`estimate`](Observer::estimate) is $\hat x(k)$, which already uses $y(k)$;
/// [`prediction`](Observer::prediction) is $\bar x(k)$.
///
/// # Accuracy
/// With the model exact and no noise the estimation error obeys
/// $\bar e(k+1) = (F - F M C)\,\bar e(k)$ and decays like the estimator eigenvalues
/// ([`Dlqe::estimator_eigenvalues`]); the recursion itself adds only rounding.
///
/// # Algorithm
/// Matrices are copied once into contiguous column-major vectors; each step is plain
/// matrix-vector loops into preallocated buffers. For up to 8 states and up to 3 outputs
/// and inputs, [`new`](Self::new) picks copies of the step compiled for those orders
/// (unrolled, no loop control or per-call size dispatch; same operations, same bits).
/// Allocation-free by construction:
/// [`correct`](Observer::correct) and [`predict`](Observer::predict) write only into
/// vectors sized in [`new`](Self::new).
///
/// ```
/// use faer::mat;
/// use lqg_estimation::{dlqe, FilteringObserver, Observer};
///
/// let (f, g, c) = (mat![[0.5]], mat![[1.0]], mat![[1.0]]);
/// let k = dlqe(f.as_ref(), None, c.as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), None)?;
/// let mut obs = FilteringObserver::from_dlqe(f.as_ref(), g.as_ref(), c.as_ref(), &k, &[3.0])?;
/// let mut x = 0.0; // the true state
/// for _ in 0..60 {
///     obs.correct(&[x]);
///     x = 0.5 * x + 1.0;
///     obs.predict(&[1.0]);
/// }
/// assert!((obs.prediction()[0] - x).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct FilteringObserver {
    n: usize,
    m: usize,
    p: usize,
    f: Vec<f64>,
    g: Vec<f64>,
    c: Vec<f64>,
    gain: Vec<f64>,
    prediction: Vec<f64>,
    estimate: Vec<f64>,
    innovation: Vec<f64>,
    correct_kernel: Kernel<Self>,
    predict_kernel: Kernel<Self>,
    feedback_kernel: FeedbackKernel<Self>,
    /// `m * n`, the length of the gain of [`Observer::step_feedback`].
    mn: usize,
}

/// Eqs. (12), the feedback law and (13) for `N` states, `P` outputs and `M` inputs, in
/// registers: the operations of [`correct_fixed`], [`feedback_law`] and
/// [`predict_fixed`] in their order, stored once at the end.
fn feedback_fixed<const N: usize, const P: usize, const M: usize>(
    o: &mut FilteringObserver,
    y: &[f64],
    u0: &[f64],
    k: &[f64],
    u: &mut [f64],
) {
    let xbar = load::<N>(&o.prediction);
    let mut nu = load::<P>(y);
    gemv_acc::<P, N>(&mut nu, &o.c, &xbar, -1.0);
    let mut xhat = xbar;
    gemv_acc::<N, P>(&mut xhat, &o.gain, &nu, 1.0);
    let v = feedback_law::<N, M>(&load::<M>(u0), k, &xhat);
    let mut next = [0.0; N];
    gemv_acc::<N, N>(&mut next, &o.f, &xhat, 1.0);
    gemv_acc::<N, M>(&mut next, &o.g, &v, 1.0);
    o.innovation[..P].copy_from_slice(&nu);
    o.estimate[..N].copy_from_slice(&xhat);
    o.prediction[..N].copy_from_slice(&next);
    u[..M].copy_from_slice(&v);
}

/// [`Observer::step_feedback`], any orders.
fn feedback_general(o: &mut FilteringObserver, y: &[f64], u0: &[f64], k: &[f64], u: &mut [f64]) {
    correct_general(o, y);
    feedback_law_general(u, u0, k, &o.estimate);
    predict_general(o, u);
}

/// Eq. (12) for `N` states and `P` outputs.
fn correct_fixed<const N: usize, const P: usize>(o: &mut FilteringObserver, y: &[f64]) {
    gemv_fixed::<P, N>(&mut o.innovation, Start::From(y), &o.c, &o.prediction, -1.0);
    gemv_fixed::<N, P>(
        &mut o.estimate,
        Start::From(&o.prediction),
        &o.gain,
        &o.innovation,
        1.0,
    );
}

/// Eq. (12), any orders.
fn correct_general(o: &mut FilteringObserver, y: &[f64]) {
    gemv_slice(&mut o.innovation, Start::From(y), &o.c, &o.prediction, -1.0);
    gemv_slice(
        &mut o.estimate,
        Start::From(&o.prediction),
        &o.gain,
        &o.innovation,
        1.0,
    );
}

/// Eq. (13) for `N` states and `M` inputs.
fn predict_fixed<const N: usize, const M: usize>(o: &mut FilteringObserver, u: &[f64]) {
    gemv_fixed::<N, N>(&mut o.prediction, Start::Zero, &o.f, &o.estimate, 1.0);
    gemv_fixed::<N, M>(&mut o.prediction, Start::Keep, &o.g, u, 1.0);
}

/// Eq. (13), any orders.
fn predict_general(o: &mut FilteringObserver, u: &[f64]) {
    gemv_slice(&mut o.prediction, Start::Zero, &o.f, &o.estimate, 1.0);
    gemv_slice(&mut o.prediction, Start::Keep, &o.g, u, 1.0);
}

impl FilteringObserver {
    /// Builds the observer of eqs. (12)-(13) for $x(k+1) = F x(k) + G u(k)$,
    /// $y(k) = C x(k)$ with filter gain `m` ($M$, `n x p`) and initial prediction
    /// `x0_prediction` ($\bar x(0)$, length `n`). `g` may have zero columns (no input).
    ///
    /// # Errors
    /// [`EstimationError::Dimension`] (`f` not square, `g` without the rows of `f`, `c`
    /// without its columns, `m` not `n x p`), [`EstimationError::VectorLength`] (`x0`),
    /// [`EstimationError::NonFinite`] (any entry).
    pub fn new(
        f: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        c: MatRef<'_, f64>,
        m: MatRef<'_, f64>,
        x0_prediction: &[f64],
    ) -> Result<Self, EstimationError> {
        let s = validate(f, g, c, "m", m, x0_prediction)?;
        let correct_kernel =
            fixed_kernel!(Kernel<Self>, correct_fixed, s.n, s.p, [1 2 3 4 5 6 7 8], [1 2 3])
                .unwrap_or(correct_general);
        let predict_kernel =
            fixed_kernel!(Kernel<Self>, predict_fixed, s.n, s.m, [1 2 3 4 5 6 7 8], [0 1 2 3])
                .unwrap_or(predict_general);
        let feedback_kernel = fixed_kernel3!(FeedbackKernel<Self>, feedback_fixed, s.n, s.p, s.m, [1 2 3 4 5 6 7 8], [1 2 3], [1 2 3])
            .unwrap_or(feedback_general);
        Ok(Self {
            n: s.n,
            m: s.m,
            p: s.p,
            f: to_vec(f),
            g: to_vec(g),
            c: to_vec(c),
            gain: to_vec(m),
            prediction: x0_prediction.to_vec(),
            estimate: x0_prediction.to_vec(),
            innovation: vec![0.0; s.p],
            correct_kernel,
            predict_kernel,
            feedback_kernel,
            mn: s.m * s.n,
        })
    }

    /// [`new`](Self::new) with the filter gain $M$ of a [`Dlqe`] design
    /// ([`Dlqe::filter_gain`]).
    ///
    /// # Errors
    /// Those of [`new`](Self::new).
    pub fn from_dlqe(
        f: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        c: MatRef<'_, f64>,
        design: &Dlqe,
        x0_prediction: &[f64],
    ) -> Result<Self, EstimationError> {
        Self::new(f, g, c, design.filter_gain.as_ref(), x0_prediction)
    }

    /// The filter gain $M$, `n x p`.
    pub fn gain(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.gain, self.n, self.p)
    }
}

steady_state_observer!(FilteringObserver, prediction: prediction, reset: |o, x0| {
    o.prediction.copy_from_slice(x0);
});

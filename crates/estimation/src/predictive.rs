//! The steady-state predictive (one-sample-delayed) observer
//! $\hat x(k+1) = F \hat x(k) + G u(k) + L (y(k) - C \hat x(k))$.

use crate::dense::{
    Start, feedback_law, feedback_law_general, gemv_acc, gemv_fixed, gemv_slice, load, to_vec,
};
use crate::filtering::{FeedbackKernel, Kernel, steady_state_observer, validate};
use crate::{Dlqe, EstimationError, Observer};
use faer::MatRef;

/// The steady-state predictive observer (python-control's `dlqe` form, MATLAB
/// `kalman`'s "delayed" estimator, `estim(sys, L, 'delayed')`):
///
/// $$\hat x(k+1) = F \hat x(k) + G u(k) + L\,(y(k) - C \hat x(k)),$$
///
/// with the predictor gain $L$ of [`dlqe`](crate::dlqe) ([`Dlqe::predictor_gain`],
/// $L = F M$ without noise cross-covariance). [`estimate`](Observer::estimate) and
/// [`prediction`](Observer::prediction) are both $\hat x(k \mid k-1)$: the estimate is one
/// sample behind the measurement. With $L = F M$ it equals the prediction $\bar x(k)$ of a
/// [`FilteringObserver`](crate::FilteringObserver) with gain $M$ fed the same data.
///
/// # Accuracy
/// With the model exact and no noise the error obeys $e(k+1) = (F - L C)\,e(k)$.
///
/// # Algorithm
/// Column-major copies of the matrices, plain loops, preallocated buffers: allocation-free
/// by construction. For up to 8 states and up to 3 outputs and inputs the step runs in
/// copies compiled for those orders, picked in [`new`](Self::new) (same operations, same
/// bits). [`correct`](Observer::correct) only forms the innovation;
/// [`predict`](Observer::predict) applies the whole update.
///
/// ```
/// use faer::mat;
/// use lqg_estimation::{dlqe, Observer, PredictiveObserver};
///
/// let (f, g, c) = (mat![[0.5]], mat![[1.0]], mat![[1.0]]);
/// let k = dlqe(f.as_ref(), None, c.as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), None)?;
/// let mut obs = PredictiveObserver::from_dlqe(f.as_ref(), g.as_ref(), c.as_ref(), &k, &[3.0])?;
/// let mut x = 0.0;
/// for _ in 0..60 {
///     obs.correct(&[x]);
///     x = 0.5 * x + 1.0;
///     obs.predict(&[1.0]);
/// }
/// assert!((obs.estimate()[0] - x).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct PredictiveObserver {
    n: usize,
    m: usize,
    p: usize,
    f: Vec<f64>,
    g: Vec<f64>,
    c: Vec<f64>,
    gain: Vec<f64>,
    estimate: Vec<f64>,
    next: Vec<f64>,
    innovation: Vec<f64>,
    correct_kernel: Kernel<Self>,
    predict_kernel: Kernel<Self>,
    feedback_kernel: FeedbackKernel<Self>,
    /// `m * n`, the length of the gain of [`Observer::step_feedback`].
    mn: usize,
}

/// The innovation, the feedback law and the prediction for `N` states, `P` outputs and
/// `M` inputs in registers: the operations of [`correct_fixed`], [`feedback_law`] and
/// [`predict_fixed`] in their order, stored once at the end.
fn feedback_fixed<const N: usize, const P: usize, const M: usize>(
    o: &mut PredictiveObserver,
    y: &[f64],
    u0: &[f64],
    k: &[f64],
    u: &mut [f64],
) {
    let xhat = load::<N>(&o.estimate);
    let mut nu = load::<P>(y);
    gemv_acc::<P, N>(&mut nu, &o.c, &xhat, -1.0);
    let v = feedback_law::<N, M>(&load::<M>(u0), k, &xhat);
    let mut next = [0.0; N];
    gemv_acc::<N, N>(&mut next, &o.f, &xhat, 1.0);
    gemv_acc::<N, M>(&mut next, &o.g, &v, 1.0);
    gemv_acc::<N, P>(&mut next, &o.gain, &nu, 1.0);
    o.innovation[..P].copy_from_slice(&nu);
    o.next[..N].copy_from_slice(&xhat);
    o.estimate[..N].copy_from_slice(&next);
    u[..M].copy_from_slice(&v);
}

/// [`Observer::step_feedback`], any orders.
fn feedback_general(o: &mut PredictiveObserver, y: &[f64], u0: &[f64], k: &[f64], u: &mut [f64]) {
    correct_general(o, y);
    feedback_law_general(u, u0, k, &o.estimate);
    predict_general(o, u);
}

/// $\nu = y - C \hat x$ for `N` states and `P` outputs.
fn correct_fixed<const N: usize, const P: usize>(o: &mut PredictiveObserver, y: &[f64]) {
    gemv_fixed::<P, N>(&mut o.innovation, Start::From(y), &o.c, &o.estimate, -1.0);
}

/// $\nu = y - C \hat x$, any orders.
fn correct_general(o: &mut PredictiveObserver, y: &[f64]) {
    gemv_slice(&mut o.innovation, Start::From(y), &o.c, &o.estimate, -1.0);
}

/// $\hat x^+ = F \hat x + G u + L \nu$ for `N` states and `M` inputs (`P` outputs).
fn predict_fixed<const N: usize, const M: usize, const P: usize>(
    o: &mut PredictiveObserver,
    u: &[f64],
) {
    gemv_fixed::<N, N>(&mut o.next, Start::Zero, &o.f, &o.estimate, 1.0);
    gemv_fixed::<N, M>(&mut o.next, Start::Keep, &o.g, u, 1.0);
    gemv_fixed::<N, P>(&mut o.next, Start::Keep, &o.gain, &o.innovation, 1.0);
    std::mem::swap(&mut o.estimate, &mut o.next);
}

/// The prediction for `N` states and `M` inputs, any number of outputs.
fn predict_general_outputs<const N: usize, const M: usize>(o: &mut PredictiveObserver, u: &[f64]) {
    gemv_fixed::<N, N>(&mut o.next, Start::Zero, &o.f, &o.estimate, 1.0);
    gemv_fixed::<N, M>(&mut o.next, Start::Keep, &o.g, u, 1.0);
    gemv_slice(&mut o.next, Start::Keep, &o.gain, &o.innovation, 1.0);
    std::mem::swap(&mut o.estimate, &mut o.next);
}

/// The prediction, any orders.
fn predict_general(o: &mut PredictiveObserver, u: &[f64]) {
    gemv_slice(&mut o.next, Start::Zero, &o.f, &o.estimate, 1.0);
    gemv_slice(&mut o.next, Start::Keep, &o.g, u, 1.0);
    gemv_slice(&mut o.next, Start::Keep, &o.gain, &o.innovation, 1.0);
    std::mem::swap(&mut o.estimate, &mut o.next);
}

impl PredictiveObserver {
    /// Builds the predictive observer for $x(k+1) = F x(k) + G u(k)$, $y(k) = C x(k)$
    /// with predictor gain `l` ($L$, `n x p`) and initial estimate `x0`
    /// ($\hat x(0 \mid -1)$, length `n`). `g` may have zero columns (no input).
    ///
    /// # Errors
    /// [`EstimationError::Dimension`] (`f` not square, `g` without the rows of `f`, `c`
    /// without its columns, `l` not `n x p`), [`EstimationError::VectorLength`] (`x0`),
    /// [`EstimationError::NonFinite`] (any entry).
    pub fn new(
        f: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        c: MatRef<'_, f64>,
        l: MatRef<'_, f64>,
        x0: &[f64],
    ) -> Result<Self, EstimationError> {
        let s = validate(f, g, c, "l", l, x0)?;
        let correct_kernel =
            fixed_kernel!(Kernel<Self>, correct_fixed, s.n, s.p, [1 2 3 4 5 6 7 8], [1 2 3])
                .unwrap_or(correct_general);
        let predict_kernel = match s.p {
            1 => fixed_kernel!(Kernel<Self>, predict_p1, s.n, s.m, [1 2 3 4 5 6 7 8], [0 1 2 3]),
            2 => fixed_kernel!(Kernel<Self>, predict_p2, s.n, s.m, [1 2 3 4 5 6 7 8], [0 1 2 3]),
            3 => fixed_kernel!(Kernel<Self>, predict_p3, s.n, s.m, [1 2 3 4 5 6 7 8], [0 1 2 3]),
            _ => None,
        }
        .or(fixed_kernel!(Kernel<Self>, predict_general_outputs, s.n, s.m, [1 2 3 4 5 6 7 8], [0 1 2 3]))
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
            gain: to_vec(l),
            estimate: x0.to_vec(),
            next: vec![0.0; s.n],
            innovation: vec![0.0; s.p],
            correct_kernel,
            predict_kernel,
            feedback_kernel,
            mn: s.m * s.n,
        })
    }

    /// [`new`](Self::new) with the predictor gain $L$ of a [`Dlqe`] design
    /// ([`Dlqe::predictor_gain`]).
    ///
    /// # Errors
    /// Those of [`new`](Self::new).
    pub fn from_dlqe(
        f: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        c: MatRef<'_, f64>,
        design: &Dlqe,
        x0: &[f64],
    ) -> Result<Self, EstimationError> {
        Self::new(f, g, c, design.predictor_gain.as_ref(), x0)
    }

    /// The predictor gain $L$, `n x p`.
    pub fn gain(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.gain, self.n, self.p)
    }
}

steady_state_observer!(PredictiveObserver, prediction: estimate, reset: |_o, _x0| {});

/// [`predict_fixed`] for one, two or three outputs, as a two-parameter kernel for
/// `fixed_kernel!`.
fn predict_p1<const N: usize, const M: usize>(o: &mut PredictiveObserver, u: &[f64]) {
    predict_fixed::<N, M, 1>(o, u)
}
fn predict_p2<const N: usize, const M: usize>(o: &mut PredictiveObserver, u: &[f64]) {
    predict_fixed::<N, M, 2>(o, u)
}
fn predict_p3<const N: usize, const M: usize>(o: &mut PredictiveObserver, u: &[f64]) {
    predict_fixed::<N, M, 3>(o, u)
}

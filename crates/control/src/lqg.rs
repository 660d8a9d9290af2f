//! The LQG servo controller: an observer and the servo law
//! $u(k) = u_{ref} - L (\hat x(k) - x_{ref})$ (paper eqs. 12-13, 19).

use crate::{ControlError, ServoMap, check};
use faer::{Mat, MatRef};
use lqg_estimation::Observer;

/// A discrete LQG servo controller: an [`Observer`] composed with the state-feedback law
///
/// $$u(k) = u_{ref} - L\,(\hat x(k) - x_{ref}), \qquad
/// [x_{ref}; u_{ref}] = T\,r(k),$$
///
/// where $L$ is a state-feedback gain (e.g. [`dlqr`](crate::dlqr)'s $K$, the paper's eq.
/// 23), $T$ the [`ServoMap`] of the servo equations and $\hat x(k)$ the observer's
/// [`estimate`](Observer::estimate). For $r = 0$ this is the paper's eq. (19),
/// $u(k) = -L \hat x(k)$, with the filtering observer of eqs. (12)-(13).
///
/// MATLAB: `lqg(sys, QXU, QWV)` builds the regulator, `lqgtrack` a tracker with integral
/// action; this type is the servo-target (feedforward) tracker of the paper, with the
/// observer of your choice.
///
/// Each [`step`](Self::step) does, in order: `observer.correct(y)`, the law above, and
/// `observer.predict(u)` with the input actually applied, so the estimate stays unbiased
/// whatever the reference; all three through one
/// [`Observer::step_feedback`] with $u_0 = N_r r$ and $K = L$.
#[derive(Clone, Debug)]
pub struct Lqg<O> {
    observer: O,
    /// $L$, `m x n`, row-major.
    gain: Vec<f64>,
    /// $N_r = N_u + L N_x$, `m x p`, row-major: $u = N_r r - L \hat x$.
    feedforward: Vec<f64>,
    /// $N_r r$ for the reference set by [`Lqg::set_reference`].
    fixed: Vec<f64>,
    servo: ServoMap,
    u: Vec<f64>,
    /// $N_r r$ of the last [`step`](Self::step) (general orders only).
    u0: Vec<f64>,
    /// The body of [`step`](Self::step), picked once in [`new`](Self::new).
    kernel: StepKernel<O>,
}

/// The body of [`Lqg::step`]: `(controller, y, r)`, writing `u`.
type StepKernel<O> = fn(&mut Lqg<O>, &[f64], &[f64]);

/// [`Lqg::step`] for `R` references and `M` inputs: $u_0 = N_r r$ with the loops
/// unrolled, then the observer's [`Observer::step_feedback`] (fused for small orders by
/// the steady-state observers). Callgrind, one `lqg_step/paper`: 412 instructions with
/// the runtime-sized law and separate observer calls, see `docs/performance.md`. The
/// same operations in the same order as [`step_general`], so the same bits.
fn step_fixed<O: Observer, const R: usize, const M: usize>(s: &mut Lqg<O>, y: &[f64], r: &[f64]) {
    assert_eq!(r.len(), R, "r: wrong length");
    let ff = &s.feedforward[..M * R];
    let mut u0 = [0.0; M];
    for i in 0..M {
        let mut acc = 0.0;
        for j in 0..R {
            acc += ff[i * R + j] * r[j];
        }
        u0[i] = acc;
    }
    s.observer.step_feedback(y, &u0, &s.gain, &mut s.u);
}

/// [`Lqg::step`] for any orders.
fn step_general<O: Observer>(s: &mut Lqg<O>, y: &[f64], r: &[f64]) {
    let p = s.servo.references();
    assert_eq!(r.len(), p, "r: wrong length");
    // Rows of the feedforward: p >= 1 entries, guaranteed by `new`.
    for (u0, ff) in s.u0.iter_mut().zip(s.feedforward.chunks_exact(p)) {
        let mut acc = 0.0;
        for (a, b) in ff.iter().zip(r) {
            acc += a * b;
        }
        *u0 = acc;
    }
    s.observer.step_feedback(y, &s.u0, &s.gain, &mut s.u);
}

impl<O: Observer> Lqg<O> {
    /// Composes `observer`, the gain `gain` ($L$, `m x n`) and the servo map `servo`.
    ///
    /// # Errors
    /// - [`ControlError::Dimension`]: `gain` is not `m x n` for the observer's `n`
    ///   states and `m` inputs, or `servo` was built for another `n` or `m`;
    /// - [`ControlError::NonFinite`]: an entry of `gain`.
    ///
    /// # Accuracy
    /// Stores $L$ and $N_r = N_u + L N_x$; the law $N_r r - L \hat x$ equals
    /// $u_{ref} - L(\hat x - x_{ref})$ up to rounding (a few ulps of $|L|\,|x_{ref}|$).
    ///
    /// # Algorithm
    /// One `m x n` by `n x p` product at construction; no allocation after it. For up to
    /// 3 references and inputs, [`step`](Self::step) runs a copy compiled for those
    /// orders, chosen here once; the observer part is [`Observer::step_feedback`], which
    /// the steady-state observers fuse for up to 8 states (same operations, same bits).
    ///
    /// ```
    /// # use lqg_estimation::Observer;
    /// # #[derive(Debug)]
    /// # struct Exact { x: Vec<f64>, f: f64, g: f64 }
    /// # impl Observer for Exact {
    /// #     fn states(&self) -> usize { 1 }
    /// #     fn outputs(&self) -> usize { 1 }
    /// #     fn inputs(&self) -> usize { 1 }
    /// #     fn correct(&mut self, y: &[f64]) { self.x[0] = y[0]; }
    /// #     fn predict(&mut self, u: &[f64]) { self.x[0] = self.f * self.x[0] + self.g * u[0]; }
    /// #     fn estimate(&self) -> &[f64] { &self.x }
    /// #     fn prediction(&self) -> &[f64] { &self.x }
    /// #     fn innovation(&self) -> &[f64] { &[0.0] }
    /// #     fn reset(&mut self, x0: &[f64]) { self.x[0] = x0[0]; }
    /// # }
    /// use faer::mat;
    /// use lqg_control::{dlqr, Lqg, ServoMap};
    ///
    /// // x+ = 0.5 x + u, y = x, with an observer that reads the state.
    /// let (f, g) = (mat![[0.5]], mat![[1.0]]);
    /// let k = dlqr(f.as_ref(), g.as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), None)?.k;
    /// let servo = ServoMap::new(f.as_ref(), g.as_ref(), mat![[1.0]].as_ref(), None)?;
    /// let mut lqg = Lqg::new(Exact { x: vec![0.0], f: 0.5, g: 1.0 }, k.as_ref(), servo)?;
    /// let mut x = 0.0;
    /// for _ in 0..60 {
    ///     let u = lqg.step(&[x], &[3.0])[0];
    ///     x = 0.5 * x + u;
    /// }
    /// assert!((x - 3.0).abs() < 1e-12);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(observer: O, gain: MatRef<'_, f64>, servo: ServoMap) -> Result<Self, ControlError> {
        let (n, m) = (observer.states(), observer.inputs());
        check::shape("gain", gain, m, n, || {
            format!("{m}x{n} (the observer has {n} states and {m} inputs)")
        })?;
        check::finite("gain", gain)?;
        if servo.states() != n || servo.inputs() != m {
            return Err(ControlError::Dimension {
                name: "servo",
                expected: format!("a map for {n} states and {m} inputs (as the observer)"),
                rows: servo.states(),
                cols: servo.inputs(),
            });
        }
        let p = servo.references();
        let nr: Mat<f64> = Mat::from_fn(m, p, |i, j| {
            servo.input_map()[(i, j)]
                + (0..n)
                    .map(|l| gain[(i, l)] * servo.state_map()[(l, j)])
                    .sum::<f64>()
        });
        let kernel: StepKernel<O> = match (p, m) {
            (1, 1) => step_fixed::<O, 1, 1>,
            (1, 2) => step_fixed::<O, 1, 2>,
            (1, 3) => step_fixed::<O, 1, 3>,
            (2, 1) => step_fixed::<O, 2, 1>,
            (2, 2) => step_fixed::<O, 2, 2>,
            (2, 3) => step_fixed::<O, 2, 3>,
            (3, 1) => step_fixed::<O, 3, 1>,
            (3, 2) => step_fixed::<O, 3, 2>,
            (3, 3) => step_fixed::<O, 3, 3>,
            _ => step_general::<O>,
        };
        Ok(Self {
            kernel,
            observer,
            gain: (0..m * n).map(|idx| gain[(idx / n, idx % n)]).collect(),
            feedforward: (0..m * p).map(|idx| nr[(idx / p, idx % p)]).collect(),
            fixed: vec![0.0; m],
            servo,
            u: vec![0.0; m],
            u0: vec![0.0; m],
        })
    }

    /// One control sample: corrects the observer with $y(k)$, returns
    /// $u(k) = u_{ref} - L(\hat x(k) - x_{ref})$ for the reference $r(k)$, and predicts
    /// the observer forward with that $u(k)$. Does not allocate.
    ///
    /// # Panics
    /// When `y` does not have the observer's output count or `r` the servo map's
    /// reference count (in a control loop a wrong length is a programming error);
    /// [`try_step`](Self::try_step) returns an error instead.
    pub fn step(&mut self, y: &[f64], r: &[f64]) -> &[f64] {
        let kernel = self.kernel;
        kernel(self, y, r);
        &self.u
    }

    /// [`step`](Self::step) for a measurement and a reference from outside the program (a
    /// sensor, a file, a network): both are checked first, and a rejected call leaves
    /// the controller as it was. Does not allocate.
    ///
    /// # Errors
    /// [`ControlError::Length`] when `y` does not have the observer's output count or `r`
    /// the servo map's reference count; [`ControlError::NonFinite`] for a NaN or
    /// infinite entry of either (a NaN measurement would stay in the estimate for good).
    pub fn try_step(&mut self, y: &[f64], r: &[f64]) -> Result<&[f64], ControlError> {
        check::vector("y", y, self.observer.outputs())?;
        check::vector("r", r, self.servo.references())?;
        Ok(self.step(y, r))
    }

    /// Stores the reference `r` for [`step_fixed`](Self::step_fixed) (precomputing
    /// $u_{ref} + L x_{ref}$).
    ///
    /// # Errors
    /// [`ControlError::Length`], [`ControlError::NonFinite`] for `r`.
    pub fn set_reference(&mut self, r: &[f64]) -> Result<(), ControlError> {
        let p = self.servo.references();
        check::vector("r", r, p)?;
        for (i, fi) in self.fixed.iter_mut().enumerate() {
            *fi = self.feedforward[i * p..(i + 1) * p]
                .iter()
                .zip(r)
                .map(|(a, b)| a * b)
                .sum();
        }
        Ok(())
    }

    /// [`step`](Self::step) with the reference of the last
    /// [`set_reference`](Self::set_reference) (zero before any: the regulator of eq. 19).
    ///
    /// # Panics
    /// When `y` has the wrong length (as the observer's `correct`).
    pub fn step_fixed(&mut self, y: &[f64]) -> &[f64] {
        self.observer
            .step_feedback(y, &self.fixed, &self.gain, &mut self.u);
        &self.u
    }

    /// The input returned by the last step (zero before the first).
    pub fn input(&self) -> &[f64] {
        &self.u
    }

    /// Restarts the observer from the prediction `x0` and clears the last input.
    pub fn reset(&mut self, x0: &[f64]) {
        self.observer.reset(x0);
        self.u.fill(0.0);
    }

    /// The observer.
    pub fn observer(&self) -> &O {
        &self.observer
    }

    /// The observer, mutably (e.g. to inspect or reset it).
    pub fn observer_mut(&mut self) -> &mut O {
        &mut self.observer
    }

    /// The servo map $r \mapsto (x_{ref}, u_{ref})$.
    pub fn servo(&self) -> &ServoMap {
        &self.servo
    }

    /// The feedback gain $L$, `m x n`.
    pub fn gain(&self) -> Mat<f64> {
        let n = self.observer.states();
        Mat::from_fn(self.u.len(), n, |i, j| self.gain[i * n + j])
    }

    /// The reference gain $N_r = N_u + L N_x$, `m x p`: $u = N_r r - L \hat x$.
    pub fn reference_gain(&self) -> Mat<f64> {
        let p = self.servo.references();
        Mat::from_fn(self.u.len(), p, |i, j| self.feedforward[i * p + j])
    }

    /// Consumes the controller, returning its observer.
    pub fn into_observer(self) -> O {
        self.observer
    }
}

//! The observer interface shared by the filtering and predictive observers and the
//! time-varying Kalman filter.

/// A discrete-time state observer for $x(k+1) = F x(k) + G u(k)$, $y(k) = C x(k)$.
///
/// One sample is `correct(y(k))`, then the control law reads [`estimate`](Self::estimate),
/// then `predict(u(k))` with the input actually applied. Implementations do not allocate
/// in `correct` or `predict`.
///
/// - Filtering observer (paper eqs. 12-13, [`FilteringObserver`](crate::FilteringObserver),
///   [`KalmanFilter`](crate::KalmanFilter)): `estimate` is $\hat x(k)$, which already
///   uses $y(k)$.
/// - Predictive observer ([`PredictiveObserver`](crate::PredictiveObserver)): `estimate`
///   is $\hat x(k|k-1)$, one sample behind the measurement.
///
/// The per-step methods cannot fail: inputs are validated when the observer is built. A
/// vector of the wrong length passed to `correct`, `predict` or `reset` is a programming
/// error, and the implementations of this crate panic on it with a message naming the
/// argument.
pub trait Observer {
    /// Number of states.
    fn states(&self) -> usize;
    /// Number of measured outputs.
    fn outputs(&self) -> usize;
    /// Number of inputs.
    fn inputs(&self) -> usize;
    /// Measurement update with $y(k)$ (length [`outputs`](Self::outputs)).
    fn correct(&mut self, y: &[f64]);
    /// Time update with the applied input $u(k)$ (length [`inputs`](Self::inputs)),
    /// moving the observer to sample $k + 1$.
    fn predict(&mut self, u: &[f64]);
    /// The state estimate the control law should use at the current sample.
    fn estimate(&self) -> &[f64];
    /// The prediction $\bar x(k)$ from the previous sample, before the measurement.
    fn prediction(&self) -> &[f64];
    /// The last innovation $y(k) - C \bar x(k)$.
    fn innovation(&self) -> &[f64];
    /// Restarts from the prediction `x0` (length [`states`](Self::states)).
    fn reset(&mut self, x0: &[f64]);

    /// One sample of the loop closed by the affine state feedback $u = u_0 - K \hat x$:
    /// [`correct`](Self::correct) with `y`, then $u = u_0 - K \hat x(k)$ with this
    /// [`estimate`](Self::estimate) written into `u` (length [`inputs`](Self::inputs)),
    /// then [`predict`](Self::predict) with that `u`. `k` is $K$, `u.len() x states`,
    /// row-major; `u0` has the length of `u`. Each entry is
    /// $u_i = (\dots((u_{0,i} - k_{i1} \hat x_1) - k_{i2} \hat x_2) \dots)$, in that order.
    ///
    /// The provided method makes exactly these calls. The steady-state observers of this
    /// crate override it with one fused kernel for small orders that keeps the vectors in
    /// registers between the three parts (the same operations in the same order, so the
    /// same bits): the controller's step of `lqg-control` runs through it.
    ///
    /// # Panics
    /// When `y`, `u0`, `k` or `u` has the wrong length.
    fn step_feedback(&mut self, y: &[f64], u0: &[f64], k: &[f64], u: &mut [f64]) {
        let (n, m) = (self.states(), self.inputs());
        assert!(
            u.len() == m && u0.len() == m && k.len() == m * n,
            "step_feedback: u0 and u need length {m}, k length {}",
            m * n
        );
        self.correct(y);
        crate::dense::feedback_law_general(u, u0, k, self.estimate());
        self.predict(u);
    }
}

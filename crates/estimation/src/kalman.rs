//! The time-varying Kalman filter: the covariance recursion
//! $P^+ = (I - K C) P (I - K C)^T + K R K^T$, $P = F P^+ F^T + G_w Q G_w^T$.

use crate::dense::{
    Cm, View, backward_solve_t, cholesky, forward_solve, gemm, gemm_nt, gemv, symmetrize, to_vec,
};
use crate::filtering::expect_len;
use crate::{EstimationError, Observer, check};
use faer::{Mat, MatRef};
use lqg_linalg::seq;

/// The model of a [`KalmanFilter`], borrowed for validation in
/// [`KalmanFilter::new`] and copied there:
///
/// $$x(k+1) = F x(k) + G u(k) + H w(k), \qquad y(k) = C x(k) + v(k),$$
///
/// $E[w w^T] = Q$, $E[v v^T] = R$, $w$ and $v$ uncorrelated. (The paper's $G$ is the input
/// matrix; MATLAB `dlqe`'s `G` is the noise input, here `noise_input`.) Problem data: no
/// `Default`.
#[derive(Clone, Copy, Debug)]
pub struct KalmanModel<'a> {
    /// $F$, `n x n`.
    pub f: MatRef<'a, f64>,
    /// $G$, `n x m` (`m` may be zero).
    pub g: MatRef<'a, f64>,
    /// $C$, `p x n`.
    pub c: MatRef<'a, f64>,
    /// $H$, `n x nw`; `None` for the identity (`nw = n`).
    pub noise_input: Option<MatRef<'a, f64>>,
    /// $Q$, `nw x nw`, symmetric positive semidefinite.
    pub q: MatRef<'a, f64>,
    /// $R$, `p x p`, symmetric positive definite.
    pub r: MatRef<'a, f64>,
}

/// The time-varying (finite-horizon) Kalman filter, in filtering form (MATLAB: the
/// recursion behind `kalman`'s current estimator; its limit is [`dlqe`](crate::dlqe)):
///
/// measurement update (paper eq. 12 with the time-varying gain $K(k)$)
/// $$S = C P C^T + R,\quad K = P C^T S^{-1},\quad \nu = y - C \bar x,\quad
///   \hat x = \bar x + K \nu,\quad P^+ = (I - K C) P (I - K C)^T + K R K^T,$$
/// time update (eq. 13)
/// $$\bar x(k+1) = F \hat x(k) + G u(k),\qquad P(k+1) = F P^+ F^T + H Q H^T.$$
///
/// From any $P(0) \succeq 0$, with $(F, C)$ detectable and $(F, H Q^{1/2})$ without
/// unreached unit-circle modes, $K(k) \to M$ and $P(k) \to P$ of [`dlqe`](crate::dlqe).
/// The per-step variants [`predict_with`](Self::predict_with) and
/// [`correct_with`](Self::correct_with) take that step's matrices for a time-varying model
/// (same dimensions). [`nis`](Self::nis) is the normalised innovation squared
/// $\nu^T S^{-1} \nu$, $\chi^2$ with `p` degrees of freedom for a consistent filter.
///
/// # Accuracy
/// The Joseph form keeps $P^+$ symmetric positive semidefinite under rounding for any gain;
/// both covariances are symmetrized after each update. Measured on the paper's model: after
/// 200 steps $K$ agrees with [`Dlqe::filter_gain`](crate::Dlqe::filter_gain) to `1e-10`
/// and $P$ with the a priori covariance to `1e-10` relative (typically ulps).
///
/// # Algorithm
/// Textbook covariance recursion (Kalman 1960; Joseph form, Bucy & Joseph 1968), with
/// $S$ factored by Cholesky so that $K$ and $\nu^T S^{-1} \nu$ come from triangular
/// solves. Allocation-free by construction: every product writes into scratch buffers
/// sized in [`new`](Self::new); the per-step variants read faer views in place.
///
/// ```
/// use faer::mat;
/// use lqg_estimation::{dlqe, KalmanFilter, KalmanModel, Observer};
///
/// let (f, g, c, q, r) = (mat![[1.0]], mat![[0.0]], mat![[1.0]], mat![[1.0]], mat![[1.0]]);
/// let model = KalmanModel { f: f.as_ref(), g: g.as_ref(), c: c.as_ref(),
///                           noise_input: None, q: q.as_ref(), r: r.as_ref() };
/// let mut kf = KalmanFilter::new(&model, &[0.0], mat![[100.0]].as_ref())?;
/// for _ in 0..50 {
///     kf.correct(&[0.0]);
///     kf.predict(&[0.0]);
/// }
/// let ss = dlqe(f.as_ref(), None, c.as_ref(), q.as_ref(), r.as_ref(), None)?;
/// assert!((kf.gain()[(0, 0)] - ss.filter_gain[(0, 0)]).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct KalmanFilter {
    n: usize,
    m: usize,
    p: usize,
    f: Vec<f64>,
    g: Vec<f64>,
    c: Vec<f64>,
    qx: Vec<f64>,
    r: Vec<f64>,
    st: State,
}

/// Estimates, covariances and scratch of a [`KalmanFilter`].
#[derive(Clone, Debug)]
struct State {
    n: usize,
    p: usize,
    x_prior: Vec<f64>,
    x_post: Vec<f64>,
    p_prior: Vec<f64>,
    p_post: Vec<f64>,
    k: Vec<f64>,
    nu: Vec<f64>,
    s: Vec<f64>,
    s_chol: Vec<f64>,
    nis: f64,
    pct: Vec<f64>,
    nn1: Vec<f64>,
    nn2: Vec<f64>,
    np: Vec<f64>,
    w: Vec<f64>,
}

impl State {
    /// Measurement update with `c` (`p x n`), `r` (`p x p`) and `y`. On a non-positive
    /// innovation covariance leaves the estimate and covariance unchanged and returns the
    /// pivot.
    fn correct(&mut self, c: &impl View, r: &impl View, y: &[f64]) -> Result<(), usize> {
        let (n, p) = (self.n, self.p);
        let pp = Cm {
            data: &self.p_prior,
            rows: n,
        };
        gemm_nt(&mut self.pct, &pp, c, n, n, p);
        gemm(
            &mut self.s,
            c,
            &Cm {
                data: &self.pct,
                rows: n,
            },
            p,
            n,
            p,
        );
        for j in 0..p {
            for i in 0..p {
                self.s[i + j * p] += r.at(i, j);
            }
        }
        symmetrize(&mut self.s, p);
        cholesky(&mut self.s_chol, &self.s, p)?;
        // K = P C' S^{-1}, row by row.
        for i in 0..n {
            for j in 0..p {
                self.w[j] = self.pct[i + j * n];
            }
            forward_solve(&self.s_chol, &mut self.w, p);
            backward_solve_t(&self.s_chol, &mut self.w, p);
            for j in 0..p {
                self.k[i + j * n] = self.w[j];
            }
        }
        // Innovation, estimate, NIS.
        for i in 0..p {
            let mut s = y[i];
            for j in 0..n {
                s -= c.at(i, j) * self.x_prior[j];
            }
            self.nu[i] = s;
        }
        self.x_post.copy_from_slice(&self.x_prior);
        let k = Cm {
            data: &self.k,
            rows: n,
        };
        gemv(&mut self.x_post, &k, n, p, &self.nu, true);
        self.w.copy_from_slice(&self.nu);
        forward_solve(&self.s_chol, &mut self.w, p);
        self.nis = self.w.iter().map(|v| v * v).sum();
        // Joseph form: (I - K C) P (I - K C)' + K R K'.
        gemm(&mut self.nn1, &k, c, n, p, n);
        for v in self.nn1.iter_mut() {
            *v = -*v;
        }
        for i in 0..n {
            self.nn1[i + i * n] += 1.0;
        }
        let ikc = Cm {
            data: &self.nn1,
            rows: n,
        };
        gemm(&mut self.nn2, &ikc, &pp, n, n, n);
        gemm_nt(
            &mut self.p_post,
            &Cm {
                data: &self.nn2,
                rows: n,
            },
            &ikc,
            n,
            n,
            n,
        );
        gemm(&mut self.np, &k, r, n, p, p);
        gemm_nt(
            &mut self.nn1,
            &Cm {
                data: &self.np,
                rows: n,
            },
            &k,
            n,
            p,
            n,
        );
        for (a, b) in self.p_post.iter_mut().zip(&self.nn1) {
            *a += b;
        }
        symmetrize(&mut self.p_post, n);
        Ok(())
    }

    /// Skips a measurement update: $\hat x = \bar x$, $P^+ = P$, $K = 0$, NIS NaN.
    fn skip_correct(&mut self, c: &impl View, y: &[f64]) {
        let (n, p) = (self.n, self.p);
        for i in 0..p {
            let mut s = y[i];
            for j in 0..n {
                s -= c.at(i, j) * self.x_prior[j];
            }
            self.nu[i] = s;
        }
        self.x_post.copy_from_slice(&self.x_prior);
        self.p_post.copy_from_slice(&self.p_prior);
        self.k.fill(0.0);
        self.nis = f64::NAN;
    }

    /// Time update with `f` (`n x n`), `g` (`n x m`), state noise covariance `qx`
    /// (`n x n`) and `u`.
    fn predict(&mut self, f: &impl View, g: &impl View, m: usize, qx: &impl View, u: &[f64]) {
        let n = self.n;
        gemv(&mut self.x_prior, f, n, n, &self.x_post, false);
        gemv(&mut self.x_prior, g, n, m, u, true);
        gemm(
            &mut self.nn2,
            f,
            &Cm {
                data: &self.p_post,
                rows: n,
            },
            n,
            n,
            n,
        );
        gemm_nt(
            &mut self.p_prior,
            &Cm {
                data: &self.nn2,
                rows: n,
            },
            f,
            n,
            n,
            n,
        );
        for j in 0..n {
            for i in 0..n {
                self.p_prior[i + j * n] += qx.at(i, j);
            }
        }
        symmetrize(&mut self.p_prior, n);
    }
}

impl KalmanFilter {
    /// Builds the filter for `model` from the initial prediction `x0` ($\bar x(0)$, length
    /// `n`) and its error covariance `p0` ($P(0)$, `n x n`). The first call is
    /// [`correct`](Observer::correct) with $y(0)$.
    ///
    /// # Errors
    /// - [`EstimationError::Dimension`] for `f` not square, `g` or `noise_input` without the
    ///   rows of `f`, `c` without its columns, `q`, `r`, `p0` of the wrong order;
    /// - [`EstimationError::VectorLength`] for `x0`;
    /// - [`EstimationError::NonFinite`] for any entry;
    /// - [`EstimationError::NotSymmetric`] for `q`, `r`, `p0`;
    /// - [`EstimationError::NotPositiveSemidefinite`] for `q`, `p0`;
    /// - [`EstimationError::NotPositiveDefinite`] for `r`.
    pub fn new(
        model: &KalmanModel<'_>,
        x0: &[f64],
        p0: MatRef<'_, f64>,
    ) -> Result<Self, EstimationError> {
        let KalmanModel {
            f,
            g,
            c,
            noise_input,
            q,
            r,
        } = *model;
        let n = check::square("f", f)?;
        check::finite("f", f)?;
        let m = check::rows("g", g, n, "rows: the states of f")?;
        check::finite("g", g)?;
        let p = check::columns("c", c, n, "outputs x states of f")?;
        check::finite("c", c)?;
        let nw = match noise_input {
            Some(h) => {
                let nw = check::rows("noise_input", h, n, "rows: the states of f")?;
                check::finite("noise_input", h)?;
                nw
            }
            None => n,
        };
        check::covariance(
            "q",
            q,
            nw,
            "the columns of noise_input",
            check::positive_semidefinite,
        )?;
        check::covariance("r", r, p, "the outputs of c", check::positive_definite)?;
        check::vector("x0", x0, n, "states of f")?;
        check::covariance("p0", p0, n, "the states of f", check::positive_semidefinite)?;
        let mut qx: Mat<f64> = match noise_input {
            Some(h) => seq::matmul(seq::matmul(h, q)?.as_ref(), h.transpose())?,
            None => q.to_owned(),
        };
        lqg_linalg::symmetrize(qx.as_mut())?;
        let p0v = to_vec(p0);
        Ok(Self {
            n,
            m,
            p,
            f: to_vec(f),
            g: to_vec(g),
            c: to_vec(c),
            qx: to_vec(qx.as_ref()),
            r: to_vec(r),
            st: State {
                n,
                p,
                x_prior: x0.to_vec(),
                x_post: x0.to_vec(),
                p_prior: p0v.clone(),
                p_post: p0v,
                k: vec![0.0; n * p],
                nu: vec![0.0; p],
                s: vec![0.0; p * p],
                s_chol: vec![0.0; p * p],
                nis: 0.0,
                pct: vec![0.0; n * p],
                nn1: vec![0.0; n * n],
                nn2: vec![0.0; n * n],
                np: vec![0.0; n * p],
                w: vec![0.0; p],
            },
        })
    }

    /// Measurement update with the stored $C$, $R$, reporting a failure instead of
    /// skipping the update as [`correct`](Observer::correct) does.
    ///
    /// # Errors
    /// [`EstimationError::VectorLength`], [`EstimationError::NonFinite`]: `y`;
    /// [`EstimationError::NotPositiveDefinite`]: `c p c' + r` lost definiteness (possible
    /// only under extreme ill-conditioning); the state is then left as before the call.
    pub fn try_correct(&mut self, y: &[f64]) -> Result<(), EstimationError> {
        check::vector("y", y, self.p, "outputs of c")?;
        let (c, r) = (
            Cm {
                data: &self.c,
                rows: self.p,
            },
            Cm {
                data: &self.r,
                rows: self.p,
            },
        );
        self.st.correct(&c, &r, y).map_err(|_| self.not_pd())
    }

    /// Measurement update with this sample's `c` (`p x n`) and `r` (`p x p`, symmetric
    /// positive definite) instead of the stored ones (a time-varying model; the stored
    /// matrices are not changed). Allocation-free.
    ///
    /// # Errors
    /// [`EstimationError::Dimension`] (`c`, `r` not `p x n`, `p x p` with the
    /// dimensions of the model), [`EstimationError::VectorLength`] (`y`),
    /// [`EstimationError::NonFinite`], [`EstimationError::NotSymmetric`] (`r`),
    /// [`EstimationError::NotPositiveDefinite`] (`c p c' + r`, e.g. when `r` is not
    /// positive definite; the state is then unchanged).
    pub fn correct_with(
        &mut self,
        c: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        y: &[f64],
    ) -> Result<(), EstimationError> {
        let (n, p) = (self.n, self.p);
        check::shape("c", c, p, n, "outputs x states of the model")?;
        check::finite("c", c)?;
        check::shape("r", r, p, p, "the outputs of the model")?;
        check::finite("r", r)?;
        check::symmetric("r", r)?;
        check::vector("y", y, p, "outputs of the model")?;
        self.st.correct(&c, &r, y).map_err(|_| self.not_pd())
    }

    /// Time update with this sample's `f` (`n x n`), `g` (`n x m`) and state noise
    /// covariance `process_noise` ($H Q H^T$, `n x n`, symmetric positive semidefinite)
    /// instead of the stored ones (a time-varying model; the stored matrices are not
    /// changed). Allocation-free.
    ///
    /// # Errors
    /// [`EstimationError::Dimension`] (shapes other than the model's),
    /// [`EstimationError::VectorLength`] (`u`), [`EstimationError::NonFinite`],
    /// [`EstimationError::NotSymmetric`] (`process_noise`). Semidefiniteness of
    /// `process_noise` is the caller's promise (checking it would need an eigensolver).
    pub fn predict_with(
        &mut self,
        f: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        process_noise: MatRef<'_, f64>,
        u: &[f64],
    ) -> Result<(), EstimationError> {
        let (n, m) = (self.n, self.m);
        check::shape("f", f, n, n, "the states of the model")?;
        check::finite("f", f)?;
        check::shape("g", g, n, m, "states x inputs of the model")?;
        check::finite("g", g)?;
        check::shape(
            "process_noise",
            process_noise,
            n,
            n,
            "the states of the model",
        )?;
        check::finite("process_noise", process_noise)?;
        check::symmetric("process_noise", process_noise)?;
        check::vector("u", u, m, "inputs of the model")?;
        self.st.predict(&f, &g, m, &process_noise, u);
        Ok(())
    }

    /// Restarts from the prediction `x0` with covariance `p0`.
    ///
    /// # Errors
    /// [`EstimationError::VectorLength`], [`EstimationError::NonFinite`] (`x0`);
    /// [`EstimationError::Dimension`], [`EstimationError::NotSymmetric`],
    /// [`EstimationError::NotPositiveSemidefinite`] (`p0`).
    pub fn reset_with_covariance(
        &mut self,
        x0: &[f64],
        p0: MatRef<'_, f64>,
    ) -> Result<(), EstimationError> {
        check::vector("x0", x0, self.n, "states of f")?;
        check::covariance(
            "p0",
            p0,
            self.n,
            "the states of f",
            check::positive_semidefinite,
        )?;
        self.reset(x0);
        let n = self.n;
        for j in 0..n {
            for i in 0..n {
                self.st.p_prior[i + j * n] = p0[(i, j)];
            }
        }
        self.st.p_post.copy_from_slice(&self.st.p_prior);
        Ok(())
    }

    /// The gain $K(k) = P C^T S^{-1}$ of the last measurement update, `n x p` (zero
    /// before the first one, and after a skipped one).
    pub fn gain(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.st.k, self.n, self.p)
    }

    /// The a priori covariance $P(k) = E[(x - \bar x)(x - \bar x)^T]$, `n x n`: after
    /// [`predict`](Observer::predict) the one of the next sample.
    pub fn covariance_a_priori(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.st.p_prior, self.n, self.n)
    }

    /// The a posteriori covariance $P^+(k) = E[(x - \hat x)(x - \hat x)^T]$ of the last
    /// measurement update, `n x n` (MATLAB's `Z` in the limit).
    pub fn covariance_a_posteriori(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.st.p_post, self.n, self.n)
    }

    /// The last innovation $\nu = y(k) - C \bar x(k)$ (as [`Observer::innovation`]).
    pub fn innovation(&self) -> &[f64] {
        &self.st.nu
    }

    /// The innovation covariance $S = C P C^T + R$ of the last measurement update,
    /// `p x p` (zero before the first one).
    pub fn innovation_covariance(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.st.s, self.p, self.p)
    }

    /// The normalised innovation squared $\nu^T S^{-1} \nu$ of the last measurement
    /// update: $\chi^2_p$ distributed, mean `p`, when the filter's model and noise
    /// covariances match the data (zero before the first update, NaN after a skipped
    /// one).
    pub fn nis(&self) -> f64 {
        self.st.nis
    }

    fn not_pd(&self) -> EstimationError {
        let s = MatRef::from_column_major_slice(&self.st.s, self.p, self.p);
        EstimationError::NotPositiveDefinite {
            name: "c p c' + r",
            min_eigenvalue: lqg_linalg::eigenvalues(s).map_or(f64::NAN, |e| {
                e.iter().map(|z| z.re).fold(f64::INFINITY, f64::min)
            }),
        }
    }
}

impl Observer for KalmanFilter {
    fn states(&self) -> usize {
        self.n
    }
    fn outputs(&self) -> usize {
        self.p
    }
    fn inputs(&self) -> usize {
        self.m
    }
    /// Measurement update with the stored $C$, $R$. Should $C P C^T + R$ lose
    /// definiteness (only under extreme ill-conditioning) the update is skipped:
    /// $\hat x = \bar x$, $K = 0$, [`nis`](KalmanFilter::nis) NaN; use
    /// [`try_correct`](KalmanFilter::try_correct) to get the error instead.
    ///
    /// # Panics
    /// When `y` does not have length [`outputs`](Observer::outputs).
    fn correct(&mut self, y: &[f64]) {
        expect_len("y", y, self.p);
        let c = Cm {
            data: &self.c,
            rows: self.p,
        };
        let r = Cm {
            data: &self.r,
            rows: self.p,
        };
        if self.st.correct(&c, &r, y).is_err() {
            self.st.skip_correct(&c, y);
        }
    }
    /// Time update with the stored $F$, $G$, $H Q H^T$.
    ///
    /// # Panics
    /// When `u` does not have length [`inputs`](Observer::inputs).
    fn predict(&mut self, u: &[f64]) {
        expect_len("u", u, self.m);
        let n = self.n;
        let f = Cm {
            data: &self.f,
            rows: n,
        };
        let g = Cm {
            data: &self.g,
            rows: n,
        };
        let qx = Cm {
            data: &self.qx,
            rows: n,
        };
        self.st.predict(&f, &g, self.m, &qx, u);
    }
    fn estimate(&self) -> &[f64] {
        &self.st.x_post
    }
    fn prediction(&self) -> &[f64] {
        &self.st.x_prior
    }
    fn innovation(&self) -> &[f64] {
        &self.st.nu
    }
    /// Sets $\bar x = \hat x =$ `x0` and the innovation to zero; the covariances are
    /// kept (see [`reset_with_covariance`](KalmanFilter::reset_with_covariance)).
    ///
    /// # Panics
    /// When `x0` does not have length [`states`](Observer::states).
    fn reset(&mut self, x0: &[f64]) {
        expect_len("x0", x0, self.n);
        self.st.x_prior.copy_from_slice(x0);
        self.st.x_post.copy_from_slice(x0);
        self.st.nu.fill(0.0);
    }
}

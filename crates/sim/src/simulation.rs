//! The closed loop $x(k+1) = F x(k) + G u(k) + v(k)$, $y(k) = C x(k) + D u(k) + w(k)$
//! with an observer (eqs. 12-13) and a control law (eqs. 19-20), and its recorded
//! trajectory.

use crate::build::cholesky_into;
use crate::noise::{GaussianNoise, fill_standard_normal};
use crate::scenario::{MetricsSpec, ObserverKind};
use faer::{Mat, MatRef};
use lqg_control::{FiniteHorizonTracking, Lqg};
use lqg_estimation::{Dlqe, FilteringObserver, KalmanFilter, Observer, PredictiveObserver};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// One of the observers of `lqg-estimation`, dispatched statically.
#[derive(Clone, Debug)]
pub(crate) enum AnyObserver {
    Filtering(FilteringObserver),
    Predictive(PredictiveObserver),
    Kalman(Box<KalmanFilter>),
}

macro_rules! dispatch {
    ($self:ident, $o:ident => $e:expr) => {
        match $self {
            AnyObserver::Filtering($o) => $e,
            AnyObserver::Predictive($o) => $e,
            AnyObserver::Kalman($o) => $e,
        }
    };
}

impl Observer for AnyObserver {
    fn states(&self) -> usize {
        dispatch!(self, o => o.states())
    }
    fn outputs(&self) -> usize {
        dispatch!(self, o => o.outputs())
    }
    fn inputs(&self) -> usize {
        dispatch!(self, o => o.inputs())
    }
    #[inline]
    fn correct(&mut self, y: &[f64]) {
        dispatch!(self, o => o.correct(y))
    }
    #[inline]
    fn predict(&mut self, u: &[f64]) {
        dispatch!(self, o => o.predict(u))
    }
    #[inline]
    fn step_feedback(&mut self, y: &[f64], u0: &[f64], k: &[f64], u: &mut [f64]) {
        // The Kalman filter's step out of line: inlined, its register needs made the
        // dispatch of the other two save and restore six registers every step.
        #[inline(never)]
        fn kalman(o: &mut KalmanFilter, y: &[f64], u0: &[f64], k: &[f64], u: &mut [f64]) {
            o.step_feedback(y, u0, k, u)
        }
        match self {
            AnyObserver::Filtering(o) => o.step_feedback(y, u0, k, u),
            AnyObserver::Predictive(o) => o.step_feedback(y, u0, k, u),
            AnyObserver::Kalman(o) => kalman(o, y, u0, k, u),
        }
    }
    fn estimate(&self) -> &[f64] {
        dispatch!(self, o => o.estimate())
    }
    fn prediction(&self) -> &[f64] {
        dispatch!(self, o => o.prediction())
    }
    fn innovation(&self) -> &[f64] {
        dispatch!(self, o => o.innovation())
    }
    fn reset(&mut self, x0: &[f64]) {
        dispatch!(self, o => o.reset(x0))
    }
}

impl AnyObserver {
    /// [`Observer::estimate`] and [`Observer::innovation`] in one dispatch.
    #[inline]
    fn estimate_and_innovation(&self) -> (&[f64], &[f64]) {
        dispatch!(self, o => (o.estimate(), o.innovation()))
    }
}

/// The control law's fixed data.
#[derive(Clone, Debug)]
pub(crate) enum Law {
    Servo {
        #[allow(dead_code)]
        gain: Mat<f64>,
    },
    FiniteHorizon(Box<FiniteHorizonTracking>),
    OpenLoop {
        inputs: Vec<f64>,
    },
}

/// The mutable controller state of one run.
#[derive(Clone, Debug)]
// One per workspace, built once and never moved in the loop: boxing the larger variant
// would only add an indirection to every step.
#[allow(clippy::large_enum_variant)]
pub(crate) enum LoopState {
    Servo(Lqg<AnyObserver>),
    Direct(AnyObserver),
}

impl LoopState {
    fn observer(&self) -> &AnyObserver {
        match self {
            LoopState::Servo(l) => l.observer(),
            LoopState::Direct(o) => o,
        }
    }
}

/// A validated experiment, ready to run: the discrete plant, the noise factors, the
/// designed observer and control law, the sampled reference. Built by
/// [`Scenario::build`](crate::Scenario::build); immutable and `Sync`, so a Monte Carlo
/// study shares one across threads.
///
/// A run is a pure function of the simulation and a seed: [`run`](Self::run) with the
/// same seed gives the same bits on every call and on every thread.
#[derive(Clone, Debug)]
pub struct Simulation {
    pub(crate) name: String,
    pub(crate) dt: f64,
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) p: usize,
    pub(crate) horizon: usize,
    pub(crate) f: Vec<f64>,
    pub(crate) g: Vec<f64>,
    pub(crate) c: Vec<f64>,
    pub(crate) d: Vec<f64>,
    pub(crate) open_loop: bool,
    pub(crate) process: GaussianNoise,
    pub(crate) measurement: GaussianNoise,
    pub(crate) x0: Vec<f64>,
    pub(crate) xhat0: Vec<f64>,
    pub(crate) kind: ObserverKind,
    pub(crate) kalman_p0: Option<Mat<f64>>,
    pub(crate) template: LoopState,
    pub(crate) law: Law,
    pub(crate) tracked: Vec<usize>,
    /// r(k), horizon x nr, row-major.
    pub(crate) reference: Vec<f64>,
    pub(crate) x_ref: Vec<f64>,
    pub(crate) u_ref: Vec<f64>,
    /// The weights $Q_1$ (`n x n`) and $Q_2$ (`m x m`) of the realised cost, column-major.
    pub(crate) cost_weights: Option<(Vec<f64>, Vec<f64>)>,
    pub(crate) est_chol: Option<Vec<f64>>,
    pub(crate) innov_chol: Option<Vec<f64>>,
    pub(crate) predicted_std: Vec<f64>,
    pub(crate) predicted_innovation_std: Vec<f64>,
    pub(crate) design: Dlqe,
    pub(crate) metrics: MetricsSpec,
    pub(crate) seed: u64,
}

/// The per-run mutable state of [`Simulation::run_into`]: the controller and observer
/// and the loop's vectors, sized once by [`Simulation::workspace`] and reused run after
/// run (a Monte Carlo worker keeps one).
#[derive(Clone, Debug)]
pub struct Workspace {
    state: LoopState,
    x: Vec<f64>,
    x_next: Vec<f64>,
    y: Vec<f64>,
    y_obs: Vec<f64>,
    u: Vec<f64>,
    e: Vec<f64>,
    chol: Vec<f64>,
    w: Vec<f64>,
    /// The standard normals of one block of samples (`NOISE_BLOCK` samples).
    z: Vec<f64>,
}

/// Everything recorded in one run, per sample $k = 0, \dots, N - 1$ ($t = k h$): the state
/// $x(k)$, the estimate $\hat x(k)$ the control law used, the prediction $\bar x(k)$
/// (eq. 13, before $y(k)$), the measurement $y(k)$ (with noise), the input $u(k)$, the
/// servo target $x_{ref}(k)$, $u_{ref}(k)$, the reference $r(k)$, the innovation
/// $y(k) - C \bar x(k)$, and NEES and NIS against the observer's own covariances.
/// The quantities of the paper's Figs. 4-8.
///
/// Vectors are stored row-major per sample (`x()` is `N x n`: sample `k` at
/// `k * n .. (k + 1) * n`); [`x_at`](Self::x_at) and friends slice one sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) p: usize,
    pub(crate) nr: usize,
    pub(crate) steps: usize,
    pub(crate) dt: f64,
    pub(crate) x: Vec<f64>,
    pub(crate) x_hat: Vec<f64>,
    pub(crate) x_bar: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) u: Vec<f64>,
    pub(crate) x_ref: Vec<f64>,
    pub(crate) u_ref: Vec<f64>,
    pub(crate) r: Vec<f64>,
    pub(crate) innovation: Vec<f64>,
    pub(crate) nees: Vec<f64>,
    pub(crate) nis: Vec<f64>,
}

macro_rules! accessor {
    ($all:ident, $at:ident, $dim:ident, $doc:literal) => {
        #[doc = concat!("All samples of ", $doc, ", row-major (`steps x dim`).")]
        pub fn $all(&self) -> &[f64] {
            &self.$all
        }
        #[doc = concat!($doc, " at sample `k`.")]
        ///
        /// # Panics
        /// When `k >= steps`.
        pub fn $at(&self, k: usize) -> &[f64] {
            &self.$all[k * self.$dim..(k + 1) * self.$dim]
        }
    };
}

impl Trajectory {
    /// Number of samples $N$.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// Sample time $h$.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Number of states, inputs, outputs and tracked outputs `(n, m, p, nr)`.
    pub fn dims(&self) -> (usize, usize, usize, usize) {
        (self.n, self.m, self.p, self.nr)
    }
    /// $t = k h$.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }
    accessor!(x, x_at, n, "the state $x(k)$");
    accessor!(x_hat, x_hat_at, n, "the estimate $\\hat x(k)$");
    accessor!(x_bar, x_bar_at, n, "the prediction $\\bar x(k)$");
    accessor!(y, y_at, p, "the measurement $y(k)$");
    accessor!(u, u_at, m, "the input $u(k)$");
    accessor!(x_ref, x_ref_at, n, "the state target $x_{ref}(k)$");
    accessor!(u_ref, u_ref_at, m, "the input target $u_{ref}(k)$");
    accessor!(r, r_at, nr, "the reference $r(k)$");
    accessor!(
        innovation,
        innovation_at,
        p,
        "the innovation $y(k) - C \\bar x(k)$"
    );
    /// NEES $(x - \hat x)^T P_{\hat x}^{-1} (x - \hat x)$ per sample, with the observer's own
    /// error covariance of its estimate (NaN if that covariance is singular).
    pub fn nees(&self) -> &[f64] {
        &self.nees
    }
    /// NIS $\nu^T S^{-1} \nu$ per sample, with the observer's innovation covariance $S$.
    pub fn nis(&self) -> &[f64] {
        &self.nis
    }
}

/// Samples a run draws its normals for at a time (`Workspace::z` holds one block).
const NOISE_BLOCK: usize = 32;

/// The orders `(n, p, m)` of the loop: compile-time constants ([`Fixed`]) or runtime
/// values ([`Dynamic`]), so that one loop body serves both.
pub(crate) trait Dims: Copy {
    fn n(self) -> usize;
    fn p(self) -> usize;
    fn m(self) -> usize;
}

/// Orders known at compile time.
#[derive(Clone, Copy)]
pub(crate) struct Fixed<const N: usize, const P: usize, const M: usize>;

impl<const N: usize, const P: usize, const M: usize> Dims for Fixed<N, P, M> {
    #[inline(always)]
    fn n(self) -> usize {
        N
    }
    #[inline(always)]
    fn p(self) -> usize {
        P
    }
    #[inline(always)]
    fn m(self) -> usize {
        M
    }
}

/// Orders known at run time.
#[derive(Clone, Copy)]
pub(crate) struct Dynamic {
    pub(crate) n: usize,
    pub(crate) p: usize,
    pub(crate) m: usize,
}

impl Dims for Dynamic {
    #[inline(always)]
    fn n(self) -> usize {
        self.n
    }
    #[inline(always)]
    fn p(self) -> usize {
        self.p
    }
    #[inline(always)]
    fn m(self) -> usize {
        self.m
    }
}

/// Evaluates `$e` with `$d` bound to the orders `(n, p, m)`: [`Fixed`] for the paper's
/// (4, 2, 1) and the other small plants (2, 1, 1), (3, 1, 1), (4, 1, 1), so that code
/// generic over [`Dims`] is compiled with unrolled products and folded slice checks,
/// [`Dynamic`] otherwise (the same operations).
macro_rules! with_dims {
    (($n:expr, $p:expr, $m:expr), $d:ident => $e:expr) => {
        match ($n, $p, $m) {
            (4, 2, 1) => {
                let $d = $crate::simulation::Fixed::<4, 2, 1>;
                $e
            }
            (2, 1, 1) => {
                let $d = $crate::simulation::Fixed::<2, 1, 1>;
                $e
            }
            (3, 1, 1) => {
                let $d = $crate::simulation::Fixed::<3, 1, 1>;
                $e
            }
            (4, 1, 1) => {
                let $d = $crate::simulation::Fixed::<4, 1, 1>;
                $e
            }
            (n, p, m) => {
                let $d = $crate::simulation::Dynamic { n, p, m };
                $e
            }
        }
    };
}
pub(crate) use with_dims;

/// Adds the sample $L z$ of `noise` to `out`: with `diagonal` (its
/// [`full_diagonal`](GaussianNoise::full_diagonal), of the length of `out`) as `l[i] z[i]`
/// in a loop of the caller's fixed length, else through
/// [`add_transformed`](GaussianNoise::add_transformed) (the same operations).
#[inline(always)]
fn add_noise(noise: &GaussianNoise, diagonal: Option<&[f64]>, z: &[f64], out: &mut [f64]) {
    match diagonal {
        Some(l) => {
            let z = &z[..out.len()];
            for i in 0..out.len() {
                out[i] += l[i] * z[i];
            }
        }
        None => noise.add_transformed(z, out),
    }
}

/// Solves $L z = v$ in place for a lower-triangular $L$ (column-major) whose diagonal
/// holds the reciprocals $1 / l_{jj}$, and returns $\|z\|^2$.
#[inline]
fn forward_norm2(l: &[f64], v: &mut [f64]) -> f64 {
    let n = v.len();
    let mut acc = 0.0;
    for j in 0..n {
        let z = v[j] * l[j + j * n];
        v[j] = z;
        acc += z * z;
        for i in j + 1..n {
            v[i] -= l[i + j * n] * z;
        }
    }
    acc
}

/// Replaces the diagonal of a Cholesky factor by its reciprocals (for [`forward_norm2`]).
pub(crate) fn invert_diagonal(l: &mut [f64], n: usize) {
    for j in 0..n {
        l[j + j * n] = 1.0 / l[j + j * n];
    }
}

impl Simulation {
    /// The scenario's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Sample time $h$ in seconds.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Number of samples $N$.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// The scenario's seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// `(n, m, p)`: states, inputs, outputs.
    pub fn dims(&self) -> (usize, usize, usize) {
        (self.n, self.m, self.p)
    }
    /// The discrete $F$ (eq. 10).
    pub fn f(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.f, self.n, self.n)
    }
    /// The discrete $G$ (eq. 10).
    pub fn g(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.g, self.n, self.m)
    }
    /// $C$ (eq. 11).
    pub fn c(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.c, self.p, self.n)
    }
    /// The observer design (`dlqe`, eqs. 15-17): gains and steady-state covariances.
    pub fn design(&self) -> &Dlqe {
        &self.design
    }
    /// The state-feedback gain $L$ of the servo law (`dlqr`, eqs. 22-23), if the
    /// controller is `servo`.
    pub fn feedback_gain(&self) -> Option<MatRef<'_, f64>> {
        match &self.law {
            Law::Servo { gain } => Some(gain.as_ref()),
            _ => None,
        }
    }
    /// The 0-based indices of the tracked outputs (empty for open loop).
    pub fn tracked_outputs(&self) -> &[usize] {
        &self.tracked
    }
    /// The process and measurement noise generators.
    pub fn noise(&self) -> (&GaussianNoise, &GaussianNoise) {
        (&self.process, &self.measurement)
    }

    /// A fresh workspace for [`run_into`](Self::run_into).
    pub fn workspace(&self) -> Workspace {
        Workspace {
            state: self.template.clone(),
            x: vec![0.0; self.n],
            x_next: vec![0.0; self.n],
            y: vec![0.0; self.p],
            y_obs: vec![0.0; self.p],
            u: vec![0.0; self.m],
            e: vec![0.0; self.n.max(self.p)],
            chol: vec![0.0; self.n * self.n],
            w: vec![0.0; self.p],
            z: vec![0.0; NOISE_BLOCK * (self.measurement.rank() + self.process.rank())],
        }
    }

    /// An empty trajectory of the right size for [`run_into`](Self::run_into).
    pub fn trajectory(&self) -> Trajectory {
        let (n, m, p, nr, s) = (self.n, self.m, self.p, self.tracked.len(), self.horizon);
        Trajectory {
            n,
            m,
            p,
            nr,
            steps: s,
            dt: self.dt,
            x: vec![0.0; s * n],
            x_hat: vec![0.0; s * n],
            x_bar: vec![0.0; s * n],
            y: vec![0.0; s * p],
            u: vec![0.0; s * m],
            x_ref: self.x_ref.clone(),
            u_ref: self.u_ref.clone(),
            r: self.reference.clone(),
            innovation: vec![0.0; s * p],
            nees: vec![0.0; s],
            nis: vec![0.0; s],
        }
    }

    /// One closed-loop run with the generator `Xoshiro256PlusPlus::seed_from_u64(seed)`;
    /// allocates the result. [`run_into`](Self::run_into) is the allocation-free form.
    pub fn run(&self, seed: u64) -> Trajectory {
        let mut ws = self.workspace();
        let mut traj = self.trajectory();
        self.run_into(seed, &mut ws, &mut traj);
        traj
    }

    /// One closed-loop run into `traj`, reusing `ws`. Per sample $k$, in this order:
    ///
    /// 1. $y(k) = C x(k) + D u(k) + w(k)$, drawing $w(k) \sim N(0, R_w)$;
    /// 2. the controller: `servo` calls [`Lqg::step`] (observer correction, the servo law
    ///    $u = u_{ref} - L(\hat x - x_{ref})$, observer prediction); `finite_horizon` and
    ///    `open_loop` correct the observer with $y(k)$, compute $u(k)$ (the tracking law on
    ///    $\hat x(k)$, or the given input) and predict with it;
    /// 3. $x(k+1) = F x(k) + G u(k) + v(k)$, drawing $v(k) \sim N(0, R_v)$.
    ///
    /// The random stream is consumed in that order ($w$ then $v$, `rank` normals each), so
    /// a run depends only on the simulation and `seed`.
    ///
    /// Does not allocate for the filtering and predictive observers; for the Kalman
    /// filter only the reset of its covariance at the start validates $P(0)$.
    ///
    /// # Panics
    /// When `ws` or `traj` were made by another simulation with other dimensions (a
    /// programming error).
    pub fn run_into(&self, seed: u64, ws: &mut Workspace, traj: &mut Trajectory) {
        let (n, m, p) = (self.n, self.m, self.p);
        assert!(
            ws.x.len() == n && ws.u.len() == m && traj.steps == self.horizon && traj.n == n,
            "workspace or trajectory of another simulation"
        );
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        match &mut ws.state {
            LoopState::Servo(l) => l.reset(&self.xhat0),
            LoopState::Direct(o) => o.reset(&self.xhat0),
        }
        if let (Some(p0), AnyObserver::Kalman(kf)) = (
            &self.kalman_p0,
            match &mut ws.state {
                LoopState::Servo(l) => l.observer_mut(),
                LoopState::Direct(o) => o,
            },
        ) {
            kf.reset_with_covariance(&self.xhat0, p0.as_ref())
                .expect("P(0) validated at build");
        }
        ws.x.copy_from_slice(&self.x0);
        traj.x_ref.copy_from_slice(&self.x_ref);
        traj.u_ref.copy_from_slice(&self.u_ref);
        traj.r.copy_from_slice(&self.reference);
        // One dispatch a run on the orders: the loop below compiled for the paper's
        // (4, 2, 1) and other small plants unrolls its products and folds its slice
        // checks; the same code with runtime orders runs the others (same operations).
        with_dims!((n, p, m), d => self.run_loop(d, &mut rng, ws, traj))
    }
    /// The loop of [`run_into`](Self::run_into) for the orders `d`.
    #[inline(always)]
    fn run_loop<D: Dims>(
        &self,
        d: D,
        rng: &mut Xoshiro256PlusPlus,
        ws: &mut Workspace,
        traj: &mut Trajectory,
    ) {
        let (n, m, p) = (d.n(), d.m(), d.p());
        let nr = self.tracked.len();
        let (rw, rv) = (self.measurement.rank(), self.process.rank());
        let per_step = rw + rv;
        let (f, g, c, dm) = (
            &self.f[..n * n],
            &self.g[..n * m],
            &self.c[..p * n],
            &self.d[..p * m],
        );
        // Diagonal covariances of full rank (the paper's): their products unrolled.
        let w_diagonal = self.measurement.full_diagonal().map(|l| &l[..p]);
        let v_diagonal = self.process.full_diagonal().map(|l| &l[..n]);
        let predictive = self.kind == ObserverKind::Predictive;
        // The recorded rows of each sample, in sample order.
        let rows = traj
            .x_bar
            .chunks_exact_mut(n)
            .zip(traj.x_hat.chunks_exact_mut(n))
            .zip(traj.innovation.chunks_exact_mut(p))
            .zip(traj.x.chunks_exact_mut(n))
            .zip(traj.y.chunks_exact_mut(p))
            .zip(traj.u.chunks_exact_mut(m))
            .zip(traj.nees.iter_mut().zip(traj.nis.iter_mut()));
        let mut zs: &[f64] = &[];
        for (k, ((((((xbar, xhat), innov), x_rec), y_rec), u_rec), (nees, nis))) in rows.enumerate()
        {
            // The normals of the next block of samples, in the order the samples use
            // them: w(k) then v(k), sample after sample.
            if zs.len() < per_step {
                let block = (self.horizon - k).min(NOISE_BLOCK) * per_step;
                fill_standard_normal(rng, &mut ws.z[..block]);
                zs = &ws.z[..block];
            }
            let (zw, rest) = zs.split_at(rw);
            let (zv, rest) = rest.split_at(rv);
            zs = rest;
            let x = &ws.x[..n];
            let u = &mut ws.u[..m];
            // Open-loop input is known before the measurement (for D u).
            if let Law::OpenLoop { inputs } = &self.law {
                u.copy_from_slice(&inputs[k * m..(k + 1) * m]);
            }
            // 1. y = C x + D u + w.
            let y = &mut ws.y[..p];
            for i in 0..p {
                let mut s = 0.0;
                for j in 0..n {
                    s += c[i + j * p] * x[j];
                }
                y[i] = s;
            }
            let w = &mut ws.w[..p];
            w.fill(0.0);
            add_noise(&self.measurement, w_diagonal, zw, w);
            let y_obs = &mut ws.y_obs[..p];
            for i in 0..p {
                let mut du = 0.0;
                if self.open_loop {
                    for j in 0..m {
                        du += dm[i + j * p] * u[j];
                    }
                }
                y_obs[i] = y[i] + w[i];
                y[i] += du + w[i];
            }
            // 2. Observer and control law.
            xbar.copy_from_slice(&ws.state.observer().prediction()[..n]);
            match &mut ws.state {
                LoopState::Servo(lqg) => {
                    let step = lqg.step(y_obs, &self.reference[k * nr..(k + 1) * nr]);
                    u.copy_from_slice(&step[..m]);
                }
                LoopState::Direct(obs) => {
                    obs.correct(y_obs);
                    if let Law::FiniteHorizon(fh) = &self.law {
                        fh.input(k, obs.estimate(), u);
                    }
                    obs.predict(u);
                }
            }
            let obs = ws.state.observer();
            let (estimate, innovation) = obs.estimate_and_innovation();
            if predictive {
                xhat.copy_from_slice(xbar);
            } else {
                xhat.copy_from_slice(&estimate[..n]);
            }
            let innovation = &innovation[..p];
            innov.copy_from_slice(innovation);
            x_rec.copy_from_slice(x);
            y_rec.copy_from_slice(y);
            u_rec.copy_from_slice(u);
            // NEES and NIS against the observer's own covariances.
            let e = &mut ws.e[..n.max(p)];
            for i in 0..n {
                e[i] = x[i] - xhat[i];
            }
            (*nees, *nis) = match obs {
                AnyObserver::Kalman(kf) => {
                    let nees = if cholesky_into(&mut ws.chol, kf.covariance_a_posteriori()) {
                        invert_diagonal(&mut ws.chol, n);
                        forward_norm2(&ws.chol, &mut e[..n])
                    } else {
                        f64::NAN
                    };
                    (nees, kf.nis())
                }
                _ => {
                    let nees = self
                        .est_chol
                        .as_ref()
                        .map_or(f64::NAN, |l| forward_norm2(&l[..n * n], &mut e[..n]));
                    let nis = match &self.innov_chol {
                        Some(l) => {
                            e[..p].copy_from_slice(innovation);
                            forward_norm2(&l[..p * p], &mut e[..p])
                        }
                        None => f64::NAN,
                    };
                    (nees, nis)
                }
            };
            // 3. x(k+1) = F x + G u + v.
            let x_next = &mut ws.x_next[..n];
            for i in 0..n {
                let mut s = 0.0;
                for j in 0..n {
                    s += f[i + j * n] * x[j];
                }
                for j in 0..m {
                    s += g[i + j * n] * u[j];
                }
                x_next[i] = s;
            }
            add_noise(&self.process, v_diagonal, zv, x_next);
            std::mem::swap(&mut ws.x, &mut ws.x_next);
        }
    }
}

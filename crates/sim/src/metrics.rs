//! Metrics of one run: the servo response of Figs. 6-8 (rise, settling, overshoot, peak
//! angle, control effort, the realised cost of eq. 20) and the observer's accuracy and
//! consistency (Figs. 4-5).

use crate::simulation::{Dims, with_dims};
use crate::{Simulation, Trajectory, chi2_quantile};
use serde::{Deserialize, Serialize};

/// A sample index and its time $t = k h$.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Instant {
    /// Sample index $k$.
    pub k: usize,
    /// Time $k h$ in seconds.
    pub t: f64,
}

/// The 10-90 % rise of the tracked output.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rise {
    /// First sample at or beyond 10 % of the step.
    pub from: Instant,
    /// First sample at or beyond 90 % of the step.
    pub to: Instant,
    /// `to.t - from.t`.
    pub seconds: f64,
}

/// The extremum of one signal: the value of largest magnitude (with its sign) and when.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// The value of largest $|\cdot|$.
    pub value: f64,
    /// When it occurs (first occurrence).
    pub at: Instant,
}

/// The servo response of the first tracked output (the paper's Fig. 7: position 0 ->
/// 100), measured on the noise-free output $C_r x(k)$, and the input (Fig. 8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServoMetrics {
    /// 0-based index into $y$ of the output measured.
    pub output: usize,
    /// Its value at $k = 0$.
    pub initial: f64,
    /// The reference at the last sample.
    pub target: f64,
    /// 10-90 % rise time (None if 90 % is never reached, or the step is zero).
    pub rise: Option<Rise>,
    /// First sample from which the output stays within `settling_band` (default 2 %) of
    /// the step size around the target until the end (None if the last sample is
    /// outside).
    pub settling: Option<Instant>,
    /// Largest excursion beyond the target, in % of the step size (0 if none).
    pub overshoot_percent: f64,
    /// The peak of every noise-free output $C x(k)$; entry 0 is the paper's peak angle
    /// $\theta$ (Fig. 7, $Y_1$).
    pub output_peaks: Vec<Peak>,
    /// Largest $|u_i(k)|$ over inputs and samples (Fig. 8).
    pub peak_control: Peak,
    /// $\sum_k u(k)^T u(k)$.
    pub total_control_effort: f64,
    /// The realised cost of eq. (20),
    /// $V = \sum_{k=0}^{N-1} (x - x_{ref})^T Q_1 (x - x_{ref}) + (u - u_{ref})^T Q_2 (u - u_{ref})$,
    /// with the controller's weights.
    pub cost: f64,
}

/// The observer's accuracy in one run, over samples $k \ge$ `burn_in` (Figs. 4-5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObserverMetrics {
    /// First sample used.
    pub burn_in: usize,
    /// RMS of $x_i - \hat x_i$ per state.
    pub rms_error: Vec<f64>,
    /// What the design predicts: $\sqrt{\operatorname{diag} Z}$ for the filtering observer
    /// and the Kalman filter (`dlqe`'s a posteriori covariance), $\sqrt{\operatorname{diag} P}$
    /// for the predictive one.
    pub predicted_std: Vec<f64>,
    /// RMS innovation per output.
    pub rms_innovation: Vec<f64>,
    /// $\sqrt{\operatorname{diag} S}$, $S = C P C^T + R$ of the design.
    pub predicted_innovation_std: Vec<f64>,
    /// Mean NEES over the samples used (expected: `n` for a consistent observer).
    pub mean_nees: f64,
    /// Mean NIS over the samples used (expected: `p`).
    pub mean_nis: f64,
}

/// All metrics of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// The servo response (None for open loop).
    pub servo: Option<ServoMetrics>,
    /// The observer's accuracy.
    pub observer: ObserverMetrics,
}

/// The chi-square consistency test of a mean of NEES or NIS values over $N$ runs, per
/// sample (Bar-Shalom, Li & Kirubarajan 2001, sec. 5.4.2): for a consistent observer
/// $N \bar\epsilon(k) \sim \chi^2(N d)$, so $\bar\epsilon(k)$ lies in
/// $[\chi^2_{0.025}(N d)/N,\ \chi^2_{0.975}(N d)/N]$ with probability 95 %.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Consistency {
    /// Degrees of freedom $d$ of one value (`n` for NEES, `p` for NIS).
    pub dim: usize,
    /// Number of runs $N$ averaged per sample.
    pub runs: usize,
    /// Mean over the samples used of the per-sample mean over runs.
    pub mean: f64,
    /// $\chi^2_{0.025}(N d)/N$.
    pub lower: f64,
    /// $\chi^2_{0.975}(N d)/N$.
    pub upper: f64,
    /// Fraction of samples $k \ge$ burn-in whose mean over runs lies within the bounds.
    pub fraction_inside: f64,
    /// Verdict: `fraction_inside >= 0.9` and `mean` within the bounds.
    pub consistent: bool,
}

impl Consistency {
    /// The test of the per-sample means `means` (samples from `burn_in` on) of $N$ =
    /// `runs` values each with `dim` degrees of freedom.
    pub fn evaluate(means: &[f64], burn_in: usize, runs: usize, dim: usize) -> Self {
        let dof = (runs * dim) as f64;
        let lower = chi2_quantile(0.025, dof) / runs as f64;
        let upper = chi2_quantile(0.975, dof) / runs as f64;
        let used = &means[burn_in.min(means.len())..];
        let count = used.len().max(1) as f64;
        let mean = used.iter().sum::<f64>() / count;
        let inside = used.iter().filter(|&&v| v >= lower && v <= upper).count() as f64 / count;
        Self {
            dim,
            runs,
            mean,
            lower,
            upper,
            fraction_inside: inside,
            consistent: inside >= 0.9 && mean >= lower && mean <= upper,
        }
    }
}

/// The first sample of largest magnitude of `v(0), ..., v(len - 1)` (strictly larger
/// values replace the best; NaN never does).
#[inline]
fn peak(v: impl Fn(usize) -> f64, len: usize, dt: f64) -> Peak {
    let (mut best, mut top) = (0, v(0).abs());
    for k in 1..len {
        let a = v(k).abs();
        if a > top {
            (best, top) = (k, a);
        }
    }
    Peak {
        value: v(best),
        at: Instant {
            k: best,
            t: best as f64 * dt,
        },
    }
}

/// The noise-free output $(C x)_i$ of one sample, summed in state order: the value every
/// servo metric reads.
#[inline]
fn output_of(c: &[f64], p: usize, i: usize, xk: &[f64]) -> f64 {
    xk.iter()
        .enumerate()
        .map(|(j, x)| c[i + j * p] * x)
        .sum::<f64>()
}

/// $(v - v_0)^T W (v - v_0)$ for a symmetric `W` (column-major, `d x d`):
/// $\sum_j e_j \sum_i w_{ij} e_i$ with $e = v - v_0$, each sum in index order. Every
/// weight takes part, so a non-finite deviation makes the value NaN or infinite even
/// where its weight is zero (0 * inf is NaN).
#[inline(always)]
fn quadratic(w: &[f64], v: &[f64], v0: &[f64]) -> f64 {
    let d = v.len();
    let mut acc = 0.0;
    for (j, wj) in w[..d * d].chunks_exact(d).enumerate() {
        let mut col = 0.0;
        for i in 0..d {
            col += wj[i] * (v[i] - v0[i]);
        }
        acc += (v[j] - v0[j]) * col;
    }
    acc
}

/// Every scalar of [`ServoMetrics`] but the output peaks.
struct ServoScan {
    initial: f64,
    target: f64,
    rise: Option<Rise>,
    settling: Option<Instant>,
    overshoot_percent: f64,
    peak_control: Peak,
    total_control_effort: f64,
    cost: f64,
}

impl Simulation {
    /// The metrics of a run of this simulation: [`ServoMetrics`] (for `servo` and
    /// `finite_horizon`) and [`ObserverMetrics`].
    pub fn metrics(&self, traj: &Trajectory) -> RunMetrics {
        RunMetrics {
            servo: self.servo_metrics(traj),
            observer: self.observer_metrics(traj),
        }
    }

    /// The peak of the noise-free output $(C x)_i$ over the run.
    fn output_peak(&self, traj: &Trajectory, i: usize) -> Peak {
        with_dims!((self.n, self.p, self.m), d => self.output_peak_in(d, traj, i))
    }

    /// [`output_peak`](Self::output_peak) for the orders `d`.
    #[inline(always)]
    fn output_peak_in<D: Dims>(&self, d: D, traj: &Trajectory, i: usize) -> Peak {
        let (n, p, s) = (d.n(), d.p(), traj.steps);
        let (c, x) = (&self.c[..p * n], &traj.x[..s * n]);
        peak(|k| output_of(c, p, i, &x[k * n..(k + 1) * n]), s, self.dt)
    }

    /// The scalars of the servo response of output `out`, allocation-free.
    fn servo_scan(&self, traj: &Trajectory, out: usize) -> ServoScan {
        with_dims!((self.n, self.p, self.m), d => self.servo_scan_in(d, traj, out))
    }

    /// [`servo_scan`](Self::servo_scan) for the orders `d`: one pass over the samples for
    /// rise, settling and overshoot (the first, last or largest sample of each
    /// definition, as a scan of the whole run finds it) and the realised cost, then the
    /// input peak and the effort.
    #[inline(always)]
    fn servo_scan_in<D: Dims>(&self, d: D, traj: &Trajectory, out: usize) -> ServoScan {
        let (n, m, p) = (d.n(), d.m(), d.p());
        let (nr, s, dt) = (self.tracked.len(), traj.steps, self.dt);
        let c = &self.c[..p * n];
        let (x, xr) = (&traj.x[..s * n], &traj.x_ref[..s * n]);
        let (u, ur) = (&traj.u[..s * m], &traj.u_ref[..s * m]);
        let initial = output_of(c, p, out, &x[..n]);
        let target = traj.r[(s - 1) * nr];
        let step = target - initial;
        let dir = if step >= 0.0 { 1.0 } else { -1.0 };
        let inst = |k: usize| Instant {
            k,
            t: k as f64 * dt,
        };
        let band = self.metrics.settling_band * step.abs();
        let inside = |y: f64| (y - target).abs() <= band;
        let (mut k10, mut k90, mut last_outside) = (None, None, None);
        let mut overshoot_percent = 0.0f64;
        let mut last = initial;
        let mut cost = 0.0;
        for k in 0..s {
            let (xk, uk) = (&x[k * n..(k + 1) * n], &u[k * m..(k + 1) * m]);
            let y = output_of(c, p, out, xk);
            if step != 0.0 {
                let progress = (y - initial) / step;
                if k10.is_none() && progress >= 0.1 {
                    k10 = Some(k);
                }
                if k90.is_none() && progress >= 0.9 {
                    k90 = Some(k);
                }
                overshoot_percent =
                    f64::max(overshoot_percent, (y - target) * dir / step.abs() * 100.0);
            }
            if !inside(y) {
                last_outside = Some(k);
            }
            last = y;
            if let Some((q, r)) = &self.cost_weights {
                let (xrk, urk) = (&xr[k * n..(k + 1) * n], &ur[k * m..(k + 1) * m]);
                cost += quadratic(&q[..n * n], xk, xrk) + quadratic(&r[..m * m], uk, urk);
            }
        }
        let rise = match (k10, k90) {
            (Some(a), Some(b)) => Some(Rise {
                from: inst(a),
                to: inst(b),
                seconds: (b - a) as f64 * dt,
            }),
            _ => None,
        };
        // The first sample of the run of samples inside the band that ends the run.
        let settling = inside(last).then(|| inst(last_outside.map_or(0, |k| k + 1)));
        let mut peak_control = peak(|k| u[k * m], s, dt);
        for i in 1..m {
            let pk = peak(|k| u[k * m + i], s, dt);
            if pk.value.abs() > peak_control.value.abs() {
                peak_control = pk;
            }
        }
        ServoScan {
            initial,
            target,
            rise,
            settling,
            overshoot_percent,
            peak_control,
            total_control_effort: u.iter().map(|u| u * u).sum(),
            cost,
        }
    }

    /// The servo response of the first tracked output, Figs. 6-8; None for open loop.
    pub fn servo_metrics(&self, traj: &Trajectory) -> Option<ServoMetrics> {
        let &out = self.tracked.first()?;
        let scan = self.servo_scan(traj, out);
        Some(ServoMetrics {
            output: out,
            initial: scan.initial,
            target: scan.target,
            rise: scan.rise,
            settling: scan.settling,
            overshoot_percent: scan.overshoot_percent,
            output_peaks: (0..self.p).map(|i| self.output_peak(traj, i)).collect(),
            peak_control: scan.peak_control,
            total_control_effort: scan.total_control_effort,
            cost: scan.cost,
        })
    }

    /// The scalar metrics of a run as numbers (NaN where undefined), in the order of
    /// [`metric_names`](Self::metric_names), appended to `out`: the same values as
    /// [`metric_values`](Self::metric_values) of [`metrics`](Self::metrics), without
    /// building [`RunMetrics`] (no allocation once `out` has room; what each Monte Carlo
    /// run computes).
    pub fn metric_values_of(&self, traj: &Trajectory, out: &mut Vec<f64>) {
        if let Some(&o) = self.tracked.first() {
            let s = self.servo_scan(traj, o);
            out.push(s.rise.map_or(f64::NAN, |r| r.seconds));
            out.push(s.settling.map_or(f64::NAN, |i| i.t));
            out.push(s.settling.map_or(f64::NAN, |i| i.k as f64));
            out.push(s.overshoot_percent);
            for i in 0..self.p {
                let p = self.output_peak(traj, i);
                out.push(p.value);
                out.push(p.at.t);
            }
            out.push(s.peak_control.value.abs());
            out.push(s.total_control_effort);
            out.push(s.cost);
        }
        let b = self.burn_in_of(traj);
        let first = out.len();
        out.resize(first + self.n, 0.0);
        rms_errors(traj, b, &mut out[first..]);
        out.push(mean_from(&traj.nees, b));
        out.push(mean_from(&traj.nis, b));
    }

    /// The first sample the observer metrics count.
    fn burn_in_of(&self, traj: &Trajectory) -> usize {
        self.metrics.burn_in.min(traj.steps - 1)
    }

    /// RMS estimation error per state against the design's $\sqrt{\operatorname{diag} Z}$,
    /// and the mean NEES and NIS of one run, over samples from `metrics.burn_in` on.
    pub fn observer_metrics(&self, traj: &Trajectory) -> ObserverMetrics {
        let (n, p, s) = (self.n, self.p, traj.steps);
        let b = self.burn_in_of(traj);
        let cnt = (s - b) as f64;
        let rms_innovation = (0..p)
            .map(|i| {
                ((b..s)
                    .map(|k| traj.innovation[k * p + i].powi(2))
                    .sum::<f64>()
                    / cnt)
                    .sqrt()
            })
            .collect();
        ObserverMetrics {
            burn_in: b,
            rms_error: {
                let mut rms = vec![0.0; n];
                rms_errors(traj, b, &mut rms);
                rms
            },
            predicted_std: self.predicted_std.clone(),
            rms_innovation,
            predicted_innovation_std: self.predicted_innovation_std.clone(),
            mean_nees: mean_from(&traj.nees, b),
            mean_nis: mean_from(&traj.nis, b),
        }
    }
}

/// The RMS of $x_i - \hat x_i$ over samples `b..` for every state, into `rms` (length
/// n): the squares of each state summed in sample order, all states in one pass.
fn rms_errors(traj: &Trajectory, b: usize, rms: &mut [f64]) {
    let (n, s) = (traj.n, traj.steps);
    rms.fill(0.0);
    let (x, x_hat) = (&traj.x[b * n..s * n], &traj.x_hat[b * n..s * n]);
    for (xk, hk) in x.chunks_exact(n).zip(x_hat.chunks_exact(n)) {
        for ((r, a), h) in rms.iter_mut().zip(xk).zip(hk) {
            *r += (a - h).powi(2);
        }
    }
    for r in rms {
        *r = (*r / (s - b) as f64).sqrt();
    }
}

/// The mean of `v[b..]`.
fn mean_from(v: &[f64], b: usize) -> f64 {
    v[b..].iter().sum::<f64>() / (v.len() - b) as f64
}

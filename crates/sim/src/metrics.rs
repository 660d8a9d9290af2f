//! Metrics of one run: the servo response of Figs. 6-8 (rise, settling, overshoot, peak
//! angle, control effort, the realised cost of eq. 20) and the observer's accuracy and
//! consistency (Figs. 4-5).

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

/// The first entry of largest magnitude of `values[offset + stride * k]`, `k < len`.
fn peak(values: &[f64], offset: usize, stride: usize, len: usize, dt: f64) -> Peak {
    let v = |k: usize| values[offset + stride * k];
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

impl Simulation {
    /// The metrics of a run of this simulation: [`ServoMetrics`] (for `servo` and
    /// `finite_horizon`) and [`ObserverMetrics`].
    pub fn metrics(&self, traj: &Trajectory) -> RunMetrics {
        RunMetrics {
            servo: self.servo_metrics(traj),
            observer: self.observer_metrics(traj),
        }
    }

    /// The servo response of the first tracked output, Figs. 6-8; None for open loop.
    pub fn servo_metrics(&self, traj: &Trajectory) -> Option<ServoMetrics> {
        let &out = self.tracked.first()?;
        let (n, m, p, nr, s, dt) = (
            self.n,
            self.m,
            self.p,
            self.tracked.len(),
            traj.steps,
            self.dt,
        );
        // The noise-free outputs C x(k), each evaluated once and stored by output
        // (`ys[i * s + k]`): the scans below read contiguous columns.
        let c = &self.c;
        let mut ys = vec![0.0; s * p];
        for (k, xk) in traj.x.chunks_exact(n).enumerate() {
            for i in 0..p {
                ys[i * s + k] = xk
                    .iter()
                    .enumerate()
                    .map(|(j, x)| c[i + j * p] * x)
                    .sum::<f64>();
            }
        }
        let yo = &ys[out * s..(out + 1) * s];
        let initial = yo[0];
        let target = traj.r[(s - 1) * nr];
        let step = target - initial;
        let dir = if step >= 0.0 { 1.0 } else { -1.0 };
        let inst = |k: usize| Instant {
            k,
            t: k as f64 * dt,
        };
        let rise = if step != 0.0 {
            let progress = |y: f64| (y - initial) / step;
            let k10 = yo.iter().position(|&y| progress(y) >= 0.1);
            let k90 = yo.iter().position(|&y| progress(y) >= 0.9);
            match (k10, k90) {
                (Some(a), Some(b)) => Some(Rise {
                    from: inst(a),
                    to: inst(b),
                    seconds: (b - a) as f64 * dt,
                }),
                _ => None,
            }
        } else {
            None
        };
        let band = self.metrics.settling_band * step.abs();
        let inside = |y: f64| (y - target).abs() <= band;
        let settling = if inside(yo[s - 1]) {
            // The first sample of the run of samples inside the band that ends the run.
            let outside = yo.iter().rposition(|&y| !inside(y));
            Some(inst(outside.map_or(0, |k| k + 1)))
        } else {
            None
        };
        let overshoot_percent = if step != 0.0 {
            yo.iter()
                .map(|&y| (y - target) * dir / step.abs() * 100.0)
                .fold(0.0f64, f64::max)
        } else {
            0.0
        };
        let output_peaks = ys
            .chunks_exact(s)
            .map(|col| peak(col, 0, 1, s, dt))
            .collect();
        let peak_control = {
            let mut best = peak(&traj.u, 0, m, s, dt);
            for i in 1..m {
                let pk = peak(&traj.u, i, m, s, dt);
                if pk.value.abs() > best.value.abs() {
                    best = pk;
                }
            }
            best
        };
        let total_control_effort = traj.u.iter().map(|u| u * u).sum();
        let cost = self.cost_weights.as_ref().map_or(0.0, |(q, r)| {
            // The deviations of each sample, formed once; the sum in the order k, then
            // j, then i, over the nonzero weights only while the deviations are finite
            // (then a zero weight adds an exact zero to a sum that starts at +0: the
            // same value), over all weights otherwise (0 * inf is NaN).
            let mut v = 0.0;
            let (mut e, mut w) = (vec![0.0; n], vec![0.0; m]);
            let nonzero = |a: &[f64], d: usize| -> Vec<(usize, usize, f64)> {
                (0..d)
                    .flat_map(|j| (0..d).map(move |i| (i, j)))
                    .filter(|&(i, j)| a[i + j * d] != 0.0)
                    .map(|(i, j)| (i, j, a[i + j * d]))
                    .collect()
            };
            let (qn, rn) = (nonzero(q, n), nonzero(r, m));
            let weigh = |v: &mut f64, e: &[f64], a: &[f64], sparse: &[(usize, usize, f64)]| {
                let mut finite = true;
                for x in e {
                    finite &= x.is_finite();
                }
                if finite {
                    for &(i, j, aij) in sparse {
                        *v += e[i] * aij * e[j];
                    }
                } else {
                    let d = e.len();
                    for j in 0..d {
                        for i in 0..d {
                            *v += e[i] * a[i + j * d] * e[j];
                        }
                    }
                }
            };
            let (x, xr) = (&traj.x[..s * n], &traj.x_ref[..s * n]);
            let (u, ur) = (&traj.u[..s * m], &traj.u_ref[..s * m]);
            for k in 0..s {
                let (xk, xrk) = (&x[k * n..(k + 1) * n], &xr[k * n..(k + 1) * n]);
                for i in 0..n {
                    e[i] = xk[i] - xrk[i];
                }
                weigh(&mut v, &e, q, &qn);
                let (uk, urk) = (&u[k * m..(k + 1) * m], &ur[k * m..(k + 1) * m]);
                for i in 0..m {
                    w[i] = uk[i] - urk[i];
                }
                weigh(&mut v, &w, r, &rn);
            }
            v
        });
        Some(ServoMetrics {
            output: out,
            initial,
            target,
            rise,
            settling,
            overshoot_percent,
            output_peaks,
            peak_control,
            total_control_effort,
            cost,
        })
    }

    /// RMS estimation error per state against the design's $\sqrt{\operatorname{diag} Z}$,
    /// and the mean NEES and NIS of one run, over samples from `metrics.burn_in` on.
    pub fn observer_metrics(&self, traj: &Trajectory) -> ObserverMetrics {
        let (n, p, s) = (self.n, self.p, traj.steps);
        let b = self.metrics.burn_in.min(s - 1);
        let cnt = (s - b) as f64;
        let rms_error = (0..n)
            .map(|i| {
                ((b..s)
                    .map(|k| (traj.x[k * n + i] - traj.x_hat[k * n + i]).powi(2))
                    .sum::<f64>()
                    / cnt)
                    .sqrt()
            })
            .collect();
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
            rms_error,
            predicted_std: self.predicted_std.clone(),
            rms_innovation,
            predicted_innovation_std: self.predicted_innovation_std.clone(),
            mean_nees: traj.nees[b..].iter().sum::<f64>() / cnt,
            mean_nis: traj.nis[b..].iter().sum::<f64>() / cnt,
        }
    }
}

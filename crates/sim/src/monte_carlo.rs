//! Monte Carlo studies: $N$ runs with per-run random streams, in parallel, reduced in run
//! order into per-sample means and percentile envelopes and metric distributions.

use crate::metrics::{Consistency, RunMetrics};
use crate::{SimError, Simulation, Trajectory, run_seed};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A recorded signal of a [`Trajectory`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Signal {
    /// The state $x$.
    X,
    /// The estimate $\hat x$.
    XHat,
    /// The prediction $\bar x$.
    XBar,
    /// The measurement $y$.
    Y,
    /// The input $u$.
    U,
    /// The state target $x_{ref}$.
    XRef,
    /// The innovation.
    Innovation,
    /// NEES per sample.
    Nees,
    /// NIS per sample.
    Nis,
}

impl Signal {
    /// The CSV column prefix (`x`, `xhat`, `xbar`, `y`, `u`, `xref`, `innov`, `nees`,
    /// `nis`).
    pub fn prefix(self) -> &'static str {
        match self {
            Signal::X => "x",
            Signal::XHat => "xhat",
            Signal::XBar => "xbar",
            Signal::Y => "y",
            Signal::U => "u",
            Signal::XRef => "xref",
            Signal::Innovation => "innov",
            Signal::Nees => "nees",
            Signal::Nis => "nis",
        }
    }

    fn dim(self, t: &Trajectory) -> usize {
        match self {
            Signal::X | Signal::XHat | Signal::XBar | Signal::XRef => t.n,
            Signal::Y | Signal::Innovation => t.p,
            Signal::U => t.m,
            Signal::Nees | Signal::Nis => 1,
        }
    }

    fn data(self, t: &Trajectory) -> &[f64] {
        match self {
            Signal::X => &t.x,
            Signal::XHat => &t.x_hat,
            Signal::XBar => &t.x_bar,
            Signal::Y => &t.y,
            Signal::U => &t.u,
            Signal::XRef => &t.x_ref,
            Signal::Innovation => &t.innovation,
            Signal::Nees => &t.nees,
            Signal::Nis => &t.nis,
        }
    }
}

/// What a Monte Carlo study computes. Problem data: no `Default`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonteCarloOptions {
    /// Number of runs $N \ge 1$.
    pub runs: usize,
    /// The signals whose per-sample mean and 5/50/95 % envelopes are returned. Memory:
    /// `runs x steps x columns x 8` bytes while reducing.
    pub signals: Vec<Signal>,
}

impl MonteCarloOptions {
    /// `runs` runs with envelopes of $x$, $y$ and $u$ (the paper's Figs. 6-8).
    pub fn new(runs: usize) -> Self {
        Self {
            runs,
            signals: vec![Signal::X, Signal::Y, Signal::U],
        }
    }
}

/// Per-sample mean and percentile envelope of one column of a signal over the runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// The signal.
    pub signal: Signal,
    /// 0-based component of the signal.
    pub index: usize,
    /// Column name as in the CSV (`y2`: 1-based).
    pub column: String,
    /// Mean over the runs per sample (summed in run order).
    pub mean: Vec<f64>,
    /// 5 % percentile per sample.
    pub p05: Vec<f64>,
    /// Median per sample.
    pub p50: Vec<f64>,
    /// 95 % percentile per sample.
    pub p95: Vec<f64>,
}

/// The distribution of a scalar metric over the runs (runs where the metric is
/// undefined, e.g. never settled, are not counted).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    /// Runs where the metric is defined.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    /// Minimum.
    pub min: f64,
    /// 5 % percentile.
    pub p05: f64,
    /// Median.
    pub p50: f64,
    /// 95 % percentile.
    pub p95: f64,
    /// Maximum.
    pub max: f64,
}

/// The result of [`Simulation::monte_carlo`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonteCarlo {
    /// The scenario's name.
    pub scenario: String,
    /// Number of runs $N$.
    pub runs: usize,
    /// Base seed; run `i` used [`run_seed`]`(seed, i)`.
    pub seed: u64,
    /// Samples per run.
    pub steps: usize,
    /// Sample time.
    pub dt: f64,
    /// Envelopes of the requested signals, in the order requested.
    pub envelopes: Vec<Envelope>,
    /// Distributions of every scalar of [`RunMetrics`], by name (`overshoot_percent`,
    /// `settling_time_s`, `peak_y1`, `rms_error_x3`, `mean_nees`, ...).
    pub metrics: BTreeMap<String, Distribution>,
    /// Mean NEES over the runs per sample.
    pub mean_nees: Vec<f64>,
    /// Mean NIS over the runs per sample.
    pub mean_nis: Vec<f64>,
    /// The NEES consistency test (dimension `n`).
    pub nees: Consistency,
    /// The NIS consistency test (dimension `p`).
    pub nis: Consistency,
}

/// Runs per work unit: fixed, so the partition of the work does not depend on the
/// number of threads.
const CHUNK: usize = 32;

/// The 5, 50 and 95 % percentiles of `v` with linear interpolation between order
/// statistics (NumPy's default), reordering `v`; `v` non-empty, no NaN.
///
/// One selection of the median over all of `v`, then the 5 % one among the values below
/// it and the 95 % one among those above: about half the work of three selections over
/// all of `v`, and the same order statistics, so the same values.
fn percentiles_5_50_95(v: &mut [f64]) -> (f64, f64, f64) {
    let last = (v.len() - 1) as f64;
    let at = |q: f64| {
        let pos = q * last;
        let lo = pos.floor() as usize;
        (lo, pos - lo as f64)
    };
    let min = |s: &[f64]| s.iter().copied().fold(f64::INFINITY, f64::min);
    let lerp = |a: f64, frac: f64, next: Option<f64>| match next {
        Some(b) if frac != 0.0 => a + frac * (b - a),
        _ => a,
    };
    let ((l05, f05), (l50, f50), (l95, f95)) = (at(0.05), at(0.5), at(0.95));
    let (below, &mut median, above) = v.select_nth_unstable_by(l50, f64::total_cmp);
    // The order statistic after the median.
    let after_median = (!above.is_empty()).then(|| min(above));
    let p50 = lerp(median, f50, after_median);
    let p05 = if l05 == l50 {
        lerp(median, f05, after_median)
    } else {
        let (_, &mut a, rest) = below.select_nth_unstable_by(l05, f64::total_cmp);
        let next = if rest.is_empty() { median } else { min(rest) };
        lerp(a, f05, Some(next))
    };
    let p95 = if l95 == l50 {
        lerp(median, f95, after_median)
    } else {
        let (_, &mut a, rest) = above.select_nth_unstable_by(l95 - l50 - 1, f64::total_cmp);
        lerp(a, f95, (!rest.is_empty()).then(|| min(rest)))
    };
    (p05, p50, p95)
}

fn distribution(mut v: Vec<f64>) -> Distribution {
    v.retain(|x| !x.is_nan());
    let count = v.len();
    if count == 0 {
        let nan = f64::NAN;
        return Distribution {
            count,
            mean: nan,
            std: nan,
            min: nan,
            p05: nan,
            p50: nan,
            p95: nan,
            max: nan,
        };
    }
    let mean = v.iter().sum::<f64>() / count as f64;
    let var = if count > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (count - 1) as f64
    } else {
        0.0
    };
    v.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        let pos = q * (count - 1) as f64;
        let lo = pos.floor() as usize;
        let hi = (lo + 1).min(count - 1);
        v[lo] + (pos - lo as f64) * (v[hi] - v[lo])
    };
    Distribution {
        count,
        mean,
        std: var.sqrt(),
        min: v[0],
        p05: pct(0.05),
        p50: pct(0.5),
        p95: pct(0.95),
        max: v[count - 1],
    }
}

impl Simulation {
    /// Names of the scalar metrics, in the order of [`metric_values`](Self::metric_values).
    pub fn metric_names(&self) -> Vec<String> {
        let mut names = Vec::new();
        if !self.tracked.is_empty() {
            names.extend(
                [
                    "rise_time_s",
                    "settling_time_s",
                    "settling_k",
                    "overshoot_percent",
                ]
                .map(String::from),
            );
            for i in 0..self.p {
                names.push(format!("peak_y{}", i + 1));
                names.push(format!("peak_y{}_time_s", i + 1));
            }
            names.extend(["peak_control", "total_control_effort", "cost"].map(String::from));
        }
        for i in 0..self.n {
            names.push(format!("rms_error_x{}", i + 1));
        }
        names.extend(["mean_nees", "mean_nis"].map(String::from));
        names
    }

    /// The scalar metrics of one run as numbers (NaN where undefined), in the order of
    /// [`metric_names`](Self::metric_names); appended to `out`.
    pub fn metric_values(&self, m: &RunMetrics, out: &mut Vec<f64>) {
        if let Some(s) = &m.servo {
            out.push(s.rise.map_or(f64::NAN, |r| r.seconds));
            out.push(s.settling.map_or(f64::NAN, |i| i.t));
            out.push(s.settling.map_or(f64::NAN, |i| i.k as f64));
            out.push(s.overshoot_percent);
            for p in &s.output_peaks {
                out.push(p.value);
                out.push(p.at.t);
            }
            out.push(s.peak_control.value.abs());
            out.push(s.total_control_effort);
            out.push(s.cost);
        }
        out.extend_from_slice(&m.observer.rms_error);
        out.push(m.observer.mean_nees);
        out.push(m.observer.mean_nis);
    }

    /// $N$ runs of the scenario, run $i$ with seed [`run_seed`]`(scenario seed, i)`, in
    /// parallel on the current rayon pool. Returns per-sample means and 5/50/95 %
    /// envelopes of the requested signals, the distribution of every scalar metric and
    /// the NEES / NIS consistency tests over the runs.
    ///
    /// The result does not depend on the number of threads: runs are grouped into fixed
    /// chunks of 32, every sum is taken in run order, and percentiles are order
    /// statistics.
    ///
    /// # Errors
    /// [`SimError::Usage`] (`runs`) for zero runs.
    pub fn monte_carlo(&self, options: &MonteCarloOptions) -> Result<MonteCarlo, SimError> {
        self.monte_carlo_with_progress(options, &|_, _| {})
    }

    /// [`monte_carlo`](Self::monte_carlo), calling `progress(done, runs)` from the worker
    /// threads each time a chunk of runs completes (`done` only grows, and reaches
    /// `runs`); for a progress bar. The result is the same as without it.
    ///
    /// # Errors
    /// As [`monte_carlo`](Self::monte_carlo).
    pub fn monte_carlo_with_progress(
        &self,
        options: &MonteCarloOptions,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<MonteCarlo, SimError> {
        let runs = options.runs;
        let finished = std::sync::atomic::AtomicUsize::new(0);
        if runs == 0 {
            return Err(SimError::Usage {
                what: "runs",
                reason: "a Monte Carlo study needs at least one run".into(),
            });
        }
        let steps = self.horizon;
        let probe = self.trajectory();
        let mut columns: Vec<(Signal, usize)> = Vec::new();
        for &s in options.signals.iter().chain(&[Signal::Nees, Signal::Nis]) {
            for i in 0..s.dim(&probe) {
                columns.push((s, i));
            }
        }
        let ncols = columns.len();
        let nchunks = runs.div_ceil(CHUNK);
        let chunks: Vec<(Vec<f64>, Vec<f64>)> = (0..nchunks)
            .into_par_iter()
            .map(|c| {
                let first = c * CHUNK;
                let count = CHUNK.min(runs - first);
                let mut ws = self.workspace();
                let mut traj = self.trajectory();
                let mut data = vec![0.0; count * ncols * steps];
                let mut values = Vec::new();
                for r in 0..count {
                    self.run_into(run_seed(self.seed, (first + r) as u64), &mut ws, &mut traj);
                    // Layout [column][step][run in chunk]: the reduction reads the runs
                    // of a chunk contiguously.
                    for (ci, &(s, i)) in columns.iter().enumerate() {
                        let d = s.dim(&traj);
                        let src = s.data(&traj);
                        for k in 0..steps {
                            data[(ci * steps + k) * count + r] = src[k * d + i];
                        }
                    }
                    let m = self.metrics(&traj);
                    self.metric_values(&m, &mut values);
                }
                let done = finished.fetch_add(count, std::sync::atomic::Ordering::Relaxed) + count;
                progress(done, runs);
                (data, values)
            })
            .collect();
        // The NEES and NIS columns (the last two) need only their means.
        let envelope_of = |ci: usize| {
            let percentiles = ci + 2 < ncols;
            let mut buf = Vec::with_capacity(runs);
            let mut out = (
                vec![0.0; steps],
                vec![0.0; steps],
                vec![0.0; steps],
                vec![0.0; steps],
            );
            for k in 0..steps {
                buf.clear();
                for (data, _) in &chunks {
                    let count = data.len() / (ncols * steps);
                    let at = (ci * steps + k) * count;
                    buf.extend_from_slice(&data[at..at + count]);
                }
                // Summed sequentially in run order: independent of the thread count.
                let mut sum = 0.0;
                for b in &buf {
                    sum += *b;
                }
                out.0[k] = sum / runs as f64;
                if !percentiles {
                    continue;
                }
                buf.retain(|v| !v.is_nan());
                if buf.is_empty() {
                    out.1[k] = f64::NAN;
                    out.2[k] = f64::NAN;
                    out.3[k] = f64::NAN;
                } else {
                    (out.1[k], out.2[k], out.3[k]) = percentiles_5_50_95(&mut buf);
                }
            }
            out
        };
        let mut envs: Vec<_> = (0..ncols).into_par_iter().map(envelope_of).collect();
        let nis_env = envs.pop().expect("nis column");
        let nees_env = envs.pop().expect("nees column");
        let envelopes = envs
            .into_iter()
            .zip(&columns)
            .map(|((mean, p05, p50, p95), &(signal, index))| Envelope {
                signal,
                index,
                column: format!("{}{}", signal.prefix(), index + 1),
                mean,
                p05,
                p50,
                p95,
            })
            .collect();
        let names = self.metric_names();
        let nm = names.len();
        let metrics = names
            .into_iter()
            .enumerate()
            .map(|(j, name)| {
                let v: Vec<f64> = chunks
                    .iter()
                    .flat_map(|(_, vals)| vals.chunks_exact(nm).map(move |row| row[j]))
                    .collect();
                (name, distribution(v))
            })
            .collect();
        let burn = self.metrics.burn_in;
        Ok(MonteCarlo {
            scenario: self.name.clone(),
            runs,
            seed: self.seed,
            steps,
            dt: self.dt,
            envelopes,
            metrics,
            nees: Consistency::evaluate(&nees_env.0, burn, runs, self.n),
            nis: Consistency::evaluate(&nis_env.0, burn, runs, self.p),
            mean_nees: nees_env.0,
            mean_nis: nis_env.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::percentiles_5_50_95;

    /// NumPy's linear percentile from a fully sorted copy: the reference.
    fn sorted_percentile(v: &[f64], q: f64) -> f64 {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let pos = q * (s.len() - 1) as f64;
        let lo = pos.floor() as usize;
        let frac = pos - lo as f64;
        if frac == 0.0 || lo + 1 == s.len() {
            s[lo]
        } else {
            s[lo] + frac * (s[lo + 1] - s[lo])
        }
    }

    #[test]
    fn percentiles_match_a_full_sort_bit_for_bit() {
        // Seeded LCG values with many ties (rounded to a coarse grid), every length from
        // 1 to 300 and the Monte Carlo's 10 000.
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 40) % 50) as f64 * 0.25 - 3.0
        };
        for len in (1..=300).chain([10_000]) {
            let v: Vec<f64> = (0..len).map(|_| next()).collect();
            let mut w = v.clone();
            let (p05, p50, p95) = percentiles_5_50_95(&mut w);
            for (q, got) in [(0.05, p05), (0.5, p50), (0.95, p95)] {
                let want = sorted_percentile(&v, q);
                assert_eq!(got.to_bits(), want.to_bits(), "len {len}, q {q}");
            }
        }
    }
}

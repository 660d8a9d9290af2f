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

/// Buckets of the counting pass of [`Percentiles`].
const BUCKETS: usize = 1024;

/// The 5, 50 and 95 % percentiles of a sample with linear interpolation between order
/// statistics (NumPy's default), with reusable scratch for the Monte Carlo reduction,
/// which takes them of every column at every sample.
///
/// # Algorithm
/// The six order statistics the three percentiles interpolate are found by counting:
/// one pass puts every value in one of 1024 buckets by the monotone map
/// $b(v) = \min(\operatorname{round}((v - v_{\min}) \cdot 1024 / (v_{\max} - v_{\min})), 1023)$
/// (rounded subtraction, multiplication by a positive number and rounding to an integer
/// never reverse an order, so every value of a bucket is at most every value of the
/// next), the running counts
/// name the buckets holding the wanted ranks, a second pass gathers the values of just
/// those buckets, and a sort of the gathered values (by `total_cmp`, as a full sort would
/// order them) reads the ranks off. The same order statistics as a full sort, so the same
/// bits, at about two passes over the data where a selection reorders it several times.
/// A full sort serves short samples, samples whose spread is not finite or zero, and
/// samples so concentrated that the wanted buckets hold more than a quarter of them.
#[derive(Debug, Default)]
struct Percentiles {
    counts: Vec<u32>,
    wanted: Vec<bool>,
    gathered: Vec<f64>,
}

impl Percentiles {
    /// The percentiles of `v` (non-empty, no NaN), which may be reordered.
    fn of(&mut self, v: &mut [f64]) -> (f64, f64, f64) {
        let len = v.len();
        let last = (len - 1) as f64;
        let at = |q: f64| {
            let pos = q * last;
            let lo = pos.floor() as usize;
            (lo, pos - lo as f64)
        };
        let wanted = [at(0.05), at(0.5), at(0.95)];
        let mut ranks = [0usize; 6];
        for (i, &(lo, _)) in wanted.iter().enumerate() {
            ranks[2 * i] = lo;
            ranks[2 * i + 1] = (lo + 1).min(len - 1);
        }
        let stats = self.order_statistics(v, &ranks);
        let pct = |i: usize| {
            let ((lo, frac), a, b) = (wanted[i], stats[2 * i], stats[2 * i + 1]);
            if frac != 0.0 && lo + 1 < len {
                a + frac * (b - a)
            } else {
                a
            }
        };
        (pct(0), pct(1), pct(2))
    }

    /// The order statistics of `v` (no NaN, may be reordered) at `ranks` (ascending,
    /// each below the length): the values at those positions of `v` sorted by
    /// `total_cmp`.
    fn order_statistics(&mut self, v: &mut [f64], ranks: &[usize; 6]) -> [f64; 6] {
        let mut stats = [0.0; 6];
        if !self.by_buckets(v, ranks, &mut stats) {
            v.sort_unstable_by(f64::total_cmp);
            for (s, &r) in stats.iter_mut().zip(ranks) {
                *s = v[r];
            }
        }
        stats
    }

    /// The order statistics of `v` at `ranks` (ascending) into `stats` by counting;
    /// false (nothing written) where the full sort is the better or the only way.
    fn by_buckets(&mut self, v: &[f64], ranks: &[usize; 6], stats: &mut [f64; 6]) -> bool {
        let len = v.len();
        if len < 4 * BUCKETS / 16 {
            return false;
        }
        let (mut lo, mut hi) = (v[0], v[0]);
        for &x in v {
            // No NaN: plain comparisons.
            if x < lo {
                lo = x;
            }
            if x > hi {
                hi = x;
            }
        }
        let spread = hi - lo;
        if !(spread.is_finite() && spread > 0.0) {
            return false;
        }
        let scale = BUCKETS as f64 / spread;
        // t = (x - lo) scale lies in [0, 1024 (1 + eps)]; adding 2^52 rounds it to the
        // nearest integer and leaves that integer in the low mantissa bits (the ulp of
        // [2^52, 2^53) is 1): a monotone map without a saturating float-to-int cast.
        const ROUND: f64 = (1u64 << 52) as f64;
        let bucket =
            |x: f64| ((((x - lo) * scale + ROUND).to_bits() & 0xF_FFFF) as usize).min(BUCKETS - 1);
        self.counts.clear();
        self.counts.resize(BUCKETS, 0);
        for &x in v {
            self.counts[bucket(x)] += 1;
        }
        // The bucket of each rank and the number of values in the buckets before it.
        let mut where_ = [(0usize, 0usize); 6];
        let (mut b, mut before) = (0usize, 0usize);
        for (w, &r) in where_.iter_mut().zip(ranks) {
            while before + self.counts[b] as usize <= r {
                before += self.counts[b] as usize;
                b += 1;
            }
            *w = (b, before);
        }
        // The wanted buckets, and the first position of each among the gathered values.
        let mut total = 0usize;
        let mut first = [0usize; 6];
        for i in 0..6 {
            let (b, _) = where_[i];
            if i > 0 && where_[i - 1].0 == b {
                first[i] = first[i - 1];
            } else {
                first[i] = total;
                total += self.counts[b] as usize;
            }
        }
        if 4 * total > len {
            return false;
        }
        self.wanted.clear();
        self.wanted.resize(BUCKETS, false);
        for &(b, _) in &where_ {
            self.wanted[b] = true;
        }
        self.gathered.clear();
        for &x in v {
            if self.wanted[bucket(x)] {
                self.gathered.push(x);
            }
        }
        // Buckets in increasing order: the sorted gathered values list the wanted
        // buckets one after the other.
        self.gathered.sort_unstable_by(f64::total_cmp);
        for i in 0..6 {
            let (_, before) = where_[i];
            stats[i] = self.gathered[first[i] + ranks[i] - before];
        }
        true
    }
}

fn distribution(mut v: Vec<f64>, order: &mut Percentiles) -> Distribution {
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
    // Minimum, maximum and the order statistics the percentiles interpolate: the
    // values a sort by `total_cmp` would put at those positions.
    let min = v.iter().copied().min_by(f64::total_cmp).unwrap_or(f64::NAN);
    let max = v.iter().copied().max_by(f64::total_cmp).unwrap_or(f64::NAN);
    let at = |q: f64| {
        let pos = q * (count - 1) as f64;
        let lo = pos.floor() as usize;
        (lo, (lo + 1).min(count - 1), pos - lo as f64)
    };
    let wanted = [at(0.05), at(0.5), at(0.95)];
    let mut ranks = [0; 6];
    for (i, &(lo, hi, _)) in wanted.iter().enumerate() {
        (ranks[2 * i], ranks[2 * i + 1]) = (lo, hi);
    }
    let stats = order.order_statistics(&mut v, &ranks);
    let pct = |i: usize| {
        let (a, b) = (stats[2 * i], stats[2 * i + 1]);
        a + wanted[i].2 * (b - a)
    };
    Distribution {
        count,
        mean,
        std: var.sqrt(),
        min,
        p05: pct(0),
        p50: pct(1),
        p95: pct(2),
        max,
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
                    self.metric_values_of(&traj, &mut values);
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
            let mut order = Percentiles::default();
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
                    (out.1[k], out.2[k], out.3[k]) = order.of(&mut buf);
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
        let mut order = Percentiles::default();
        let metrics = names
            .into_iter()
            .enumerate()
            .map(|(j, name)| {
                let v: Vec<f64> = chunks
                    .iter()
                    .flat_map(|(_, vals)| vals.chunks_exact(nm).map(move |row| row[j]))
                    .collect();
                (name, distribution(v, &mut order))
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
    use super::{Percentiles, distribution};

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

    /// Knuth's MMIX LCG from `seed`, the top 53 bits of each state.
    fn lcg(seed: u64) -> impl FnMut() -> u64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            state >> 11
        }
    }

    #[test]
    fn percentiles_match_a_full_sort_bit_for_bit() {
        // Seeded LCG values: on a coarse grid (many ties), continuous, with signed zeros,
        // concentrated with far outliers (the sort fallback), with infinities, every
        // length from 1 to 300 and the Monte Carlo's 10 000.
        let mut next = lcg(12345);
        let mut percentiles = Percentiles::default();
        type Gen = fn(u64, usize) -> f64;
        let kinds: [(&str, Gen); 5] = [
            ("grid", |r, _| (r % 50) as f64 * 0.25 - 3.0),
            ("continuous", |r, _| {
                r as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            }),
            ("zeros", |r, _| match r % 3 {
                0 => 0.0,
                1 => -0.0,
                _ => (r % 7) as f64 - 3.0,
            }),
            ("outliers", |r, i| {
                if i % 1000 == 0 {
                    1e300
                } else {
                    1.0 + (r % 1000) as f64 * 1e-12
                }
            }),
            ("infinite", |r, i| {
                if i == 3 {
                    f64::INFINITY
                } else {
                    (r % 1000) as f64
                }
            }),
        ];
        for (kind, gen_value) in kinds {
            for len in (1..=300).chain([1000, 10_000]) {
                let v: Vec<f64> = (0..len).map(|i| gen_value(next(), i)).collect();
                let mut w = v.clone();
                let (p05, p50, p95) = percentiles.of(&mut w);
                for (q, got) in [(0.05, p05), (0.5, p50), (0.95, p95)] {
                    let want = sorted_percentile(&v, q);
                    assert_eq!(got.to_bits(), want.to_bits(), "{kind}: len {len}, q {q}");
                }
            }
        }
    }

    /// The counting path is the one taken for a Monte Carlo-sized sample of spread
    /// values, and declines the concentrated and infinite ones.
    #[test]
    fn percentiles_count_where_they_can() {
        let mut p = Percentiles::default();
        let mut stats = [0.0; 6];
        let ranks = [499, 500, 4999, 5000, 9499, 9500];
        let spread: Vec<f64> = (0..10_000).map(|i| ((i * 7919) % 10_000) as f64).collect();
        assert!(p.by_buckets(&spread, &ranks, &mut stats));
        assert_eq!(stats, [499.0, 500.0, 4999.0, 5000.0, 9499.0, 9500.0]);
        let mut concentrated = vec![1.0; 10_000];
        concentrated[0] = 1e300;
        assert!(!p.by_buckets(&concentrated, &ranks, &mut stats));
        let mut infinite = spread.clone();
        infinite[5] = f64::NEG_INFINITY;
        assert!(!p.by_buckets(&infinite, &ranks, &mut stats));
    }

    /// A metric's distribution against its definition from a full sort: min, max and
    /// `v[lo] + frac (v[lo + 1] - v[lo])`, bit for bit, NaN left out, on spread values,
    /// integers with ties (settling samples) and short samples.
    #[test]
    fn distributions_match_a_full_sort_bit_for_bit() {
        let mut next = lcg(99);
        let mut order = Percentiles::default();
        for len in [1, 2, 3, 17, 255, 256, 1000, 10_000] {
            for kind in 0..2 {
                let mut v: Vec<f64> = (0..len)
                    .map(|_| match kind {
                        0 => next() as f64 / (1u64 << 53) as f64 - 0.5,
                        _ => (next() % 13) as f64,
                    })
                    .collect();
                v.push(f64::NAN);
                let got = distribution(v.clone(), &mut order);
                let mut s: Vec<f64> = v.into_iter().filter(|x| !x.is_nan()).collect();
                s.sort_by(f64::total_cmp);
                let c = s.len();
                let pct = |q: f64| {
                    let pos = q * (c - 1) as f64;
                    let lo = pos.floor() as usize;
                    s[lo] + (pos - lo as f64) * (s[(lo + 1).min(c - 1)] - s[lo])
                };
                assert_eq!(got.count, c);
                for (name, g, w) in [
                    ("min", got.min, s[0]),
                    ("p05", got.p05, pct(0.05)),
                    ("p50", got.p50, pct(0.5)),
                    ("p95", got.p95, pct(0.95)),
                    ("max", got.max, s[c - 1]),
                ] {
                    assert_eq!(g.to_bits(), w.to_bits(), "len {len} kind {kind} {name}");
                }
            }
        }
    }
}

//! Everything one run measured, the goals of the issues and their evaluation, and the
//! flop count of each benchmark from the models of `flops.rs`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::criterion::Estimate;
use super::flops;
use super::machine::{Load, Machine};
use super::peers::{PeerTiming, Venv};
use super::profile::Profile;

/// The machine's measured matmul rates (2048 x 2048), GFlop/s.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// faer, one thread, after the criterion run.
    pub faer_one: f64,
    /// faer, one thread, before the criterion run (when measured).
    pub faer_one_before: Option<f64>,
    /// The best one-thread peak recorded on this machine by earlier runs, and its date
    /// (`machine::best_recorded`).
    pub recorded_best: Option<(f64, String)>,
    /// faer, one product on each of two threads.
    pub faer_two: f64,
    /// numpy (its BLAS) on one thread, when the peers ran.
    pub numpy_one: Option<f64>,
}

impl Peak {
    /// The one-core peak: the faster of faer and the peers' BLAS.
    pub fn one_core(&self) -> f64 {
        self.faer_best().max(self.numpy_one.unwrap_or(0.0))
    }

    /// faer's one-thread peak of this run: the higher of the two measurements.
    pub fn faer_best(&self) -> f64 {
        self.faer_one.max(self.faer_one_before.unwrap_or(0.0))
    }

    /// How far faer's one-thread peak moved between the measurements before and after
    /// the criterion run: `1 - min / max` (0 with one measurement). Other processes
    /// taking the core show up as a drop in either.
    pub fn swing(&self) -> f64 {
        match self.faer_one_before {
            Some(b) if b > 0.0 && self.faer_one > 0.0 => {
                1.0 - b.min(self.faer_one) / b.max(self.faer_one)
            }
            _ => 0.0,
        }
    }

    /// How far this run's best faer one-thread peak falls short of the best recorded on
    /// the machine: `1 - run / recorded` (0 without a record or when the run is faster).
    pub fn shortfall(&self) -> f64 {
        let run = self.faer_best();
        match &self.recorded_best {
            Some((best, _)) if *best > run && run > 0.0 => 1.0 - run / best,
            _ => 0.0,
        }
    }
    /// The peak of `threads` cores (1 or 2).
    pub fn cores(&self, threads: usize) -> f64 {
        if threads >= 2 {
            self.faer_two.max(self.one_core())
        } else {
            self.one_core()
        }
    }
}

/// Heap allocations of one call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Alloc {
    /// Allocations (and reallocations) per call.
    pub allocations: f64,
    /// Bytes requested per call.
    pub bytes: f64,
}

/// One run of `bench-compare`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// UTC date.
    pub date: String,
    /// Wall time of the whole command, seconds.
    pub duration_s: f64,
    /// Smoke-test run with shortened times.
    pub quick: bool,
    /// The machine.
    pub machine: Machine,
    /// Tool versions, in display order.
    pub versions: Vec<(String, String)>,
    /// Load average during the run.
    pub load: Load,
    /// Criterion warm-up and measurement seconds.
    pub criterion_times: (f64, f64),
    /// Our medians, by id.
    pub ours: BTreeMap<String, Estimate>,
    /// Peer timings.
    pub peers: Vec<PeerTiming>,
    /// Skips and other notes.
    pub notes: Vec<String>,
    /// Matmul peaks.
    pub peak: Option<Peak>,
    /// What the solvers did on each problem (`bench-probe info`).
    pub info: BTreeMap<String, Value>,
    /// Allocations per call.
    pub allocs: BTreeMap<String, Alloc>,
    /// Instruction profiles.
    pub profiles: BTreeMap<String, Profile>,
    /// The peers' venv.
    pub venv: Option<Venv>,
    /// Threads of the Monte Carlo (rayon's pool: the cores).
    pub mc_threads: usize,
    /// The ids measured in two criterion rounds: (first median, second median); `ours`
    /// holds the lower (`criterion::keep_lower`).
    #[serde(default)]
    pub rounds: BTreeMap<String, (f64, f64)>,
}

/// The Monte Carlo's id.
pub const MC_ID: &str = "monte_carlo/paper_servo_10000x100";
/// Closed-loop steps of one `sim/paper_servo_100` call.
pub const SIM_STEPS: usize = 100;

/// What a goal asks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// Median at most this many seconds a call.
    AtMost(f64),
    /// Median strictly below this many seconds a call.
    Below(f64),
    /// Median at most `factor` times the median of another id.
    Relative(&'static str, f64),
    /// Median per closed-loop step (the call divided by `steps`) at most this.
    PerStep(usize, f64),
}

/// A goal of the issues.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Goal {
    /// Benchmark id.
    pub id: &'static str,
    /// The goal as the issue states it.
    pub text: &'static str,
    /// The threshold.
    pub target: Target,
}

/// The goals set in the other issues.
pub const GOALS: &[Goal] = &[
    Goal {
        id: "expm/5x5",
        text: "≤ 0.5 µs",
        target: Target::AtMost(0.5e-6),
    },
    Goal {
        id: "dare/paper",
        text: "≤ 2 µs",
        target: Target::AtMost(2e-6),
    },
    Goal {
        id: "dare/random_n64",
        text: "≤ 1 ms",
        target: Target::AtMost(1e-3),
    },
    Goal {
        id: "dare/random_n256",
        text: "≤ 60 ms (one core)",
        target: Target::AtMost(60e-3),
    },
    Goal {
        id: "lqg_step/paper",
        text: "≤ 20 ns",
        target: Target::AtMost(20e-9),
    },
    Goal {
        id: "dlqe/paper",
        text: "≤ 1.5 × `dare/paper`",
        target: Target::Relative("dare/paper", 1.5),
    },
    Goal {
        id: "dlqr/paper",
        text: "≤ 1.5 × `dare/paper`",
        target: Target::Relative("dare/paper", 1.5),
    },
    Goal {
        id: "sim/paper_servo_100",
        text: "≤ 40 ns per closed-loop step (100 steps a run)",
        target: Target::PerStep(SIM_STEPS, 40e-9),
    },
    Goal {
        id: MC_ID,
        text: "< 15 ms on 2 cores",
        target: Target::Below(15e-3),
    },
];

/// A goal's evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdict {
    /// The goal.
    pub goal: Goal,
    /// Our median, seconds a call; `None` when the benchmark did not run.
    pub median_s: Option<f64>,
    /// The threshold in seconds a call.
    pub limit_s: Option<f64>,
    /// Met, not met, or unknown (a benchmark missing).
    pub met: Option<bool>,
}

impl Verdict {
    /// How many times faster the benchmark must become (above 1 when not met).
    pub fn speedup_needed(&self) -> Option<f64> {
        Some(self.median_s? / self.limit_s?)
    }
}

impl Results {
    /// Our median of `id`, seconds.
    pub fn median(&self, id: &str) -> Option<f64> {
        self.ours.get(id).map(|e| e.median_s)
    }

    /// Evaluates every goal.
    pub fn verdicts(&self) -> Vec<Verdict> {
        GOALS
            .iter()
            .map(|&goal| {
                let median_s = self.median(goal.id);
                let limit_s = match goal.target {
                    Target::AtMost(s) | Target::Below(s) => Some(s),
                    Target::Relative(other, f) => self.median(other).map(|m| f * m),
                    Target::PerStep(steps, s) => Some(steps as f64 * s),
                };
                let met = match (median_s, limit_s) {
                    (Some(m), Some(l)) => Some(match goal.target {
                        Target::Below(_) => m < l,
                        _ => m <= l,
                    }),
                    _ => None,
                };
                Verdict {
                    goal,
                    median_s,
                    limit_s,
                    met,
                }
            })
            .collect()
    }

    pub fn info_usize(&self, id: &str, key: &str) -> Option<usize> {
        self.info.get(id)?.get(key)?.as_u64().map(|v| v as usize)
    }

    /// What the Newton refinement of DARE benchmark `id` did (`bench-probe info`).
    pub fn refinement(&self, id: &str) -> Option<flops::Refinement> {
        Some(flops::Refinement {
            smith_steps: self.info_usize(id, "smith_steps")?,
            residual_evaluations: self.info_usize(id, "residual_evaluations")?,
        })
    }

    /// The flop-count estimate of one call of `id` (`flops.rs`).
    pub fn flops(&self, id: &str) -> Option<f64> {
        let dare_of = |key: &str| {
            Some(flops::dare(
                self.info_usize(key, "n")?,
                self.info_usize(key, "m")?,
                self.info_usize(key, "iterations")?,
                self.info_usize(key, "low_rank_steps")?,
                self.refinement(key)?,
            ))
        };
        let sim_step = || {
            let n = self.info_usize("sim/paper_servo_100", "n")?;
            let m = self.info_usize("sim/paper_servo_100", "m")?;
            let p = self.info_usize("sim/paper_servo_100", "p")?;
            Some(flops::sim_step(n, m, p, 1))
        };
        match id {
            "expm/5x5" | "expm_into/5x5" | "c2d/paper" => {
                let d = self.info_usize(id, "pade_degree")?;
                let s = self.info_usize(id, "squarings")?;
                flops::expm(self.info_usize(id, "n")?, d, s as u32)
            }
            "dare/paper" | "dare_into/paper" | "dlqr/paper" => dare_of(id),
            "dlqe/paper" | "dlqe_into/paper" => Some(flops::dlqe(
                self.info_usize(id, "n")?,
                self.info_usize(id, "m")?,
                self.info_usize(id, "iterations")?,
                self.info_usize(id, "low_rank_steps")?,
                self.refinement(id)?,
            )),
            "lqg_step/paper" | "filtering_observer_step/paper" => Some(flops::lqg_step(4, 1, 2, 1)),
            "sim/paper_servo_100" => Some(SIM_STEPS as f64 * sim_step()?),
            MC_ID => Some(10_000.0 * SIM_STEPS as f64 * sim_step()?),
            _ => {
                if id.starts_with("dare/random_n") {
                    return dare_of(id);
                }
                let n: usize = id.strip_prefix("lqg_step/random_n")?.parse().ok()?;
                let m = (n / 4).max(1);
                Some(flops::lqg_step(n, m, m, m))
            }
        }
    }

    /// Threads a benchmark runs on (the Monte Carlo uses rayon's pool).
    pub fn threads(&self, id: &str) -> usize {
        if id == MC_ID {
            self.mc_threads.max(1)
        } else {
            1
        }
    }

    /// Achieved GFlop/s and the fraction of the peak of the cores it runs on.
    pub fn rate(&self, id: &str) -> Option<(f64, f64)> {
        let f = self.flops(id)?;
        let t = self.median(id)?;
        let peak = self.peak.as_ref()?.cores(self.threads(id));
        let gflops = f / t / 1e9;
        Some((gflops, if peak > 0.0 { gflops / peak } else { f64::NAN }))
    }

    /// The peer timing of `(id, peer)`, if any.
    pub fn peer(&self, id: &str, peer: &str) -> Option<&PeerTiming> {
        self.peers.iter().find(|p| p.id == id && p.peer == peer)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use serde_json::json;

    pub(crate) fn est(id: &str, s: f64) -> Estimate {
        Estimate {
            id: id.into(),
            median_s: s,
            spread_s: s * 0.02,
            median_ci_s: (s * 0.99, s * 1.01),
        }
    }

    /// A results struct with every goal's benchmark, for the page tests too.
    pub fn sample() -> Results {
        let mut ours = BTreeMap::new();
        for (id, s) in [
            ("expm/5x5", 1.5e-6),
            ("c2d/paper", 2.5e-6),
            ("dare/paper", 12e-6),
            ("lqg_step/paper", 24e-9),
            ("dlqe/paper", 14e-6),
            ("dlqr/paper", 19e-6),
            ("sim/paper_servo_100", 3.9e-6),
            (MC_ID, 155e-3),
            ("noise/standard_normal_ziggurat_x1000", 3.6e-6),
        ] {
            ours.insert(id.to_string(), est(id, s));
        }
        for n in [4usize, 8, 16, 32, 64, 128, 256, 400] {
            let nf = n as f64;
            let d = format!("dare/random_n{n}");
            ours.entry(d.clone())
                .or_insert_with(|| est(&d, 1e-8 * nf.powi(3)));
            let s = format!("lqg_step/random_n{n}");
            ours.insert(s.clone(), est(&s, 1e-9 * nf * nf));
        }
        let mut info = BTreeMap::new();
        info.insert(
            "expm/5x5".to_string(),
            json!({"n": 5, "pade_degree": 7, "squarings": 0}),
        );
        for id in ["dare/paper", "dlqr/paper"] {
            info.insert(
                id.to_string(),
                json!({"n": 4, "m": 1, "iterations": 8, "low_rank_steps": 0,
                    "refinement_steps": 1, "smith_steps": 5, "residual_evaluations": 2}),
            );
        }
        info.insert(
            "dlqe/paper".into(),
            json!({"n": 4, "m": 2, "iterations": 7, "low_rank_steps": 0,
                "refinement_steps": 1, "smith_steps": 6, "residual_evaluations": 3}),
        );
        info.insert(
            "dare/random_n64".into(),
            json!({"n": 64, "m": 16, "iterations": 7, "low_rank_steps": 2,
                "refinement_steps": 0, "smith_steps": 0, "residual_evaluations": 1}),
        );
        info.insert(
            "sim/paper_servo_100".into(),
            json!({"n": 4, "m": 1, "p": 2, "horizon": 100}),
        );
        let timing = |id: &str, peer: &str, s: f64| PeerTiming {
            id: id.into(),
            peer: peer.into(),
            what: format!("{peer} call"),
            median_s: Some(s),
            spread_s: Some(s * 0.05),
            skipped: None,
            check: None,
            error: None,
        };
        let mut peers = vec![
            timing("dare/paper", "scipy", 420e-6),
            timing("dare/paper", "slicot", 15e-6),
            PeerTiming {
                skipped: Some("slycot not installed".into()),
                median_s: None,
                spread_s: None,
                ..timing("dare/random_n64", "slicot", 0.0)
            },
        ];
        for n in [4usize, 8, 16, 32, 64, 128, 256, 400] {
            let nf = n as f64;
            peers.push(timing(
                &format!("dare/random_n{n}"),
                "scipy",
                3e-8 * nf.powi(3),
            ));
            peers.push(timing(&format!("lqg_step/random_n{n}"), "numpy", 2e-6));
        }
        let mut allocs = BTreeMap::new();
        allocs.insert(
            "dare/paper".to_string(),
            Alloc {
                allocations: 40.0,
                bytes: 6000.0,
            },
        );
        let mut profiles = BTreeMap::new();
        profiles.insert(
            "dare/paper".to_string(),
            Profile {
                instructions: 160_000.0,
                runs: None,
                top: vec![("lqg_linalg::dare::doubling".into(), 0.55)],
            },
        );
        Results {
            date: "2026-12-13".into(),
            duration_s: 400.0,
            quick: false,
            machine: Machine {
                cpu: "Test CPU".into(),
                cores: 2,
                simd: vec!["avx2".into()],
                memory_gib: 24.0,
                os: "Test OS".into(),
            },
            versions: vec![
                ("rustc".into(), "1.95.0".into()),
                ("scipy".into(), "1.17.1".into()),
            ],
            load: Load {
                min: 1.0,
                mean: 1.5,
                max: 2.0,
                samples: 10,
            },
            criterion_times: (0.5, 2.0),
            ours,
            peers,
            notes: vec!["Octave not installed: skipped".into()],
            peak: Some(Peak {
                faer_one: 30.0,
                faer_one_before: Some(31.0),
                recorded_best: None,
                faer_two: 58.0,
                numpy_one: Some(40.0),
            }),
            info,
            allocs,
            profiles,
            venv: None,
            mc_threads: 2,
            rounds: BTreeMap::new(),
        }
    }

    #[test]
    fn verdicts_of_the_sample() {
        let r = sample();
        let v = r.verdicts();
        assert_eq!(v.len(), GOALS.len());
        let by = |id: &str| v.iter().find(|x| x.goal.id == id).unwrap();
        assert_eq!(by("expm/5x5").met, Some(false));
        assert!((by("expm/5x5").speedup_needed().unwrap() - 3.0).abs() < 1e-12);
        // 14 us <= 1.5 x 12 us = 18 us; 19 us is not.
        assert_eq!(by("dlqe/paper").met, Some(true));
        assert_eq!(by("dlqr/paper").met, Some(false));
        assert!((by("dlqr/paper").limit_s.unwrap() - 18e-6).abs() < 1e-18);
        // 3.9 us a run of 100 steps = 39 ns a step <= 40 ns.
        assert_eq!(by("sim/paper_servo_100").met, Some(true));
        assert_eq!(by(MC_ID).met, Some(false));
    }

    #[test]
    fn strict_and_missing() {
        let mut r = sample();
        r.ours.insert(MC_ID.into(), est(MC_ID, 15e-3));
        r.ours.remove("dare/paper");
        let v = r.verdicts();
        let by = |id: &str| v.iter().find(|x| x.goal.id == id).unwrap().met;
        assert_eq!(by(MC_ID), Some(false), "15 ms is not < 15 ms");
        assert_eq!(by("dare/paper"), None);
        assert_eq!(by("dlqe/paper"), None, "its limit depends on dare/paper");
    }

    #[test]
    fn flops_and_rates() {
        let r = sample();
        let f = r.flops("dare/paper").unwrap();
        let newton = flops::Refinement {
            smith_steps: 5,
            residual_evaluations: 2,
        };
        assert_eq!(f, flops::dare(4, 1, 8, 0, newton));
        assert_eq!(r.flops("expm/5x5"), flops::expm(5, 7, 0));
        assert_eq!(
            r.flops("lqg_step/random_n64"),
            Some(flops::lqg_step(64, 16, 16, 16))
        );
        assert_eq!(r.flops(MC_ID), Some(1e6 * flops::sim_step(4, 1, 2, 1)));
        assert!(r.flops("dare/random_n400").is_none(), "no solver info");
        let (g, frac) = r.rate("dare/paper").unwrap();
        assert!((g - f / 12e-6 / 1e9).abs() < 1e-12);
        assert!(
            (frac - g / 40.0).abs() < 1e-12,
            "one-core peak is numpy's 40"
        );
        let (gm, fm) = r.rate(MC_ID).unwrap();
        assert!((fm - gm / 58.0).abs() < 1e-12, "two-core peak");
    }
}

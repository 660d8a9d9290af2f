//! A harness for instruction counts of the closed-loop hot paths under
//! `valgrind --tool=callgrind` (repeatable where criterion timings are not): run a mode
//! with a count and with count 0 and divide the difference of the totals by the count.
//!
//! `cargo run -p lqg-sim --release --example callgrind_loop -- <mode> <count>` with mode
//! `lqg` (one `Lqg::step` of the paper's controller, as `lqg_step/paper`), `sim` (one
//! 100-step run of the paper's servo, as `sim/paper_servo_100`), `mc` (`count` runs of
//! the Monte Carlo study with Y and U, as `monte_carlo/paper_servo_10000x100`), `metrics`
//! (the metrics of one run, as each Monte Carlo run computes them), `dlqe`, `dlqr` (as
//! `dlqe/paper`, `dlqr/paper`), `dare_filter`, `dare_control` (the DAREs inside them),
//! `normal`
//! (one `StandardNormal` f64 draw), `normal32` (f32), `u64` (raw Xoshiro256++).
//!
//! It also prints the time on the CPU a unit took (from `/proc/thread-self/schedstat`,
//! which, unlike wall time, leaves out the time other processes had the core: a rough
//! figure on a loaded machine; the Monte Carlo's worker threads are not counted).

use lqg_control::{Lqg, ServoMap};
use lqg_estimation::FilteringObserver;
use lqg_sim::{MonteCarloOptions, Scenario, Signal};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::hint::black_box;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("sim", String::as_str);
    let count: usize = args.get(2).map_or(Ok(1000), |s| s.parse())?;
    let mut scenario = Scenario::builtin("paper-servo")?;
    scenario.horizon = 100;
    let sim = scenario.build()?;
    let mut acc = 0.0;
    let start = on_cpu_ns();
    match mode {
        "lqg" => {
            // The controller of `lqg_step/paper`: Lqg<FilteringObserver>.
            let (f, g, c) = (sim.f(), sim.g(), sim.c());
            let observer = FilteringObserver::from_dlqe(f, g, c, sim.design(), &[0.0; 4])?;
            let cr = faer::mat![[0.0, 0.0, 1.0, 0.0]];
            let servo = ServoMap::new(f, g, cr.as_ref(), None)?;
            let gain = sim.feedback_gain().ok_or("servo controller")?;
            let mut lqg = Lqg::new(observer, gain, servo)?;
            let (y, r) = ([0.01, 50.0], [100.0]);
            for _ in 0..count {
                acc += lqg.step(black_box(&y), black_box(&r))[0];
            }
        }
        "sim" => {
            let mut ws = sim.workspace();
            let mut traj = sim.trajectory();
            for seed in 0..count as u64 {
                sim.run_into(black_box(seed), &mut ws, &mut traj);
                acc += traj.y()[10];
            }
        }
        "metrics" => {
            let traj = sim.run(1);
            for _ in 0..count {
                acc += black_box(sim.metrics(black_box(&traj))).observer.mean_nees;
            }
        }
        "dlqe" | "dlqr" | "dare_filter" | "dare_control" => {
            // The calls of `dlqe/paper`, `dlqr/paper` and the DAREs inside them.
            let (f, g, c) = (sim.f(), sim.g(), sim.c());
            let (i4, i2) = (
                faer::Mat::<f64>::identity(4, 4),
                faer::Mat::<f64>::identity(2, 2),
            );
            let (q, r) = (&i4 * 0.01, &i2 * 0.01);
            let (ft, ct) = (f.transpose().to_owned(), c.transpose().to_owned());
            let (qc, rc) = (faer::Mat::<f64>::identity(4, 4), faer::mat![[0.2]]);
            let params = lqg_linalg::DareParams::default();
            for _ in 0..count {
                acc += match mode {
                    "dlqe" => {
                        let d = lqg_estimation::dlqe(
                            black_box(f),
                            Some(i4.as_ref()),
                            c,
                            q.as_ref(),
                            r.as_ref(),
                            None,
                        )?;
                        d.filter_gain[(0, 0)]
                    }
                    "dlqr" => {
                        lqg_control::dlqr(black_box(f), g, qc.as_ref(), rc.as_ref(), None)?.k
                            [(0, 0)]
                    }
                    "dare_filter" => {
                        lqg_linalg::dare(
                            black_box(ft.as_ref()),
                            ct.as_ref(),
                            q.as_ref(),
                            r.as_ref(),
                            None,
                            &params,
                        )?
                        .x[(0, 0)]
                    }
                    _ => {
                        lqg_linalg::dare(black_box(f), g, qc.as_ref(), rc.as_ref(), None, &params)?
                            .x[(0, 0)]
                    }
                };
            }
        }
        "mc" => {
            if count > 0 {
                let opts = MonteCarloOptions {
                    runs: count,
                    signals: vec![Signal::Y, Signal::U],
                };
                acc += black_box(sim.monte_carlo(&opts)?).envelopes[0].mean[10];
            }
        }
        "normal" | "normal32" | "u64" => {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            for _ in 0..count {
                acc += match mode {
                    "normal" => rng.sample::<f64, _>(StandardNormal),
                    "normal32" => f64::from(rng.sample::<f32, _>(StandardNormal)),
                    _ => (rng.random::<u64>() >> 11) as f64,
                };
            }
        }
        _ => return Err(format!("unknown mode {mode}").into()),
    }
    if let (Some(a), Some(b), true) = (start, on_cpu_ns(), count > 0) {
        println!("on-CPU ns a unit: {:.2}", (b - a) as f64 / count as f64);
    }
    println!("{acc}");
    Ok(())
}

/// Nanoseconds this thread has run on a CPU, if the kernel reports it.
fn on_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

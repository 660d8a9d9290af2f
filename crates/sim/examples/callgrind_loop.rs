//! A harness for instruction counts of the closed-loop hot paths under
//! `valgrind --tool=callgrind` (repeatable where criterion timings are not): run a mode
//! with a count and with count 0 and divide the difference of the totals by the count.
//!
//! `cargo run -p lqg-sim --release --example callgrind_loop -- <mode> <count>` with mode
//! `lqg` (one `Lqg::step` of the paper's controller, as `lqg_step/paper`), `sim` (one
//! 100-step run of the paper's servo, as `sim/paper_servo_100`), `mc` (`count` runs of
//! the Monte Carlo study with Y and U, as `monte_carlo/paper_servo_10000x100`), `normal`
//! (one `StandardNormal` f64 draw), `normal32` (f32), `u64` (raw Xoshiro256++).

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
    println!("{acc}");
    Ok(())
}

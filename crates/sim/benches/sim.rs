//! Criterion benchmarks: one 100-step run of the paper's servo, a 10000 x 100 Monte Carlo
//! study (both from the problem file of `cargo xtask bench-problems`, the scenario the
//! peers of `cargo xtask bench-compare` simulate too), and the normal samplers the noise
//! is drawn with.

#[path = "../../../xtask/src/bench_compare/problem_file.rs"]
mod problem_file;

use criterion::{Criterion, SamplingMode, black_box, criterion_group, criterion_main};
use lqg_sim::{MonteCarloOptions, Scenario, Signal};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The simulation, the Monte Carlo run count and the recorded signals.
fn problem() -> (lqg_sim::Simulation, usize, Vec<Signal>) {
    let v = &problem_file::load("paper");
    let scenario =
        Scenario::from_json(&problem_file::at(v, "sim/scenario").to_string()).expect("scenario");
    let runs = problem_file::number(v, "monte_carlo/runs") as usize;
    let signals = problem_file::at(v, "monte_carlo/signals")
        .as_array()
        .expect("signals")
        .iter()
        .map(|s| match s.as_str() {
            Some("x") => Signal::X,
            Some("xhat") => Signal::XHat,
            Some("y") => Signal::Y,
            Some("u") => Signal::U,
            other => panic!("signals: unexpected {other:?}"),
        })
        .collect();
    (scenario.build().expect("build"), runs, signals)
}

fn sim(c: &mut Criterion) {
    let (sim, _, _) = problem();
    let mut ws = sim.workspace();
    let mut traj = sim.trajectory();
    let mut seed = 0u64;
    c.bench_function("sim/paper_servo_100", |b| {
        b.iter(|| {
            seed += 1;
            sim.run_into(black_box(seed), &mut ws, &mut traj);
            black_box(traj.y()[10])
        })
    });
}

fn monte_carlo(c: &mut Criterion) {
    let (sim, runs, signals) = problem();
    let opts = MonteCarloOptions { runs, signals };
    let mut g = c.benchmark_group("monte_carlo");
    g.sample_size(10).sampling_mode(SamplingMode::Flat);
    g.bench_function("paper_servo_10000x100", |b| {
        b.iter(|| black_box(sim.monte_carlo(&opts).unwrap()))
    });
    g.finish();
}

fn normals(c: &mut Criterion) {
    let mut g = c.benchmark_group("noise");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    g.bench_function("standard_normal_ziggurat_x1000", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for _ in 0..1000 {
                let z: f64 = rng.sample(StandardNormal);
                s += z;
            }
            black_box(s)
        })
    });
    let normal = Normal::new(0.0, 1.0).unwrap();
    g.bench_function("normal_distr_x1000", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for _ in 0..1000 {
                s += normal.sample(&mut rng);
            }
            black_box(s)
        })
    });
    g.bench_function("standard_normal_f32_x1000", |b| {
        b.iter(|| {
            let mut s = 0.0f64;
            for _ in 0..1000 {
                let z: f32 = rng.sample(StandardNormal);
                s += z as f64;
            }
            black_box(s)
        })
    });
    g.bench_function("xoshiro_u64_x1000", |b| {
        b.iter(|| {
            let mut s = 0u64;
            for _ in 0..1000 {
                s = s.wrapping_add(rng.random::<u64>());
            }
            black_box(s)
        })
    });
    g.finish();
}

criterion_group!(benches, sim, monte_carlo, normals);
criterion_main!(benches);

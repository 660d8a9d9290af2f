//! Criterion benchmark of the discretization: `c2d/paper`, the ZOH of the paper's
//! helicopter (eq. (7)) at h = 0.4 (one 5x5 matrix exponential plus validation), on the
//! problem file of `cargo xtask bench-problems` that the peers time too.

#[path = "../../../xtask/src/bench_compare/problem_file.rs"]
mod problem_file;

use criterion::{Criterion, criterion_group, criterion_main};
use lqg_plant::{ContinuousStateSpace, Discretization, c2d};
use std::hint::black_box;

fn bench_c2d(c: &mut Criterion) {
    let p = &problem_file::load("paper");
    let sys = ContinuousStateSpace::new(
        problem_file::mat(p, "continuous/a"),
        problem_file::mat(p, "continuous/b"),
        problem_file::mat(p, "continuous/c"),
        Some(problem_file::mat(p, "continuous/d")),
    )
    .expect("paper model");
    let h = problem_file::number(p, "dt");
    c.bench_function("c2d/paper", |bench| {
        bench.iter(|| {
            c2d(black_box(&sys), black_box(h), Discretization::ZeroOrderHold).expect("c2d")
        })
    });
}

criterion_group!(benches, bench_c2d);
criterion_main!(benches);

//! Criterion benchmarks: `dlqr/paper` (the paper's eq. 22; compare with lqg-linalg's
//! `dare/paper`), `lqg_step/paper` (one controller step with a filtering observer, eqs.
//! 12-13 and 19) and `lqg_step/random_n{n}` (the same step on the random systems of the
//! scaling study). The matrices, including the gains, come from the problem files of
//! `cargo xtask bench-problems`, which the peers of `cargo xtask bench-compare` read too.

#[path = "../../../xtask/src/bench_compare/problem_file.rs"]
mod problem_file;

use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;
use lqg_control::{Lqg, ServoMap, dlqr};
use lqg_estimation::FilteringObserver;
use serde_json::Value;
use std::hint::black_box;

fn bench_dlqr(c: &mut Criterion) {
    let p = &problem_file::load("paper");
    let (f, g, q, r) = (
        problem_file::mat(p, "discrete/f"),
        problem_file::mat(p, "discrete/g"),
        problem_file::mat(p, "lqr/q"),
        problem_file::mat(p, "lqr/r"),
    );
    c.bench_function("dlqr/paper", |bch| {
        bch.iter(|| {
            dlqr(
                black_box(f.as_ref()),
                g.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
            )
            .unwrap()
        })
    });
}

/// The LQG servo of plant (F, G, C) with the problem file's `controller`, and the
/// measurement and reference of its `step`.
fn controller(
    v: &Value,
    f: Mat<f64>,
    g: Mat<f64>,
    cm: Mat<f64>,
) -> (Lqg<FilteringObserver>, Vec<f64>, Vec<f64>) {
    let cr = problem_file::mat(v, "controller/cr");
    let servo = ServoMap::new(f.as_ref(), g.as_ref(), cr.as_ref(), None).unwrap();
    let observer = FilteringObserver::new(
        f.as_ref(),
        g.as_ref(),
        cm.as_ref(),
        problem_file::mat(v, "controller/m").as_ref(),
        &problem_file::vector(v, "controller/x0_prediction"),
    )
    .unwrap();
    let lqg = Lqg::new(
        observer,
        problem_file::mat(v, "controller/l").as_ref(),
        servo,
    )
    .unwrap();
    (
        lqg,
        problem_file::vector(v, "step/y"),
        problem_file::vector(v, "step/r"),
    )
}

fn bench_lqg_step(c: &mut Criterion) {
    let p = &problem_file::load("paper");
    let (mut lqg, y, r) = controller(
        p,
        problem_file::mat(p, "discrete/f"),
        problem_file::mat(p, "discrete/g"),
        problem_file::mat(p, "discrete/c"),
    );
    c.bench_function("lqg_step/paper", |bch| {
        bch.iter(|| lqg.step(black_box(&y), black_box(&r))[0])
    });
    let mut group = c.benchmark_group("lqg_step");
    for n in problem_file::SIZES {
        let v = &problem_file::load(&format!("random_n{n}"));
        let (mut lqg, y, r) = controller(
            v,
            problem_file::mat(v, "a"),
            problem_file::mat(v, "b"),
            problem_file::mat(v, "c"),
        );
        group.bench_function(format!("random_n{n}"), |bch| {
            bch.iter(|| lqg.step(black_box(&y), black_box(&r))[0])
        });
    }
    group.finish();
}

criterion_group!(benches, bench_dlqr, bench_lqg_step);
criterion_main!(benches);

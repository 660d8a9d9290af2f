//! Criterion benchmarks of lqg-estimation on the paper's model: `dlqe/paper` (the design,
//! goal within 1.5x of `dare/paper` in lqg-linalg), `dlqe_into/paper` (the same design into
//! the storage of the last, allocation-free), `dare/paper_filter` (the dual DARE alone, for
//! the overhead of `dlqe` around it), and one step of each observer. The
//! matrices come from the problem file of `cargo xtask bench-problems`.

#[path = "../../../xtask/src/bench_compare/problem_file.rs"]
mod problem_file;

use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;
use lqg_estimation::{FilteringObserver, KalmanFilter, KalmanModel, Observer, dlqe, dlqe_into};
use lqg_linalg::{DareParams, dare};
use std::hint::black_box;

/// (F, G_w, C, Q, R) of `dlqe/paper` and the input matrix G of the plant.
fn paper() -> [Mat<f64>; 6] {
    let v = &problem_file::load("paper");
    [
        problem_file::mat(v, "discrete/f"),
        problem_file::mat(v, "kalman/g"),
        problem_file::mat(v, "discrete/c"),
        problem_file::mat(v, "kalman/q"),
        problem_file::mat(v, "kalman/r"),
        problem_file::mat(v, "discrete/g"),
    ]
}

fn bench_dlqe(c: &mut Criterion) {
    let [f, gw, cm, q, r, _] = paper();
    c.bench_function("dlqe/paper", |b| {
        b.iter(|| {
            dlqe(
                black_box(f.as_ref()),
                Some(gw.as_ref()),
                cm.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
            )
            .unwrap()
        })
    });
    let mut out = dlqe(
        f.as_ref(),
        Some(gw.as_ref()),
        cm.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
    )
    .unwrap();
    c.bench_function("dlqe_into/paper", |b| {
        b.iter(|| {
            dlqe_into(
                black_box(f.as_ref()),
                Some(gw.as_ref()),
                cm.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &mut out,
            )
            .unwrap()
        })
    });
    let ft = f.transpose().to_owned();
    let ct = cm.transpose().to_owned();
    let params = DareParams::default();
    c.bench_function("dare/paper_filter", |b| {
        b.iter(|| {
            dare(
                black_box(ft.as_ref()),
                ct.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &params,
            )
            .unwrap()
        })
    });
}

fn bench_steps(c: &mut Criterion) {
    let [f, _, cm, q, r, g] = paper();
    let d = dlqe(f.as_ref(), None, cm.as_ref(), q.as_ref(), r.as_ref(), None).unwrap();
    let mut obs =
        FilteringObserver::from_dlqe(f.as_ref(), g.as_ref(), cm.as_ref(), &d, &[0.0; 4]).unwrap();
    c.bench_function("filtering_observer_step/paper", |b| {
        b.iter(|| {
            obs.correct(black_box(&[0.01, 0.02]));
            obs.predict(black_box(&[0.1]));
            black_box(obs.estimate()[0])
        })
    });
    let model = KalmanModel {
        f: f.as_ref(),
        g: g.as_ref(),
        c: cm.as_ref(),
        noise_input: None,
        q: q.as_ref(),
        r: r.as_ref(),
    };
    let mut kf = KalmanFilter::new(&model, &[0.0; 4], q.as_ref()).unwrap();
    c.bench_function("kalman_step/paper", |b| {
        b.iter(|| {
            kf.correct(black_box(&[0.01, 0.02]));
            kf.predict(black_box(&[0.1]));
            black_box(kf.nis())
        })
    });
}

criterion_group!(benches, bench_dlqe, bench_steps);
criterion_main!(benches);

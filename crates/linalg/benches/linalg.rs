//! Criterion benchmarks of the numerical core: `expm/5x5`, `dare/paper` and
//! `dare/random_n{4,8,16,32,64,128,256,400}`, on the problem files of
//! `cargo xtask bench-problems` (`target/bench-problems/`), the same matrices the peers
//! of `cargo xtask bench-compare` time. Goals and measured medians: `docs/performance.md`.

#[path = "../../../xtask/src/bench_compare/problem_file.rs"]
mod problem_file;

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use lqg_linalg::{DareParams, dare, expm};
use std::hint::black_box;

fn bench_expm(c: &mut Criterion) {
    let m = problem_file::mat(&problem_file::load("paper"), "expm_input");
    c.bench_function("expm/5x5", |bch| {
        bch.iter(|| expm(black_box(m.as_ref())).unwrap())
    });
}

fn bench_dare(c: &mut Criterion) {
    let p = &problem_file::load("paper");
    let (f, g, q, r) = (
        problem_file::mat(p, "discrete/f"),
        problem_file::mat(p, "discrete/g"),
        problem_file::mat(p, "lqr/q"),
        problem_file::mat(p, "lqr/r"),
    );
    let params = DareParams::default();
    c.bench_function("dare/paper", |bch| {
        bch.iter(|| {
            dare(
                black_box(f.as_ref()),
                g.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &params,
            )
            .unwrap()
        })
    });
    let mut group = c.benchmark_group("dare");
    for n in problem_file::SIZES {
        let v = &problem_file::load(&format!("random_n{n}"));
        let (a, b, q, r) = (
            problem_file::mat(v, "a"),
            problem_file::mat(v, "b"),
            problem_file::mat(v, "q"),
            problem_file::mat(v, "r"),
        );
        if n >= 128 {
            // Seconds a call: ten single-iteration samples instead of criterion's
            // 1 + 2 + ... + 10 iterations of linear sampling.
            group.sample_size(10).sampling_mode(SamplingMode::Flat);
        }
        group.bench_function(format!("random_n{n}"), |bch| {
            bch.iter(|| {
                dare(
                    black_box(a.as_ref()),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    None,
                    &params,
                )
                .unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_expm, bench_dare);
criterion_main!(benches);

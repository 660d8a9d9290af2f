//! Criterion benchmarks of the numerical core: `expm/5x5` (and `expm_into/5x5`, the same
//! exponential into a preallocated matrix), `dare/paper` (and `dare_into/paper`, the same
//! solve into an earlier solution's storage),
//! `dare/random_n{4,8,16,32,64,128,256,400}` (and `dare_into/random_n{16,64}`),
//! `dare/mixed_n12` (a hard problem: the generalized Schur fallback), on the problem files of
//! `cargo xtask bench-problems` (`target/bench-problems/`), the same matrices the peers
//! of `cargo xtask bench-compare` time. Goals and measured medians: `docs/performance.md`.
//!
//! The `parts/*` ids time, alone, pieces of work that the goals' calls cannot avoid: the
//! allocation of the returned matrices, the closed-loop eigenvalues a DARE solution must
//! report, `dare/paper` without its Newton step (a strict subset of its work), and at
//! the orders of the large DAREs faer's matrix product, LU and LU solve with n
//! right-hand sides (the kernels of the doubling, the residual and the Smith steps). `cargo xtask bench-compare` sums them into the measured floor of each goal it
//! finds out of reach.

#[path = "../../../xtask/src/bench_compare/problem_file.rs"]
mod problem_file;

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::factor::{
    PartialPivLuParams, lu_in_place, lu_in_place_scratch,
};
use faer::linalg::triangular_solve::{
    solve_unit_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Accum, Mat, MatRef, Par};
use lqg_linalg::{DareParams, DareSolution, dare, dare_into, eigenvalues, expm, expm_into};
use std::hint::black_box;

fn bench_expm(c: &mut Criterion) {
    let m = problem_file::mat(&problem_file::load("paper"), "expm_input");
    c.bench_function("expm/5x5", |bch| {
        bch.iter(|| expm(black_box(m.as_ref())).unwrap())
    });
    // The same exponential into a preallocated matrix: the kernel without the returned
    // matrix's allocation.
    let mut out = Mat::<f64>::zeros(5, 5);
    c.bench_function("expm_into/5x5", |bch| {
        bch.iter(|| {
            expm_into(black_box(m.as_ref()), out.as_mut()).unwrap();
            black_box(&out);
        })
    });
}

/// The paper's LQR DARE: F, G (ZOH at h = 0.4 s), Q and R.
fn paper_lqr() -> [Mat<f64>; 4] {
    let p = &problem_file::load("paper");
    ["discrete/f", "discrete/g", "lqr/q", "lqr/r"].map(|k| problem_file::mat(p, k))
}

/// `dare` on the paper's LQR problem (`f` through `black_box`).
fn paper_dare(d: &[Mat<f64>; 4], params: &DareParams) -> DareSolution {
    let [f, g, q, r] = d;
    dare(
        black_box(f.as_ref()),
        g.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        params,
    )
    .unwrap()
}

fn bench_dare(c: &mut Criterion) {
    let d = paper_lqr();
    let params = DareParams::default();
    c.bench_function("dare/paper", |bch| bch.iter(|| paper_dare(&d, &params)));
    // The same solve into an earlier solution's storage: no allocation.
    let mut out = paper_dare(&d, &params);
    c.bench_function("dare_into/paper", |bch| {
        bch.iter(|| {
            let [f, g, q, r] = &d;
            dare_into(
                black_box(f.as_ref()),
                g.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &params,
                &mut out,
            )
            .unwrap()
        })
    });
    // The hard problem of `mixed_n12` (a closed-form DARE that defeats the doubling):
    // the generalized Schur fallback's path, QZ of the order-24 pencils and the
    // candidates' refinement and verification.
    let mixed = dare_data(&problem_file::load("mixed_n12"));
    c.bench_function("dare/mixed_n12", |bch| {
        bch.iter(|| solve_dare(&mixed, &params))
    });
    let mut group = c.benchmark_group("dare");
    for n in problem_file::SIZES {
        let data = random_dare(n);
        if n >= 128 {
            // Seconds a call: ten single-iteration samples instead of criterion's
            // 1 + 2 + ... + 10 iterations of linear sampling.
            group.sample_size(10).sampling_mode(SamplingMode::Flat);
        }
        group.bench_function(format!("random_n{n}"), |bch| {
            bch.iter(|| solve_dare(&data, &params))
        });
    }
    group.finish();
    // The same solves into an earlier solution of the same shapes, which keeps the general
    // solver's buffers: no allocation at orders 16 and 64.
    let mut group = c.benchmark_group("dare_into");
    for n in [16, 64] {
        let [a, b, q, r] = random_dare(n);
        let solve = |out: &mut DareSolution| {
            dare_into(
                black_box(a.as_ref()),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                None,
                &params,
                out,
            )
            .unwrap()
        };
        let mut out = DareSolution::default();
        solve(&mut out);
        group.bench_function(format!("random_n{n}"), |bch| bch.iter(|| solve(&mut out)));
    }
    group.finish();
}

/// The DARE data `[a, b, q, r]` of the problem file `random_n{n}`.
fn random_dare(n: usize) -> [Mat<f64>; 4] {
    dare_data(&problem_file::load(&format!("random_n{n}")))
}

/// The DARE data `[a, b, q, r]` of a problem file.
fn dare_data(v: &serde_json::Value) -> [Mat<f64>; 4] {
    ["a", "b", "q", "r"].map(|name| problem_file::mat(v, name))
}

/// `dare` on `[a, b, q, r]` (`a` through `black_box`).
fn solve_dare(d: &[Mat<f64>; 4], params: &DareParams) -> DareSolution {
    let [a, b, q, r] = d;
    dare(
        black_box(a.as_ref()),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        params,
    )
    .unwrap()
}

/// `A - B K` of the DARE `(a, b, q, r)`: the closed loop whose eigenvalues the solution
/// reports.
fn closed_loop(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Mat<f64> {
    let sol = dare(a, b, q, r, None, &DareParams::default()).unwrap();
    a - b * &sol.k
}

fn bench_parts(c: &mut Criterion) {
    let mut group = c.benchmark_group("parts");
    // The faer matrices (aligned allocations) that `expm` on a 5x5 input and `dare` on
    // the paper (n = 4, m = 1: X and K) return; the eigenvalues' vector is allocated in
    // `eigenvalues_paper`.
    group.bench_function("alloc_expm_5x5", |bch| {
        bch.iter(|| black_box(Mat::<f64>::zeros(black_box(5), 5)))
    });
    group.bench_function("alloc_dare_paper", |bch| {
        bch.iter(|| {
            let n = black_box(4);
            black_box((Mat::<f64>::zeros(n, n), Mat::<f64>::zeros(1, n)))
        })
    });
    let d = paper_lqr();
    let ac = closed_loop(d[0].as_ref(), d[1].as_ref(), d[2].as_ref(), d[3].as_ref());
    group.bench_function("eigenvalues_paper", |bch| {
        bch.iter(|| eigenvalues(black_box(ac.as_ref())).unwrap())
    });
    // `dare/paper` without its Newton step: the same call with no refinement, a strict
    // subset of its work (the same transformation and doubling steps, one residual
    // evaluation, the closed-loop eigenvalues and the returned matrices).
    let without_newton = DareParams {
        max_refinement_steps: 0,
        ..DareParams::default()
    };
    let full = paper_dare(&d, &DareParams::default());
    let part = paper_dare(&d, &without_newton);
    assert!(
        full.info.iterations == part.info.iterations && part.info.residual_evaluations == 1,
        "parts/dare_paper_without_newton must run dare/paper's doubling steps"
    );
    group.bench_function("dare_paper_without_newton", |bch| {
        bch.iter(|| paper_dare(&d, &without_newton))
    });
    for n in [64, 256] {
        let v = &problem_file::load(&format!("random_n{n}"));
        let (a, b) = (problem_file::mat(v, "a"), problem_file::mat(v, "b"));
        let ac = closed_loop(
            a.as_ref(),
            b.as_ref(),
            problem_file::mat(v, "q").as_ref(),
            problem_file::mat(v, "r").as_ref(),
        );
        if n >= 128 {
            group.sample_size(10).sampling_mode(SamplingMode::Flat);
        }
        group.bench_function(format!("eigenvalues_n{n}"), |bch| {
            bch.iter(|| eigenvalues(black_box(ac.as_ref())).unwrap())
        });
        // C = A Ac on one thread, as the doubling's products run.
        let mut out = Mat::<f64>::zeros(n, n);
        group.bench_function(format!("matmul_n{n}"), |bch| {
            bch.iter(|| {
                faer::linalg::matmul::matmul(
                    out.as_mut(),
                    Accum::Replace,
                    black_box(a.as_ref()),
                    ac.as_ref(),
                    1.0,
                    Par::Seq,
                )
            })
        });
        // The LU of W = I + G H and the solve Y1 = W^{-1} A (n right-hand sides) as
        // `lqg_linalg`'s doubling runs them: faer's partial-pivoting LU in place with its
        // default parameters, then the row permutation and the two triangular solves, on
        // one thread. The matrix: I + Ac Ac', as well conditioned as the doubling's W.
        let w = Mat::<f64>::identity(n, n) + &ac * ac.transpose();
        let params = faer::Spec::new(<PartialPivLuParams as faer::Auto<f64>>::auto());
        let mut scratch = MemBuffer::new(lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, params));
        let mut lu = w.clone();
        let (mut fwd, mut bwd) = (vec![0usize; n], vec![0usize; n]);
        group.bench_function(format!("lu_n{n}"), |bch| {
            bch.iter(|| {
                lu.copy_from(black_box(&w));
                lu_in_place(
                    lu.as_mut(),
                    &mut fwd,
                    &mut bwd,
                    Par::Seq,
                    MemStack::new(&mut scratch),
                    params,
                );
            })
        });
        let mut y = Mat::<f64>::zeros(n, n);
        group.bench_function(format!("solve_n{n}"), |bch| {
            bch.iter(|| {
                // The permuted copy of the right-hand sides, then L and U.
                let src = black_box(&a);
                for j in 0..n {
                    let (d, s) = (y.col_as_slice_mut(j), src.col_as_slice(j));
                    for (x, &p) in d.iter_mut().zip(&fwd) {
                        *x = s[p];
                    }
                }
                solve_unit_lower_triangular_in_place(lu.as_ref(), y.as_mut(), Par::Seq);
                solve_upper_triangular_in_place(lu.as_ref(), y.as_mut(), Par::Seq);
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_expm, bench_dare, bench_parts);
criterion_main!(benches);

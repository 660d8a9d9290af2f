//! Minimum-of-batches timing of the small kernels on the paper's matrices, robust to other
//! processes sharing the cores (each batch is short; the minimum over many batches is the
//! undisturbed cost). Usage: `cargo run -p lqg-linalg --release --example min_time -- expm|expm_into|dare`.
//! Criterion (`cargo bench`) stays the reference for the goals; this is for A/B comparisons
//! while the machine is busy.

use faer::Mat;
use std::hint::black_box;
use std::time::Instant;

fn min_ns(mut f: impl FnMut()) -> f64 {
    const BATCH: u32 = 200;
    let mut best = f64::INFINITY;
    for _ in 0..2000 {
        let t = Instant::now();
        for _ in 0..BATCH {
            f();
        }
        best = best.min(t.elapsed().as_nanos() as f64 / f64::from(BATCH));
    }
    best
}

/// h [[A, B], [0, 0]] of the paper's helicopter at h = 0.4 s (the `expm/5x5` input).
fn paper_zoh_input() -> Mat<f64> {
    let rows = [
        [0.0, 0.4, 0.0, 0.0, 0.0],
        [0.0, -0.166, 0.0, -0.00444, 2.508],
        [0.0, 0.0, 0.0, 0.4, 0.0],
        [
            3.9240000000000004,
            -0.572,
            0.0,
            -0.007920000000000002,
            3.9240000000000004,
        ],
        [0.0; 5],
    ];
    Mat::from_fn(5, 5, |i, j| rows[i][j])
}

fn main() {
    let what = std::env::args().nth(1).unwrap_or_else(|| "expm".into());
    let m = paper_zoh_input();
    match what.as_str() {
        "expm" => {
            let ns = min_ns(|| {
                black_box(lqg_linalg::expm(black_box(m.as_ref())).unwrap());
            });
            println!("expm/5x5 min {ns:.1} ns");
        }
        "expm_into" => {
            let mut out = Mat::<f64>::zeros(5, 5);
            let ns = min_ns(|| {
                lqg_linalg::expm_into(black_box(m.as_ref()), out.as_mut()).unwrap();
                black_box(&out);
            });
            println!("expm_into/5x5 min {ns:.1} ns");
        }
        "dare" => {
            let p = lqg_plant_free_paper_lqr();
            let ns = min_ns(|| {
                black_box(
                    lqg_linalg::dare(
                        black_box(p.0.as_ref()),
                        p.1.as_ref(),
                        p.2.as_ref(),
                        p.3.as_ref(),
                        None,
                        &lqg_linalg::DareParams::default(),
                    )
                    .unwrap(),
                );
            });
            println!("dare (paper LQR) min {ns:.1} ns");
        }
        other => eprintln!("unknown: {other}"),
    }
}

/// The paper's discretized plant (F, G at h = 0.4 s) with Q = I4, R = 0.2, computed here
/// with this crate's `expm` so that the example needs no other crate.
fn lqg_plant_free_paper_lqr() -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let e = lqg_linalg::expm(paper_zoh_input().as_ref()).unwrap();
    (
        Mat::from_fn(4, 4, |i, j| e[(i, j)]),
        Mat::from_fn(4, 1, |i, _| e[(i, 4)]),
        Mat::identity(4, 4),
        Mat::from_fn(1, 1, |_, _| 0.2),
    )
}

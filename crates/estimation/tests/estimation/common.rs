//! Shared helpers: the paper's discrete model and references from
//! `crates/linalg/tests/fixtures/paper_design.json` (written by
//! `scripts/oracles/paper_design.py`), and a thread-local allocation counter.
#![allow(dead_code)]

use faer::Mat;
use lqg_linalg::{DareParams, dare};
use serde_json::Value;

#[path = "../../../../tests/support/counting_alloc.rs"]
mod counting_alloc;

pub use counting_alloc::{CountingAlloc, allocations};

/// `cases[0]` of the paper fixture.
pub fn paper_case() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../linalg/tests/fixtures/paper_design.json"
    );
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    v["cases"][0].clone()
}

/// A matrix stored as an array of rows.
pub fn mat(v: &Value) -> Mat<f64> {
    let rows = v.as_array().expect("array of rows");
    let n = rows.len();
    let m = rows[0].as_array().map_or(1, |r| r.len());
    Mat::from_fn(n, m, |i, j| match &rows[i] {
        Value::Array(r) => r[j].as_f64().unwrap(),
        x => x.as_f64().unwrap(),
    })
}

/// `||a - b||_F / ||b||_F`.
pub fn rel_err(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    (a - b).norm_l2() / b.norm_l2()
}

/// The paper's discrete model (eq. 10 at full precision): F, G (input), C.
pub struct Paper {
    pub f: Mat<f64>,
    pub g: Mat<f64>,
    pub c: Mat<f64>,
    pub qv: Mat<f64>,
    pub rw: Mat<f64>,
}

pub fn paper() -> Paper {
    let case = paper_case();
    Paper {
        f: mat(&case["f"]),
        g: mat(&case["g"]),
        c: mat(&case["c"]),
        qv: mat(&case["kalman_weights"]["qv"]),
        rw: mat(&case["kalman_weights"]["rw"]),
    }
}

/// A stabilizing state-feedback gain for the paper's model (LQR with Q = I, R = 0.2), used
/// only to keep simulated trajectories bounded (the open-loop model is unstable).
pub fn stabilizing_gain(p: &Paper) -> Mat<f64> {
    let q = Mat::<f64>::identity(4, 4);
    let r = Mat::from_fn(1, 1, |_, _| 0.2);
    dare(
        p.f.as_ref(),
        p.g.as_ref(),
        q.as_ref(),
        r.as_ref(),
        None,
        &DareParams::default(),
    )
    .unwrap()
    .k
}

/// `y = a x`.
pub fn mul(a: &Mat<f64>, x: &[f64]) -> Vec<f64> {
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)] * x[j]).sum())
        .collect()
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

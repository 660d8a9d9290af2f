//! Shared helpers of the tests: reading `tests/fixtures/*.json` (written by
//! `scripts/oracles/*.py`, see `scripts/oracles/README.md`), and a formula-defined DARE.
#![allow(dead_code)]

use faer::Mat;
use serde_json::Value;

/// Loads a fixture file's `cases` array.
pub fn cases(file: &str) -> Vec<Value> {
    let path = format!("{}/tests/fixtures/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    v["cases"].as_array().expect("cases").clone()
}

/// A matrix stored as an array of rows; a bare number is a 1x1 matrix, a flat array a
/// column.
pub fn mat(v: &Value) -> Mat<f64> {
    match v {
        Value::Number(x) => Mat::from_fn(1, 1, |_, _| x.as_f64().unwrap()),
        Value::Array(rows) if rows.iter().all(|r| r.is_number()) => {
            Mat::from_fn(rows.len(), 1, |i, _| rows[i].as_f64().unwrap())
        }
        Value::Array(rows) => {
            let n = rows.len();
            let m = rows
                .first()
                .and_then(|r| r.as_array())
                .map_or(0, |r| r.len());
            Mat::from_fn(n, m, |i, j| rows[i][j].as_f64().unwrap())
        }
        other => panic!("not a matrix: {other}"),
    }
}

/// `||a - b||_F / ||b||_F` (absolute when `b` is zero).
pub fn rel_err(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let d = (a - b).norm_l2();
    let nb = b.norm_l2();
    if nb == 0.0 { d } else { d / nb }
}

/// `||a - b||_1 / ||b||_1` (matrix 1-norms).
pub fn rel_err_1(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let norm1 = |m: &Mat<f64>| {
        (0..m.ncols())
            .map(|j| (0..m.nrows()).map(|i| m[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let nb = norm1(b);
    let d = norm1(&(a - b));
    if nb == 0.0 { d } else { d / nb }
}

/// A stabilizable, detectable system of order `n` with `m` inputs, entries from a formula
/// (spectral radius of `a` above one for `n >= 2`), `q` positive definite, `r = I`.
pub fn dare_system(n: usize, m: usize) -> [Mat<f64>; 4] {
    let a = Mat::<f64>::from_fn(n, n, |i, j| {
        1.4 * (0.3 + 1.7 * (i * n + j) as f64).sin() / (n as f64).sqrt()
    });
    let b = Mat::<f64>::from_fn(n, m, |i, j| (1.1 + 0.9 * (i * m + j) as f64).cos());
    let q = Mat::<f64>::from_fn(n, n, |i, j| {
        if i == j {
            2.0
        } else {
            0.3 / (1 + i + j) as f64
        }
    });
    [a, b, q, Mat::identity(m, m)]
}

/// [`dare_system`] with a cross weight `S` (`n x m`, small) when `cross`, and with
/// `R = diag(1, ..., 1, 1e-10)` when `shifted`: the squared ratio of its Cholesky pivots,
/// 1e-10, is below the 1e-8 from which `transform` shifts the problem.
pub fn dare_case(
    n: usize,
    m: usize,
    cross: bool,
    shifted: bool,
) -> ([Mat<f64>; 4], Option<Mat<f64>>) {
    let [a, b, q, mut r] = dare_system(n, m);
    if shifted {
        r[(m - 1, m - 1)] = 1e-10;
    }
    let s = cross.then(|| Mat::<f64>::from_fn(n, m, |i, j| 0.01 * ((i + 2 * j) as f64).cos()));
    ([a, b, q, r], s)
}

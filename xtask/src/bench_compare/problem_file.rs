//! Reading the shared benchmark problem files (`target/bench-problems/*.json`), written by
//! `cargo xtask bench-problems` (xtask/src/bench_compare/problems.rs, the only generator)
//! and read by the criterion benches of every crate (which include this file with
//! `#[path]`), by the xtask probe and, through `scripts/peers/`, by SciPy,
//! python-control, SLICOT and Octave: everyone times the same matrices.
//!
//! A matrix is an array of rows; a vector an array of numbers. Depends only on `std`,
//! `faer` and `serde_json`.
#![allow(dead_code)]

use faer::Mat;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Environment variable that overrides the problem directory.
pub const ENV_DIR: &str = "LQG_BENCH_PROBLEMS";

/// Alias of [`ENV_DIR`].
pub const DIR_VAR: &str = ENV_DIR;

/// Orders of the random systems `random_n{n}.json` (the scaling study of issue 7).
pub const SIZES: [usize; 8] = [4, 8, 16, 32, 64, 128, 256, 400];

/// `$LQG_BENCH_PROBLEMS`, else `<workspace>/target/bench-problems` (the workspace found
/// as the first ancestor of the including crate that holds `Cargo.lock`).
pub fn problems_dir() -> PathBuf {
    if let Some(d) = std::env::var_os(ENV_DIR) {
        return PathBuf::from(d);
    }
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = manifest
        .ancestors()
        .find(|p| p.join("Cargo.lock").is_file())
        .unwrap_or(manifest);
    root.join("target").join("bench-problems")
}

/// Alias of [`problems_dir`].
pub fn dir() -> PathBuf {
    problems_dir()
}

/// Reads and parses `<dir>/<name>.json`.
///
/// # Errors
/// A message naming the file and how to create it.
pub fn try_load(name: &str) -> Result<Value, String> {
    let path = problems_dir().join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "{}: {e}; run `cargo xtask bench-problems` (or `cargo xtask bench-compare`) first",
            path.display()
        )
    })?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// [`try_load`] for benchmark setup code, where a missing file is fatal.
///
/// # Panics
/// With [`try_load`]'s message.
pub fn load(name: &str) -> Value {
    try_load(name).unwrap_or_else(|e| panic!("{e}"))
}

/// The value at `path` below `v`, `/`-separated keys (`"discrete/f"`); `Null` if absent.
pub fn at<'a>(v: &'a Value, path: &str) -> &'a Value {
    path.split('/').fold(v, |cur, k| &cur[k])
}

/// The number at `path` (see [`at`]).
///
/// # Panics
/// When it is missing or not a number (benchmark setup).
pub fn number(v: &Value, path: &str) -> f64 {
    at(v, path)
        .as_f64()
        .unwrap_or_else(|| panic!("{path}: not a number"))
}

/// The matrix (array of rows) at `path` (see [`at`]).
///
/// # Errors
/// Names the path when it is missing, ragged or not numeric.
pub fn try_mat(v: &Value, key: &str) -> Result<Mat<f64>, String> {
    let rows = at(v, key)
        .as_array()
        .ok_or_else(|| format!("{key}: not an array of rows"))?;
    let ncols = rows.first().and_then(Value::as_array).map_or(0, Vec::len);
    let mut data = Vec::with_capacity(rows.len() * ncols);
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .filter(|r| r.len() == ncols)
            .ok_or_else(|| format!("{key}: row {i} is not an array of {ncols} numbers"))?;
        for (j, x) in row.iter().enumerate() {
            data.push(
                x.as_f64()
                    .ok_or_else(|| format!("{key}[{i}][{j}]: not a number"))?,
            );
        }
    }
    Ok(Mat::from_fn(rows.len(), ncols, |i, j| data[i * ncols + j]))
}

/// [`try_mat`] for benchmark setup code.
///
/// # Panics
/// With [`try_mat`]'s message.
pub fn mat(v: &Value, key: &str) -> Mat<f64> {
    try_mat(v, key).unwrap_or_else(|e| panic!("{e}"))
}

/// The field `key` of `v` as a vector of numbers.
///
/// # Panics
/// When it is missing or not numeric (benchmark setup).
pub fn vector(v: &Value, key: &str) -> Vec<f64> {
    at(v, key)
        .as_array()
        .unwrap_or_else(|| panic!("{key}: not an array"))
        .iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .unwrap_or_else(|| panic!("{key}[{i}]: not a number"))
        })
        .collect()
}

/// A matrix as an array of rows (the writer's side of [`try_mat`]).
pub fn rows(m: faer::MatRef<'_, f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| Value::from(m[(i, j)])).collect()))
            .collect(),
    )
}

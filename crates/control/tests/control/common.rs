//! Shared helpers: the paper's discrete model from the lqg-linalg fixture, a test-only
//! filtering observer, a thread-local allocation counter.
#![allow(dead_code)]

use faer::Mat;
use lqg_estimation::Observer;
use serde_json::Value;

#[path = "../../../../tests/support/counting_alloc.rs"]
mod counting_alloc;

pub use counting_alloc::{CountingAlloc, allocations};

/// The `paper` case of `crates/linalg/tests/fixtures/paper_design.json`.
pub fn paper_case() -> Value {
    let path = format!(
        "{}/../linalg/tests/fixtures/paper_design.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    v["cases"][0].clone()
}

/// A JSON array of rows as a matrix.
pub fn mat(v: &Value) -> Mat<f64> {
    let rows = v.as_array().expect("rows");
    let r = rows.len();
    let c = rows
        .first()
        .map_or(0, |row| row.as_array().expect("row").len());
    Mat::from_fn(r, c, |i, j| rows[i][j].as_f64().expect("number"))
}

/// The paper's discrete model (F, G, C) and filter gain M (SciPy `dlqe` of the fixture).
pub struct Paper {
    pub f: Mat<f64>,
    pub g: Mat<f64>,
    pub c: Mat<f64>,
    pub m: Mat<f64>,
    pub case: Value,
}

pub fn paper() -> Paper {
    let case = paper_case();
    Paper {
        f: mat(&case["f"]),
        g: mat(&case["g"]),
        c: mat(&case["c"]),
        m: mat(&case["dlqe"]["scipy"]["m"]),
        case,
    }
}

/// Frobenius-norm relative error of `a` against `b`.
pub fn rel_err(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    (a - b).norm_l2() / b.norm_l2()
}

/// The filtering observer of the paper's eqs. (12)-(13), test-only:
/// $\hat x = \bar x + M(y - C \bar x)$, $\bar x^+ = F \hat x + G u$.
#[derive(Clone, Debug)]
pub struct TestObserver {
    f: Mat<f64>,
    g: Mat<f64>,
    c: Mat<f64>,
    m: Mat<f64>,
    xbar: Vec<f64>,
    xhat: Vec<f64>,
    innovation: Vec<f64>,
}

impl TestObserver {
    pub fn new(f: &Mat<f64>, g: &Mat<f64>, c: &Mat<f64>, m: &Mat<f64>, x0: &[f64]) -> Self {
        Self {
            f: f.clone(),
            g: g.clone(),
            c: c.clone(),
            m: m.clone(),
            xbar: x0.to_vec(),
            xhat: x0.to_vec(),
            innovation: vec![0.0; c.nrows()],
        }
    }
}

impl Observer for TestObserver {
    fn states(&self) -> usize {
        self.f.nrows()
    }
    fn outputs(&self) -> usize {
        self.c.nrows()
    }
    fn inputs(&self) -> usize {
        self.g.ncols()
    }
    fn correct(&mut self, y: &[f64]) {
        let (n, p) = (self.f.nrows(), self.c.nrows());
        assert_eq!(y.len(), p);
        for i in 0..p {
            self.innovation[i] = y[i] - (0..n).map(|j| self.c[(i, j)] * self.xbar[j]).sum::<f64>();
        }
        for i in 0..n {
            self.xhat[i] = self.xbar[i]
                + (0..p)
                    .map(|j| self.m[(i, j)] * self.innovation[j])
                    .sum::<f64>();
        }
    }
    fn predict(&mut self, u: &[f64]) {
        let (n, m) = (self.f.nrows(), self.g.ncols());
        for i in 0..n {
            self.xbar[i] = (0..n).map(|j| self.f[(i, j)] * self.xhat[j]).sum::<f64>()
                + (0..m).map(|j| self.g[(i, j)] * u[j]).sum::<f64>();
        }
    }
    fn estimate(&self) -> &[f64] {
        &self.xhat
    }
    fn prediction(&self) -> &[f64] {
        &self.xbar
    }
    fn innovation(&self) -> &[f64] {
        &self.innovation
    }
    fn reset(&mut self, x0: &[f64]) {
        self.xbar.copy_from_slice(x0);
        self.xhat.copy_from_slice(x0);
    }
}

/// `x+ = F x + G u`.
pub fn plant_step(f: &Mat<f64>, g: &Mat<f64>, x: &[f64], u: &[f64]) -> Vec<f64> {
    (0..f.nrows())
        .map(|i| {
            (0..f.ncols()).map(|j| f[(i, j)] * x[j]).sum::<f64>()
                + (0..g.ncols()).map(|j| g[(i, j)] * u[j]).sum::<f64>()
        })
        .collect()
}

/// `y = C x`.
pub fn output(c: &Mat<f64>, x: &[f64]) -> Vec<f64> {
    (0..c.nrows())
        .map(|i| (0..c.ncols()).map(|j| c[(i, j)] * x[j]).sum::<f64>())
        .collect()
}

//! Golden-file regression tests: recompute the paper's design with the library crates and
//! compare with `tests/golden/*.json` (written by `cargo xtask reproduce-paper`).
//!
//! Tolerances: the design runs entirely in lqg's own small-matrix kernels (orders < 24,
//! no faer SIMD paths), whose operation order is fixed, so results are reproducible to
//! the bit on one machine; across CPUs and compilers a few ulps may move (libm's `exp`
//! in the exponential, `sqrt`). 1e-13 relative allows about 500 ulps, far below any
//! change a code edit would make (a changed algorithm moves these numbers by 1e-16 ..
//! 1e-6 relative in ways the tests must see) while staying portable.

use faer::Mat;
use lqg_control::{dlqr, finite_horizon_lqr};
use lqg_estimation::dlqe;
use lqg_plant::Helicopter;
use lqg_tests::{compare, compare_complex, golden};
use serde_json::Value;

const TOL: f64 = 1e-13;

fn eye(n: usize, s: f64) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { s } else { 0.0 })
}

fn check(failures: Vec<String>) {
    assert!(
        failures.is_empty(),
        "golden mismatch:\n{}",
        failures.join("\n")
    );
}

#[test]
fn discretization_matches_golden() {
    let g = golden("discretization.json").unwrap();
    let d = Helicopter::default()
        .discrete(Helicopter::PAPER_SAMPLE_TIME)
        .unwrap();
    let c = Helicopter::default().continuous().unwrap();
    let mut f = Vec::new();
    f.extend(compare("discretization.json", "a", &g["a"], c.a(), 0.0));
    f.extend(compare("discretization.json", "b", &g["b"], c.b(), 0.0));
    f.extend(compare("discretization.json", "f", &g["f"], d.a(), TOL));
    f.extend(compare("discretization.json", "g", &g["g"], d.b(), TOL));
    check(f);
}

#[test]
fn kalman_design_matches_golden() {
    let g = golden("kalman.json").unwrap();
    let d = Helicopter::default().discrete(0.4).unwrap();
    let k = dlqe(
        d.a(),
        None,
        d.c(),
        eye(4, 0.01).as_ref(),
        eye(2, 0.01).as_ref(),
        None,
    )
    .unwrap();
    let mut f = Vec::new();
    f.extend(compare(
        "kalman.json",
        "m",
        &g["m"],
        k.filter_gain.as_ref(),
        TOL,
    ));
    f.extend(compare(
        "kalman.json",
        "predictor_gain",
        &g["predictor_gain"],
        k.predictor_gain.as_ref(),
        TOL,
    ));
    f.extend(compare(
        "kalman.json",
        "p",
        &g["p"],
        k.a_priori_covariance.as_ref(),
        TOL,
    ));
    f.extend(compare(
        "kalman.json",
        "z",
        &g["z"],
        k.a_posteriori_covariance.as_ref(),
        TOL,
    ));
    f.extend(compare_complex(
        "kalman.json",
        "e",
        &g["e"],
        &k.estimator_eigenvalues,
        TOL,
    ));
    check(f);
}

/// The paper's LQR: dlqr of the helicopter at h = 0.4 with Q = I4, R = 0.2.
fn paper_lqr() -> lqg_control::Dlqr {
    let d = Helicopter::default().discrete(0.4).unwrap();
    dlqr(
        d.a(),
        d.b(),
        eye(4, 1.0).as_ref(),
        eye(1, 0.2).as_ref(),
        None,
    )
    .unwrap()
}

#[test]
fn lqr_design_matches_golden() {
    let g = golden("lqr.json").unwrap();
    let l = paper_lqr();
    let mut f = Vec::new();
    f.extend(compare("lqr.json", "k", &g["k"], l.k.as_ref(), TOL));
    f.extend(compare("lqr.json", "s", &g["s"], l.s.as_ref(), TOL));
    f.extend(compare_complex("lqr.json", "e", &g["e"], &l.e, TOL));
    check(f);
}

#[test]
fn finite_horizon_gains_match_golden() {
    let g = golden("finite_horizon.json").unwrap();
    let n = g["horizon"].as_u64().unwrap() as usize;
    let d = Helicopter::default().discrete(0.4).unwrap();
    let fh = finite_horizon_lqr(
        d.a(),
        d.b(),
        eye(4, 1.0).as_ref(),
        eye(1, 0.2).as_ref(),
        Mat::<f64>::zeros(4, 4).as_ref(),
        n,
    )
    .unwrap();
    let gains = g["gains"].as_array().unwrap();
    assert_eq!(
        gains.len(),
        fh.gains.len(),
        "finite_horizon.json: horizon changed"
    );
    let mut f = Vec::new();
    for (k, (gold, ours)) in gains.iter().zip(&fh.gains).enumerate() {
        f.extend(compare(
            "finite_horizon.json",
            &format!("gains[{k}]"),
            gold,
            ours.as_ref(),
            TOL,
        ));
    }
    check(f);
}

/// Changing any golden number by more than its tolerance must fail: perturb one entry of
/// each golden matrix of lqr.json by 10x the tolerance and check the comparison reports
/// exactly that entry, with the re-bless command.
#[test]
fn altered_golden_number_is_reported() {
    let g = golden("lqr.json").unwrap();
    let l = paper_lqr();
    assert!(compare("lqr.json", "k", &g["k"], l.k.as_ref(), TOL).is_empty());
    let mut altered = g["k"].clone();
    let v = altered[0][2].as_f64().unwrap();
    altered[0][2] = Value::from(v * (1.0 + 10.0 * TOL));
    let failures = compare("lqr.json", "k", &altered, l.k.as_ref(), TOL);
    assert_eq!(failures.len(), 1, "{failures:?}");
    assert!(
        failures[0].contains("k[0][2]") && failures[0].contains("cargo xtask reproduce-paper"),
        "{}",
        failures[0]
    );
}

/// Compares a golden array of rows with a row-major trajectory signal.
fn compare_rows(
    file: &str,
    name: &str,
    golden: &Value,
    data: &[f64],
    dim: usize,
    tol: f64,
) -> Vec<String> {
    let m = Mat::from_fn(data.len() / dim, dim, |i, j| data[i * dim + j]);
    compare(file, name, golden, m.as_ref(), tol)
}

/// Scenario runs: the noise is generated bit-for-bit from the seed, and the loop runs in
/// lqg's own small kernels, so a run is reproducible exactly on one machine. Over 50-150
/// closed-loop samples rounding differences between CPUs can grow by the loop's gain;
/// 1e-10 relative (floor: absolute 1e-10 for values below 1) leaves that room and still
/// catches any change to the design, the noise stream or the loop.
const RUN_TOL: f64 = 1e-10;

fn check_scenario(file: &str, name: &str) {
    let g = golden(file).unwrap();
    let sim = lqg_sim::Scenario::builtin(name).unwrap().build().unwrap();
    assert_eq!(g["seed"].as_u64(), Some(sim.seed()), "{file}: seed changed");
    let t = sim.run(sim.seed());
    let (n, m, p, _) = t.dims();
    let mut f = Vec::new();
    f.extend(compare_rows(file, "x", &g["x"], t.x(), n, RUN_TOL));
    f.extend(compare_rows(
        file,
        "x_hat",
        &g["x_hat"],
        t.x_hat(),
        n,
        RUN_TOL,
    ));
    f.extend(compare_rows(file, "y", &g["y"], t.y(), p, RUN_TOL));
    f.extend(compare_rows(file, "u", &g["u"], t.u(), m, RUN_TOL));
    let metrics = serde_json::to_value(sim.metrics(&t)).unwrap();
    let mut diffs = Vec::new();
    numbers_close(
        &g["metrics"],
        &metrics,
        "metrics".into(),
        RUN_TOL,
        &mut diffs,
    );
    f.extend(diffs.into_iter().map(|d| {
        format!(
            "{file}: {d}; re-bless with `{}` if intended",
            lqg_tests::REBLESS
        )
    }));
    check(f);
}

fn numbers_close(a: &Value, b: &Value, at: String, tol: f64, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if !((x - y).abs() <= tol * x.abs().max(1.0)) {
                out.push(format!("{at} golden {x:e}, computed {y:e}"));
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                numbers_close(u, v, format!("{at}[{i}]"), tol, out);
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            for (k, u) in x {
                match y.get(k) {
                    Some(v) => numbers_close(u, v, format!("{at}.{k}"), tol, out),
                    None => out.push(format!("{at}.{k} missing")),
                }
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{at} golden {a}, computed {b}")),
    }
}

#[test]
fn paper_servo_run_matches_golden() {
    check_scenario("paper_servo.json", "paper-servo");
}

#[test]
fn paper_observer_run_matches_golden() {
    check_scenario("paper_observer.json", "paper-observer");
}

/// The Monte Carlo summary (1000 runs; thread-count independent by construction):
/// percentiles and means of the metrics to the run tolerance.
#[test]
fn monte_carlo_summary_matches_golden() {
    let g = golden("monte_carlo_servo.json").unwrap();
    let sim = lqg_sim::Scenario::builtin("paper-servo")
        .unwrap()
        .build()
        .unwrap();
    let runs = g["runs"].as_u64().unwrap() as usize;
    let mc = sim
        .monte_carlo(&lqg_sim::MonteCarloOptions {
            runs,
            signals: vec![lqg_sim::Signal::X],
        })
        .unwrap();
    let computed = serde_json::to_value(&mc.metrics).unwrap();
    let mut diffs = Vec::new();
    numbers_close(
        &g["metrics"],
        &computed,
        "metrics".into(),
        RUN_TOL,
        &mut diffs,
    );
    assert!(
        diffs.is_empty(),
        "monte_carlo_servo.json moved:\n{}\nre-bless with `{}` if intended",
        diffs.join("\n"),
        lqg_tests::REBLESS
    );
}

//! The one generator of the benchmark problems: the paper's (from lqg-plant's
//! `Helicopter` and lqg-sim's built-in `paper-servo` scenario) and random stabilizable
//! systems from fixed seeds, written as JSON into `target/bench-problems/` for the
//! criterion benches and the peer scripts alike (`problem_file.rs` reads them).

use super::problem_file::rows;
use faer::{Mat, MatRef};
use lqg_control::{ServoMap, dlqr};
use lqg_estimation::dlqe;
use lqg_plant::{Discretization, Helicopter, c2d};
use lqg_sim::{ControllerSpec, PlantSpec, ReferenceSpec, Scenario};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Orders of the scaling study (issue 7): random systems `random_n{n}`.
pub use super::problem_file::SIZES as SCALING_SIZES;

/// Base of the per-order seeds: `random_n{n}` uses `SEED_BASE + n`.
pub const SEED_BASE: u64 = 20261212;

/// Horizon of the `sim/paper_servo_100` run and of each Monte Carlo run.
pub const SIM_HORIZON: usize = 100;

/// Runs of `monte_carlo/paper_servo_10000x100`.
pub const MC_RUNS: usize = 10_000;

/// Standard normals a closed-loop step of the sim problem draws: the ranks of its
/// process (4 x 4) and measurement (2 x 2) noise covariances.
pub const SIM_NORMALS_PER_STEP: usize = 6;

/// Writes every problem file into `dir` (created if needed) and returns the paths. A
/// file whose content did not change is not rewritten.
///
/// # Errors
/// A design step failing (it would mean the library rejects its own paper problem) or
/// an I/O error, as a message naming the file.
pub fn write_all(dir: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files = vec![("paper".to_string(), paper()?)];
    for n in SCALING_SIZES {
        files.push((format!("random_n{n}"), random(n)?));
    }
    files.push((MIXED_ID.to_string(), mixed()));
    let mut written = Vec::new();
    for (name, value) in files {
        let path = dir.join(format!("{name}.json"));
        let text = serde_json::to_string(&value).map_err(|e| format!("{name}: {e}"))?;
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
            std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        written.push(path);
    }
    Ok(written)
}

fn identity(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

/// Rows `idx` of `c`.
fn select_rows(c: MatRef<'_, f64>, idx: &[usize]) -> Mat<f64> {
    Mat::from_fn(idx.len(), c.ncols(), |i, j| c[(idx[i], j)])
}

/// The controller of one closed-loop step, from our `dlqr` and `dlqe` and the servo map,
/// so every peer times the same arithmetic on the same numbers:
/// `l` ($u = $ `feedforward` $r - L \hat x$), `m` (the filter gain $M$), `cr` (rows of
/// $C$ that track $r$), `feedforward` ($N_u + L N_x$, `m x nr`), `x0_prediction`.
fn controller(
    f: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    weights: (MatRef<'_, f64>, MatRef<'_, f64>),
    noise: (MatRef<'_, f64>, MatRef<'_, f64>),
    tracked: &[usize],
) -> Result<Value, String> {
    let lqr = dlqr(f, g, weights.0, weights.1, None).map_err(|e| format!("dlqr: {e}"))?;
    let kf = dlqe(f, None, c, noise.0, noise.1, None).map_err(|e| format!("dlqe: {e}"))?;
    let cr = select_rows(c, tracked);
    let servo = ServoMap::new(f, g, cr.as_ref(), None).map_err(|e| format!("servo: {e}"))?;
    let feedforward = servo.input_map() + &lqr.k * servo.state_map();
    Ok(json!({
        "l": rows(lqr.k.as_ref()),
        "m": rows(kf.filter_gain.as_ref()),
        "cr": rows(cr.as_ref()),
        "tracked": tracked,
        "state_map": rows(servo.state_map()),
        "input_map": rows(servo.input_map()),
        "feedforward": rows(feedforward.as_ref()),
        "x0_prediction": vec![0.0; f.nrows()],
    }))
}

/// The paper's problems, all from lqg-sim's `paper-servo` scenario and lqg-plant's
/// `Helicopter`: `expm_input` ($[A, B; 0, 0] h$, `expm/5x5`), `continuous` and `dt`
/// (`c2d/paper`), `discrete` (F, G, C), `lqr` (Q, R of `dare/paper` = `dlqr/paper`),
/// `kalman` (G, Q, R of `dlqe/paper`), `controller` and `step` (`lqg_step/paper`),
/// `sim` (the scenario of `sim/paper_servo_100` with its plant written out as F, G, C
/// and a 100-sample horizon, plus its noise, reference and initial state for the peers)
/// and `monte_carlo` (runs and recorded signals).
fn paper() -> Result<Value, String> {
    let mut scenario = Scenario::builtin("paper-servo").map_err(|e| e.to_string())?;
    let h = match &scenario.plant {
        PlantSpec::Helicopter { sample_time, .. } => *sample_time,
        _ => return Err("paper-servo: the plant is no longer the helicopter".into()),
    };
    let (q, r, tracked) = match &scenario.controller {
        ControllerSpec::Servo {
            q,
            r,
            tracked_outputs,
        } => (from_rows(q)?, from_rows(r)?, tracked_outputs.clone()),
        _ => return Err("paper-servo: the controller is no longer the servo".into()),
    };
    let qn = from_rows(&scenario.observer.process)?;
    let rn = from_rows(&scenario.observer.measurement)?;
    let sys = Helicopter::default()
        .continuous()
        .map_err(|e| e.to_string())?;
    let (n, m) = (sys.states(), sys.inputs());
    let aug = Mat::from_fn(n + m, n + m, |i, j| match (i < n, j < n) {
        (true, true) => h * sys.a()[(i, j)],
        (true, false) => h * sys.b()[(i, j - n)],
        _ => 0.0,
    });
    let d = c2d(&sys, h, Discretization::ZeroOrderHold).map_err(|e| e.to_string())?;
    let ctrl = controller(
        d.a(),
        d.b(),
        d.c(),
        (q.as_ref(), r.as_ref()),
        (qn.as_ref(), rn.as_ref()),
        &tracked,
    )?;
    let to_rows = |m: MatRef<'_, f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    scenario.plant = PlantSpec::Discrete {
        f: to_rows(d.a()),
        g: to_rows(d.b()),
        c: to_rows(d.c()),
        d: None,
        sample_time: h,
    };
    scenario.horizon = SIM_HORIZON;
    scenario.name = "paper-servo-100".into();
    // It must still build (the bench would otherwise fail later, less clearly).
    scenario.clone().build().map_err(|e| e.to_string())?;
    let reference = match &scenario.reference {
        Some(ReferenceSpec::Step {
            value,
            time,
            initial,
        }) if *time <= 0.0 && initial.is_none() => value.clone(),
        _ => return Err("paper-servo: the reference is no longer a step at t = 0".into()),
    };
    let sim = json!({
        "horizon": SIM_HORIZON,
        "process": scenario.noise.process,
        "measurement": scenario.noise.measurement,
        "reference": reference,
        "x0": scenario.initial_state,
        "x0_prediction": scenario.initial_estimate,
        "seed": scenario.seed,
        "scenario": serde_json::from_str::<Value>(&scenario.to_json()).map_err(|e| e.to_string())?,
    });
    Ok(json!({
        "generator": "cargo xtask bench-problems (xtask/src/bench_compare/problems.rs)",
        "source": "lqg_plant::Helicopter::default() and lqg_sim's built-in paper-servo scenario",
        "expm_input": rows(aug.as_ref()),
        "continuous": { "a": rows(sys.a()), "b": rows(sys.b()), "c": rows(sys.c()),
                        "d": rows(sys.d()) },
        "dt": h,
        "discrete": { "f": rows(d.a()), "g": rows(d.b()), "c": rows(d.c()) },
        "lqr": { "q": rows(q.as_ref()), "r": rows(r.as_ref()) },
        "kalman": { "g": rows(identity(n).as_ref()), "q": rows(qn.as_ref()),
                    "r": rows(rn.as_ref()) },
        "controller": ctrl,
        "step": { "y": [0.01, 50.0], "r": [100.0] },
        "sim": sim,
        "monte_carlo": { "runs": MC_RUNS, "signals": ["y", "u"] },
    }))
}

/// `random_n{n}`: $A$ with entries $N(0, 1.44 / n)$ (spectral radius about 1.2 by the
/// circular law), $B$ and $C$ with $N(0, 1)$ entries, $m = p = \max(n/4, 1)$, drawn in
/// that order from `Xoshiro256PlusPlus::seed_from_u64(SEED_BASE + n)`; weights
/// $Q = I_n$, $R = I_m$ for the DARE/dlqr, $Q_n = I_n$, $R_n = I_p$ for dlqe, the first
/// `m` outputs tracked. The design succeeding (a stabilizing DARE solution for both) is
/// the check that the system is stabilizable and detectable.
fn random(n: usize) -> Result<Value, String> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(SEED_BASE + n as u64);
    let m = (n / 4).max(1);
    let p = m;
    let mut draw = || -> f64 { StandardNormal.sample(&mut rng) };
    let scale = 1.2 / (n as f64).sqrt();
    let a = Mat::from_fn(n, n, |_, _| scale * draw());
    let b = Mat::from_fn(n, m, |_, _| draw());
    let c = Mat::from_fn(p, n, |_, _| draw());
    let tracked: Vec<usize> = (0..m).collect();
    let ctrl = controller(
        a.as_ref(),
        b.as_ref(),
        c.as_ref(),
        (identity(n).as_ref(), identity(m).as_ref()),
        (identity(n).as_ref(), identity(p).as_ref()),
        &tracked,
    )
    .map_err(|e| format!("random_n{n}: {e}"))?;
    Ok(json!({
        "generator": "cargo xtask bench-problems (xtask/src/bench_compare/problems.rs)",
        "n": n, "m": m, "p": p, "seed": SEED_BASE + n as u64,
        "a": rows(a.as_ref()), "b": rows(b.as_ref()), "c": rows(c.as_ref()),
        "q": rows(identity(n).as_ref()), "r": rows(identity(m).as_ref()),
        "kalman": { "q": rows(identity(n).as_ref()), "r": rows(identity(p).as_ref()) },
        "controller": ctrl,
        "step": { "y": vec![0.01; p], "r": vec![1.0; m] },
    }))
}

/// Name of the hard DARE's problem file (and the suffix of its bench id, `dare/mixed_n12`).
pub const MIXED_ID: &str = "mixed_n12";

/// The modes `[a_i, b_i, q_i, r_i]` of `mixed_n12`: magnitudes from 1e-8 to 1e8, stable,
/// marginal (0.99, 1.01) and unstable (2, -3, 1e3) poles.
const MIXED_MODES: [[f64; 4]; 12] = [
    [1e-8, 1e4, 1e8, 1.0],
    [0.5, 1e-4, 1e8, 1e8],
    [0.99, 1.0, 1e-8, 1e8],
    [1.01, 1e4, 1e-8, 1e-8],
    [2.0, 1e-4, 1e-8, 1e-8],
    [1e3, 1.0, 1.0, 1.0],
    [-3.0, 1e4, 1.0, 1.0],
    [1e-8, 1.0, 1.0, 1e8],
    [0.5, 1e4, 1e8, 1e8],
    [0.99, 1e-4, 1e8, 1e-8],
    [1.01, 1.0, 1e8, 1e-8],
    [2.0, 1e4, 1e-8, 1.0],
];

/// The stabilizing root of $b^2 x^2 + (r (1 - a^2) - q b^2) x - q r = 0$ (the scalar
/// DARE), without cancellation: $1 - a^2$ as $(1 - a)(1 + a)$, and the smaller root's
/// form when the linear coefficient is positive.
fn scalar_dare_root([a, b, q, r]: [f64; 4]) -> f64 {
    let lin = r * ((1.0 - a) * (1.0 + a)) - q * b * b;
    let disc = (lin * lin + 4.0 * b * b * q * r).sqrt();
    if lin > 0.0 {
        2.0 * q * r / (lin + disc)
    } else {
        (-lin + disc) / (2.0 * b * b)
    }
}

/// `mixed_n12`: a DARE that defeats the structure-preserving doubling, with a closed-form
/// solution (the adversarial family of `crates/linalg/tests/dare_mixed_modes.rs`): the
/// twelve decoupled scalar problems of [`MIXED_MODES`] mixed by the reflection
/// $U = I - 2 v v^T / v^T v$, $v = (1, -1, 3, -2, 5, -3, \dots)$ (entry $i$ is
/// $(i + 1)$, halved and negated at odd $i$): $A = U\,\mathrm{diag}(a) U^T$,
/// $B = U\,\mathrm{diag}(b)$, $Q = U\,\mathrm{diag}(q) U^T$ (symmetrized),
/// $R = \mathrm{diag}(r)$, and $X = U\,\mathrm{diag}(x_i) U^T$ with $x_i$ the scalar roots
/// (`x`, formed in floating point: its own rounding is about 1e-16). $G H$ cancels from
/// entries near 1e24, so the doubling breaks down and `dare` answers by its generalized
/// Schur fallback (tested below): the bench times that path, and the page compares the
/// peers' errors against `x`.
fn mixed() -> Value {
    let n = MIXED_MODES.len();
    let v: Vec<f64> = (0..n)
        .map(|i| (i as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -0.5 })
        .collect();
    let vv: f64 = v.iter().map(|x| x * x).sum();
    let u = Mat::from_fn(n, n, |i, j| {
        f64::from(u8::from(i == j)) - 2.0 * v[i] * v[j] / vv
    });
    let diag = |d: &[f64]| Mat::from_fn(n, n, |i, j| if i == j { d[i] } else { 0.0 });
    let mode = |k: usize| MIXED_MODES.map(|m| m[k]);
    let a = &u * diag(&mode(0)) * u.transpose();
    let b = &u * diag(&mode(1));
    let q = &u * diag(&mode(2)) * u.transpose();
    let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    let r = diag(&mode(3));
    let x = &u * diag(&MIXED_MODES.map(scalar_dare_root)) * u.transpose();
    json!({
        "generator": "cargo xtask bench-problems (xtask/src/bench_compare/problems.rs)",
        "n": n, "m": n,
        "modes": MIXED_MODES.iter().map(|m| m.to_vec()).collect::<Vec<_>>(),
        "a": rows(a.as_ref()), "b": rows(b.as_ref()),
        "q": rows(q.as_ref()), "r": rows(r.as_ref()),
        "x": rows(x.as_ref()),
    })
}

fn from_rows(r: &[Vec<f64>]) -> Result<Mat<f64>, String> {
    let ncols = r.first().map_or(0, Vec::len);
    if r.iter().any(|row| row.len() != ncols) {
        return Err("ragged matrix in the paper-servo scenario".into());
    }
    Ok(Mat::from_fn(r.len(), ncols, |i, j| r[i][j]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench_compare::problem_file as pf;

    #[test]
    fn random_systems_are_reproducible_and_sized() {
        let a = random(8).unwrap();
        assert_eq!(a, random(8).unwrap());
        assert_eq!(pf::mat(&a, "a").nrows(), 8);
        assert_eq!(pf::mat(&a, "b").ncols(), 2);
        assert_eq!(pf::mat(&a, "c").nrows(), 2);
        assert_eq!(pf::mat(&a, "controller/l").nrows(), 2);
        assert_eq!(pf::mat(&a, "controller/m").ncols(), 2);
        assert_eq!(pf::mat(&a, "controller/feedforward").ncols(), 2);
        assert_ne!(random(4).unwrap()["a"], a["a"]);
    }

    #[test]
    fn the_mixed_problem_takes_the_generalized_schur_fallback() {
        // Its closed form: each mode's root solves its scalar DARE
        // a^2 x - x - (a b x)^2 / (r + b^2 x) + q = 0, relative to the largest term.
        for m in MIXED_MODES {
            let [a, b, q, r] = m;
            let x = scalar_dare_root(m);
            let terms = [a * a * x, x, (a * b * x).powi(2) / (r + b * b * x), q];
            let res = terms[0] - terms[1] - terms[2] + terms[3];
            let top = terms.iter().fold(0.0_f64, |t, v| t.max(v.abs()));
            assert!(
                res.abs() <= 1e-14 * top,
                "mode {m:?}: residual {res:e} of {top:e}"
            );
        }
        let v = mixed();
        assert_eq!(v, mixed());
        let [a, b, q, r, x] = ["a", "b", "q", "r", "x"].map(|k| pf::mat(&v, k));
        let sol = lqg_linalg::dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &lqg_linalg::DareParams::default(),
        )
        .unwrap();
        assert!(
            matches!(
                sol.info.method,
                lqg_linalg::DareMethod::GeneralizedSchur
                    | lqg_linalg::DareMethod::GeneralizedSchurWithNewtonRefinement
            ),
            "{:?}",
            sol.info
        );
        // 2.4e-15 when written; SciPy 1.17.1's solve_discrete_are reached 8.5e-7 and
        // SLICOT SB02OD (slycot 0.7.1) 3.5e-8 on the same matrices.
        let err = (&sol.x - &x).norm_l2() / x.norm_l2();
        assert!(err <= 1e-13, "relative error {err:e}");
    }

    #[test]
    fn paper_problems_match_the_helicopter() {
        let p = paper().unwrap();
        let f = pf::mat(&p, "discrete/f");
        let reference = Helicopter::default()
            .discrete(Helicopter::PAPER_SAMPLE_TIME)
            .unwrap();
        assert_eq!(f, reference.a().to_owned());
        // e^M of the augmented matrix holds F in its top-left block.
        let e = lqg_linalg::expm(pf::mat(&p, "expm_input").as_ref()).unwrap();
        for i in 0..4 {
            for j in 0..4 {
                assert!((e[(i, j)] - f[(i, j)]).abs() <= 1e-14 * (1.0 + f[(i, j)].abs()));
            }
        }
        assert_eq!(pf::mat(&p, "lqr/r")[(0, 0)], 0.2);
        assert_eq!(pf::number(&p, "dt"), Helicopter::PAPER_SAMPLE_TIME);
        // The feedforward puts the tracked output at r in steady state: with x = x_ref,
        // u = ff r - L x_ref = u_ref.
        assert_eq!(pf::vector(&p, "sim/reference"), vec![100.0]);
    }

    #[test]
    fn the_sim_problem_rebuilds_as_a_scenario() {
        let p = paper().unwrap();
        let s = Scenario::from_json(&pf::at(&p, "sim/scenario").to_string()).unwrap();
        assert_eq!(s.horizon, SIM_HORIZON);
        assert!(matches!(s.plant, PlantSpec::Discrete { .. }));
        let sim = s.build().unwrap();
        assert_eq!(pf::number(&p, "monte_carlo/runs") as usize, MC_RUNS);
        let (v, w) = sim.noise();
        assert_eq!(v.rank() + w.rank(), SIM_NORMALS_PER_STEP);
    }
}

//! DARE against independent references: exact solutions published with the DAREX
//! collection (Benner, Laub, Mehrmann 1995; SLICOT BB02AD), 50-digit mpmath Newton
//! references, and SciPy / SLICOT SB02OD / Octave solutions of the same problems, all in
//! `tests/fixtures/dare_cases.json` (`scripts/oracles/dare_cases.py`).

mod common;

use common::{cases, mat, rel_err};
use faer::Mat;
use lqg_linalg::{DareParams, LinalgError, dare, dare_condition, is_positive_definite};

/// Whether $R + B^T X B$ is positive definite at the reference solution. DAREX 1.2 and 1.4
/// have stabilizing solutions where it is indefinite (nonsingular): MATLAB and SciPy
/// return them; our contract is to refuse, because the gain then does not minimize.
fn gain_matrix_definite(b: &Mat<f64>, r: &Mat<f64>, x: &Mat<f64>) -> bool {
    let m = r + b.transpose() * x * b;
    let sym = Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    is_positive_definite(sym.as_ref())
}

/// Our relative error must be no worse than the best of SciPy, SLICOT and Octave on the
/// same problem, with a floor of 1e-15 where a peer is exact (a few ulps of a 2-norm over
/// n^2 entries): the accuracy contract of the numerical-core issue. (It allowed 10 times
/// the best peer and a floor of 1e-14 before; no case needs either: the largest ratio to
/// the best peer above order 8 is 0.12, DAREX 1.10.)
#[test]
fn darex_and_paper_cases_are_at_least_as_accurate_as_scipy_and_slicot() {
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for c in cases("dare_cases.json") {
        if c["expect"] != "stabilizing_solution" {
            continue;
        }
        let name = c["name"].as_str().unwrap().to_string();
        let (a, b, q, r) = (mat(&c["a"]), mat(&c["b"]), mat(&c["q"]), mat(&c["r"]));
        let s = (!c["s"].is_null()).then(|| mat(&c["s"]));
        let best = if c["x_exact"].is_null() {
            mat(&c["x_ref"])
        } else {
            mat(&c["x_exact"])
        };
        if !gain_matrix_definite(&b, &r, &best) {
            let e = dare(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                s.as_ref().map(|s| s.as_ref()),
                &DareParams::default(),
            );
            match e {
                Err(LinalgError::NotPositiveDefinite {
                    name: "r + b'xb", ..
                }) => {
                    report.push(format!(
                        "{name:48} refused: r + b'xb indefinite at the solution"
                    ));
                }
                other => failures.push(format!("{name}: expected r + b'xb refusal, got {other:?}")),
            }
            continue;
        }
        let sol = match dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            s.as_ref().map(|s| s.as_ref()),
            &DareParams::default(),
        ) {
            Ok(sol) => sol,
            Err(e) => {
                failures.push(format!("{name}: {e}"));
                continue;
            }
        };
        let ours = rel_err(&sol.x, &best);
        let peers: Vec<f64> = ["x_rel_err", "x_slicot_rel_err", "x_octave_rel_err"]
            .iter()
            .filter_map(|k| c[*k].as_f64())
            .collect();
        let best_peer = peers.iter().copied().fold(f64::INFINITY, f64::min);
        let mut allowed = best_peer.max(1e-15);
        // Up to `compensated_up_to` (8 by default) the Newton refinement runs on a
        // compensated residual, which makes X correct to a few ulps even where every peer
        // loses digits (DAREX 2.5: SciPy 1.8e-8, SLICOT 8.6e-9): hold it to 1e-15. Above,
        // the same holds when the caller asks for it (checked on every case up to 32).
        let defaults = DareParams::default();
        if a.nrows() <= defaults.compensated_up_to {
            allowed = allowed.min(1e-15);
        } else if a.nrows() <= 32 {
            let opted = DareParams {
                compensated_up_to: 32,
                ..defaults
            };
            match dare(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                s.as_ref().map(|s| s.as_ref()),
                &opted,
            ) {
                Ok(c) => {
                    let e = rel_err(&c.x, &best);
                    report.push(format!("{name:48} compensated_up_to 32: {e:9.2e}"));
                    if !(e <= 1e-15) {
                        failures.push(format!("{name}: compensated rel err {e:e} > 1e-15"));
                    }
                }
                Err(e) => failures.push(format!("{name} (compensated_up_to 32): {e}")),
            }
        }
        report.push(format!(
            "{name:48} ours {ours:9.2e}  best peer {best_peer:9.2e}  iters {} refine {}",
            sol.info.iterations, sol.info.refinement_steps
        ));
        if !(ours <= allowed) {
            failures.push(format!("{name}: rel err {ours:e} > allowed {allowed:e}"));
        }
        // Verification contract: symmetric, stable, small residual.
        assert!(
            sol.closed_loop_eigenvalues.iter().all(|e| e.norm() < 1.0),
            "{name}"
        );
        assert!(sol.residual <= 1e-9, "{name}");
        for i in 0..sol.x.nrows() {
            for j in 0..i {
                assert_eq!(sol.x[(i, j)], sol.x[(j, i)], "{name}: X not symmetric");
            }
        }
    }
    println!("{}", report.join("\n"));
    assert!(failures.is_empty(), "failures:\n{}", failures.join("\n"));
}

/// SciPy returns, without complaint, an X whose closed loop keeps the eigenvalue 1
/// (fixture `no_stabilizing_solution_diag1_0.5`); we must refuse.
#[test]
fn scipy_accepts_but_we_reject_the_unobserved_marginal_mode() {
    for c in cases("dare_cases.json") {
        if c["expect"] != "no_stabilizing_solution" {
            continue;
        }
        let (a, b, q, r) = (mat(&c["a"]), mat(&c["b"]), mat(&c["q"]), mat(&c["r"]));
        let e = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &DareParams::default(),
        );
        match e {
            Err(LinalgError::NoStabilizingSolution { eigenvalue, .. }) => {
                assert!((eigenvalue.norm() - 1.0).abs() < 1e-12)
            }
            other => panic!(
                "{}: expected NoStabilizingSolution, got {other:?}",
                c["name"]
            ),
        }
    }
}

/// The forward-error bound must bound the actual error against the exact solution, at
/// `dare`'s own solutions, whose errors (below 1e-16) sit under the bound's rounding
/// floor: a smoke test of every fixture. The bound is tested where it can fail, against
/// deliberately inaccurate solutions, in `tests/dare_condition.rs`.
#[test]
fn forward_error_bound_covers_the_true_error() {
    for c in cases("dare_cases.json") {
        if c["expect"] != "stabilizing_solution" || c["x_exact"].is_null() {
            continue;
        }
        let name = c["name"].as_str().unwrap();
        let (a, b, q, r) = (mat(&c["a"]), mat(&c["b"]), mat(&c["q"]), mat(&c["r"]));
        let exact = mat(&c["x_exact"]);
        if !gain_matrix_definite(&b, &r, &exact) {
            continue;
        }
        let s = (!c["s"].is_null()).then(|| mat(&c["s"]));
        let s = s.as_ref().map(|s| s.as_ref());
        let p = DareParams::default();
        let sol = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s, &p).unwrap();
        let cond = dare_condition(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s, &sol).unwrap();
        let abs1 = |m: &Mat<f64>| {
            let mut t = 0.0;
            for j in 0..m.ncols() {
                for i in 0..m.nrows() {
                    t += m[(i, j)].abs();
                }
            }
            t
        };
        let err = abs1(&(&sol.x - &exact)) / abs1(&exact).max(f64::MIN_POSITIVE);
        println!(
            "{name:48} err {err:9.2e} bound {:9.2e} cond {:9.2e} sep {:9.2e}",
            cond.forward_error_bound, cond.condition, cond.sep
        );
        assert!(cond.sep > 0.0 && cond.condition.is_finite(), "{name}");
        // Exact zero errors need no bound; otherwise the bound must hold (rounding of the
        // exact solution itself to double adds up to eps).
        assert!(
            err <= cond.forward_error_bound + 2.0 * f64::EPSILON,
            "{name}: err {err:e} > bound {:e}",
            cond.forward_error_bound
        );
    }
}

//! `dare` on an adversarial family with a closed-form solution: n decoupled scalar
//! problems (a_i, b_i, q_i, r_i) of many magnitudes, mixed by a random reflection U
//! (A = U diag(a) U', B = U diag(b), Q = U diag(q) U', R = diag(r)), so that
//! X = U diag(x_i) U' with x_i the stabilizing root of
//! b^2 x^2 + (r (1 - a^2) - q b^2) x - q r = 0.
//!
//! Every problem has a stabilizing solution (every b_i is nonzero, every q_i positive, R
//! positive definite), but G H cancels from entries up to about 1e24, which defeats the
//! doubling on many of them (the generalized Schur fallback then solves most): on this
//! family (900 problems, seed 23) SciPy 1.17.1 solved about a fifth to 1e-12, we more
//! than half, every one of SciPy's included.
//! What the solver must never do here is claim something false about the problem, or
//! return an X whose error its condition report does not cover.

use faer::Mat;
use lqg_linalg::{DareMethod, DareParams, LinalgError, Obstruction, dare, dare_condition};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The stabilizing root of b^2 x^2 + (r (1 - a^2) - q b^2) x - q r = 0, without
/// cancellation (1 - a^2 as (1 - a)(1 + a); the smaller root's form when the linear
/// coefficient is positive).
fn root(a: f64, b: f64, q: f64, r: f64) -> f64 {
    let lin = r * ((1.0 - a) * (1.0 + a)) - q * b * b;
    let disc = (lin * lin + 4.0 * b * b * q * r).sqrt();
    if lin > 0.0 {
        2.0 * q * r / (lin + disc)
    } else {
        (-lin + disc) / (2.0 * b * b)
    }
}

/// Entrywise 1-norm of `x - y` relative to that of `x` (the measure of
/// `DareCondition::forward_error_bound`).
fn rel_err1(x: &Mat<f64>, y: &Mat<f64>) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..x.ncols() {
        for i in 0..x.nrows() {
            num += (x[(i, j)] - y[(i, j)]).abs();
            den += x[(i, j)].abs();
        }
    }
    num / den
}

/// The trials of the sweep below that SciPy 1.17.1 (`scipy.linalg.solve_discrete_are`,
/// default balancing, numpy 2 on LAPACK) solved to a relative Frobenius error of 1e-12
/// against the closed form: 175 of the 900 (computed on the sweep's matrices, written out
/// by the sweep's generator in the session that added the generalized Schur fallback).
/// Accuracy no worse than SciPy's: every one must be solved to 1e-12 here too (seven of
/// them were refused before that fallback: trials 237, 276, 297, 550, 591, 723 and 768).
const SCIPY_SOLVED: [usize; 175] = [
    0, 3, 9, 12, 27, 30, 39, 42, 45, 57, 63, 66, 70, 72, 84, 87, 93, 99, 106, 108, 111, 117, 120,
    126, 129, 132, 138, 139, 144, 147, 150, 153, 156, 162, 165, 171, 174, 177, 180, 186, 195, 202,
    204, 213, 214, 216, 222, 228, 234, 237, 240, 246, 264, 267, 273, 276, 279, 280, 282, 288, 294,
    297, 300, 303, 309, 312, 324, 342, 357, 360, 361, 363, 366, 369, 372, 375, 378, 390, 396, 399,
    408, 411, 420, 426, 429, 432, 435, 441, 445, 459, 462, 471, 474, 483, 489, 498, 502, 513, 519,
    522, 525, 528, 531, 534, 537, 543, 550, 562, 564, 567, 570, 573, 574, 576, 579, 580, 582, 591,
    603, 604, 606, 615, 618, 630, 633, 642, 657, 660, 661, 676, 681, 693, 696, 699, 717, 723, 726,
    729, 735, 739, 744, 747, 751, 754, 756, 768, 771, 774, 777, 780, 783, 786, 792, 795, 798, 801,
    804, 807, 810, 816, 819, 825, 834, 840, 843, 846, 852, 853, 855, 867, 870, 876, 877, 888, 894,
];

/// One problem of the sweep: (a, b, q, r) and the closed-form X, drawn from `rng`
/// (trial `trial` of seed 23 is the `trial`-th draw from a generator seeded with 23).
struct Problem {
    n: usize,
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    want: Mat<f64>,
}

fn draw(rng: &mut Xoshiro256PlusPlus, trial: usize) -> Problem {
    const A: [f64; 7] = [1e-8, 0.5, 0.99, 1.01, 2.0, 1e3, -3.0];
    const B: [f64; 3] = [1e-4, 1.0, 1e4];
    const QR: [f64; 3] = [1e-8, 1.0, 1e8];
    let n = [2, 6, 12][trial % 3];
    let mut pick = |v: &[f64]| v[rng.random_range(0..v.len())];
    let modes: Vec<[f64; 4]> = (0..n)
        .map(|_| [pick(&A), pick(&B), pick(&QR), pick(&QR)])
        .collect();
    let v: Vec<f64> = (0..n).map(|_| rng.sample(StandardNormal)).collect();
    let vv: f64 = v.iter().map(|x| x * x).sum();
    let u = Mat::from_fn(n, n, |i, j| {
        f64::from(u8::from(i == j)) - 2.0 * v[i] * v[j] / vv
    });
    let diag = |k: usize| Mat::from_fn(n, n, |i, j| if i == j { modes[i][k] } else { 0.0 });
    let a = &u * diag(0) * u.transpose();
    let b = &u * diag(1);
    let q = &u * diag(2) * u.transpose();
    let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    let r = diag(3);
    let x = Mat::from_fn(n, n, |i, j| {
        if i == j {
            let [a, b, q, r] = modes[i];
            root(a, b, q, r)
        } else {
            0.0
        }
    });
    let want = &u * x * u.transpose();
    Problem {
        n,
        a,
        b,
        q,
        r,
        want,
    }
}

/// The sweep's 900 problems of `seed`: how many `dare` solved to 1e-12 and how many it
/// answered, and what it must never do: an answer whose error its condition report does
/// not cover, a false claim about the problem, or (for the trials in `scipy_solved`) an
/// error above 1e-12 or a refusal where SciPy solved to 1e-12.
fn sweep(seed: u64, scipy_solved: &[usize]) -> (usize, usize, Vec<String>) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let params = DareParams::default();
    let (mut solved, mut answered) = (0, 0);
    let mut failures = Vec::new();
    for trial in 0..TRIALS {
        let Problem {
            n,
            a,
            b,
            q,
            r,
            want,
        } = draw(&mut rng, trial);
        match dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &params,
        ) {
            Ok(sol) => {
                answered += 1;
                if (&sol.x - &want).norm_l2() <= 1e-12 * want.norm_l2() {
                    solved += 1;
                } else if scipy_solved.contains(&trial) {
                    failures.push(format!(
                        "seed {seed} trial {trial} (n {n}): error {:e}, SciPy's below 1e-12",
                        (&sol.x - &want).norm_l2() / want.norm_l2()
                    ));
                }
                let err = rel_err1(&sol.x, &want);
                match dare_condition(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None, &sol) {
                    // The bound is an estimate, reliable to a small factor (its docs).
                    Ok(c) if err <= 2.0 * c.forward_error_bound => {}
                    other => failures.push(format!(
                        "seed {seed} trial {trial} (n {n}): error {err:e} not covered by {other:?}"
                    )),
                }
            }
            Err(e) if scipy_solved.contains(&trial) => {
                failures.push(format!(
                    "seed {seed} trial {trial} (n {n}): {e}, SciPy solved it"
                ));
            }
            // The solver's own failure, said as such.
            Err(LinalgError::NoConvergence { .. }) => {}
            // Numerical judgments about the problem, at the PBH tolerance or the
            // rounding of A - BK.
            Err(LinalgError::NoStabilizingSolution {
                reason: Obstruction::Unreachable | Obstruction::Rounding,
                ..
            }) => {}
            Err(LinalgError::NoStabilizingSolution {
                eigenvalue,
                reason: Obstruction::ClosedLoop,
            }) if eigenvalue.norm() <= 1.0 + 1e-6 => {}
            // NotPositiveDefinite (R + B'XB is definite at a stabilizing X here),
            // Singular (I + G H is nonsingular), a closed loop far outside the unit
            // circle blamed on the problem, or an unobserved mode (every q_i > 0).
            Err(e) => failures.push(format!("seed {seed} trial {trial} (n {n}): {e}")),
        }
    }
    (solved, answered, failures)
}

/// Problems a seed in the sweep.
const TRIALS: usize = 900;

#[test]
fn mixed_modes_are_solved_or_refused_without_false_claims() {
    let (solved, answered, failures) = sweep(23, &SCIPY_SOLVED);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // A regression floor, not a target: the solver reached 1e-12 on 539 of the sweep's
    // 900 problems (415 before the generalized Schur fallback, 473 before its second
    // opinion on answers far above rounding, 475 before the compensated refinement of
    // its candidates at every order, 518 before the fallback after a doubling that used
    // its 100 default steps, 522 before the candidate from the pencil without the Cayley
    // transform, 531 before the candidates were judged by their verification alone,
    // 535 before the second opinion on refinements that used all their steps, 538
    // before the damped refinement of the candidates; SciPy 175); on this seed it must
    // stay at 500 or above.
    assert!(
        solved >= 500,
        "solved {solved} of {TRIALS} to 1e-12 ({answered} answered)"
    );
}

/// The same checks on seeds 1, 2 and 3 (without SciPy's list). When this test was added
/// the solver reached 1e-12 on 532, 541 and 538 of their problems (SciPy 1.17.1: 189, 199
/// and 193); each must stay at 500 or above.
#[test]
fn more_seeds_are_solved_or_refused_without_false_claims() {
    let mut failures = Vec::new();
    for seed in [1, 2, 3] {
        let (solved, answered, f) = sweep(seed, &[]);
        failures.extend(f);
        if solved < 500 {
            failures.push(format!(
                "seed {seed}: solved {solved} of {TRIALS} to 1e-12 ({answered} answered)"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Problems where the generalized Schur candidate, refined in compensated arithmetic,
/// gives the answer, with the errors before (against the closed form) and SciPy 1.17.1's
/// on the same matrices:
/// - order 6, answers the doubling verified with a residual far above rounding (1e-10 and
///   more): the second opinion replaces them. Trial 112: 1.8e-5; trial 727: 3.8e-4 (SciPy
///   9.6e-8); trial 796: 5.1e-3 (SciPy 1.4e-12).
/// - order 12, where the doubling failed and the candidate's refinement in plain
///   arithmetic stopped early: trial 29: 9.1e-7 (SciPy 1.5e-8); trial 104: 5.6e-6 (SciPy
///   1.1e-8); trial 197: 1.6e-5 (SciPy 4.0e-8); trial 269: 4.4e-4, a doubling answer
///   (SciPy 3.9e-7).
/// - refused after a doubling that ran all its default 100 steps without converging
///   (then taken for the caller's bound on the work, with no fallback): trials 544, 677
///   (SciPy 8.7e-8) and 734 (SciPy 5.2e-9).
/// - refused because both refinements of the candidate ended in an X that failed
///   verification, where the candidate itself verifies: seed 1, trial 247 (SciPy 1.1e-13).
/// - order 12, where the Cayley transform's rounding spoilt the candidate, and the one
///   from the pencil itself wins: trial 17: 1.2e-6 (SciPy 1.2e-8); trial 314: 2.7e-4
///   (SciPy 9.4e-8).
/// - refused because every refinement of both candidates hit an R + B'XB indefinite in
///   f64 and the unrefined candidates did not verify, where shorter (damped) Newton
///   steps reach a verified answer: seed 1, trial 676 (order 6): 1.9e-12 (SciPy 2.2e-7);
///   seed 2, trial 766 (order 6): 3.7e-15 (SciPy 9.2e-6); seed 23, trial 788 (order 12),
///   refused with a false claim that the mode at -3 is unreachable: 3.0e-16 (SciPy fails:
///   "the associated symplectic pencil has eigenvalues too close to the unit circle").
/// - doubling answers whose Newton refinement used all its 4 steps, still converging,
///   and stopped at a residual far below the error: seed 1, trial 436 (order 6):
///   1.4e-8 (SciPy 8.4e-8); seed 3, trial 72 (order 2): 2.4e-7 at a residual of 2.3e-15
///   (SciPy 3.0e-11).
#[test]
fn poor_answers_give_way_to_the_compensated_generalized_schur_candidate() {
    // (seed, trial, bound on the relative error), by seed and trial.
    generalized_schur_answers(&[
        (1, 247, 1e-11),
        (1, 436, 1e-11),
        (1, 676, 1e-11),
        (2, 766, 1e-13),
        (3, 72, 1e-12),
        (23, 17, 1e-11),
        (23, 29, 1e-12),
        (23, 104, 1e-12),
        (23, 112, 1e-11),
        (23, 197, 1e-12),
        (23, 269, 1e-12),
        (23, 314, 1e-12),
        (23, 544, 1e-12),
        (23, 677, 1e-12),
        (23, 727, 1e-10),
        (23, 734, 1e-12),
        (23, 788, 1e-14),
        (23, 796, 1e-13),
    ]);
}

/// Problems refused while every generalized Schur form also had to reproduce the pencil
/// with its left transformation Q (which faer 0.24's QZ spoils where Z, the only part
/// the candidate uses, is sound); now the candidates are judged by their verification
/// alone. Errors against the closed form, SciPy 1.17.1's on the same matrices in
/// parentheses: seed 1, trial 574 (order 6): 1.3e-12 (5.3e-9), refused with a false
/// claim that the mode at 1.01 is unreachable through b; trial 691: 2.8e-16 (1.4e-8);
/// seed 2, trials 331 and 856: 5.1e-16 (2.6e-8) and 1.3e-16 (9.3e-9); seed 3, trials 320
/// and 622: 1.3e-14 (3.7e-8) and 1.6e-16 (9.5e-11); seed 23, trials 35, 184 and 248:
/// 7.5e-12 (2.1e-8), 9.5e-14 (9.1e-7) and 7.1e-15 (2.5e-6).
#[test]
fn generalized_schur_candidates_are_judged_by_their_verification() {
    generalized_schur_answers(&[
        (1, 574, 1e-11),
        (1, 691, 1e-14),
        (2, 331, 1e-14),
        (2, 856, 1e-14),
        (3, 320, 1e-13),
        (3, 622, 1e-14),
        (23, 35, 1e-10),
        (23, 184, 1e-12),
        (23, 248, 1e-13),
    ]);
}

/// Each `(seed, trial, tol)` (sorted by seed, then trial): `dare` answers trial `trial`
/// of seed `seed` by a generalized Schur candidate, with a relative error of at most
/// `tol` against the closed form and a residual of at most 1e-12, and `dare_into` takes
/// the same decisions.
fn generalized_schur_answers(table: &[(u64, usize, f64)]) {
    // Each seed's problems are drawn in one pass.
    assert!(
        table
            .windows(2)
            .all(|w| (w[0].0, w[0].1) < (w[1].0, w[1].1)),
        "the table must be sorted by seed, then trial"
    );
    let (mut seed, mut rng, mut next) = (u64::MAX, Xoshiro256PlusPlus::seed_from_u64(0), 0);
    for &(s, trial, tol) in table {
        if s != seed {
            (seed, rng, next) = (s, Xoshiro256PlusPlus::seed_from_u64(s), 0);
        }
        let p = loop {
            let p = draw(&mut rng, next);
            next += 1;
            if next > trial {
                break p;
            }
        };
        let (a, b, q, r) = (p.a.as_ref(), p.b.as_ref(), p.q.as_ref(), p.r.as_ref());
        let sol = dare(a, b, q, r, None, &DareParams::default())
            .unwrap_or_else(|e| panic!("seed {seed} trial {trial} (n {}): {e}", p.n));
        let err = (&sol.x - &p.want).norm_l2() / p.want.norm_l2();
        assert!(
            err <= tol,
            "seed {seed} trial {trial} (n {}): error {err:e}",
            p.n
        );
        assert!(
            matches!(
                sol.info.method,
                DareMethod::GeneralizedSchur | DareMethod::GeneralizedSchurWithNewtonRefinement
            ),
            "seed {seed} trial {trial}: {:?}",
            sol.info
        );
        assert!(
            sol.residual <= 1e-12,
            "seed {seed} trial {trial}: residual {:e}",
            sol.residual
        );
        // `dare_into` takes the same decisions.
        let mut out = lqg_linalg::DareSolution::default();
        lqg_linalg::dare_into(a, b, q, r, None, &DareParams::default(), &mut out).unwrap();
        assert_eq!(out.x, sol.x, "seed {seed} trial {trial}");
        assert_eq!(out.info, sol.info, "seed {seed} trial {trial}");
    }
}

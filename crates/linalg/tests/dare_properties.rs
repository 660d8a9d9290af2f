//! Property tests of `dare` over seeded random systems, and the scalable accuracy check
//! against SciPy at n = 16..400 (`tests/fixtures/dare_large.json`).

mod common;

use common::cases;
use faer::Mat;
use lqg_linalg::{DareParams, dare, spectral_radius};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Random systems with open-loop spectral radius up to about 1.5, m in 1..=n, Q = C'C
/// with C random of full column rank (so detectable), R random symmetric positive
/// definite: the returned X must be symmetric, stabilizing, with a tiny residual, and
/// its gain must satisfy the optimality (stationarity) condition.
#[test]
fn random_stabilizable_detectable_systems() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let params = DareParams::default();
    for trial in 0..200 {
        let n = 1 + trial % 12;
        let m = 1 + (trial / 12) % n;
        let radius = 0.3 + 1.2 * rng.random::<f64>();
        let mut normal = || -> f64 { rng.sample(StandardNormal) };
        let a = Mat::from_fn(n, n, |_, _| normal() * radius / (n as f64).sqrt());
        let b = Mat::from_fn(n, m, |_, _| normal());
        let c = Mat::from_fn(n, n, |_, _| normal());
        let q = c.transpose() * &c;
        let l = Mat::from_fn(m, m, |i, j| if i >= j { normal() } else { 0.0 });
        let r = &l * l.transpose() + Mat::<f64>::identity(m, m) * 0.1;
        let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
        let r = Mat::from_fn(m, m, |i, j| 0.5 * (r[(i, j)] + r[(j, i)]));
        let sol = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &params,
        )
        .unwrap_or_else(|e| panic!("trial {trial} (n={n}, m={m}): {e}"));
        // Tolerances: residual 1e-13 relative to the terms; stationarity of the gain
        // (R + B'XB) K = B'XA to 1e-12 relative.
        assert!(
            sol.residual < 1e-13,
            "trial {trial}: residual {:e}",
            sol.residual
        );
        for i in 0..n {
            for j in 0..i {
                assert_eq!(sol.x[(i, j)], sol.x[(j, i)]);
            }
        }
        let rho = spectral_radius((&a - &b * &sol.k).as_ref()).unwrap();
        assert!(rho < 1.0, "trial {trial}: closed-loop radius {rho}");
        assert!((rho - sol.closed_loop_eigenvalues[0].norm()).abs() < 1e-10);
        let lhs = (&r + b.transpose() * &sol.x * &b) * &sol.k;
        let rhs = b.transpose() * &sol.x * &a;
        let scale = rhs.norm_l2().max(1.0);
        assert!(
            (&lhs - &rhs).norm_l2() <= 1e-12 * scale,
            "trial {trial}: stationarity"
        );
    }
}

/// Random systems of orders 2 to 40 (the fixed-size path, the general one, the Woodbury
/// steps) with weights that are only semidefinite and a cross term: the joint weight
/// `[Q S; S' R] = Z'Z + diag(0, 0.05 I)` with `Z = [C D]` of `p` rows, `p` from 1 to n, so
/// `Q = C'C` is singular when `p < n` (the pair is detectable, not observable, in general
/// position) and `S = C'D`. The solution must be symmetric, positive semidefinite and
/// stabilizing, with a small residual and a stationary gain
/// `(R + B'XB) K = B'XA + S'`. The other property test has definite Q and no S.
#[test]
fn random_semidefinite_weights_with_cross_terms() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let params = DareParams::default();
    for trial in 0..120 {
        let n = 2 + (trial * 7) % 39;
        let m = 1 + trial % n.min(10);
        let p = 1 + (trial / 3) % n;
        let radius = 0.5 + 1.0 * rng.random::<f64>();
        let mut normal = || -> f64 { rng.sample(StandardNormal) };
        let a = Mat::from_fn(n, n, |_, _| normal() * radius / (n as f64).sqrt());
        let b = Mat::from_fn(n, m, |_, _| normal());
        let c = Mat::from_fn(p, n, |_, _| normal());
        let d = Mat::from_fn(p, m, |_, _| normal());
        let sym =
            |x: Mat<f64>| Mat::from_fn(x.nrows(), x.ncols(), |i, j| 0.5 * (x[(i, j)] + x[(j, i)]));
        let q = sym(c.transpose() * &c);
        let s = c.transpose() * &d;
        let r = sym(d.transpose() * &d + Mat::<f64>::identity(m, m) * 0.05);
        let sol = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            Some(s.as_ref()),
            &params,
        )
        .unwrap_or_else(|e| panic!("trial {trial} (n={n}, m={m}, p={p}): {e}"));
        let at = format!("trial {trial} (n={n}, m={m}, p={p})");
        assert!(sol.residual < 1e-13, "{at}: residual {:e}", sol.residual);
        for i in 0..n {
            for j in 0..i {
                assert_eq!(sol.x[(i, j)], sol.x[(j, i)], "{at}");
            }
        }
        let rho = spectral_radius((&a - &b * &sol.k).as_ref()).unwrap();
        assert!(rho < 1.0, "{at}: closed-loop radius {rho}");
        let eig = lqg_linalg::seq::symmetric_eigenvalues(sol.x.as_ref()).unwrap();
        let top = eig.iter().fold(0.0_f64, |t, v| t.max(v.abs()));
        assert!(
            eig[0] >= -1e-12 * top,
            "{at}: X has eigenvalue {:e}",
            eig[0]
        );
        let lhs = (&r + b.transpose() * &sol.x * &b) * &sol.k;
        let rhs = b.transpose() * &sol.x * &a + s.transpose();
        let scale = rhs.norm_l2().max(1.0);
        assert!(
            (&lhs - &rhs).norm_l2() <= 1e-11 * scale,
            "{at}: stationarity {:e}",
            (&lhs - &rhs).norm_l2() / scale
        );
    }
}

/// The formula-defined systems of `dare_large.json` (A = a_scale sin(1 + 3i + 7j),
/// B = cos(2 + 5i + 11j), Q = I, R = I, spectral radius 1.2), solved by SciPy
/// (`solve_discrete_are`) and SLICOT SB02OD in `scripts/oracles/dare_large.py`: our
/// residual must be no larger than the smaller of theirs (observed: 0.46 times it at
/// n = 16, 0.003 at n = 400), and trace and Frobenius norm of X must agree with SciPy's to
/// within 10 times SciPy's own accuracy (its difference from SLICOT, with a floor of
/// 1e-12).
#[test]
fn scalable_systems_up_to_n400_match_scipy() {
    for c in cases("dare_large.json") {
        let n = c["n"].as_u64().unwrap() as usize;
        let m = c["m"].as_u64().unwrap() as usize;
        let scale = c["a_scale"].as_f64().unwrap();
        let a = Mat::from_fn(n, n, |i, j| {
            scale * (1.0 + 3.0 * i as f64 + 7.0 * j as f64).sin()
        });
        let b = Mat::from_fn(n, m, |i, j| (2.0 + 5.0 * i as f64 + 11.0 * j as f64).cos());
        let sum_a: f64 = (0..n)
            .flat_map(|j| (0..n).map(move |i| (i, j)))
            .map(|(i, j)| a[(i, j)])
            .sum();
        let want_sum = c["checksums"]["sum_a"].as_f64().unwrap();
        assert!(
            (sum_a - want_sum).abs() < 1e-9 * (1.0 + want_sum.abs()),
            "n={n}: generator differs"
        );
        let q = Mat::<f64>::identity(n, n);
        let r = Mat::<f64>::identity(m, m);
        let sol = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &DareParams::default(),
        )
        .unwrap();
        let x = &sol.x;
        let ab = a.transpose() * x * &b;
        let rbxb = &r + b.transpose() * x * &b;
        let gain = rbxb.partial_piv_lu();
        let k = faer::linalg::solvers::Solve::solve(&gain, ab.transpose());
        let res = a.transpose() * x * &a - x - &ab * &k + &q;
        let ours = res.norm_l2() / x.norm_l2();
        let scipy = &c["scipy"];
        // No exact solution at these orders: the residual must be no worse than the better
        // peer's (it was 2x SciPy's), and X must agree with SciPy's to within 10 times the
        // disagreement of SciPy and SLICOT (whose own errors set that distance: ours has a
        // residual 2 to 400 times smaller).
        let theirs = scipy["rel_residual"]
            .as_f64()
            .unwrap()
            .min(c["slicot"]["rel_residual"].as_f64().unwrap());
        let trace: f64 = (0..n).map(|i| x[(i, i)]).sum();
        let tol = c["scipy_vs_slicot_rel_diff"].as_f64().unwrap().max(1e-12);
        let want_trace = scipy["trace"].as_f64().unwrap();
        let want_fro = scipy["fro"].as_f64().unwrap();
        println!(
            "n={n:3}: residual ours {ours:9.2e} better peer {theirs:9.2e}; trace diff {:9.2e}",
            (trace - want_trace).abs() / want_trace
        );
        assert!(
            ours <= theirs,
            "n={n}: residual {ours:e} > the better peer's {theirs:e}"
        );
        assert!(
            (trace - want_trace).abs() <= 10.0 * tol * want_trace,
            "n={n}: trace"
        );
        assert!(
            (x.norm_l2() - want_fro).abs() <= 10.0 * tol * want_fro,
            "n={n}: fro"
        );
    }
}

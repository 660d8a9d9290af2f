//! `dlqr` against the SciPy / python-control / SLICOT / Octave / mpmath fixture, the
//! paper's eq. (23), the cross weight, closed-loop stability on seeded random systems.

use crate::common::{allocations, mat, paper, rel_err};
use faer::{Mat, mat};
use lqg_control::{ControlError, dlqr, dlqr_into};
use lqg_linalg::{eigenvalues, spectral_radius};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn paper_dlqr() -> lqg_control::Dlqr {
    let p = paper();
    let q = Mat::<f64>::identity(4, 4);
    let r = mat![[0.2]];
    dlqr(p.f.as_ref(), p.g.as_ref(), q.as_ref(), r.as_ref(), None).unwrap()
}

/// K, S and e of the paper's design agree with every oracle to 1e-12 relative
/// (Frobenius norm; eigenvalues entrywise in modulus-sorted order).
#[test]
fn paper_dlqr_matches_every_oracle() {
    let p = paper();
    let lqr = paper_dlqr();
    for tool in ["scipy", "control", "slicot", "octave", "mp"] {
        let o = &p.case["dlqr"][tool];
        let k = mat(&o["k"]);
        let s = mat(&o["s"]);
        assert!(
            rel_err(&lqr.k, &k) < 1e-12,
            "{tool}: K rel err {:e}",
            rel_err(&lqr.k, &k)
        );
        assert!(
            rel_err(&lqr.s, &s) < 1e-12,
            "{tool}: S rel err {:e}",
            rel_err(&lqr.s, &s)
        );
        let e = o["closed_loop_eigs"].as_array().unwrap();
        let mut want: Vec<(f64, f64)> = e
            .iter()
            .map(|z| (z[0].as_f64().unwrap(), z[1].as_f64().unwrap()))
            .collect();
        want.sort_by(|a, b| {
            b.0.hypot(b.1)
                .total_cmp(&a.0.hypot(a.1))
                .then(a.1.total_cmp(&b.1))
        });
        let mut got: Vec<(f64, f64)> = lqr.e.iter().map(|z| (z.re, z.im)).collect();
        got.sort_by(|a, b| {
            b.0.hypot(b.1)
                .total_cmp(&a.0.hypot(a.1))
                .then(a.1.total_cmp(&b.1))
        });
        for (g, w) in got.iter().zip(&want) {
            assert!(
                (g.0 - w.0).hypot(g.1 - w.1) < 1e-12,
                "{tool}: eig {g:?} vs {w:?}"
            );
        }
    }
    // The six-decimal value.
    let k6 = [1.364008, 0.215930, 0.134429, 0.233587];
    for j in 0..4 {
        assert!((lqr.k[(0, j)] - k6[j]).abs() < 5e-7);
    }
    assert_eq!(lqr.gain(), lqr.k.as_ref());
    assert_eq!(lqr.riccati_solution(), lqr.s.as_ref());
    assert_eq!(lqr.closed_loop_eigenvalues(), &lqr.e[..]);
}

/// The paper prints L = [1.3458 0.2214 0.1274 0.2208] (eq. 23) for dlqr(F, G, I4, 0.2)
/// (eq. 22). It does not follow from those inputs: every entry differs from the computed
/// gain by far more than the printed rounding (5e-5), the largest by 0.018. We compute,
/// never fit; the printed gain is still stabilizing but not optimal for eq. (21).
#[test]
fn paper_eq23_gain_does_not_follow_from_eq21_weights() {
    let p = paper();
    let lqr = paper_dlqr();
    let printed = [1.3458, 0.2214, 0.1274, 0.2208];
    let diffs: Vec<f64> = (0..4).map(|j| lqr.k[(0, j)] - printed[j]).collect();
    for (j, d) in diffs.iter().enumerate() {
        assert!(
            d.abs() > 5e-4,
            "entry {j}: difference {d} within the paper's rounding"
        );
    }
    let max = diffs.iter().fold(0.0f64, |a, d| a.max(d.abs()));
    assert!((max - 0.0182).abs() < 1e-3, "largest difference {max}");
    // The printed gain still stabilizes the model.
    let l = Mat::from_fn(1, 4, |_, j| printed[j]);
    let ac = &p.f - &p.g * &l;
    let rho = spectral_radius(ac.as_ref()).unwrap();
    assert!(rho < 1.0, "printed L: spectral radius {rho}");
}

/// F - G K has the returned eigenvalues, all inside the unit circle (paper: radius
/// 0.7792 to 1e-4), and S satisfies the DARE to 1e-13 relative.
#[test]
fn paper_closed_loop_is_stable_and_s_solves_the_dare() {
    let p = paper();
    let lqr = paper_dlqr();
    let ac = &p.f - &p.g * &lqr.k;
    let mut eig = eigenvalues(ac.as_ref()).unwrap();
    eig.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(a.im.total_cmp(&b.im)));
    let mut e = lqr.e.clone();
    e.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(a.im.total_cmp(&b.im)));
    for (a, b) in eig.iter().zip(&e) {
        assert!((a - b).norm() < 1e-12);
    }
    assert!(e[0].norm() < 1.0);
    assert!((e[0].norm() - 0.77917).abs() < 1e-4, "{}", e[0].norm());
    check_dare(
        &p.f,
        &p.g,
        &Mat::identity(4, 4),
        &mat![[0.2]],
        None,
        &lqr,
        1e-13,
    );
}

fn check_dare(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    n: Option<&Mat<f64>>,
    lqr: &lqg_control::Dlqr,
    tol: f64,
) {
    let s = &lqr.s;
    let zero = Mat::zeros(b.nrows(), b.ncols());
    let n = n.unwrap_or(&zero);
    // K = (R + B'SB)^{-1}(B'SA + N')  <=>  (R + B'SB) K = B'SA + N'.
    let lhs = (r + b.transpose() * s * b) * &lqr.k;
    let rhs = b.transpose() * s * a + n.transpose();
    assert!(
        rel_err(&lhs, &rhs) < tol,
        "gain equation {:e}",
        rel_err(&lhs, &rhs)
    );
    let res = a.transpose() * s * a - s - (a.transpose() * s * b + n) * &lqr.k + q;
    let scale = q.norm_l2() + (a.transpose() * s * a).norm_l2() + s.norm_l2();
    assert!(
        res.norm_l2() / scale < tol,
        "dare residual {:e}",
        res.norm_l2() / scale
    );
}

/// Seeded random systems (n = 1..8, m = 1..3, spectral radius about 1.3): the closed loop
/// is stable, S solves the DARE to 1e-11 relative, e are the eigenvalues of A - BK.
#[test]
fn random_systems_closed_loop_stable() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for n in 1..=8 {
        for m in 1..=3 {
            let scale = 1.3 / (n as f64).sqrt();
            let a = Mat::from_fn(n, n, |_, _| scale * rng.random_range(-1.7..1.7));
            let b = Mat::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
            let q = Mat::<f64>::identity(n, n);
            let r = Mat::<f64>::identity(m, m) * 0.5;
            let lqr = dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), None).unwrap();
            let ac = &a - &b * &lqr.k;
            let rho = spectral_radius(ac.as_ref()).unwrap();
            assert!(rho < 1.0, "n {n} m {m}: rho {rho}");
            assert!((rho - lqr.e[0].norm()).abs() < 1e-10);
            check_dare(&a, &b, &q, &r, None, &lqr, 1e-11);
        }
    }
}

/// With a cross weight N, MATLAB's dlqr equals dlqr of the N-free problem
/// Ã = A - B R⁻¹ N', Q̃ = Q - N R⁻¹ N' plus R⁻¹ N': K = K̃ + R⁻¹ N' (1e-12 relative).
#[test]
fn cross_weight_matches_the_eliminated_problem() {
    let p = paper();
    let q = Mat::<f64>::identity(4, 4);
    let r = mat![[0.2]];
    let n = mat![[0.1], [0.0], [0.05], [-0.02]];
    let with_n = dlqr(
        p.f.as_ref(),
        p.g.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Some(n.as_ref()),
    )
    .unwrap();
    let rinv_nt = n.transpose() * (1.0 / 0.2);
    let at = &p.f - &p.g * &rinv_nt;
    let qt = &q - &n * &rinv_nt;
    let free = dlqr(at.as_ref(), p.g.as_ref(), qt.as_ref(), r.as_ref(), None).unwrap();
    let k = &free.k + &rinv_nt;
    assert!(
        rel_err(&with_n.k, &k) < 1e-12,
        "{:e}",
        rel_err(&with_n.k, &k)
    );
    assert!(rel_err(&with_n.s, &free.s) < 1e-12);
    check_dare(&p.f, &p.g, &q, &r, Some(&n), &with_n, 1e-13);
}

/// `dlqr_into` gives `dlqr`'s result in an earlier result's storage: on the paper's
/// design with a sweep of input weights (no allocation at order 4), on systems of order
/// 12 and 24 (the general solver, which allocates nothing either once `out` holds its
/// buffers, nor does the check of an r of order 12)
/// and back, with a cross weight, and through the errors.
#[test]
fn dlqr_into_matches_dlqr_and_does_not_allocate_at_the_papers_order() {
    let p = paper();
    let q = Mat::<f64>::identity(4, 4);
    let paper_into = |r: &Mat<f64>, out: &mut lqg_control::Dlqr| {
        dlqr_into(
            p.f.as_ref(),
            p.g.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            out,
        )
    };
    let mut out = paper_dlqr();
    for rho in [0.05, 0.2, 1.0, 5.0] {
        let r = mat![[rho]];
        let before = allocations();
        paper_into(&r, &mut out).unwrap();
        assert_eq!(allocations() - before, 0, "rho = {rho}");
        let fresh = dlqr(p.f.as_ref(), p.g.as_ref(), q.as_ref(), r.as_ref(), None).unwrap();
        assert_eq!(out, fresh, "rho = {rho}");
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
    // Order 12 with 3 inputs, and order 24 with 12 (r above order 8: its check once
    // allocated a vector).
    for (n, m) in [(12, 3), (24, 12)] {
        let a = Mat::from_fn(n, n, |_, _| rng.random_range(-0.5..0.5));
        let b = Mat::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
        let cross = Mat::from_fn(n, m, |_, _| rng.random_range(-0.05..0.05));
        let (qn, rn) = (Mat::<f64>::identity(n, n), Mat::<f64>::identity(m, m));
        for nw in [None, Some(cross.as_ref())] {
            let run = |out: &mut lqg_control::Dlqr| {
                dlqr_into(a.as_ref(), b.as_ref(), qn.as_ref(), rn.as_ref(), nw, out)
            };
            run(&mut out).unwrap();
            // The general solver's buffers stay in `out`: the same shapes again allocate
            // nothing.
            let before = allocations();
            run(&mut out).unwrap();
            assert_eq!(allocations() - before, 0, "order {n}, cross weight {nw:?}");
            assert_eq!(
                out,
                dlqr(a.as_ref(), b.as_ref(), qn.as_ref(), rn.as_ref(), nw).unwrap()
            );
        }
    }
    // An unreachable unstable mode: dlqr's error; then the storage serves again.
    let (au, bu) = (mat![[1.2, 0.0], [0.0, 0.5]], mat![[0.0], [1.0]]);
    let qu = Mat::<f64>::identity(2, 2);
    let e = dlqr_into(
        au.as_ref(),
        bu.as_ref(),
        qu.as_ref(),
        mat![[1.0]].as_ref(),
        None,
        &mut out,
    );
    assert!(
        matches!(e, Err(ControlError::NotStabilizable { .. })),
        "{e:?}"
    );
    paper_into(&mat![[0.2]], &mut out).unwrap();
    assert_eq!(out, paper_dlqr());
    // Bad input names the argument, as dlqr does (r = q has the wrong shape).
    let e = paper_into(&q, &mut out);
    assert_eq!(
        e.unwrap_err(),
        dlqr(p.f.as_ref(), p.g.as_ref(), q.as_ref(), q.as_ref(), None).unwrap_err()
    );
}

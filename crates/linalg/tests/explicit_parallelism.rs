//! lqg-linalg never reads faer's global parallelism setting: every faer call it makes
//! names its parallelism (sequential). faer's high-level methods (`MatRef::llt`,
//! `singular_values`, `self_adjoint_eigenvalues`, the `*` of matrices, ...) read the
//! global setting instead, so inside this crate they would make a program that disables
//! it (`faer::disable_global_parallelism`, whose calls then panic) panic in our code, and
//! one that enables faer's `rayon` feature run our kernels on its thread pool.
//!
//! This test binary disables the setting and then drives every public routine through its
//! paths: the fixed-size ones (orders up to 8), the general ones, faer's factorizations
//! (from order 24), the Woodbury steps, the Newton refinement, the diagnosis of a problem
//! without a stabilizing solution, and faer's eigenvalues (above order 160). A single test,
//! so that no other test of the binary runs with the setting disabled.

use faer::Mat;
use lqg_linalg::{
    DareParams, DareSolution, LinalgError, Obstruction, dare, dare_condition, dare_into,
    eigenvalues, expm, expm_into, expm_with_info, is_positive_definite, is_positive_semidefinite,
    spectral_radius, stein, symmetrize,
};

mod common;

use common::{dare_case, dare_system};

#[test]
fn no_routine_reads_faers_global_parallelism() {
    faer::disable_global_parallelism();

    for n in [2, 5, 12, 30] {
        // Norms from 1e-8 to about 40 (with squarings).
        for scale in [1e-8, 1.0, 40.0] {
            let a = Mat::<f64>::from_fn(n, n, |i, j| {
                scale * (0.2 + (i * n + j) as f64).sin() / n as f64
            });
            let e = expm(a.as_ref()).unwrap();
            let mut out = Mat::<f64>::zeros(n, n);
            expm_into(a.as_ref(), out.as_mut()).unwrap();
            assert_eq!(out, e, "n = {n}, scale {scale}");
            expm_with_info(a.as_ref()).unwrap();
        }
    }

    let params = DareParams::default();
    // (n, m, cross weight, ill-conditioned r): the fixed-size path, the general one, faer's
    // Cholesky (order 24 on), Woodbury steps of rank 24 or more, the handover to Newton.
    for (n, m, cross, shifted) in [
        (4, 1, false, false),
        (12, 3, true, true),
        (30, 7, false, false),
        (64, 16, true, false),
        (64, 32, false, false),
        (100, 25, false, true),
    ] {
        let ([a, b, q, r], s) = dare_case(n, m, cross, shifted);
        let s = s.as_ref().map(Mat::as_ref);
        let what = format!("n = {n}, m = {m}");
        let sol = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s, &params).unwrap();
        assert!(sol.residual < 1e-12, "{what}: residual {}", sol.residual);
        let mut into = DareSolution::default();
        dare_into(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            s,
            &params,
            &mut into,
        )
        .unwrap();
        assert_eq!(into, sol, "{what}");
        if n <= 30 {
            let cond =
                dare_condition(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s, &sol).unwrap();
            assert!(cond.condition.is_finite(), "{what}");
        }
        assert!(is_positive_definite(sol.x.as_ref()), "{what}");
        assert!(is_positive_semidefinite(sol.x.as_ref()), "{what}");
    }
    // R singular: the definiteness check of R runs faer's symmetric eigensolver. A
    // semidefinite R is solved (by the shift), an indefinite one rejected.
    let [a, b, q, _] = dare_system(30, 2);
    for (r22, ok) in [(0.0, true), (-1.0, false)] {
        let r = Mat::<f64>::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) => 1.0,
            (1, 1) => r22,
            _ => 0.0,
        });
        let got = dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &params,
        );
        match got {
            Ok(sol) => assert!(ok && sol.residual < 1e-12, "r22 = {r22}: {}", sol.residual),
            Err(e) => assert!(
                !ok && matches!(e, LinalgError::NotPositiveDefinite { name: "r", .. }),
                "r22 = {r22}: {e}"
            ),
        }
    }

    // No stabilizing solution (the issue's example, padded to the general path): the
    // diagnosis runs faer's SVD.
    for n in [2, 10] {
        let a = Mat::<f64>::from_fn(n, n, |i, j| match (i, j) {
            (0, 0) => 1.0,
            (i, j) if i == j => 0.5,
            _ => 0.0,
        });
        let b = Mat::<f64>::from_fn(n, 1, |_, _| 1.0);
        let q = Mat::<f64>::from_fn(n, n, |i, j| if i == j && i > 0 { 1.0 } else { 0.0 });
        let r = Mat::<f64>::identity(1, 1);
        match dare(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            None,
            &params,
        ) {
            Err(LinalgError::NoStabilizingSolution { reason, .. }) => {
                assert_eq!(reason, Obstruction::UnobservedOnUnitCircle, "n = {n}");
            }
            other => panic!("n = {n}: {other:?}"),
        }
    }

    for n in [5, 50, 170] {
        let [a, _, q, _] = dare_system(n, 1);
        assert_eq!(eigenvalues(a.as_ref()).unwrap().len(), n);
        let rho = spectral_radius(a.as_ref()).unwrap();
        let mut stable = a.clone();
        for x in stable.col_iter_mut().flat_map(|c| c.iter_mut()) {
            *x *= 0.5 / rho;
        }
        let x = stein(stable.as_ref(), q.as_ref()).unwrap();
        assert!(x.residual < 1e-12, "n = {n}: {}", x.residual);
        // Q is definite, -Q (symmetrized) is not even semidefinite.
        assert!(is_positive_definite(q.as_ref()), "n = {n}");
        assert!(is_positive_semidefinite(q.as_ref()), "n = {n}");
        let mut neg = &q * -1.0;
        symmetrize(neg.as_mut()).unwrap();
        assert!(!is_positive_definite(neg.as_ref()), "n = {n}");
        assert!(!is_positive_semidefinite(neg.as_ref()), "n = {n}");
    }
}

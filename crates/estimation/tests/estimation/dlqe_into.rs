//! `dlqe_into`: the bits of `dlqe` into an earlier design's storage, without allocating at
//! the paper's order.

use crate::common::{Paper, allocations, paper};
use faer::{Mat, MatRef, mat};
use lqg_estimation::{Dlqe, EstimationError, dlqe, dlqe_into};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// `dlqe` on the paper's model with process-noise input `g` and measurement noise `r`.
fn design(p: &Paper, g: Option<MatRef<'_, f64>>, r: &Mat<f64>) -> Result<Dlqe, EstimationError> {
    dlqe(
        p.f.as_ref(),
        g,
        p.c.as_ref(),
        p.qv.as_ref(),
        r.as_ref(),
        None,
    )
}

/// `dlqe_into` with the arguments of [`design`].
fn design_into(
    p: &Paper,
    g: Option<MatRef<'_, f64>>,
    r: &Mat<f64>,
    out: &mut Dlqe,
) -> Result<(), EstimationError> {
    dlqe_into(
        p.f.as_ref(),
        g,
        p.c.as_ref(),
        p.qv.as_ref(),
        r.as_ref(),
        None,
        out,
    )
}

/// Over a sweep of measurement-noise levels on the paper's model (`g` the identity, as in
/// eq. 15, and absent): the same design as `dlqe`, field by field and bit for bit, and no
/// allocation once `out` has the shapes.
#[test]
fn dlqe_into_matches_dlqe_and_does_not_allocate_at_the_papers_order() {
    let p = paper();
    let i4 = Mat::<f64>::identity(4, 4);
    let before = allocations();
    let mut out = design(&p, None, &p.rw).unwrap();
    // The counter sees the allocations of dlqe's results.
    assert!(allocations() - before >= 5);
    for g in [None, Some(i4.as_ref())] {
        for level in [1e-4, 1e-2, 1.0, 1e2] {
            let r = Mat::<f64>::identity(2, 2) * level;
            let before = allocations();
            design_into(&p, g, &r, &mut out).unwrap();
            assert_eq!(allocations() - before, 0, "r = {level} I");
            assert_eq!(out, design(&p, g, &r).unwrap(), "r = {level} I");
        }
    }
    // Noise through the plant's input (g 4x1, not the identity), with and without a cross
    // covariance n (1x2): the products G Q G' and G N go into out's storage too.
    let qw = mat![[0.01]];
    let cross = mat![[0.001, -0.0005]];
    for nw in [None, Some(cross.as_ref())] {
        let run = |out: &mut Dlqe| {
            let (f, c, r) = (p.f.as_ref(), p.c.as_ref(), p.rw.as_ref());
            dlqe_into(f, Some(p.g.as_ref()), c, qw.as_ref(), r, nw, out)
        };
        run(&mut out).unwrap();
        let before = allocations();
        run(&mut out).unwrap();
        assert_eq!(allocations() - before, 0, "n = {nw:?}");
        let fresh = dlqe(
            p.f.as_ref(),
            Some(p.g.as_ref()),
            p.c.as_ref(),
            qw.as_ref(),
            p.rw.as_ref(),
            nw,
        );
        assert_eq!(out, fresh.unwrap(), "n = {nw:?}");
    }
}

/// Other shapes (one output, then a random model of order 12 on the general Riccati path),
/// a non-identity `g`, a cross covariance `n` with and without `g`, a singular `q`: the
/// bits of `dlqe`, with `out` resized as needed, and at order 12 no allocation once `out`
/// has the shapes.
#[test]
fn dlqe_into_matches_dlqe_on_other_shapes_and_weights() {
    let p = paper();
    let mut out = design(&p, None, &p.rw).unwrap();
    let one_output = Paper {
        c: p.c.subrows(1, 1).to_owned(),
        ..paper()
    };
    let r1 = mat![[0.01]];
    design_into(&one_output, None, &r1, &mut out).unwrap();
    assert_eq!(out, design(&one_output, None, &r1).unwrap());

    let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
    let (n, nw, ny) = (12, 5, 3);
    let a = Mat::from_fn(n, n, |_, _| rng.random_range(-0.45..0.45));
    let g = Mat::from_fn(n, nw, |_, _| rng.random_range(-1.0..1.0));
    let c = Mat::from_fn(ny, n, |_, _| rng.random_range(-1.0..1.0));
    let q = Mat::<f64>::identity(nw, nw);
    let r = Mat::<f64>::identity(ny, ny) * 0.1;
    let cross = Mat::from_fn(nw, ny, |_, _| rng.random_range(-0.05..0.05));
    let cross_n = Mat::from_fn(n, ny, |_, _| rng.random_range(-0.05..0.05));
    let qn = Mat::<f64>::identity(n, n);
    // Semidefinite: no noise on the last state (its check runs the eigensolver).
    let mut q_singular = qn.clone();
    q_singular[(n - 1, n - 1)] = 0.0;
    let cases = [
        (Some(g.as_ref()), q.as_ref(), None),
        (Some(g.as_ref()), q.as_ref(), Some(cross.as_ref())),
        (None, qn.as_ref(), Some(cross_n.as_ref())),
        (None, q_singular.as_ref(), None),
    ];
    for (k, (gk, qk, nk)) in cases.into_iter().enumerate() {
        dlqe_into(a.as_ref(), gk, c.as_ref(), qk, r.as_ref(), nk, &mut out).unwrap();
        // The general Riccati solver's buffers stay in `out`, and the input checks of q
        // (of order 12 in the last two cases, definite then singular) and r keep their
        // buffers per thread (`lqg_linalg::is_positive_definite`,
        // `is_positive_semidefinite`): the same shapes again allocate nothing.
        let before = allocations();
        dlqe_into(a.as_ref(), gk, c.as_ref(), qk, r.as_ref(), nk, &mut out).unwrap();
        assert_eq!(allocations() - before, 0, "case {k}");
        let fresh = dlqe(a.as_ref(), gk, c.as_ref(), qk, r.as_ref(), nk).unwrap();
        assert_eq!(out, fresh, "case {k}");
    }
}

/// Errors are those of `dlqe`, and the storage serves again afterwards.
#[test]
fn dlqe_into_reports_the_errors_of_dlqe_and_recovers() {
    let p = paper();
    let mut out = design(&p, None, &p.rw).unwrap();
    // An unstable mode the output does not see.
    let undetectable = Paper {
        f: mat![[1.2, 0.0], [0.0, 0.5]],
        c: mat![[0.0, 1.0]],
        qv: Mat::identity(2, 2),
        ..paper()
    };
    let e = design_into(&undetectable, None, &mat![[1.0]], &mut out);
    assert!(
        matches!(e, Err(EstimationError::NotDetectable { .. })),
        "{e:?}"
    );
    design_into(&p, None, &p.rw, &mut out).unwrap();
    assert_eq!(out, design(&p, None, &p.rw).unwrap());
    // Bad input names the argument as dlqe does (r of the wrong shape).
    let e = design_into(&p, None, &p.qv, &mut out);
    assert_eq!(e.unwrap_err(), design(&p, None, &p.qv).unwrap_err());
}

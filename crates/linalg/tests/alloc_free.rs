//! Allocation counts of the fixed-size paths (counting global allocator, this thread):
//! `expm_into` allocates nothing up to order 8, `expm` only its result;
//! `dare_into` nothing up to order 8, `dare` only its three results;
//! `is_positive_definite` and `is_positive_semidefinite` nothing up to order 160 (buffers
//! kept per thread), one set a call above.

use faer::{Mat, MatRef};
use lqg_linalg::{
    DareParams, DareSolution, dare, dare_into, expm, expm_into, is_positive_definite,
    is_positive_semidefinite,
};
mod common;
#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;

use common::{dare_case, dare_system};

use counting_alloc::{CountingAlloc, allocations};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// Orders 1 to 8, with norms from 0.01 to 50 (every Padé degree, with and without
/// squarings): `expm_into` makes no allocation, `expm` exactly one (the returned matrix).
#[test]
fn expm_into_does_not_allocate_up_to_order_8() {
    for n in 1..=8 {
        for norm in [0.01, 0.5, 2.0, 50.0] {
            let a = Mat::<f64>::from_fn(n, n, |i, j| {
                norm * (0.7 + 1.3 * (i * n + j) as f64).sin() / n as f64
            });
            let mut out = Mat::<f64>::zeros(n, n);
            // Warm-up: run-time CPU feature detection may allocate on its first call.
            expm_into(a.as_ref(), out.as_mut()).unwrap();
            let before = allocations();
            let info = expm_into(a.as_ref(), out.as_mut()).unwrap();
            let into = allocations() - before;
            let before = allocations();
            let value = expm(a.as_ref()).unwrap();
            let owned = allocations() - before;
            assert_eq!(value, out, "n = {n}, norm {norm} ({info:?})");
            assert_eq!((into, owned), (0, 1), "n = {n}, norm {norm} ({info:?})");
        }
    }
}

/// On a new thread (so with none of the buffers a check keeps per thread): `check` on
/// `warm`, then the allocations of `check` on `a` and on `b`, with its two answers.
fn counted_on_a_new_thread(
    check: fn(MatRef<'_, f64>) -> bool,
    [warm, a, b]: [Mat<f64>; 3],
) -> (usize, (bool, bool)) {
    std::thread::spawn(move || {
        check(warm.as_ref());
        let before = allocations();
        let answers = (check(a.as_ref()), check(b.as_ref()));
        (allocations() - before, answers)
    })
    .join()
    .unwrap()
}

/// `is_positive_definite` factors on the stack up to order 8 and in a buffer kept per
/// thread up to order 160, one vector a call above. After a thread's first call (which
/// may create the buffer), a definite and an indefinite matrix (answers checked) allocate
/// nothing up to order 160, and one vector each above; a smaller order after a larger one
/// reuses the buffer too.
#[test]
fn positive_definite_check_allocates_nothing_up_to_order_160() {
    let matrices = |n: usize| {
        let definite = Mat::<f64>::from_fn(n, n, |i, j| if i == j { 2.0 } else { 0.5 / n as f64 });
        let mut indefinite = definite.clone();
        indefinite[(n - 1, n - 1)] = -1.0;
        (definite, indefinite)
    };
    for n in (1..=12).chain([24, 64, 159, 160, 161, 200]) {
        let (definite, indefinite) = matrices(n);
        let (count, answers) = counted_on_a_new_thread(
            is_positive_definite,
            [definite.clone(), definite, indefinite],
        );
        assert_eq!(answers, (true, false), "n = {n}");
        assert_eq!(count, if n <= 160 { 0 } else { 2 }, "n = {n}");
    }
    let (big, small) = (matrices(100).0, matrices(30).1);
    let counted = counted_on_a_new_thread(is_positive_definite, [big.clone(), small, big]);
    assert_eq!(counted, (0, (false, true)));
}

/// `is_positive_semidefinite` keeps the eigenvalues and faer's scratch per thread up to
/// order 160: after a thread's first call, a singular semidefinite matrix (rank n - 1) and
/// an indefinite one allocate nothing (answers checked), and above order 160 they do.
#[test]
fn semidefinite_check_allocates_nothing_up_to_order_160() {
    for n in [1, 2, 9, 24, 64, 160, 161] {
        // The Gram matrix of n - 1 vectors (rank n - 1; zero at order 1), and the same
        // with its last diagonal entry lowered by one.
        let v = Mat::<f64>::from_fn(n, n.saturating_sub(1).max(1), |i, j| {
            if n == 1 {
                0.0
            } else {
                ((i * 5 + j * 11) as f64 * 0.29).cos()
            }
        });
        let semidefinite = &v * v.transpose();
        let mut indefinite = semidefinite.clone();
        indefinite[(n - 1, n - 1)] -= 1.0;
        let (count, answers) = counted_on_a_new_thread(
            is_positive_semidefinite,
            [semidefinite.clone(), semidefinite, indefinite],
        );
        assert_eq!(answers, (true, false), "n = {n}");
        if n <= 160 {
            assert_eq!(count, 0, "n = {n}");
        } else {
            assert!(count > 0, "n = {n}: the counter sees faer's buffers");
        }
    }
}

/// Orders 1 to 8 with one to `n` inputs: with an earlier solution's storage of the right
/// shapes, `dare_into` makes no allocation and returns `dare`'s bits; `dare` allocates its
/// three results (X, K and the eigenvalue vector).
#[test]
fn dare_into_does_not_allocate_up_to_order_8() {
    let params = DareParams::default();
    for n in 1..=8 {
        for m in 1..=n {
            let [a, b, q, r] = dare_system(n, m);
            let solve = |q: &Mat<f64>| {
                dare(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    None,
                    &params,
                )
            };
            let solve_into = |q: &Mat<f64>, out: &mut DareSolution| {
                dare_into(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    None,
                    &params,
                    out,
                )
            };
            let mut out = solve(&q).unwrap();
            // A different problem of the same shapes first, so that every field changes.
            solve_into(&(&q * 3.0), &mut out).unwrap();
            let before = allocations();
            solve_into(&q, &mut out).unwrap();
            let into = allocations() - before;
            let before = allocations();
            let fresh = solve(&q).unwrap();
            let owned = allocations() - before;
            assert_eq!((into, owned), (0, 3), "n = {n}, m = {m}");
            assert_eq!(out, fresh, "n = {n}, m = {m}");
        }
    }
}

/// The general path (orders above 8) into a solution that has held one solve of the same
/// shapes makes no allocation, at orders 200 and 400 too (faer's eigenvalues above order
/// 160 keep their buffers in the workspace; they allocated 3 times a call before
/// 2026-12-22, and their sort once from order 256): the
/// factorizations too keep their buffers in the workspace (faer's Cholesky
/// factorizations, from order 24 on, of Q-hat and of M in the Woodbury steps of rank 24
/// or more, allocated 2 or 4 times a call before 2026-12-22). Over one to n / 2 inputs,
/// with and without a cross weight, with an ill-conditioned R (the shifted problem), and
/// with the Newton refinement running (order 64 with 32 inputs). Every result has the bits of `dare` on a new thread
/// (with none of the buffers an earlier solve left), and `dare` allocates no more than
/// before the workspace existed (the counts of 20d4497).
#[test]
fn dare_into_reuses_the_general_workspace() {
    let params = DareParams::default();
    // (n, m, cross weight, ill-conditioned r): dare's allocations at 20d4497 (not
    // counted for the shifted problem and above order 64).
    let cases: [(usize, usize, bool, bool, Option<usize>); 17] = [
        (9, 1, false, false, Some(43)),
        (9, 4, true, false, Some(35)),
        (12, 2, false, true, None),
        (12, 3, true, false, Some(46)),
        (16, 4, false, false, Some(43)),
        (16, 8, true, false, Some(39)),
        (23, 5, true, false, Some(46)),
        (24, 6, false, false, Some(45)),
        (32, 16, true, false, Some(41)),
        (48, 12, false, false, Some(46)),
        (64, 16, true, false, Some(49)),
        (64, 32, false, false, Some(46)),
        (96, 24, false, true, None),
        (128, 32, true, false, None),
        (160, 40, false, false, None),
        (200, 50, true, false, None),
        (400, 20, false, false, None),
    ];
    for (n, m, cross, shifted, before_dare) in cases {
        let ([a, b, q, r], s) = dare_case(n, m, cross, shifted);
        let s = s.as_ref().map(Mat::as_ref);
        let what = format!("n = {n}, m = {m}, cross weight {cross}, shifted {shifted}");
        let mut out = DareSolution::default();
        let q3 = &q * 3.0;
        // A problem of the same shapes first, so that every buffer is reused.
        dare_into(
            a.as_ref(),
            b.as_ref(),
            q3.as_ref(),
            r.as_ref(),
            s,
            &params,
            &mut out,
        )
        .unwrap();
        let before = allocations();
        dare_into(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            s,
            &params,
            &mut out,
        )
        .unwrap();
        let into = allocations() - before;
        let before = allocations();
        let fresh = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s, &params).unwrap();
        let owned = allocations() - before;
        // `dare` on this thread reuses the thread's cached buffers too: the reference is
        // solved on a new thread, whose buffers are all new.
        let reference = std::thread::scope(|scope| {
            scope
                .spawn(|| dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), s, &params))
                .join()
                .expect("the reference solve does not panic")
        })
        .unwrap();
        assert_eq!(out, reference, "{what}");
        assert_eq!(fresh, reference, "{what}");
        assert_eq!(into, 0, "{what}");
        // The counter is live: dare allocates at least its three results.
        assert!(owned >= 3, "{what}");
        if let Some(before_dare) = before_dare {
            assert!(owned <= before_dare, "{what}: dare allocates {owned}");
        }
        if n == 64 && m == 32 {
            assert!(fresh.info.refinement_steps > 0, "{what}: {:?}", fresh.info);
        }
    }
}

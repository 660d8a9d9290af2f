//! One test per `ControlError` variant, asserting on the `Err` value and its message.

use crate::common::{TestObserver, paper};
use faer::{Mat, c64, mat};
use lqg_control::{
    ControlError, Lqg, ServoMap, dlqr, finite_horizon_lqr, finite_horizon_tracking, servo_target,
};
use lqg_linalg::{LinalgError, Obstruction};

fn check(err: ControlError, expected: ControlError, message: &str) {
    assert_eq!(err, expected);
    assert_eq!(err.to_string(), message);
}

#[test]
fn dimension() {
    let p = paper();
    let b = Mat::<f64>::zeros(3, 1);
    let err = dlqr(
        p.f.as_ref(),
        b.as_ref(),
        Mat::identity(4, 4).as_ref(),
        mat![[0.2]].as_ref(),
        None,
    )
    .unwrap_err();
    check(
        err,
        ControlError::Dimension {
            name: "b",
            expected: "4 rows (as a) and at least one column".into(),
            rows: 3,
            cols: 1,
        },
        "b: expected 4 rows (as a) and at least one column, found 3x1",
    );
    // Lqg::new: a gain for the wrong number of states.
    let servo = ServoMap::new(
        p.f.as_ref(),
        p.g.as_ref(),
        mat![[0.0, 0.0, 1.0, 0.0]].as_ref(),
        None,
    )
    .unwrap();
    let obs = TestObserver::new(&p.f, &p.g, &p.c, &p.m, &[0.0; 4]);
    let err = Lqg::new(obs, Mat::<f64>::zeros(1, 3).as_ref(), servo).unwrap_err();
    check(
        err,
        ControlError::Dimension {
            name: "gain",
            expected: "1x4 (the observer has 4 states and 1 inputs)".into(),
            rows: 1,
            cols: 3,
        },
        "gain: expected 1x4 (the observer has 4 states and 1 inputs), found 1x3",
    );
    // A servo map for another plant.
    let other = ServoMap::new(
        mat![[0.5]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[1.0]].as_ref(),
        None,
    )
    .unwrap();
    let obs = TestObserver::new(&p.f, &p.g, &p.c, &p.m, &[0.0; 4]);
    let err = Lqg::new(obs, Mat::<f64>::zeros(1, 4).as_ref(), other).unwrap_err();
    assert!(
        matches!(
            err,
            ControlError::Dimension {
                name: "servo",
                rows: 1,
                cols: 1,
                ..
            }
        ),
        "{err:?}"
    );
    // Tracking: u_ref with the wrong number of columns.
    let one = mat![[1.0]];
    let err = finite_horizon_tracking(
        one.as_ref(),
        one.as_ref(),
        one.as_ref(),
        one.as_ref(),
        one.as_ref(),
        Mat::<f64>::zeros(1, 4).as_ref(),
        Mat::<f64>::zeros(1, 7).as_ref(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            ControlError::Dimension {
                name: "u_ref",
                rows: 1,
                cols: 7,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn length() {
    let (f, g, cr) = (mat![[0.5]], mat![[1.0]], mat![[1.0]]);
    let err = servo_target(f.as_ref(), g.as_ref(), cr.as_ref(), None, &[1.0, 2.0]).unwrap_err();
    check(
        err,
        ControlError::Length {
            name: "r",
            expected: 1,
            found: 2,
        },
        "r: expected length 1, found 2",
    );
}

#[test]
fn non_finite() {
    let a = mat![[1.0, 0.0], [0.0, 0.5]];
    let b = mat![[1.0], [1.0]];
    let q = mat![[1.0, 0.0], [0.0, f64::NAN]];
    let err = dlqr(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        mat![[1.0]].as_ref(),
        None,
    )
    .unwrap_err();
    assert!(
        matches!(err, ControlError::NonFinite { name: "q", row: 1, col: 1, value } if value.is_nan()),
        "{err:?}"
    );
    assert_eq!(
        err.to_string(),
        "q: entry (1, 1) is NaN, not a finite number"
    );
    let err = servo_target(
        mat![[0.5]].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[1.0]].as_ref(),
        None,
        &[f64::INFINITY],
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            ControlError::NonFinite {
                name: "r",
                row: 0,
                col: 0,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn not_symmetric() {
    let a = mat![[1.0, 0.0], [0.0, 0.5]];
    let b = mat![[1.0], [1.0]];
    let q = mat![[1.0, 0.5], [0.0, 1.0]];
    let err = dlqr(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        mat![[1.0]].as_ref(),
        None,
    )
    .unwrap_err();
    check(
        err,
        ControlError::NotSymmetric {
            name: "q",
            row: 1,
            col: 0,
            difference: 0.5,
        },
        "q: not symmetric: entries (1, 0) and (0, 1) differ by 5e-1",
    );
}

#[test]
fn not_positive_definite() {
    let (a, b, q) = (mat![[0.5]], mat![[1.0]], mat![[1.0]]);
    let err = dlqr(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        mat![[0.0]].as_ref(),
        None,
    )
    .unwrap_err();
    check(
        err,
        ControlError::NotPositiveDefinite { name: "r" },
        "r: not positive definite",
    );
    // Finite horizon: a negative terminal weight makes r + b'S(N)b = 1 - 10 indefinite.
    let err = finite_horizon_lqr(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        mat![[1.0]].as_ref(),
        mat![[-10.0]].as_ref(),
        5,
    )
    .unwrap_err();
    check(
        err,
        ControlError::NotPositiveDefinite {
            name: "r + b's(k+1)b",
        },
        "r + b's(k+1)b: not positive definite",
    );
}

#[test]
fn not_stabilizable() {
    // The mode at 1.2 is not reachable through b.
    let a = mat![[1.2, 0.0], [0.0, 0.5]];
    let b = mat![[0.0], [1.0]];
    let q = Mat::<f64>::identity(2, 2);
    let err = dlqr(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        mat![[1.0]].as_ref(),
        None,
    )
    .unwrap_err();
    match &err {
        ControlError::NotStabilizable { eigenvalue } => {
            assert!(
                (eigenvalue - c64::new(1.2, 0.0)).norm() < 1e-12,
                "{eigenvalue:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.starts_with("(a, b) is not stabilizable: mode at eigenvalue 1.2"),
        "{msg}"
    );
    assert!(msg.ends_with("is not reachable through b"), "{msg}");
}

#[test]
fn unreachable_target() {
    // Two references on the same output of x+ = x + u: x = 1 and x = 2 is contradictory.
    let (f, g) = (mat![[1.0]], mat![[1.0]]);
    let cr = mat![[1.0], [1.0]];
    let err = servo_target(f.as_ref(), g.as_ref(), cr.as_ref(), None, &[1.0, 2.0]).unwrap_err();
    match err {
        ControlError::UnreachableTarget {
            residual,
            tolerance,
        } => {
            assert!(residual > 0.1, "{residual:e}");
            assert_eq!(tolerance, 1e-9);
        }
        other => panic!("{other:?}"),
    }
    assert!(err_message_starts(
        &servo_target(f.as_ref(), g.as_ref(), cr.as_ref(), None, &[1.0, 2.0]).unwrap_err(),
        "r: target not reachable: the best equilibrium leaves relative residual"
    ));
}

fn err_message_starts(err: &ControlError, prefix: &str) -> bool {
    err.to_string().starts_with(prefix)
}

#[test]
fn linalg() {
    // x+ = x + u with q = 0: the unit-circle mode is unseen by the cost; no stabilizing
    // solution exists though (a, b) is stabilizable.
    let one = mat![[1.0]];
    let err = dlqr(
        one.as_ref(),
        one.as_ref(),
        mat![[0.0]].as_ref(),
        one.as_ref(),
        None,
    )
    .unwrap_err();
    match &err {
        ControlError::Linalg(LinalgError::NoStabilizingSolution { reason, .. }) => {
            assert_eq!(*reason, Obstruction::UnobservedOnUnitCircle);
        }
        other => panic!("{other:?}"),
    }
    assert!(
        err.to_string().starts_with("no stabilizing solution"),
        "{err}"
    );
    assert!(
        err.to_string()
            .ends_with("lies on the unit circle and is not seen by the cost q"),
        "{err}"
    );
}

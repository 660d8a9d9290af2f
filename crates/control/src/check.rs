//! Input validation shared by the design functions: shapes, finite entries, symmetry,
//! definiteness.

use crate::ControlError;
use faer::MatRef;
use lqg_linalg::{LinalgError, validate};

/// The checks are lqg-linalg's ([`lqg_linalg::validate`]); their errors become this
/// crate's input variants.
fn input(e: LinalgError) -> ControlError {
    match e {
        LinalgError::Dimension {
            name,
            expected,
            rows,
            cols,
        } => ControlError::Dimension {
            name,
            expected,
            rows,
            cols,
        },
        LinalgError::Empty { name, rows, cols } => ControlError::Dimension {
            name,
            expected: "a non-empty square matrix".into(),
            rows,
            cols,
        },
        LinalgError::NonFinite {
            name,
            row,
            col,
            value,
        } => ControlError::NonFinite {
            name,
            row,
            col,
            value,
        },
        LinalgError::NotSymmetric {
            name,
            row,
            col,
            difference,
        } => ControlError::NotSymmetric {
            name,
            row,
            col,
            difference,
        },
        other => ControlError::Linalg(other),
    }
}

/// Checks that `a` is `rows x cols`.
pub(crate) fn shape(
    name: &'static str,
    a: MatRef<'_, f64>,
    rows: usize,
    cols: usize,
    expected: impl FnOnce() -> String,
) -> Result<(), ControlError> {
    validate::shape(name, a, rows, cols, expected).map_err(input)
}

/// Checks that `a` is square and not empty; returns its order.
pub(crate) fn square(name: &'static str, a: MatRef<'_, f64>) -> Result<usize, ControlError> {
    validate::square(name, a).map_err(|e| match input(e) {
        ControlError::Dimension {
            name, rows, cols, ..
        } => ControlError::Dimension {
            name,
            expected: "a non-empty square matrix".into(),
            rows,
            cols,
        },
        other => other,
    })
}

/// Checks that every entry of `a` is finite.
pub(crate) fn finite(name: &'static str, a: MatRef<'_, f64>) -> Result<(), ControlError> {
    validate::finite(name, a).map_err(input)
}

/// Checks that the vector argument `name` has length `expected` and finite entries
/// ([`ControlError::Length`], [`ControlError::NonFinite`] at its first bad entry).
pub(crate) fn vector(name: &'static str, v: &[f64], expected: usize) -> Result<(), ControlError> {
    if v.len() != expected {
        return Err(ControlError::Length {
            name,
            expected,
            found: v.len(),
        });
    }
    match v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        Some((row, &value)) => Err(ControlError::NonFinite {
            name,
            row,
            col: 0,
            value,
        }),
        None => Ok(()),
    }
}

/// Checks symmetry to within `100 n eps max|a_ij|` (the tolerance of `lqg-linalg`).
pub(crate) fn symmetric(name: &'static str, a: MatRef<'_, f64>) -> Result<(), ControlError> {
    validate::symmetric(name, a).map_err(input)
}

/// Checks that the (symmetric) `a` is positive definite.
pub(crate) fn positive_definite(
    name: &'static str,
    a: MatRef<'_, f64>,
) -> Result<(), ControlError> {
    if lqg_linalg::is_positive_definite(a) {
        Ok(())
    } else {
        Err(ControlError::NotPositiveDefinite { name })
    }
}

/// Validates the LQR data: `a` `n x n`, `b` `n x m`, `q` `n x n` symmetric, `r` `m x m`
/// symmetric positive definite, all finite; returns `(n, m)`.
pub(crate) fn lqr_data(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Result<(usize, usize), ControlError> {
    let n = square("a", a)?;
    let m = b.ncols();
    if b.nrows() != n || m == 0 {
        return Err(ControlError::Dimension {
            name: "b",
            expected: format!("{n} rows (as a) and at least one column"),
            rows: b.nrows(),
            cols: b.ncols(),
        });
    }
    shape("q", q, n, n, || format!("{n}x{n} (as a)"))?;
    shape("r", r, m, m, || format!("{m}x{m} (b has {m} columns)"))?;
    for (name, x) in [("a", a), ("b", b), ("q", q), ("r", r)] {
        finite(name, x)?;
    }
    symmetric("q", q)?;
    symmetric("r", r)?;
    positive_definite("r", r)?;
    Ok((n, m))
}

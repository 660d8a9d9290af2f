//! Input validation shared by every routine: shapes, finite entries, symmetry.

use crate::LinalgError;
use faer::MatRef;

/// Checks that `a` is `rows x cols`; `expected` describes the requirement for the message.
pub fn shape(
    name: &'static str,
    a: MatRef<'_, f64>,
    rows: usize,
    cols: usize,
    expected: impl FnOnce() -> String,
) -> Result<(), LinalgError> {
    if a.nrows() != rows || a.ncols() != cols {
        return Err(LinalgError::Dimension {
            name,
            expected: expected(),
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    Ok(())
}

/// Checks that `a` is square and not empty; returns its order.
pub fn square(name: &'static str, a: MatRef<'_, f64>) -> Result<usize, LinalgError> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Err(LinalgError::Empty {
            name,
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    if a.nrows() != a.ncols() {
        return Err(LinalgError::Dimension {
            name,
            expected: "a square matrix".into(),
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    Ok(a.nrows())
}

/// Checks that every entry of `a` is finite.
pub fn finite(name: &'static str, a: MatRef<'_, f64>) -> Result<(), LinalgError> {
    for j in 0..a.ncols() {
        // Contiguous columns (the usual case) are scanned eight entries at a time without
        // a branch per entry; the first non-finite entry is then located as before.
        if let Some(col) = a.col(j).try_as_col_major()
            && crate::dense::all_finite(col.as_slice())
        {
            continue;
        }
        for i in 0..a.nrows() {
            let value = a[(i, j)];
            if !value.is_finite() {
                return Err(LinalgError::NonFinite {
                    name,
                    row: i,
                    col: j,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// Checks that the square matrix `a` is symmetric to within `100 n eps max|a_ij|`
/// (the rounding of a product formed in a different order).
///
/// # Errors
/// [`LinalgError::Dimension`] if `a` is not square (an empty `0 x 0` is symmetric),
/// [`LinalgError::NotSymmetric`] with the largest difference `|a_ij - a_ji|` and where it
/// is, if that exceeds the tolerance.
pub fn symmetric(name: &'static str, a: MatRef<'_, f64>) -> Result<(), LinalgError> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(LinalgError::Dimension {
            name,
            expected: "a square matrix".into(),
            rows: n,
            cols: a.ncols(),
        });
    }
    // The largest entry does not depend on the order of the comparisons.
    let mut scale = 0.0_f64;
    for j in 0..n {
        match a.col(j).try_as_col_major() {
            Some(col) => scale = scale.max(crate::dense::max_abs(col.as_slice())),
            None => {
                for i in 0..n {
                    scale = scale.max(a[(i, j)].abs());
                }
            }
        }
    }
    let tol = 100.0 * n as f64 * f64::EPSILON * scale;
    let (mut worst, mut at) = (0.0_f64, (0, 0));
    for j in 0..n {
        for i in j + 1..n {
            let d = (a[(i, j)] - a[(j, i)]).abs();
            if d > worst {
                worst = d;
                at = (i, j);
            }
        }
    }
    if worst > tol {
        return Err(LinalgError::NotSymmetric {
            name,
            row: at.0,
            col: at.1,
            difference: worst,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    #[test]
    fn finite_names_the_first_bad_entry_in_column_order_for_any_layout() {
        // Contiguous columns take the chunked scan, a transposed view the entry loop;
        // both report the first non-finite entry in column-major order.
        for (bad, want) in [((11, 5), (11, 5)), ((0, 0), (0, 0)), ((12, 6), (12, 6))] {
            let mut a = Mat::<f64>::from_fn(13, 7, |i, j| (i * 7 + j) as f64);
            a[bad] = f64::NAN;
            a[(12, 6)] = f64::INFINITY;
            match finite("a", a.as_ref()) {
                Err(LinalgError::NonFinite { row, col, .. }) => assert_eq!((row, col), want),
                other => panic!("{other:?}"),
            }
            match finite("a", a.transpose()) {
                Err(LinalgError::NonFinite { row, col, .. }) => {
                    // Entry (i, j) of `a` is (j, i) of the transpose, whose column-major
                    // order runs over i first: the first bad one has the smallest (i, j).
                    let (i, j) = bad.min((12, 6));
                    assert_eq!((row, col), (j, i));
                }
                other => panic!("{other:?}"),
            }
        }
        assert!(finite("a", Mat::<f64>::zeros(9, 3).as_ref()).is_ok());
    }

    /// Before, 3 x 2 failed faer's bounds assertion and 2 x 3 checked its leading 2 x 2.
    #[test]
    fn symmetric_rejects_a_rectangular_matrix() {
        for (rows, cols) in [(3, 2), (2, 3), (0, 3)] {
            let a = Mat::<f64>::zeros(rows, cols);
            assert_eq!(
                symmetric("q", a.as_ref()).unwrap_err().to_string(),
                format!("q: expected a square matrix, found {rows}x{cols}")
            );
        }
        assert!(symmetric("q", Mat::<f64>::zeros(0, 0).as_ref()).is_ok());
    }

    #[test]
    fn symmetric_scale_and_worst_entry_for_any_layout() {
        let mut a = Mat::<f64>::from_fn(10, 10, |i, j| (i + j) as f64 - 4.5);
        assert!(symmetric("q", a.as_ref()).is_ok());
        a[(7, 2)] += 1e-3;
        a[(8, 1)] -= 2e-3;
        for v in [a.as_ref(), a.transpose()] {
            match symmetric("q", v) {
                Err(LinalgError::NotSymmetric { difference, .. }) => {
                    assert_eq!(difference, (a[(8, 1)] - a[(1, 8)]).abs());
                }
                other => panic!("{other:?}"),
            }
        }
    }
}

//! Servo targets: the equilibrium $(x_{ref}, u_{ref})$ with
//! $[F - I, G; C_r, D_r] [x_{ref}; u_{ref}] = [0; r]$.

use crate::{ControlError, check};
use faer::{Mat, MatRef};
use lqg_linalg::seq;

/// Largest relative residual $\|M z - b\| / (\|M\|_F \|z\| + \|b\|)$ accepted as an exact
/// solution of the servo equations (rounding gives about `1e-16`; an unreachable target
/// order one).
pub const SERVO_RESIDUAL_TOLERANCE: f64 = 1e-9;

/// An equilibrium of the plant that puts the chosen outputs at the reference:
/// $x_{ref} = F x_{ref} + G u_{ref}$, $C_r x_{ref} + D_r u_{ref} = r$.
#[derive(Clone, Debug, PartialEq)]
pub struct ServoTarget {
    /// $x_{ref}$, length `n`.
    pub x_ref: Vec<f64>,
    /// $u_{ref}$, length `m`.
    pub u_ref: Vec<f64>,
}

/// The linear map $r \mapsto (x_{ref}, u_{ref})$ of the servo equations, precomputed
/// once ([`ServoMap::new`]) so that each use is a small matrix-vector product.
#[derive(Clone, Debug)]
pub struct ServoMap {
    /// `(n + m) x p`: $[x_{ref}; u_{ref}] = T r$.
    map: Mat<f64>,
    states: usize,
    inputs: usize,
    unique: bool,
}

impl ServoMap {
    /// Precomputes $T$ with $[x_{ref}; u_{ref}] = T r$ from
    /// $[F - I, G; C_r, D_r] [x_{ref}; u_{ref}] = [0; r]$ for every reference $r$ (`p`
    /// entries, one per row of `cr`), with `f` `n x n`, `g` `n x m`, `cr` `p x n` and
    /// `dr` `p x m` (`None` is $D_r = 0$).
    ///
    /// When the equilibrium is not unique (the matrix has rank below $n + m$), $T r$ is
    /// the solution of minimum Euclidean norm $\|[x_{ref}; u_{ref}]\|_2$ (MATLAB
    /// `pinv(M) * [0; r]`); [`is_unique`](Self::is_unique) tells which case holds.
    ///
    /// MATLAB: the servo targets $N_x$, $N_u$ of Franklin, Powell & Workman (*Digital
    /// Control of Dynamic Systems*, 3rd ed., sec. 8.4.2) are `state_map` and `input_map`;
    /// `lqgtrack` instead adds integral action.
    ///
    /// # Errors
    /// - [`ControlError::Dimension`], [`ControlError::NonFinite`]: the shapes above,
    ///   `p >= 1`, `m >= 1`, finite entries;
    /// - [`ControlError::UnreachableTarget`]: some reference has no exact equilibrium
    ///   (the matrix has rank below $n + p$), e.g. more tracked outputs than inputs, or a
    ///   plant with a zero at $z = 1$. [`servo_target`] accepts such a map for the
    ///   references that are reachable.
    ///
    /// # Accuracy
    /// $T$ satisfies the equations to a relative residual below
    /// [`SERVO_RESIDUAL_TOLERANCE`] (checked); the equilibrium's error is that of a
    /// backward-stable solve, about $\kappa(M)\,\epsilon$.
    ///
    /// # Algorithm
    /// The singular values of $M$ fix its rank (tolerance $\max(n+p, n+m)\,\epsilon\,
    /// \sigma_{\max}$, as MATLAB `rank`). Square and nonsingular: LU with partial
    /// pivoting; otherwise the pseudo-inverse $M^+$ from the SVD, with the same rank
    /// tolerance.
    ///
    /// ```
    /// use faer::mat;
    /// use lqg_control::ServoMap;
    ///
    /// // x+ = 0.5 x + u, y = x: holding y = r needs u = r / 2.
    /// let map = ServoMap::new(mat![[0.5]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), None)?;
    /// let t = map.target(&[4.0])?;
    /// assert!((t.x_ref[0] - 4.0).abs() < 1e-15 && (t.u_ref[0] - 2.0).abs() < 1e-15);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(
        f: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        cr: MatRef<'_, f64>,
        dr: Option<MatRef<'_, f64>>,
    ) -> Result<Self, ControlError> {
        let (map, big) = Self::build(f, g, cr, dr)?;
        let p = cr.nrows();
        let n = f.nrows();
        // Residual of M T = [0; I].
        let mut res = seq::matmul(big.as_ref(), map.map.as_ref())?;
        for j in 0..p {
            res[(n + j, j)] -= 1.0;
        }
        let residual = res.norm_l2() / (big.norm_l2() * map.map.norm_l2() + (p as f64).sqrt());
        if !(residual <= SERVO_RESIDUAL_TOLERANCE) {
            return Err(ControlError::UnreachableTarget {
                residual,
                tolerance: SERVO_RESIDUAL_TOLERANCE,
            });
        }
        Ok(map)
    }

    fn build(
        f: MatRef<'_, f64>,
        g: MatRef<'_, f64>,
        cr: MatRef<'_, f64>,
        dr: Option<MatRef<'_, f64>>,
    ) -> Result<(Self, Mat<f64>), ControlError> {
        let n = check::square("f", f)?;
        let m = g.ncols();
        if g.nrows() != n || m == 0 {
            return Err(ControlError::Dimension {
                name: "g",
                expected: format!("{n} rows (as f) and at least one column"),
                rows: g.nrows(),
                cols: g.ncols(),
            });
        }
        let p = cr.nrows();
        if cr.ncols() != n || p == 0 {
            return Err(ControlError::Dimension {
                name: "cr",
                expected: format!("{n} columns (as f) and at least one row"),
                rows: cr.nrows(),
                cols: cr.ncols(),
            });
        }
        if let Some(dr) = dr {
            check::shape("dr", dr, p, m, || {
                format!("{p}x{m} (cr has {p} rows, g {m} columns)")
            })?;
            check::finite("dr", dr)?;
        }
        check::finite("f", f)?;
        check::finite("g", g)?;
        check::finite("cr", cr)?;
        let (rows, cols) = (n + p, n + m);
        let big = Mat::from_fn(rows, cols, |i, j| match (i < n, j < n) {
            (true, true) => f[(i, j)] - if i == j { 1.0 } else { 0.0 },
            (true, false) => g[(i, j - n)],
            (false, true) => cr[(i - n, j)],
            (false, false) => dr.map_or(0.0, |d| d[(i - n, j - n)]),
        });
        let rhs = Mat::from_fn(rows, p, |i, j| if i == n + j { 1.0 } else { 0.0 });
        let svd = seq::svd(big.as_ref()).map_err(|_| ControlError::UnreachableTarget {
            residual: f64::NAN,
            tolerance: SERVO_RESIDUAL_TOLERANCE,
        })?;
        let sv = &svd.s;
        let smax = sv.iter().copied().fold(0.0f64, f64::max);
        let tol = rows.max(cols) as f64 * f64::EPSILON * smax;
        let rank = sv.iter().filter(|&&s| s > tol).count();
        let map = if rows == cols && rank == cols {
            seq::Lu::new(big.as_ref())?.solve(rhs.as_ref())?
        } else {
            // T = V S^+ U^T [0; I] over the singular values above the tolerance.
            let (u, v) = (&svd.u, &svd.v);
            let mut t = Mat::zeros(cols, p);
            for k in 0..rank {
                for j in 0..p {
                    let c = u[(n + j, k)] / sv[k];
                    for i in 0..cols {
                        t[(i, j)] += v[(i, k)] * c;
                    }
                }
            }
            t
        };
        Ok((
            Self {
                map,
                states: n,
                inputs: m,
                unique: rank == cols,
            },
            big,
        ))
    }

    /// Number of states `n`.
    pub fn states(&self) -> usize {
        self.states
    }

    /// Number of inputs `m`.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Number of tracked outputs `p` (the length of a reference).
    pub fn references(&self) -> usize {
        self.map.ncols()
    }

    /// Whether the equilibrium is unique (else the minimum-norm one is returned).
    pub fn is_unique(&self) -> bool {
        self.unique
    }

    /// $N_x$, `n x p`: $x_{ref} = N_x r$.
    pub fn state_map(&self) -> MatRef<'_, f64> {
        self.map.as_ref().subrows(0, self.states)
    }

    /// $N_u$, `m x p`: $u_{ref} = N_u r$.
    pub fn input_map(&self) -> MatRef<'_, f64> {
        self.map.as_ref().subrows(self.states, self.inputs)
    }

    /// The target for the reference `r` (allocating; see
    /// [`target_into`](Self::target_into)).
    ///
    /// # Errors
    /// [`ControlError::Length`] when `r` does not have [`references`](Self::references)
    /// entries, [`ControlError::NonFinite`] for a NaN or infinite entry.
    pub fn target(&self, r: &[f64]) -> Result<ServoTarget, ControlError> {
        check::vector("r", r, self.references())?;
        let mut t = ServoTarget {
            x_ref: vec![0.0; self.states],
            u_ref: vec![0.0; self.inputs],
        };
        self.target_into(r, &mut t.x_ref, &mut t.u_ref);
        Ok(t)
    }

    /// Writes $x_{ref} = N_x r$ and $u_{ref} = N_u r$. Does not allocate.
    ///
    /// # Panics
    /// When a slice has the wrong length.
    pub fn target_into(&self, r: &[f64], x_ref: &mut [f64], u_ref: &mut [f64]) {
        assert_eq!(r.len(), self.references(), "r: wrong length");
        assert_eq!(x_ref.len(), self.states, "x_ref: wrong length");
        assert_eq!(u_ref.len(), self.inputs, "u_ref: wrong length");
        for (i, out) in x_ref.iter_mut().chain(u_ref.iter_mut()).enumerate() {
            *out = r
                .iter()
                .enumerate()
                .map(|(j, rj)| self.map[(i, j)] * rj)
                .sum();
        }
    }
}

/// The servo target for one reference: the equilibrium $(x_{ref}, u_{ref})$ solving
///
/// $$\begin{bmatrix} F - I & G \\ C_r & D_r \end{bmatrix}
/// \begin{bmatrix} x_{ref} \\ u_{ref} \end{bmatrix} = \begin{bmatrix} 0 \\ r \end{bmatrix},$$
///
/// with `f` `n x n`, `g` `n x m`, `cr` `p x n`, `dr` `p x m` (`None` is zero) and `r` of
/// length `p`. These are the $x_{ref}$, $u_{ref}$ of the paper's eq. (20) for a constant
/// reference. For the paper's helicopter with $C_r = [0, 0, 1, 0]$ (position) it gives
/// $x_{ref} = [0, 0, r, 0]$, $u_{ref} = 0$. When the equilibrium is not unique, the one of
/// minimum norm (see [`ServoMap::new`]).
///
/// # Errors
/// - [`ControlError::Dimension`], [`ControlError::NonFinite`], [`ControlError::Length`]:
///   shapes, entries, the length of `r`;
/// - [`ControlError::UnreachableTarget`]: this `r` has no exact equilibrium (the
///   least-squares one leaves a relative residual above [`SERVO_RESIDUAL_TOLERANCE`]).
///
/// # Accuracy
/// The returned target satisfies the equations to a relative residual below
/// [`SERVO_RESIDUAL_TOLERANCE`] (checked).
///
/// # Algorithm
/// That of [`ServoMap::new`], then $[x_{ref}; u_{ref}] = T r$ and the residual check.
///
/// ```
/// use faer::mat;
/// use lqg_control::servo_target;
///
/// let t = servo_target(mat![[0.5]].as_ref(), mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), None, &[4.0])?;
/// assert_eq!(t.x_ref.len(), 1);
/// assert!((t.u_ref[0] - 2.0).abs() < 1e-15);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn servo_target(
    f: MatRef<'_, f64>,
    g: MatRef<'_, f64>,
    cr: MatRef<'_, f64>,
    dr: Option<MatRef<'_, f64>>,
    r: &[f64],
) -> Result<ServoTarget, ControlError> {
    let (map, big) = ServoMap::build(f, g, cr, dr)?;
    let t = map.target(r)?;
    let n = map.states;
    let z: Vec<f64> = t.x_ref.iter().chain(&t.u_ref).copied().collect();
    let mut res2 = 0.0;
    for i in 0..big.nrows() {
        let mut acc: f64 = (0..big.ncols()).map(|j| big[(i, j)] * z[j]).sum();
        if i >= n {
            acc -= r[i - n];
        }
        res2 += acc * acc;
    }
    let znorm = z.iter().map(|v| v * v).sum::<f64>().sqrt();
    let bnorm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
    let denom = big.norm_l2() * znorm + bnorm;
    let residual = if denom == 0.0 {
        0.0
    } else {
        res2.sqrt() / denom
    };
    if !(residual <= SERVO_RESIDUAL_TOLERANCE) {
        return Err(ControlError::UnreachableTarget {
            residual,
            tolerance: SERVO_RESIDUAL_TOLERANCE,
        });
    }
    Ok(t)
}

//! Flop-count models: the floating-point operations (a multiply and an add count as two)
//! that each benchmark's algorithm needs at the least, from its dimensions and from what
//! the solver reported doing on the problem (doubling and Newton steps, Padé degree).
//! Dividing by the measured time gives the achieved rate; dividing that by the machine's
//! measured peak says how far from the physical limit a benchmark is.
//!
//! Dense kernels: a product `m x k` by `k x n` is `2 m n k`; an LU of order `n` is
//! `2 n^3 / 3`; a solve with `r` right-hand sides from an LU is `2 n^2 r`; a Cholesky
//! is `n^3 / 3`; the eigenvalues of a real `n x n` matrix (Hessenberg reduction and
//! Francis QR) about `10 n^3` (Golub & Van Loan, *Matrix Computations*, 4th ed., 7.5.6).

/// A product `(m x k) (k x n)`.
pub fn gemm(m: usize, n: usize, k: usize) -> f64 {
    2.0 * (m * n * k) as f64
}

fn cube(n: usize) -> f64 {
    (n as f64).powi(3)
}

/// An LU factorization of order `n`.
pub fn lu(n: usize) -> f64 {
    2.0 / 3.0 * cube(n)
}

/// A solve with `nrhs` right-hand sides from an LU of order `n`.
pub fn lu_solve(n: usize, nrhs: usize) -> f64 {
    2.0 * (n * n * nrhs) as f64
}

/// The eigenvalues of a real `n x n` matrix: Hessenberg reduction and Francis QR, about
/// $10 n^3$.
pub fn eigenvalues(n: usize) -> f64 {
    10.0 * cube(n)
}

/// Matrix products of the Padé approximant of degree `m` (Higham 2005, Table 2.2:
/// $\pi_m$); `None` for a degree the algorithm does not use.
pub fn pade_products(degree: usize) -> Option<usize> {
    match degree {
        3 => Some(2),
        5 => Some(3),
        7 => Some(4),
        9 => Some(5),
        13 => Some(6),
        _ => None,
    }
}

/// `expm` of order `n` by scaling and squaring: $\pi_m + s$ products and one solve
/// $(V - U) X = V + U$ with `n` right-hand sides (LU and solve).
pub fn expm(n: usize, degree: usize, squarings: u32) -> Option<f64> {
    let products = pade_products(degree)? + squarings as usize;
    Some(products as f64 * gemm(n, n, n) + lu(n) + lu_solve(n, n))
}

/// The updates of $H$ and $A$ from $Y_1$ that every doubling step runs, in either form:
/// `H Y1`, the symmetric `A' (H Y1)` (half a product) and `A Y1`, $5 n^3$.
fn h_and_a_updates(n: usize) -> f64 {
    2.0 * gemm(n, n, n) + cube(n)
}

/// One general step of the structure-preserving doubling for the DARE of order `n`:
/// $W = I + G H$ (a product), its LU, $Y_1 = W^{-1} A$, $H \mathrel{+}= A^T (H Y_1)$ (a
/// product and a symmetric one, half a product), $A \leftarrow A Y_1$, and unless
/// `last`, $Y_2 = W^{-1} G$ and $G \mathrel{+}= (A Y_2) A^T$ (a product and a symmetric
/// one): $14\tfrac{2}{3} n^3$, or $9\tfrac{2}{3} n^3$ for the last step.
pub fn doubling_step(n: usize, last: bool) -> f64 {
    let step = gemm(n, n, n) + lu(n) + lu_solve(n, n) + h_and_a_updates(n);
    if last {
        step
    } else {
        step + lu_solve(n, n) + gemm(n, n, n) + cube(n)
    }
}

/// One doubling step in the Woodbury form of `lqg_linalg`'s `LowRankStep`, for $G = F
/// F^T$ with `F` `n x r`: $P = H F$, $M = I + F^T P$ and its Cholesky factor,
/// $Y_1 = A - F M^{-1} (P^T A)$, the updates of $H$ and $A$ as in [`doubling_step`], and
/// unless `last`, $U = L^{-1} (A F)^T$ and $G \mathrel{+}= U^T U$:
/// $5 n^3 + 6 n^2 r + 4 n r^2 + r^3/3$, and $3 n^2 r + n r^2$ for $G$.
pub fn woodbury_step(n: usize, r: usize, last: bool) -> f64 {
    let (nf, rf) = (n as f64, r as f64);
    let step = h_and_a_updates(n)
        + gemm(n, r, n)
        + gemm(r, r, n)
        + cube(r) / 3.0
        + gemm(r, n, n)
        + 2.0 * nf * rf * rf
        + gemm(n, n, r);
    if last {
        step
    } else {
        step + gemm(r, n, n) + nf * rf * rf + nf * nf * rf
    }
}

/// The flops of `steps` doubling steps as `lqg_linalg::dare` runs them on order `n` with
/// `m` inputs: the first `woodbury` in Woodbury form (step `k` on a factor of rank
/// $2^{k-1} m$; the solver reports how many, `DareInfo::low_rank_steps`), the others
/// general; the last step skips $G$'s update.
pub fn doubling(n: usize, m: usize, steps: usize, woodbury: usize) -> f64 {
    (1..=steps)
        .map(|k| {
            let last = k == steps;
            if k <= woodbury {
                woodbury_step(n, m << (k - 1), last)
            } else {
                doubling_step(n, last)
            }
        })
        .sum()
}

/// Dense kernels of order `n` (`n x n` operands, `n` right-hand sides), counted for the
/// measured floors, which time each alone (`parts/matmul_n*`, `parts/lu_n*`,
/// `parts/solve_n*`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernels {
    /// Products; a symmetric one, of which only a triangle is computed, counts a half.
    pub products: f64,
    /// LU factorizations.
    pub lus: usize,
    /// LU solves with `n` right-hand sides.
    pub solves: usize,
}

impl Kernels {
    /// Their flops at order `n`, as [`gemm`], [`lu`] and [`lu_solve`] count them.
    pub fn flops(&self, n: usize) -> f64 {
        self.products * gemm(n, n, n)
            + self.lus as f64 * lu(n)
            + self.solves as f64 * lu_solve(n, n)
    }
}

/// The order-`n` kernels a DARE call certainly runs, given its `steps` doubling steps,
/// the first `woodbury` of them in Woodbury form, and its `refinement` (a lower bound, for
/// the measured floors):
/// - every doubling step, in either form, updates $H$ and $A$: `H Y1`, the symmetric
///   `A' (H Y1)` and `A Y1`, 2.5 products;
/// - every general step (after the `woodbury` ones) also forms `W = I + G H` (a
///   product), its LU and the solve `Y1 = W^{-1} A`;
/// - every general step but the last updates $G$: the solve `Y2 = W^{-1} G`, `A Y2` and
///   the symmetric `(A Y2) A'`, a solve and 1.5 products;
/// - every residual evaluation forms `X A` and the symmetric `A' X A`, 1.5 products;
/// - every Smith step forms `T D` and the symmetric `(T D) T'`, 1.5 products, and
///   `T^2` but on the last step of each solve (one solve at most for each evaluation:
///   at least `smith_steps - residual_evaluations` squarings).
///
/// Not counted: the Woodbury steps' work on the factor of $G$ (products with `n x r`
/// operands), the products with the `m` columns of $B$, the transformation, checks and
/// copies.
pub fn certain_kernels(steps: usize, woodbury: usize, refinement: Refinement) -> Kernels {
    let general = steps.saturating_sub(woodbury);
    let g_updates = general.saturating_sub(1);
    let squarings = refinement
        .smith_steps
        .saturating_sub(refinement.residual_evaluations);
    Kernels {
        products: 2.5 * steps as f64
            + general as f64
            + 1.5 * g_updates as f64
            + 1.5 * refinement.residual_evaluations as f64
            + 1.5 * refinement.smith_steps as f64
            + squarings as f64,
        lus: general,
        solves: general + g_updates,
    }
}

/// What the Newton refinement of a DARE did, as `lqg_linalg::DareInfo` reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refinement {
    /// Smith doubling steps, summed over the refinement's Stein solves.
    pub smith_steps: usize,
    /// Residual evaluations: the doubling's result and each Newton candidate.
    pub residual_evaluations: usize,
}

/// One residual evaluation of the DARE of order `n` with `m` inputs: the gain and the
/// residual matrix ($XA$, $A^T X A$, $XB$, $B^T X B$, $A^T X B$, $T K$); the symmetric
/// $A^T X A$ and $T K$ count a half, the triangle they need.
pub fn dare_residual(n: usize, m: usize) -> f64 {
    gemm(n, n, n) + cube(n) + 3.0 * gemm(n, m, n) + gemm(m, m, n) + (n * n * m) as f64
}

/// One Smith doubling step of the refinement's Stein solve $\Delta = A_c^T \Delta A_c + R$
/// on order `n`: $T \Delta$ (a product), $(T \Delta) T^T$ (symmetric, half a product) and
/// $T^2$ (a product), $5 n^3$. The last step of each solve skips $T^2$, which this counts.
pub fn smith_step(n: usize) -> f64 {
    2.0 * gemm(n, n, n) + cube(n)
}

/// The DARE of order `n` with `m` inputs: the weights' transformation ($G = B R^{-1}
/// B^T$, symmetric: half a product), `steps` doubling steps, `woodbury` of them in
/// Woodbury form ([`doubling`]), the Newton refinement's Smith steps ([`smith_step`]) and
/// residual evaluations ([`dare_residual`]: the doubling's result, each candidate), and
/// the closed-loop eigenvalues.
pub fn dare(n: usize, m: usize, steps: usize, woodbury: usize, refinement: Refinement) -> f64 {
    let transform = cube(m) / 3.0 + (n * m * m) as f64 + (n * n * m) as f64;
    let eig = eigenvalues(n);
    transform
        + doubling(n, m, steps, woodbury)
        + refinement.smith_steps as f64 * smith_step(n)
        + refinement.residual_evaluations as f64 * dare_residual(n, m)
        + eig
}

/// `dlqe` on `n` states and `p` outputs: the dual DARE (order `n`, `p` "inputs") from
/// `steps` doubling steps (`woodbury` in Woodbury form) and its `refinement`, then
/// $M = P C^T (C P C^T + R)^{-1}$ and $Z = P - M C P$.
pub fn dlqe(n: usize, p: usize, steps: usize, woodbury: usize, refinement: Refinement) -> f64 {
    dare(n, p, steps, woodbury, refinement)
        + gemm(n, p, n)
        + gemm(p, p, n)
        + cube(p) / 3.0
        + 2.0 * (n * p * p) as f64
        + gemm(n, n, p)
        + gemm(n, n, n)
}

/// One LQG step (eqs. 12-13, 19) with `n` states, `m` inputs, `p` outputs and `nr`
/// references: $C \bar x$, $M (y - C \bar x)$, $u = N r - L \hat x$,
/// $\bar x^+ = F \hat x + G u$.
pub fn lqg_step(n: usize, m: usize, p: usize, nr: usize) -> f64 {
    gemm(p, 1, n) + gemm(n, 1, p) + gemm(m, 1, nr) + gemm(m, 1, n) + gemm(n, 1, n) + gemm(n, 1, m)
}

/// One closed-loop sample of lqg-sim: the LQG step, the plant $y = C x + w$,
/// $x^+ = F x + G u + v$ with the noise factors applied (`p^2` and `n^2`), and NEES and
/// NIS (triangular solves, `n^2` and `p^2`).
pub fn sim_step(n: usize, m: usize, p: usize, nr: usize) -> f64 {
    let (n2, p2) = ((n * n) as f64, (p * p) as f64);
    lqg_step(n, m, p, nr) + gemm(p, 1, n) + gemm(n, 1, n) + gemm(n, 1, m) + 2.0 * (n2 + p2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels() {
        assert_eq!(gemm(2, 3, 4), 48.0);
        assert_eq!(pade_products(7), Some(4));
        assert_eq!(pade_products(4), None);
        // Degree 7, no squaring, order 5: 4 products (1000) + LU and solve (333.3).
        let e = expm(5, 7, 0).unwrap();
        assert!((e - (1000.0 + 250.0 / 3.0 + 250.0)).abs() < 1e-9);
        assert!(expm(5, 6, 0).is_none());
    }

    #[test]
    fn doubling_steps_count_what_they_run() {
        let n = 64;
        let n3 = (n as f64).powi(3);
        let per = |f: f64| f / n3;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        // General: 14 2/3 n^3, 9 2/3 n^3 without G's update.
        assert!((per(doubling_step(n, false)) - 44.0 / 3.0).abs() < 1e-12);
        assert!((per(doubling_step(n, true)) - 29.0 / 3.0).abs() < 1e-12);
        // Woodbury at r = n/4: 5 + 6/4 + 4/16 + 1/192, and 3/4 + 1/16 for G.
        let w = 5.0 + 1.5 + 0.25 + 1.0 / 192.0;
        assert!((per(woodbury_step(n, 16, true)) - w).abs() < 1e-12);
        assert!((per(woodbury_step(n, 16, false)) - w - 0.8125).abs() < 1e-12);
        // dare/random_n64's 6 steps: Woodbury (r = 16), Woodbury (r = 32), three general,
        // the last general without G.
        let want = woodbury_step(n, 16, false)
            + woodbury_step(n, 32, false)
            + 3.0 * doubling_step(n, false)
            + doubling_step(n, true);
        assert!(close(doubling(n, 16, 6, 2), want));
        // Only the second step is general when 4m > n (one Woodbury step); both when
        // 3m > n or n <= 8 (none).
        assert!(close(
            doubling(n, 20, 3, 1),
            woodbury_step(n, 20, false) + doubling_step(n, false) + doubling_step(n, true)
        ));
        let general_two = |n| doubling_step(n, false) + doubling_step(n, true);
        assert!(close(doubling(n, 22, 2, 0), general_two(n)));
        assert!(close(doubling(8, 2, 2, 0), general_two(8)));
        assert_eq!(doubling(n, 16, 0, 0), 0.0);
    }

    #[test]
    fn dare_grows_with_steps_and_order() {
        // No Newton step tried: the doubling's result evaluated once.
        let none = Refinement {
            smith_steps: 0,
            residual_evaluations: 1,
        };
        let base = dare(64, 16, 7, 2, none);
        // One more step: the old last step updates G, the new one does not.
        assert!((dare(64, 16, 8, 2, none) - base - doubling_step(64, false)).abs() < 1e-6);
        // A Newton step of 4 Smith steps and one candidate: 4 * 5 n^3 + a residual
        // (3 n^3 + 7 n^2 m + 2 n m^2 = 4.875 n^3 at m = n / 4).
        let newton = Refinement {
            smith_steps: 4,
            residual_evaluations: 2,
        };
        let extra = (dare(64, 16, 7, 2, newton) - base) / 64f64.powi(3);
        assert!((extra - 24.875).abs() < 1e-12, "{extra}");
        assert_eq!(smith_step(10), 5000.0);
        // XA 16, the triangle of A'XA 8, XB, A'XB and B'XB 24 + 4, half of TK 4.
        assert_eq!(dare_residual(2, 1), 16.0 + 8.0 + 24.0 + 4.0 + 4.0);
        // Dominated by the n^3 terms: 7 steps (86.7) + residual (4.9) + eigenvalues (10)
        // + transformation (0.3) ~ 101.9 n^3.
        let lead = base / 64f64.powi(3);
        assert!(lead > 101.5 && lead < 102.5, "{lead}");
        assert!(dlqe(4, 2, 8, 0, newton) > dare(4, 2, 8, 0, newton));
    }

    #[test]
    fn woodbury_steps_take_the_rank_of_the_factor() {
        // m = n / 8: three Woodbury steps on factors of rank m, 2m and 4m, then a general
        // last step (the rank rules themselves are tested against the solver in
        // lqg-linalg, `woodbury_steps_match_the_dense_doubling`).
        let three = woodbury_step(64, 8, false)
            + woodbury_step(64, 16, false)
            + woodbury_step(64, 32, false)
            + doubling_step(64, true);
        assert!((doubling(64, 8, 4, 3) - three).abs() <= 1e-9 * three);
    }

    #[test]
    fn certain_kernels_count_what_every_call_runs() {
        // dare/random_n64: 6 steps (2 Woodbury, 4 general), one evaluation. Products:
        // 6 * 2.5 (H, A) + 4 (W) + 3 * 1.5 (G) + 1.5 (residual) = 25; 4 LUs; 4 + 3
        // solves.
        let none = Refinement {
            smith_steps: 0,
            residual_evaluations: 1,
        };
        let k = certain_kernels(6, 2, none);
        assert_eq!((k.products, k.lus, k.solves), (25.0, 4, 7));
        // dare/random_n256: 5 steps (2 Woodbury), a Newton step of 4 Smith steps and
        // two evaluations: 12.5 + 3 + 3 + 3 + 4 * 1.5 + 2 (squarings) = 29.5.
        let newton = Refinement {
            smith_steps: 4,
            residual_evaluations: 2,
        };
        let k = certain_kernels(5, 2, newton);
        assert_eq!((k.products, k.lus, k.solves), (29.5, 3, 5));
        // Every counted kernel is in the flop model: products of 2 n^3, LUs of 2/3 n^3
        // and solves of 2 n^3 flops.
        for (n, m, steps, woodbury, r) in [
            (64, 16, 6, 2, none),
            (256, 64, 5, 2, newton),
            (40, 20, 7, 0, newton),
        ] {
            let k = certain_kernels(steps, woodbury, r);
            let n3 = cube(n);
            let counted =
                k.products * 2.0 * n3 + k.lus as f64 * 2.0 / 3.0 * n3 + k.solves as f64 * 2.0 * n3;
            assert_eq!(k.flops(n), counted);
            // With the eigenvalues, still within the model: the measured floors add the
            // difference at the peak rate.
            assert!(
                counted + eigenvalues(n) < dare(n, m, steps, woodbury, r),
                "n={n}"
            );
        }
    }

    #[test]
    fn paper_step_counts() {
        // n = 4, m = 1, p = 2, one reference: 8 + 8 + 1 + 4 + 16 + 4 multiply-adds.
        assert_eq!(lqg_step(4, 1, 2, 1), 82.0);
        assert_eq!(sim_step(4, 1, 2, 1), 82.0 + 16.0 + 32.0 + 8.0 + 40.0);
    }
}

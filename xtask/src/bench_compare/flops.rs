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
    Some(products as f64 * gemm(n, n, n) + 2.0 / 3.0 * cube(n) + 2.0 * cube(n))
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
    let step = gemm(n, n, n) + 2.0 / 3.0 * cube(n) + 2.0 * cube(n) + h_and_a_updates(n);
    if last {
        step
    } else {
        step + 2.0 * cube(n) + gemm(n, n, n) + cube(n)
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
/// `m` inputs and a positive definite $\hat Q$ (every benchmark problem: $Q = I$, no
/// cross weight): above order 8 (the fixed-size path has only the general step) the
/// first step in Woodbury form when $3m \le n$, the second too when $4m \le n$ (rank
/// $2m \le n/2$), the others general; the last step skips $G$'s update. These rules
/// repeat `dare.rs`'s (`LOW_RANK_FROM`, the `factor` of `doubling`); a change there must
/// be made here.
pub fn doubling(n: usize, m: usize, steps: usize) -> f64 {
    let first = n > 8 && 3 * m <= n;
    let second = first && 4 * m <= n;
    (1..=steps)
        .map(|k| {
            let last = k == steps;
            match k {
                1 if first => woodbury_step(n, m, last),
                2 if second => woodbury_step(n, 2 * m, last),
                _ => doubling_step(n, last),
            }
        })
        .sum()
}

/// A lower bound on the flops of `steps` doubling steps of order `n`, for the measured
/// floors. The first step is not counted (it may be the cheap Woodbury one). The second
/// may run in Woodbury form too (while the rank of $G$ is at most $n/2$), so only the
/// updates of $H$ and $A$ that both forms run are counted for it: `H Y1`, the symmetric
/// `A' (H Y1)` (half a product) and `A Y1`, $5 n^3$. Every later step also runs
/// `W = I + G H`, the LU of `W` and the solve `Y1 = W^{-1} A` (n right-hand sides):
/// $29/3\, n^3$. The update of `G` (skipped on the last step), the Newton step, the
/// transformation and the residual are not counted.
pub fn doubling_floor(n: usize, steps: usize) -> f64 {
    match steps {
        0 | 1 => 0.0,
        _ => h_and_a_updates(n) + (steps - 2) as f64 * doubling_step(n, true),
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
/// residual matrix ($XA$, $A^T X A$, $XB$, $B^T X B$, $A^T X B$, $T K$).
pub fn dare_residual(n: usize, m: usize) -> f64 {
    2.0 * gemm(n, n, n) + 3.0 * gemm(n, m, n) + gemm(m, m, n) + gemm(n, n, m)
}

/// One Smith doubling step of the refinement's Stein solve $\Delta = A_c^T \Delta A_c + R$
/// on order `n`: $T \Delta$ (a product), $(T \Delta) T^T$ (symmetric, half a product) and
/// $T^2$ (a product), $5 n^3$. The last step of each solve skips $T^2$, which this counts.
pub fn smith_step(n: usize) -> f64 {
    2.0 * gemm(n, n, n) + cube(n)
}

/// The DARE of order `n` with `m` inputs: the weights' transformation ($G = B R^{-1}
/// B^T$), `steps` doubling steps ([`doubling`]), the Newton refinement's Smith steps
/// ([`smith_step`]) and residual evaluations ([`dare_residual`]: the doubling's result,
/// each candidate), and the closed-loop eigenvalues.
pub fn dare(n: usize, m: usize, steps: usize, refinement: Refinement) -> f64 {
    let transform = cube(m) / 3.0 + (n * m * m) as f64 + gemm(n, n, m);
    let eig = 10.0 * cube(n);
    transform
        + doubling(n, m, steps)
        + refinement.smith_steps as f64 * smith_step(n)
        + refinement.residual_evaluations as f64 * dare_residual(n, m)
        + eig
}

/// `dlqe` on `n` states and `p` outputs: the dual DARE (order `n`, `p` "inputs") from
/// `steps` doubling steps and its `refinement`, then $M = P C^T (C P C^T + R)^{-1}$ and
/// $Z = P - M C P$.
pub fn dlqe(n: usize, p: usize, steps: usize, refinement: Refinement) -> f64 {
    dare(n, p, steps, refinement)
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
        assert!(close(doubling(n, 16, 6), want));
        // Only the second form is general when 4m > n; both when 3m > n or n <= 8.
        assert!(close(
            doubling(n, 20, 3),
            woodbury_step(n, 20, false) + doubling_step(n, false) + doubling_step(n, true)
        ));
        let general_two = |n| doubling_step(n, false) + doubling_step(n, true);
        assert!(close(doubling(n, 22, 2), general_two(n)));
        assert!(close(doubling(8, 2, 2), general_two(8)));
        assert_eq!(doubling(n, 16, 0), 0.0);
    }

    #[test]
    fn dare_grows_with_steps_and_order() {
        // No Newton step tried: the doubling's result evaluated once.
        let none = Refinement {
            smith_steps: 0,
            residual_evaluations: 1,
        };
        let base = dare(64, 16, 7, none);
        // One more step: the old last step updates G, the new one does not.
        assert!((dare(64, 16, 8, none) - base - doubling_step(64, false)).abs() < 1e-6);
        // A Newton step of 4 Smith steps and one candidate: 4 * 5 n^3 + a residual
        // (4 n^3 + 8 n^2 m + 2 n m^2 = 6.125 n^3 at m = n / 4).
        let newton = Refinement {
            smith_steps: 4,
            residual_evaluations: 2,
        };
        let extra = (dare(64, 16, 7, newton) - base) / 64f64.powi(3);
        assert!((extra - 26.125).abs() < 1e-12, "{extra}");
        assert_eq!(smith_step(10), 5000.0);
        assert_eq!(dare_residual(2, 1), 32.0 + 24.0 + 4.0 + 8.0);
        // Dominated by the n^3 terms: 7 steps (86.7) + residual (6.1) + eigenvalues (10)
        // + transformation (0.6) ~ 103.4 n^3.
        let lead = base / 64f64.powi(3);
        assert!(lead > 103.0 && lead < 104.0, "{lead}");
        assert!(dlqe(4, 2, 8, newton) > dare(4, 2, 8, newton));
    }

    #[test]
    fn doubling_floor_counts_the_products_every_later_step_runs() {
        // The second step: 2 products and half a product (5 n^3). Each later one: 3
        // products (6 n^3), the LU (2/3 n^3), a solve with n right-hand sides (2 n^3) and
        // half a product (n^3), 29/3 n^3. The first step is not counted.
        let n = 30;
        let n3 = (n as f64).powi(3);
        let second = doubling_floor(n, 2) / n3;
        assert!((second - 5.0).abs() < 1e-12, "{second}");
        let per = (doubling_floor(n, 3) - doubling_floor(n, 2)) / n3;
        assert!((per - 29.0 / 3.0).abs() < 1e-12, "{per}");
        assert_eq!(doubling_floor(n, 1), 0.0);
        assert_eq!(doubling_floor(n, 0), 0.0);
        // A lower bound on what the solver runs, with and without the Woodbury steps.
        assert!(doubling_floor(n, 7) < doubling(n, n / 4, 7));
        assert!(doubling_floor(n, 7) < doubling(n, n, 7));
    }

    #[test]
    fn paper_step_counts() {
        // n = 4, m = 1, p = 2, one reference: 8 + 8 + 1 + 4 + 16 + 4 multiply-adds.
        assert_eq!(lqg_step(4, 1, 2, 1), 82.0);
        assert_eq!(sim_step(4, 1, 2, 1), 82.0 + 16.0 + 32.0 + 8.0 + 40.0);
    }
}

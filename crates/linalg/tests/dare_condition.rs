//! `dare_condition` against what it claims, on solutions whose error is known.
//!
//! References are computed here, in the test, with faer 0.24.4 (the workspace's, see
//! `Cargo.lock`): the $n^2 \times n^2$ Kronecker matrix of
//! $\Omega(Z) = Z - A_c^T Z A_c$, its LU inverse (exact $\|\Omega^{-1}\|_1$ up to
//! $\varepsilon \kappa(\Omega)$) and an SVD for the first-order condition number. Problems and
//! their solutions come from `tests/fixtures/dare_cases.json` (`scripts/oracles/dare_cases.py`):
//! the paper's helicopter design (`paper_lqr`, and its Kalman filter DARE `paper_kalman`),
//! DAREX examples with exact solutions (`x_exact`) or 50-digit mpmath references (`x_ref`),
//! both rounded to double.
//!
//! What `dare_condition` computes (`src/dare.rs`), and what is tested against it:
//! - `sep`: $1/\mathrm{est}$, with est the LAPACK DLACN2 (Hager-Higham) estimate of
//!   $\|\Omega^{-1}\|_1$ on the full $n^2$-space, $A_c = A - BK$ with the solution's `k`;
//! - `forward_error_bound`:
//!   $\mathrm{est}\,(\|\mathcal R(X)\|_1 + \gamma\,\|\,|Q| + |A^T||X||A| + |X| + |T||K|\,\|_1)
//!   / \|X\|_1$, entrywise 1-norms, $\gamma = (2n+m+4)\varepsilon$, with the residual
//!   $\mathcal R(X)$ re-evaluated (compensated up to order 32) from `x` and a gain recomputed
//!   from `x`. This is the first-order error of one Newton step,
//!   $X_\star - X \approx \Omega^{-1}(\mathcal R(X))$, plus a rounding allowance;
//! - `condition`: $\mathrm{est}\,(\|\hat Q\|_F + 2\|\hat A\|_F\|XA_c\|_F + \|G\|_F\|XA_c\|_F^2)
//!   / \|X\|_F$ on the $S$-free data.
//!
//! `dare_condition` reads only `x` and `k` of the solution, so a deliberately inaccurate
//! solution is a clone of a solved one with `x` replaced and `k` (and, for consistency, the
//! eigenvalues and residual) recomputed from it.

mod common;

use common::{cases, mat};
use faer::Mat;
use faer::linalg::solvers::Solve;
use lqg_linalg::{
    DareCondition, DareParams, DareSolution, LinalgError, dare, dare_condition, eigenvalues,
};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A stabilizing-solution case of `dare_cases.json`, with its best known solution.
struct Case {
    name: String,
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    s: Option<Mat<f64>>,
    /// `x_exact` if published, else the 50-digit `x_ref`; rounded to double either way.
    x: Mat<f64>,
}

fn case(name: &str) -> Case {
    let c = cases("dare_cases.json")
        .into_iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no case {name} in dare_cases.json"));
    let x = if c["x_exact"].is_null() {
        mat(&c["x_ref"])
    } else {
        mat(&c["x_exact"])
    };
    Case {
        name: name.to_string(),
        a: mat(&c["a"]),
        b: mat(&c["b"]),
        q: mat(&c["q"]),
        r: mat(&c["r"]),
        s: (!c["s"].is_null()).then(|| mat(&c["s"])),
        x,
    }
}

impl Case {
    fn n(&self) -> usize {
        self.a.nrows()
    }

    /// $R + B^T X B$.
    fn w(&self, x: &Mat<f64>) -> Mat<f64> {
        &self.r + self.b.transpose() * x * &self.b
    }

    /// $T = A^T X B + S$.
    fn t(&self, x: &Mat<f64>) -> Mat<f64> {
        let mut t = self.a.transpose() * x * &self.b;
        if let Some(s) = &self.s {
            t += s;
        }
        t
    }

    /// $K = (R + B^T X B)^{-1} T^T$.
    fn gain(&self, x: &Mat<f64>) -> Mat<f64> {
        self.w(x).partial_piv_lu().solve(self.t(x).transpose())
    }

    fn closed_loop(&self, x: &Mat<f64>) -> Mat<f64> {
        &self.a - &self.b * self.gain(x)
    }

    fn solve(&self, params: &DareParams) -> Result<DareSolution, LinalgError> {
        dare(
            self.a.as_ref(),
            self.b.as_ref(),
            self.q.as_ref(),
            self.r.as_ref(),
            self.s.as_ref().map(|s| s.as_ref()),
            params,
        )
    }

    fn condition(&self, sol: &DareSolution) -> DareCondition {
        dare_condition(
            self.a.as_ref(),
            self.b.as_ref(),
            self.q.as_ref(),
            self.r.as_ref(),
            self.s.as_ref().map(|s| s.as_ref()),
            sol,
        )
        .unwrap_or_else(|e| panic!("{}: {e}", self.name))
    }

    /// The relative residual as [`DareSolution::residual`] defines it (plain arithmetic).
    fn residual(&self, x: &Mat<f64>) -> f64 {
        let tk = self.t(x) * self.gain(x);
        let axa = self.a.transpose() * x * &self.a;
        let res = &self.q + &axa - x - &tk;
        res.norm_l2() / (self.q.norm_l2() + axa.norm_l2() + x.norm_l2() + tk.norm_l2())
    }

    /// `base` with `x` replaced and everything `dare` derives from it recomputed.
    fn with_x(&self, base: &DareSolution, x: Mat<f64>) -> DareSolution {
        let mut sol = base.clone();
        sol.k = self.gain(&x);
        let mut eigs = eigenvalues((&self.a - &self.b * &sol.k).as_ref()).unwrap();
        eigs.sort_by(|u, v| v.norm().total_cmp(&u.norm()));
        sol.closed_loop_eigenvalues = eigs;
        sol.residual = self.residual(&x);
        sol.x = x;
        sol
    }

    /// How far from first order an error $\Delta = X - X_\star$ is. Exactly (Lancaster and
    /// Rodman's expansion of the Riccati operator about $X$),
    /// $\Omega_X(\Delta) = N - \mathcal R(X)$ with
    /// $N = A_c^T \Delta B (R + B^T X_\star B)^{-1} B^T \Delta A_c$, $A_c$ at $X$; the bound
    /// is built on $\Omega_X^{-1}\mathcal R(X) \approx -\Delta$, so it is first-order
    /// accurate when $\theta = \|\Omega^{-1}\|_1 \|N\|_1 / \|\Delta\|_1 \ll 1$.
    fn theta(&self, x: &Mat<f64>, inv_norm: f64) -> f64 {
        let d = x - &self.x;
        let dn = abs_sum(&d);
        if dn == 0.0 {
            return 0.0;
        }
        let ac = self.closed_loop(x);
        let right = self
            .w(&self.x)
            .partial_piv_lu()
            .solve(self.b.transpose() * &d * &ac);
        let nonlinear = ac.transpose() * &d * &self.b * right;
        inv_norm * abs_sum(&nonlinear) / dn
    }

    /// The documented error measure $\|X - X_\star\|_1 / \|X\|_1$ (entrywise).
    fn error(&self, x: &Mat<f64>) -> f64 {
        abs_sum(&(x - &self.x)) / abs_sum(x)
    }
}

/// Whether the closed loop passes `dare`'s acceptance test (modulus below
/// `1 - stability_margin`, default margin).
fn stabilizing(sol: &DareSolution) -> bool {
    sol.closed_loop_eigenvalues[0].norm() < 1.0 - DareParams::default().stability_margin
}

/// Entrywise 1-norm.
fn abs_sum(m: &Mat<f64>) -> f64 {
    let mut t = 0.0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            t += m[(i, j)].abs();
        }
    }
    t
}

/// Operator 1-norm (largest column sum).
fn norm1(m: &Mat<f64>) -> f64 {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// $Y \mapsto L Y R$ as an $n^2 \times n^2$ matrix on column-major vec:
/// $\mathrm{vec}(LYR) = (R^T \otimes L)\,\mathrm{vec}(Y)$.
fn lyr(l: &Mat<f64>, r: &Mat<f64>) -> Mat<f64> {
    let n = l.nrows();
    Mat::from_fn(n * n, n * n, |row, col| {
        let (i, j) = (row % n, row / n);
        let (k, m) = (col % n, col / n);
        l[(i, k)] * r[(m, j)]
    })
}

fn inverse(m: &Mat<f64>) -> Mat<f64> {
    let mut inv = Mat::<f64>::identity(m.nrows(), m.nrows());
    m.partial_piv_lu().solve_in_place(inv.as_mut());
    inv
}

/// Exact quantities of $\Omega = I - A_c^T \otimes A_c^T$.
struct Kronecker {
    /// $\Omega^{-1}$, $n^2 \times n^2$.
    inv: Mat<f64>,
    /// $\|\Omega\|_1$.
    norm: f64,
    /// $\|\Omega^{-1}\|_1$, what `1 / sep` estimates.
    inv_norm: f64,
    /// $\|\Omega^{-1}\|_1$ restricted to symmetric arguments, and the image
    /// $\Omega^{-1}(F)$ of the symmetric $F$ of unit entrywise 1-norm that attains it.
    /// The maximum of a convex function over the unit ball of symmetric matrices in the
    /// entrywise 1-norm is at an extreme point, $e_i e_i^T$ or
    /// $(e_i e_j^T + e_j e_i^T)/2$: there are $n(n+1)/2$ to try.
    inv_norm_sym: f64,
    worst: Mat<f64>,
}

impl Kronecker {
    fn new(ac: &Mat<f64>) -> Self {
        let n = ac.nrows();
        let omega = Mat::<f64>::identity(n * n, n * n) - lyr(&ac.transpose().to_owned(), ac);
        let inv = inverse(&omega);
        let mut best = (-1.0, Mat::zeros(n, n));
        for i in 0..n {
            for j in i..n {
                let image = Mat::from_fn(n, n, |k, l| {
                    0.5 * (inv[(k + l * n, i + j * n)] + inv[(k + l * n, j + i * n)])
                });
                let v = abs_sum(&image);
                if v > best.0 {
                    best = (v, image);
                }
            }
        }
        Self {
            norm: norm1(&omega),
            inv_norm: norm1(&inv),
            inv_norm_sym: best.0,
            worst: best.1,
            inv,
        }
    }

    /// $\kappa_1(\Omega) = \|\Omega\|_1 \|\Omega^{-1}\|_1$.
    fn kappa(&self) -> f64 {
        self.norm * self.inv_norm
    }

    /// Accuracy of the exact values themselves (LU of $\Omega$, and the Smith solves the
    /// library uses): a few $\varepsilon\,\kappa_1(\Omega)$; 64 of them, and a floor.
    fn tolerance(&self) -> f64 {
        1e-12 + 64.0 * f64::EPSILON * self.kappa()
    }
}

/// LAPACK 3.12 DLACN2 (Higham 1988, "FORTRAN codes for estimating the one-norm of a real
/// or complex matrix", ACM TOMS 14(4), Algorithm 4.1) on an explicit matrix, transcribed
/// from the reference Fortran: start at $x = e/N$, at most 5 iterations, stop at a repeated
/// sign vector or a nonincreasing estimate, then Higham's alternating vector.
fn dlacn2(m: &Mat<f64>) -> f64 {
    let n = m.nrows();
    let apply = |v: &[f64], transpose: bool| -> Vec<f64> {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| v[j] * if transpose { m[(j, i)] } else { m[(i, j)] })
                    .sum()
            })
            .collect()
    };
    let sign = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .map(|&x| if x >= 0.0 { 1.0 } else { -1.0 })
            .collect()
    };
    // IDAMAX: the first index of the largest modulus.
    let idamax = |v: &[f64]| (1..n).fold(0, |j, i| if v[i].abs() > v[j].abs() { i } else { j });
    let asum = |v: &[f64]| v.iter().map(|x| x.abs()).sum::<f64>();
    let v = apply(&vec![1.0 / n as f64; n], false);
    if n == 1 {
        return v[0].abs();
    }
    let mut est = asum(&v);
    let mut isgn = sign(&v);
    let mut j = idamax(&apply(&isgn, true));
    let mut iter = 2;
    loop {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        let y = apply(&e, false);
        let estold = est;
        est = asum(&y);
        let signs = sign(&y);
        if signs == isgn || est <= estold {
            break;
        }
        isgn = signs;
        let z = apply(&isgn, true);
        let jlast = j;
        j = idamax(&z);
        if z[jlast] == z[j].abs() || iter >= 5 {
            break;
        }
        iter += 1;
    }
    let alt: Vec<f64> = (0..n)
        .map(|i| (if i % 2 == 0 { 1.0 } else { -1.0 }) * (1.0 + i as f64 / (n - 1) as f64))
        .collect();
    est.max(2.0 * asum(&apply(&alt, false)) / (3.0 * n as f64))
}

fn random_symmetric(n: usize, seed: u64) -> Mat<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let e = Mat::from_fn(n, n, |_, _| rng.sample::<f64, _>(StandardNormal));
    Mat::from_fn(n, n, |i, j| e[(i, j)] + e[(j, i)])
}

/// `e` scaled to the entrywise 1-norm of `like`, so that `like + delta * e` has relative
/// error `delta` (to rounding).
fn scaled_to(e: &Mat<f64>, like: &Mat<f64>) -> Mat<f64> {
    e * (abs_sum(like) / abs_sum(e))
}

/// Orders 2 to 10 and the paper's problem. Exact solutions: DAREX 1.3, 2.1, 2.3, 2.4, 2.5
/// and 4.1. Ill-conditioned (closed-loop spectral radius near one): DAREX 1.7 (0.99998,
/// sep 3.6e-5), 2.1 with r = 1e6 (0.9990, 8.0e-5), 2.5 with tau = 1e4 (0.99978, 4.5e-4)
/// and tau = 1e8 (1 - 2.2e-8, sep 4.5e-8). DAREX 1.2 and 1.4 are left out: R + B'XB is
/// indefinite at their solutions and `dare` refuses them. The last two have R with
/// Cholesky pivots whose squared ratio is at most 1e-8, which makes the library solve a
/// shifted problem (see `condition_follows_its_formula_when_r_is_ill_conditioned`).
const CASES: &[&str] = &[
    "paper_lqr",
    "paper_kalman",
    "darex_1.3",
    "darex_1.5",
    "darex_1.6",
    "darex_1.7",
    "darex_1.8",
    "darex_1.9",
    "darex_1.10",
    "darex_2.1_r1.0",
    "darex_2.1_r1000000.0",
    "darex_2.2_eps1.0",
    "darex_2.3_eps1.0",
    "darex_2.4_eps1.0",
    "darex_2.5_tau10000.0_D1.0_K1.0_r0.25",
    "darex_2.5_tau100000000.0_D1.0_K1.0_r0.25",
    "darex_4.1_n10_r1.0",
    "cross_term_3x3",
    "wide_scaling_q1e-6_1e6",
    "darex_2.2_eps1000000.0",
];

/// The cases whose R is far from the shift threshold (the first 18 of [`CASES`]).
const UNSHIFTED: usize = 18;

/// Relative sizes of the deliberate errors.
const DELTAS: [f64; 4] = [1e-12, 1e-10, 1e-8, 1e-6];

/// Largest $\theta$ (see [`Case::theta`]) at which first-order relations are asserted.
const FIRST_ORDER: f64 = 0.1;

/// The exact solution perturbed by $\delta E$ in random symmetric directions $E$.
///
/// Covers: `error <= bound`. The bound is, to first order, $\mathrm{est}\,\|\Omega(\Delta)\|_1
/// / \|X\|_1$ and the error $\|\Delta\|_1 / \|X\|_1$; in a random direction
/// $\|\Omega^{-1}\Omega(\Delta)\| = \|\Delta\|$ is far below
/// $\|\Omega^{-1}\|_1\|\Omega(\Delta)\|_1$, so this holds with room (smallest ratio seen 1.11,
/// DAREX 2.4).
///
/// Not wildly loose: $\mathcal R(X_\star + \Delta) = \mathcal R(X_\star) - \Omega(\Delta) +
/// O(\theta)$ and $\mathrm{est} \le \|\Omega^{-1}\|_1$ give
/// `bound <= bound_0 + (1 + theta) kappa_1(Omega) error`, where `bound_0` is the bound at
/// the exact solution (its rounding floor; the rounding allowance moves with $|X|$ by
/// $O(\delta)$, hence 1.1 `bound_0`): $C = \kappa_1(\Omega)(1 + \theta)$ above the floor.
/// No smaller C holds for every direction (see the sharp test below for the
/// other end), and random directions do come close: (bound - bound_0) / error reached
/// 0.69 $\kappa_1(\Omega)$ for DAREX 2.5 with tau = 1e8 (3.0e7 against 4.5e7) and 0.87 for
/// DAREX 2.1 with r = 1e6 (6.9e5 against 7.9e5): for ill-conditioned problems the bound is
/// that loose in a typical direction, as any norm-wise bound is.
/// Perturbed solutions whose closed loop is not stable are skipped (one: DAREX 1.7,
/// delta = 1e-6, seed 3).
#[test]
fn bound_covers_random_perturbations_within_the_kronecker_condition_number() {
    let mut report = Vec::new();
    for name in CASES {
        let c = case(name);
        let base = c.solve(&DareParams::default()).unwrap();
        let exact = c.with_x(&base, c.x.clone());
        let bound0 = c.condition(&exact).forward_error_bound;
        let kr = Kronecker::new(&c.closed_loop(&c.x));
        let (mut min_ratio, mut max_of_kappa) = (f64::INFINITY, 0.0_f64);
        let (mut first_order, mut unstable) = (0, 0);
        for seed in 1..=3 {
            let e = scaled_to(&random_symmetric(c.n(), seed), &c.x);
            for delta in DELTAS {
                let x = &c.x + &e * delta;
                let theta = c.theta(&x, kr.inv_norm);
                let err = c.error(&x);
                let sol = c.with_x(&base, x);
                if !stabilizing(&sol) {
                    // Not a solution `dare` could return (DAREX 1.7, delta = 1e-6: the
                    // closed-loop eigenvalue -0.99998 moved to modulus 1.00005), and
                    // `dare_condition` then returns NaN for all three numbers.
                    unstable += 1;
                    continue;
                }
                let bound = c.condition(&sol).forward_error_bound;
                assert!(
                    err <= bound,
                    "{name} seed {seed} delta {delta:e}: error {err:e} > bound {bound:e}"
                );
                min_ratio = min_ratio.min(bound / err);
                if theta <= FIRST_ORDER {
                    first_order += 1;
                    let allowed = 1.1 * bound0 + (1.0 + theta) * kr.kappa() * err;
                    assert!(
                        bound <= allowed,
                        "{name} seed {seed} delta {delta:e}: bound {bound:e} > {allowed:e} \
                         (bound0 {bound0:e}, kappa {:e}, error {err:e})",
                        kr.kappa()
                    );
                    max_of_kappa = max_of_kappa.max((bound - bound0) / (kr.kappa() * err));
                }
            }
        }
        // At least the three smallest deltas of each direction are first order everywhere
        // (DAREX 1.7 at 1e-6 is not: theta = 9).
        assert!(first_order >= 9, "{name}: {first_order} first-order checks");
        assert!(
            unstable <= 1,
            "{name}: {unstable} perturbed closed loops unstable"
        );
        report.push(format!(
            "{name:42} kappa {:9.3e} bound0 {bound0:9.3e} min bound/err {min_ratio:9.3e} \
             max (bound-bound0)/(kappa err) {max_of_kappa:.3} unstable {unstable}",
            kr.kappa()
        ));
    }
    println!("{}", report.join("\n"));
}

/// The exact solution perturbed in the direction the error is most amplified in:
/// $\Delta = \delta\,\Omega^{-1}(F)$ with $F$ the symmetric extreme point of
/// [`Kronecker::inv_norm_sym`]. The residual is then $-\delta F$ (to first order) and small,
/// the error $\|\Omega^{-1}\|_{1,\mathrm{sym}}$ times larger, and the bound must say so:
/// bound / error $\to \mathrm{est} / \|\Omega^{-1}\|_{1,\mathrm{sym}}$ (1 when the estimate is
/// exact). Asserted within $1 + 2\theta + 10^{-3}$ (first order, and the rounding of the
/// perturbed X) above the floor `1.1 bound_0`:
/// - covered with the exact norm: `error <= bound * exact / est`;
/// - sharp: `bound <= 1.1 bound_0 + (est / exact_sym) error`, i.e. $C = 1$ here.
///
/// With the library's own estimate the bound falls short where DLACN2 underestimates:
/// DAREX 1.5 (est / exact = 0.823: bound 8.23e-7 for an error of 1e-6) and DAREX 2.4
/// (0.991). That is the documented "reliable to a small factor"; see the sep test.
#[test]
fn bound_is_sharp_in_the_most_amplified_direction() {
    let mut report = Vec::new();
    for name in CASES {
        let c = case(name);
        let base = c.solve(&DareParams::default()).unwrap();
        let exact = c.with_x(&base, c.x.clone());
        let cond0 = c.condition(&exact);
        let (bound0, est) = (cond0.forward_error_bound, 1.0 / cond0.sep);
        let kr = Kronecker::new(&c.closed_loop(&c.x));
        let e = scaled_to(&kr.worst, &c.x);
        let mut line = format!("{name:42} est/exact {:.6}", est / kr.inv_norm);
        let mut first_order = 0;
        for delta in DELTAS {
            let x = &c.x + &e * delta;
            let theta = c.theta(&x, kr.inv_norm);
            let err = c.error(&x);
            let residual = c.residual(&x);
            let bound = c.condition(&c.with_x(&base, x)).forward_error_bound;
            line += &format!(
                " | {delta:.0e}: res {residual:8.2e} bound/err {:8.3e}",
                bound / err
            );
            if theta > FIRST_ORDER {
                line += &format!(" (theta {theta:.1e})");
                continue;
            }
            first_order += 1;
            let slack = 1.0 + 2.0 * theta + 1e-3;
            assert!(
                err <= slack * bound * kr.inv_norm / est,
                "{name} delta {delta:e}: error {err:e} > bound {bound:e} * exact {:e} / est {est:e}",
                kr.inv_norm
            );
            let sharp = 1.1 * bound0 + slack * est / kr.inv_norm_sym * err;
            assert!(
                bound <= sharp,
                "{name} delta {delta:e}: bound {bound:e} > {sharp:e} (bound0 {bound0:e}, error {err:e})"
            );
        }
        assert!(first_order >= 3, "{name}: {first_order} first-order checks");
        report.push(line);
    }
    println!("{}", report.join("\n"));
}

/// Ill-conditioned problems where a solution with a rounding-level residual is wrong in
/// the sixth (eighth) digit: the residual cannot tell, the bound must. DAREX 2.5 with
/// tau = 1e8 (closed-loop radius 1 - 2.2e-8, 1/sep = 2.2e7) with an error of 1e-6 in the
/// most amplified direction has relative residual 2.2e-14, under `dare`'s default
/// `residual_tolerance` (1e-9) and near the rounding level; DAREX 1.7 (radius 0.99998,
/// 1/sep = 2.8e4) with an error of 1e-8, residual 2.4e-13. Both would pass `dare`'s own
/// acceptance test, and the error is 4.5e7 and 4.2e4 times the residual; the bound covers
/// the error and exceeds it by less than 1.3 (1.13 and 1.27: first order, and the
/// rounding floor of 1.3e-7 and 3.5e-9 of these problems).
#[test]
fn bound_flags_a_wrong_solution_whose_residual_is_at_rounding_level() {
    for (name, delta) in [
        ("darex_2.5_tau100000000.0_D1.0_K1.0_r0.25", 1e-6),
        ("darex_1.7", 1e-8),
    ] {
        let c = case(name);
        let base = c.solve(&DareParams::default()).unwrap();
        let kr = Kronecker::new(&c.closed_loop(&c.x));
        let x = &c.x + scaled_to(&kr.worst, &c.x) * delta;
        let sol = c.with_x(&base, x);
        let err = c.error(&sol.x);
        let cond = c.condition(&sol);
        let bound = cond.forward_error_bound;
        println!(
            "{name}: residual {:.3e} error {err:.3e} bound {bound:.3e} 1/sep {:.3e}",
            sol.residual,
            1.0 / cond.sep
        );
        assert!(sol.residual <= 1e-12, "{name}: residual {:e}", sol.residual);
        assert!(sol.residual <= DareParams::default().residual_tolerance);
        assert!(err >= 1e4 * sol.residual, "{name}: error {err:e}");
        assert!(
            err <= bound && bound <= 1.3 * err,
            "{name}: error {err:e}, bound {bound:e}"
        );
    }
}

/// Solutions from the doubling stopped after 1 to 7 steps, without Newton refinement and
/// accepted with `residual_tolerance: 1.0`: inaccurate (relative errors 1e-16 to 1.5e7),
/// stabilizing, and consistent (`k` from `x`, as `dare` returns them).
///
/// Covers, at every accepted iterate, near the solution or not: `error <= bound`. Hewer's
/// argument: $X_k + \Omega_k^{-1}(\mathcal R(X_k))$ is the cost of the stabilizing gain
/// $K(X_k)$, so it is $\succeq X_\star$, and the doubling's iterates increase to $X_\star$
/// ($\hat Q \succeq 0$), so $0 \preceq X_\star - X_k \preceq \Omega_k^{-1}(\mathcal R(X_k))$,
/// the Newton correction whose norm the bound estimates. (Entrywise that orders the norms
/// only up to a factor n, but no iterate came closer than bound / error = 1.015, DAREX
/// 2.2 with eps = 1; the two shifted cases, whose shifted $\tilde Q$ is indefinite, have
/// iterates that are not below $X_\star$, and are covered too.) 125 iterates with nonzero
/// error, 69 of them first order.
///
/// Not wildly loose where the error is first order ($\theta \le 0.1$): as for the random
/// perturbations, `bound <= 1.1 bound_0 + (1 + theta) kappa_1(Omega) error`.
#[test]
fn bound_covers_the_error_of_capped_doubling() {
    let params = |steps| DareParams {
        max_iterations: steps,
        max_refinement_steps: 0,
        residual_tolerance: 1.0,
        ..DareParams::default()
    };
    let mut report = Vec::new();
    let (mut covered, mut first_order) = (0, 0);
    for name in CASES {
        let c = case(name);
        let exact = c.with_x(&c.solve(&DareParams::default()).unwrap(), c.x.clone());
        let bound0 = c.condition(&exact).forward_error_bound;
        let kr = Kronecker::new(&c.closed_loop(&c.x));
        let mut line = format!("{name:42}");
        for steps in 1..=7 {
            let Ok(sol) = c.solve(&params(steps)) else {
                line += " | -";
                continue;
            };
            let err = c.error(&sol.x);
            let bound = c.condition(&sol).forward_error_bound;
            line += &format!(" | {err:8.2e} {:8.2e}", bound / err);
            if err == 0.0 {
                continue;
            }
            covered += 1;
            assert!(
                err <= bound,
                "{name} after {steps} steps: error {err:e} > bound {bound:e}"
            );
            let theta = c.theta(&sol.x, kr.inv_norm);
            if theta <= FIRST_ORDER {
                first_order += 1;
                let allowed = 1.1 * bound0 + (1.0 + theta) * kr.kappa() * err;
                assert!(
                    bound <= allowed,
                    "{name} after {steps} steps: bound {bound:e} > {allowed:e}"
                );
            }
        }
        report.push(line);
    }
    println!(
        "error, bound / error after 1..=7 doubling steps\n{}",
        report.join("\n")
    );
    assert!(
        covered >= 120 && first_order >= 60,
        "{covered} {first_order}"
    );
}

/// `sep` against the exact $1/\|\Omega^{-1}\|_1$ from the LU inverse of the Kronecker
/// matrix, at `dare`'s own solutions. The estimate is a lower bound of the norm (every
/// value DLACN2 returns is $\|\Omega^{-1} v\|_1 / \|v\|_1$ for some $v$), so
/// `est <= exact (1 + tol)`, tol the accuracy of the two computations (see
/// [`Kronecker::tolerance`], at most 6.4e-7 here, for DAREX 2.5 with tau = 1e8); and it is
/// DLACN2's: it equals the estimate of a transcription of DLACN2 run on the explicit
/// inverse. DLACN2 has no guaranteed lower bound; Higham reports estimates almost always
/// within a factor 3, the floor asserted (and that of the unit test
/// `condition_estimate_matches_kronecker_sep`). Seen: exact to 1e-9 in all but two
/// cases, DAREX 1.5 (est / exact = 0.8233, 19.78 for 24.03: DLACN2 stops at a local
/// maximum) and DAREX 2.4 (0.9910).
#[test]
fn sep_is_the_dlacn2_estimate_of_the_kronecker_norm() {
    let mut report = Vec::new();
    for name in CASES {
        let c = case(name);
        let sol = c.solve(&DareParams::default()).unwrap();
        let est = 1.0 / c.condition(&sol).sep;
        let kr = Kronecker::new(&(&c.a - &c.b * &sol.k));
        let (exact, tol) = (kr.inv_norm, kr.tolerance());
        let replica = dlacn2(&kr.inv);
        report.push(format!(
            "{name:42} n {:2} 1/sep {est:10.4e} exact {exact:10.4e} est/exact {:.9} \
             |est/dlacn2 - 1| {:.1e} (tol {tol:.1e})",
            c.n(),
            est / exact,
            (est / replica - 1.0).abs()
        ));
        assert!(
            est <= exact * (1.0 + tol),
            "{name}: est {est:e} > exact {exact:e}"
        );
        assert!(
            est >= exact / 3.0,
            "{name}: est {est:e} < exact {exact:e} / 3"
        );
        assert!(
            (est - replica).abs() <= tol * exact,
            "{name}: est {est:e}, DLACN2 on the explicit inverse {replica:e}"
        );
    }
    println!("{}", report.join("\n"));
}

/// The first-order relative condition number of X with respect to $(\hat Q, \hat A, G)$,
/// measured in the Frobenius norm of the stacked relative perturbation: the largest
/// singular value of
/// $[\Omega^{-1}\|\hat Q\|, \Omega^{-1} M_A \|\hat A\|, -\Omega^{-1} M_G \|G\|] / \|X\|_F$,
/// from the derivative of $X = \hat A^T X (I + GX)^{-1} \hat A + \hat Q$:
/// $\Omega(\dot X) = \dot Q + A_c^T X \dot A + \dot A^T X A_c - A_c^T X \dot G X A_c$.
fn linearized_condition(c: &Case, x: &Mat<f64>, ac: &Mat<f64>, inv: &Mat<f64>) -> f64 {
    let n = c.n();
    let nn = n * n;
    let (a_hat, q_hat, g) = s_free(c);
    let acx = ac.transpose() * x;
    let xac = x * ac;
    // Y -> Ac' X Y + Y' X Ac.
    let ma = lyr(&acx, &Mat::identity(n, n))
        + Mat::from_fn(nn, nn, |row, col| {
            let (i, j) = (row % n, row / n);
            let (k, m) = (col % n, col / n);
            if m == i { xac[(k, j)] } else { 0.0 }
        });
    let mg = lyr(&acx, &xac);
    let blocks = [
        inv * q_hat.norm_l2(),
        inv * ma * a_hat.norm_l2(),
        inv * mg * (-g.norm_l2()),
    ];
    let stacked = Mat::from_fn(nn, 3 * nn, |i, j| blocks[j / nn][(i, j % nn)]);
    let top = stacked.singular_values().unwrap();
    top.into_iter().fold(0.0, f64::max) / x.norm_l2()
}

/// $\hat A = A - B R^{-1} S^T$, $\hat Q = Q - S R^{-1} S^T$, $G = B R^{-1} B^T$.
fn s_free(c: &Case) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let m = c.r.nrows();
    let rinv = c.r.partial_piv_lu().solve(Mat::<f64>::identity(m, m));
    let g = &c.b * &rinv * c.b.transpose();
    match &c.s {
        Some(s) => (
            &c.a - &c.b * &rinv * s.transpose(),
            &c.q - s * &rinv * s.transpose(),
            g,
        ),
        None => (c.a.clone(), c.q.clone(), g),
    }
}

/// The documented formula evaluated with the exact $\|\Omega^{-1}\|_1$, and the quotient of
/// the formula without it (`condition * sep` must be it, to rounding).
fn documented_condition(c: &Case, x: &Mat<f64>, ac: &Mat<f64>) -> f64 {
    let (a_hat, q_hat, g) = s_free(c);
    let xac = (x * ac).norm_l2();
    (q_hat.norm_l2() + 2.0 * a_hat.norm_l2() * xac + g.norm_l2() * xac * xac) / x.norm_l2()
}

/// `condition` against its documented formula with the exact Kronecker sep, at `dare`'s
/// own solutions of the unshifted cases:
/// - `condition * sep` is the formula's quotient to 1e-12 (the norms are rounded
///   independently here, with the S-free data formed by faer);
/// - hence `condition` is within the sep estimate's range of the exact value;
/// - and it measures the sensitivity it claims: the true first-order condition number
///   (`linearized_condition`, checked against central differences of `dare` to 1e-8 while
///   writing this test) is at most $3n$ times `condition` ($\|\Omega^{-1}\|_2 \le
///   n \|\Omega^{-1}\|_1$ for $n^2 \times n^2$, the triangle inequality over the three blocks,
///   and the factor 3 of the estimate). Seen: `condition` / linearized from 0.50
///   (DAREX 2.5) to 20 (DAREX 1.7).
#[test]
fn condition_is_the_documented_formula_with_the_kronecker_sep() {
    let mut report = Vec::new();
    for name in &CASES[..UNSHIFTED] {
        let c = case(name);
        let sol = c.solve(&DareParams::default()).unwrap();
        let cond = c.condition(&sol);
        let ac = &c.a - &c.b * &sol.k;
        let kr = Kronecker::new(&ac);
        let quotient = documented_condition(&c, &sol.x, &ac);
        let exact = kr.inv_norm * quotient;
        let linearized = linearized_condition(&c, &sol.x, &ac, &kr.inv);
        report.push(format!(
            "{name:42} condition {:10.4e} exact formula {exact:10.4e} linearized {linearized:10.4e}",
            cond.condition
        ));
        let rel = (cond.condition * cond.sep / quotient - 1.0).abs();
        assert!(
            rel <= 1e-12,
            "{name}: condition * sep off the formula by {rel:e}"
        );
        assert!(
            cond.condition <= exact * (1.0 + kr.tolerance()) && cond.condition >= exact / 3.0,
            "{name}: condition {:e}, exact {exact:e}",
            cond.condition
        );
        assert!(
            linearized <= 3.0 * c.n() as f64 * cond.condition,
            "{name}: linearized {linearized:e} > 3n condition {:e}",
            cond.condition
        );
    }
    println!("{}", report.join("\n"));
}

/// The same relations where R's Cholesky pivots have a squared ratio at most 1e-8
/// (`wide_scaling_q1e-6_1e6`: R = diag(1e-4, 1e4), exactly at the threshold; DAREX 2.2
/// with eps = 1e6: 1.1e-13), where `dare` solves the shifted problem $X = \alpha I + Y$
/// ($\tilde R = R + \alpha B^T B$). `dare_condition` took $\hat Q, \hat A, G$ from that
/// shifted problem, not the data the documentation names, while keeping X in the
/// formula: `condition` was 7.67 for `wide_scaling` where the documented formula gives
/// 3.53e5 and the linearized condition number is 3.88e4 (DAREX 2.2: 3.61e6, 4.11e7,
/// 3.75e7). Now it shifts only a singular R.
#[test]
fn condition_follows_its_formula_when_r_is_ill_conditioned() {
    for name in &CASES[UNSHIFTED..] {
        let c = case(name);
        let sol = c.solve(&DareParams::default()).unwrap();
        let cond = c.condition(&sol);
        let ac = &c.a - &c.b * &sol.k;
        let kr = Kronecker::new(&ac);
        let exact = kr.inv_norm * documented_condition(&c, &sol.x, &ac);
        let linearized = linearized_condition(&c, &sol.x, &ac, &kr.inv);
        println!(
            "{name}: condition {:e} exact formula {exact:e} linearized {linearized:e}",
            cond.condition
        );
        assert!(
            cond.condition >= exact / 3.0 && linearized <= 3.0 * c.n() as f64 * cond.condition,
            "{name}: condition {:e}, documented formula {exact:e}, linearized {linearized:e}",
            cond.condition
        );
    }
}

/// An `x` whose gain does not stabilize has no Stein operator to expand: a typed error,
/// where every field was NaN. The paper's LQR problem with `x = 0`: the gain is then 0,
/// and the closed loop the plant's F, whose position integrator is the eigenvalue 1.
#[test]
fn an_x_that_does_not_stabilize_is_refused() {
    let c = case("paper_lqr");
    let sol = c.solve(&DareParams::default()).unwrap();
    let n = c.n();
    let bad = c.with_x(&sol, Mat::zeros(n, n));
    let radius = bad.closed_loop_eigenvalues[0].norm();
    assert!(radius >= 1.0, "{radius}");
    match dare_condition(
        c.a.as_ref(),
        c.b.as_ref(),
        c.q.as_ref(),
        c.r.as_ref(),
        c.s.as_ref().map(|s| s.as_ref()),
        &bad,
    ) {
        Err(LinalgError::NotStable {
            name: "a - b solution.k",
            eigenvalue,
        }) => assert_eq!(eigenvalue.norm(), radius),
        other => panic!("expected NotStable, got {other:?}"),
    }
}

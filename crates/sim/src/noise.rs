//! Seeded Gaussian noise $v = L z$, $z \sim N(0, I_r)$, $L L^T = R$ for a symmetric
//! positive semidefinite $R$ (paper eq. 16: $v(k) \sim N(0, R_v)$, $w(k) \sim N(0, R_w)$),
//! and the per-run seed streams of the Monte Carlo study.

use crate::SimError;
use faer::{Mat, MatRef};
use rand::Rng;
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A zero-mean Gaussian generator for a covariance $R = L L^T$ (`dim x dim`, symmetric
/// positive semidefinite, possibly singular): the process noise $v(k) \sim N(0, R_v)$ and
/// the measurement noise $w(k) \sim N(0, R_w)$ of the paper's section III, eq. (16).
///
/// $L$ is `dim x rank`: a sample costs `rank` standard normals. A zero covariance has
/// rank 0 and draws nothing, so a noise-free run consumes no random numbers.
///
/// # Accuracy
/// $L L^T = R$ to a few ulps of $\|R\|$ after clamping: eigenvalues with
/// $|\lambda| \le 64\,n\,\epsilon\,\lambda_{\max}$ are treated as zero.
///
/// # Algorithm
/// A diagonal $R$ gives $L = \operatorname{diag}(\sqrt{r_{ii}})$ restricted to its nonzero
/// entries (exact). Otherwise the symmetric eigendecomposition $R = U \Lambda U^T$ (faer)
/// gives $L = U_+ \Lambda_+^{1/2}$ over the eigenvalues above the clamp. Normals are
/// rand_distr's [`StandardNormal`] (the ziggurat of Marsaglia & Tsang, 2000), drawn from
/// the caller's [`Xoshiro256PlusPlus`].
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianNoise {
    dim: usize,
    rank: usize,
    /// `dim x rank`, column-major.
    factor: Vec<f64>,
    /// For a diagonal covariance, the row and the value of the one nonzero entry of each
    /// column of `factor` (then [`add_transformed`](Self::add_transformed) touches only
    /// those).
    diagonal: Option<(Vec<usize>, Vec<f64>)>,
}

impl GaussianNoise {
    /// Factors the covariance `cov` (`dim x dim`); `field` names it in errors.
    ///
    /// # Errors
    /// [`SimError::Dimension`] if `cov` is not square; [`SimError::Value`] if an entry is
    /// not finite, `cov` is not symmetric (relative $10^{-12}$), or it has an eigenvalue
    /// below $-64\,n\,\epsilon\,\lambda_{\max}$ (not positive semidefinite).
    pub fn new(field: &str, cov: MatRef<'_, f64>) -> Result<Self, SimError> {
        let n = cov.nrows();
        if cov.ncols() != n {
            return Err(SimError::dim(
                field,
                format!("a square matrix ({n}x{n})"),
                format!("{n}x{}", cov.ncols()),
            ));
        }
        let mut scale = 0.0f64;
        for j in 0..n {
            for i in 0..n {
                let v = cov[(i, j)];
                if !v.is_finite() {
                    return Err(SimError::value(
                        field,
                        format!("entry ({i}, {j}) is {v}, not a finite number"),
                    ));
                }
                scale = scale.max(v.abs());
            }
        }
        for j in 0..n {
            for i in 0..j {
                let d = (cov[(i, j)] - cov[(j, i)]).abs();
                if d > 1e-12 * scale {
                    return Err(SimError::value(
                        field,
                        format!("not symmetric: entries ({i}, {j}) and ({j}, {i}) differ by {d:e}"),
                    ));
                }
            }
        }
        let diagonal = (0..n).all(|j| (0..n).all(|i| i == j || cov[(i, j)] == 0.0));
        let mut factor = Vec::new();
        let mut rank = 0;
        let (mut diagonal_rows, mut diagonal_values) = (Vec::new(), Vec::new());
        if diagonal {
            for j in 0..n {
                let v = cov[(j, j)];
                if v < 0.0 {
                    return Err(SimError::value(
                        field,
                        format!("not positive semidefinite: diagonal entry ({j}, {j}) is {v}"),
                    ));
                }
                if v > 0.0 {
                    let mut col = vec![0.0; n];
                    col[j] = v.sqrt();
                    factor.extend_from_slice(&col);
                    diagonal_rows.push(j);
                    diagonal_values.push(col[j]);
                    rank += 1;
                }
            }
        } else {
            let sym = Mat::from_fn(n, n, |i, j| 0.5 * (cov[(i, j)] + cov[(j, i)]));
            let eig = lqg_linalg::seq::symmetric_eigen(sym.as_ref()).map_err(|_| {
                SimError::value(field, "symmetric eigendecomposition did not converge")
            })?;
            let s = &eig.values;
            let u = &eig.vectors;
            let lmax = (0..n).map(|i| s[i].abs()).fold(0.0f64, f64::max);
            let tol = 64.0 * n as f64 * f64::EPSILON * lmax;
            for j in 0..n {
                let l = s[j];
                if l < -tol {
                    return Err(SimError::value(
                        field,
                        format!("not positive semidefinite: eigenvalue {l:e}"),
                    ));
                }
                if l > tol {
                    let r = l.sqrt();
                    factor.extend((0..n).map(|i| u[(i, j)] * r));
                    rank += 1;
                }
            }
        }
        Ok(Self {
            dim: n,
            rank,
            factor,
            diagonal: diagonal.then_some((diagonal_rows, diagonal_values)),
        })
    }

    /// Dimension of a sample.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Rank of the covariance: the number of standard normals a sample draws.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// The factor $L$ (`dim x rank`, $L L^T = R$).
    pub fn factor(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.factor, self.dim, self.rank)
    }

    /// For a diagonal covariance of full rank, the diagonal of $L$ (length
    /// [`dim`](Self::dim)): then [`add_transformed`](Self::add_transformed) adds
    /// `l[i] * z[i]` to `out[i]`, and a caller that knows the dimension can do the same
    /// with its loop unrolled.
    pub fn full_diagonal(&self) -> Option<&[f64]> {
        match &self.diagonal {
            Some((_, values)) if self.rank == self.dim => Some(values),
            _ => None,
        }
    }

    /// Adds one sample $L z$ to `out` (length [`dim`](Self::dim)), drawing
    /// [`rank`](Self::rank) standard normals from `rng`. Allocation-free.
    ///
    /// # Panics
    /// When `out` does not have length `dim` (a programming error).
    #[inline]
    pub fn add_sample(&self, rng: &mut Xoshiro256PlusPlus, out: &mut [f64]) {
        assert_eq!(out.len(), self.dim, "out: wrong length");
        for col in self.factor.chunks_exact(self.dim) {
            let mut z = [0.0];
            fill_standard_normal(rng, &mut z);
            let z = z[0];
            for (o, l) in out.iter_mut().zip(col) {
                *o += l * z;
            }
        }
    }

    /// Adds $L z$ to `out` (length [`dim`](Self::dim)) for given standard normals `z`
    /// (length [`rank`](Self::rank)), column by column as
    /// [`add_sample`](Self::add_sample): `add_sample` is this with `z` drawn by
    /// [`fill_standard_normal`]. For a diagonal covariance only the nonzero entry of each
    /// column is added (the others add $\pm 0$: the same values). Allocation-free.
    ///
    /// # Panics
    /// When `out` or `z` has the wrong length (a programming error).
    #[inline]
    pub fn add_transformed(&self, z: &[f64], out: &mut [f64]) {
        assert!(
            out.len() == self.dim && z.len() == self.rank,
            "out or z: wrong length"
        );
        match &self.diagonal {
            Some((rows, values)) => {
                for ((&i, &l), &z) in rows.iter().zip(values).zip(z) {
                    out[i] += l * z;
                }
            }
            None => {
                for (col, &z) in self.factor.chunks_exact(self.dim).zip(z) {
                    for (o, l) in out.iter_mut().zip(col) {
                        *o += l * z;
                    }
                }
            }
        }
    }
}

/// Fills `z` with independent standard normals from `rng`, in order: the same stream as
/// `z.len()` calls of `rng.sample(StandardNormal)`.
///
/// # Sampler (measured)
/// rand_distr's [`StandardNormal`] for `f64`, the ziggurat of Marsaglia & Tsang (2000),
/// drawing one `u64` per sample in 98.8 % of the cases. Measured on this machine
/// (callgrind instructions a draw in a loop; criterion `noise/*` medians): the f64
/// ziggurat 74 instructions, 3.6 ns; the f32 ziggurat (`StandardNormal` for `f32`)
/// the same code and 74 instructions, 3.65 ns, and it would round the noise to 24 bits;
/// `Normal::new(0, 1)` the ziggurat plus a multiply-add, 3.76 ns; the raw
/// Xoshiro256++ `u64` alone 32 instructions, 0.94 ns (times from `docs/performance.md`,
/// instructions from `examples/callgrind_loop.rs`). The f64 ziggurat is exact to the
/// last bit of its tables, and no other rand_distr sampler is cheaper.
///
/// Called per value, rand_distr's sampler is not inlined (about 22 of the 57
/// instructions a draw are then the call: six saved registers, the generator's state
/// loaded and stored). This function is the crate's one call site of it
/// ([`GaussianNoise::add_sample`] comes here too), kept out of line, and the crate is
/// built with one codegen unit in release (workspace `Cargo.toml`): the sampler is then
/// inlined here, 43 instructions a draw in the closed loop's blocks. The closed loop
/// draws the normals of a block of samples here, before the steps that use them, in the
/// order the steps would have drawn them.
#[inline(never)]
pub fn fill_standard_normal(rng: &mut Xoshiro256PlusPlus, z: &mut [f64]) {
    for zi in z {
        *zi = rng.sample(StandardNormal);
    }
}

/// The SplitMix64 finalizer (Steele, Lea & Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014): a bijection of `u64` with good avalanche.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `run` of a Monte Carlo study with seed `seed`:
/// `splitmix64(splitmix64(seed) ^ run)`. Run `run` of
/// [`Simulation::monte_carlo`](crate::Simulation::monte_carlo) is exactly
/// [`Simulation::run`](crate::Simulation::run) with this seed, whose generator is
/// `Xoshiro256PlusPlus::seed_from_u64(run_seed(seed, run))`. Distinct runs get
/// distinct seeds (both maps are bijections).
pub fn run_seed(seed: u64, run: u64) -> u64 {
    splitmix64(splitmix64(seed) ^ run)
}

//! Eigenvalues of a real matrix of order up to [`MAX_ORDER`](super::MAX_ORDER), on stack
//! arrays: the small-order algorithm of `crate::eig` (LAPACK `dgebal` balancing,
//! `dgehd2` Hessenberg reduction, `dlahqr` Francis double-shift QR, `dlanv2` 2x2
//! standardization), called with the order a compile-time constant
//! (`crate::eig::francis_eigenvalues` is always inlined) so that the index arithmetic
//! folds and the workspace lives on the stack. The same code, hence the same bits as
//! `crate::eig::eigenvalues` (tested).

use super::Sq;
use crate::LinalgError;
use faer::c64;

/// Eigenvalues of the finite matrix `a` into `out` (cleared first), sorted as by
/// `crate::eig::eigenvalues`: decreasing modulus, then real part, then imaginary part.
#[inline(always)]
pub(crate) fn eigenvalues<const N: usize>(
    a: &Sq<N>,
    out: &mut Vec<c64>,
) -> Result<(), LinalgError> {
    out.clear();
    if N == 0 {
        return Ok(());
    }
    let mut hm = *a;
    let mut scale = [0.0; N];
    let mut v = [0.0; N];
    let mut w = [0.0; N];
    crate::eig::francis_eigenvalues(out, hm.as_flattened_mut(), N, &mut scale, &mut v, &mut w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    fn check<const N: usize>(a: &Sq<N>, what: &str) {
        let view = Mat::from_fn(N, N, |i, j| a[j][i]);
        let want = crate::eigenvalues(view.as_ref()).unwrap();
        let mut got = Vec::new();
        eigenvalues(a, &mut got).unwrap();
        assert_eq!(got.len(), want.len(), "{what}");
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(
                (g.re.to_bits(), g.im.to_bits()),
                (w.re.to_bits(), w.im.to_bits()),
                "{what}: {g} vs {w}"
            );
        }
    }

    fn all_shapes<const N: usize>(seed: u64) {
        let mut stream = crate::eig::tests::Stream(seed);
        let mut next = || stream.next();
        for trial in 0..20 {
            let scale = [1e-3, 1.0, 1e3, 1e150][trial % 4];
            let mut a = [[0.0; N]; N];
            for x in a.as_flattened_mut() {
                *x = scale * next();
            }
            check(&a, &format!("N = {N}, dense {trial}"));
            // Upper triangular (isolated by the balancing), Hessenberg, a zero column,
            // badly scaled rows.
            let mut t = a;
            let mut hess = a;
            for (j, col) in t.iter_mut().enumerate() {
                for (i, x) in col.iter_mut().enumerate() {
                    if i > j {
                        *x = 0.0;
                    }
                    if i > j + 1 {
                        hess[j][i] = 0.0;
                    }
                }
            }
            check(&t, &format!("N = {N}, triangular {trial}"));
            check(&hess, &format!("N = {N}, Hessenberg {trial}"));
            let mut z = a;
            z[0] = [0.0; N];
            check(&z, &format!("N = {N}, zero column {trial}"));
            let mut bad = a;
            for (j, col) in bad.iter_mut().enumerate() {
                for (i, x) in col.iter_mut().enumerate() {
                    *x *= 2f64.powi(8 * (i as i32 - j as i32));
                }
            }
            check(&bad, &format!("N = {N}, badly scaled {trial}"));
        }
        // Rotation blocks (complex pairs), a Jordan block, the zero matrix.
        let mut rot = [[0.0; N]; N];
        for k in 0..N {
            rot[k][k] = 0.9;
            if k + 1 < N && k % 2 == 0 {
                rot[k + 1][k] = -0.4;
                rot[k][k + 1] = 0.4;
            }
        }
        check(&rot, &format!("N = {N}, rotations"));
        let mut jordan = [[0.0; N]; N];
        for k in 0..N {
            jordan[k][k] = 0.5;
            if k + 1 < N {
                jordan[k + 1][k] = 1.0;
            }
        }
        check(&jordan, &format!("N = {N}, Jordan"));
        check(&[[0.0; N]; N], &format!("N = {N}, zero"));
    }

    #[test]
    fn same_bits_as_the_general_routine() {
        // Tolerance: none (the same operations in the same order).
        all_shapes::<1>(1);
        all_shapes::<2>(2);
        all_shapes::<3>(3);
        all_shapes::<4>(4);
        all_shapes::<5>(5);
        all_shapes::<6>(6);
        all_shapes::<7>(7);
        all_shapes::<8>(8);
    }
}

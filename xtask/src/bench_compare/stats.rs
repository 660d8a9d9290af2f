//! The least-squares exponent of a power law (the scaling figures). Medians and spreads
//! come from criterion's JSON and from the peer scripts.

/// A fitted power law $t = c\,n^k$: the exponent `k`, the factor `c`, and the number of
/// points used.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PowerFit {
    /// The exponent.
    pub exponent: f64,
    /// The factor.
    pub factor: f64,
    /// Points in the fit.
    pub points: usize,
}

/// Least-squares fit of $\log t = \log c + k \log n$ over the points with `n >= n_min`
/// and a positive finite `t`; `None` with fewer than two such points or a single `n`.
pub fn power_fit(points: &[(f64, f64)], n_min: f64) -> Option<PowerFit> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(n, t)| *n >= n_min && *n > 0.0 && t.is_finite() && *t > 0.0)
        .map(|(n, t)| (n.ln(), t.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let k = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / k, b + y / k));
    let sxx: f64 = pts.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let sxy: f64 = pts.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let slope = sxy / sxx;
    Some(PowerFit {
        exponent: slope,
        factor: (my - slope * mx).exp(),
        points: pts.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_fit_recovers_exponent_and_factor() {
        let pts: Vec<(f64, f64)> = [4.0, 8.0, 16.0, 32.0, 64.0]
            .iter()
            .map(|&n: &f64| (n, 2.5e-9 * n.powf(2.8)))
            .collect();
        let f = power_fit(&pts, 0.0).unwrap();
        assert!((f.exponent - 2.8).abs() < 1e-12);
        assert!((f.factor / 2.5e-9 - 1.0).abs() < 1e-9);
        assert_eq!(f.points, 5);
        let f16 = power_fit(&pts, 16.0).unwrap();
        assert_eq!(f16.points, 3);
        assert!((f16.exponent - 2.8).abs() < 1e-12);
    }

    #[test]
    fn power_fit_needs_two_distinct_points() {
        assert!(power_fit(&[(4.0, 1.0)], 0.0).is_none());
        assert!(power_fit(&[(4.0, 1.0), (4.0, 2.0)], 0.0).is_none());
        assert!(power_fit(&[(4.0, 1.0), (8.0, f64::NAN)], 0.0).is_none());
        assert!(power_fit(&[(4.0, 1.0), (8.0, 0.0)], 0.0).is_none());
    }
}

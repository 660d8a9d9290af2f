//! The steady-state observers' step kernels, compiled for small orders and picked at
//! construction, against plain loops with the documented order of operations: the same
//! bits for every order from 1 to 9 states (9 runs the general loops), 1 to 4 outputs and
//! 0 to 4 inputs; and `step_feedback` against `correct`, the law and `predict`.

use faer::{Mat, MatRef};
use lqg_estimation::{FilteringObserver, Observer, PredictiveObserver};

/// A seeded linear congruential generator on [-1, 1) (test data only).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn mat(&mut self, r: usize, c: usize) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| self.next())
    }
    fn vec(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.next()).collect()
    }
}

/// `base + alpha a x`, accumulated column by column as the kernels document.
fn gemv(base: &[f64], a: MatRef<'_, f64>, x: &[f64], alpha: f64) -> Vec<f64> {
    let mut y = base.to_vec();
    for (j, &xj) in x.iter().enumerate() {
        let s = alpha * xj;
        for (i, yi) in y.iter_mut().enumerate() {
            *yi += a[(i, j)] * s;
        }
    }
    y
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn filtering_and_predictive_kernels_match_plain_loops_bit_for_bit() {
    let mut rng = Lcg(7);
    for n in 1..=9 {
        for p in 1..=4 {
            for m in 0..=4 {
                let (f, g, c, gain) = (rng.mat(n, n), rng.mat(n, m), rng.mat(p, n), rng.mat(n, p));
                let x0 = rng.vec(n);
                let mut filt =
                    FilteringObserver::new(f.as_ref(), g.as_ref(), c.as_ref(), gain.as_ref(), &x0)
                        .unwrap();
                let mut pred =
                    PredictiveObserver::new(f.as_ref(), g.as_ref(), c.as_ref(), gain.as_ref(), &x0)
                        .unwrap();
                let (mut xbar, mut xp) = (x0.clone(), x0.clone());
                for _ in 0..5 {
                    let (y, u) = (rng.vec(p), rng.vec(m));
                    // Filtering, eqs. (12)-(13).
                    filt.correct(&y);
                    let nu = gemv(&y, c.as_ref(), &xbar, -1.0);
                    let xhat = gemv(&xbar, gain.as_ref(), &nu, 1.0);
                    assert_eq!(bits(filt.innovation()), bits(&nu), "n {n} p {p} m {m}");
                    assert_eq!(bits(filt.estimate()), bits(&xhat), "n {n} p {p} m {m}");
                    filt.predict(&u);
                    xbar = gemv(
                        &gemv(&vec![0.0; n], f.as_ref(), &xhat, 1.0),
                        g.as_ref(),
                        &u,
                        1.0,
                    );
                    assert_eq!(bits(filt.prediction()), bits(&xbar), "n {n} p {p} m {m}");
                    // Predictive.
                    pred.correct(&y);
                    let nu = gemv(&y, c.as_ref(), &xp, -1.0);
                    assert_eq!(bits(pred.innovation()), bits(&nu), "n {n} p {p} m {m}");
                    pred.predict(&u);
                    let fx = gemv(&vec![0.0; n], f.as_ref(), &xp, 1.0);
                    xp = gemv(&gemv(&fx, g.as_ref(), &u, 1.0), gain.as_ref(), &nu, 1.0);
                    assert_eq!(bits(pred.estimate()), bits(&xp), "n {n} p {p} m {m}");
                }
            }
        }
    }
}

/// `step_feedback` on `obs` against `correct`, `u = u0 - K x̂` and `predict` on a copy.
fn check_feedback<O: Observer + Clone>(obs: &mut O, rng: &mut Lcg, label: &str) {
    let (n, p, m) = (obs.states(), obs.outputs(), obs.inputs());
    let k = rng.vec(m * n);
    let mut reference = obs.clone();
    for _ in 0..5 {
        let (y, u0) = (rng.vec(p), rng.vec(m));
        let mut u = vec![f64::NAN; m];
        obs.step_feedback(&y, &u0, &k, &mut u);
        reference.correct(&y);
        let xh = reference.estimate().to_vec();
        let want: Vec<f64> = (0..m)
            .map(|i| {
                let mut acc = u0[i];
                for j in 0..n {
                    acc -= k[i * n + j] * xh[j];
                }
                acc
            })
            .collect();
        reference.predict(&want);
        assert_eq!(bits(&u), bits(&want), "{label}");
        assert_eq!(bits(obs.estimate()), bits(reference.estimate()), "{label}");
        assert_eq!(
            bits(obs.prediction()),
            bits(reference.prediction()),
            "{label}"
        );
        assert_eq!(
            bits(obs.innovation()),
            bits(reference.innovation()),
            "{label}"
        );
    }
}

#[test]
fn step_feedback_matches_correct_law_predict_bit_for_bit() {
    let mut rng = Lcg(11);
    for n in 1..=9 {
        for p in 1..=4 {
            for m in 1..=4 {
                let (f, g, c, gain) = (rng.mat(n, n), rng.mat(n, m), rng.mat(p, n), rng.mat(n, p));
                let x0 = rng.vec(n);
                let label = format!("n {n} p {p} m {m}");
                let mut filt =
                    FilteringObserver::new(f.as_ref(), g.as_ref(), c.as_ref(), gain.as_ref(), &x0)
                        .unwrap();
                check_feedback(&mut filt, &mut rng, &format!("filtering {label}"));
                let mut pred =
                    PredictiveObserver::new(f.as_ref(), g.as_ref(), c.as_ref(), gain.as_ref(), &x0)
                        .unwrap();
                check_feedback(&mut pred, &mut rng, &format!("predictive {label}"));
            }
        }
    }
}

#[test]
fn step_feedback_rejects_wrong_lengths() {
    let mut rng = Lcg(3);
    let (f, g, c, gain) = (rng.mat(4, 4), rng.mat(4, 1), rng.mat(2, 4), rng.mat(4, 2));
    let obs = FilteringObserver::new(f.as_ref(), g.as_ref(), c.as_ref(), gain.as_ref(), &[0.0; 4])
        .unwrap();
    // Lengths of (y, u0, k, u); the right ones are (2, 1, 4, 1).
    for (y, u0, k, u) in [(3, 1, 4, 1), (2, 2, 4, 1), (2, 1, 3, 1), (2, 1, 4, 2)] {
        let mut o = obs.clone();
        let result = std::panic::catch_unwind(move || {
            let mut out = vec![0.0; u];
            o.step_feedback(&vec![0.0; y], &vec![0.0; u0], &vec![0.0; k], &mut out);
        });
        assert!(result.is_err(), "y {y} u0 {u0} k {k} u {u}");
    }
}

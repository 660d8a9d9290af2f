//! `c2d`: Octave fixtures (FOH, Tustin) and closed forms (ZOH).

use crate::common::{assert_close, cases, mat};
use faer::mat;
use lqg_plant::{ContinuousStateSpace, Discretization, c2d};

fn continuous(case: &serde_json::Value) -> ContinuousStateSpace {
    ContinuousStateSpace::new(
        mat(&case["a"]),
        mat(&case["b"]),
        mat(&case["c"]),
        Some(mat(&case["d"])),
    )
    .unwrap()
}

/// Checks one method against Octave's `c2d(sys, h, method)` to 1e-12 (relative, max norm).
fn check_against_octave(method: Discretization, key: &str) {
    for case in cases("plant_cases.json") {
        let name = case["name"].as_str().unwrap();
        let h = case["h"].as_f64().unwrap();
        let got = c2d(&continuous(&case), h, method).unwrap();
        let want = &case[key];
        assert_eq!(got.dt(), h);
        for (part, g) in [
            ("a", got.a()),
            ("b", got.b()),
            ("c", got.c()),
            ("d", got.d()),
        ] {
            let w = mat(&want[part]);
            assert_close(&format!("{name} {key} {part}"), g, w.as_ref(), 1e-12);
        }
    }
}

#[test]
fn foh_matches_octave() {
    check_against_octave(Discretization::FirstOrderHold, "foh");
}

#[test]
fn tustin_matches_octave() {
    check_against_octave(Discretization::Tustin, "tustin");
}

/// Scalar ZOH: a_d = e^{ah}, b_d = (e^{ah} - 1)/a b, to 4 ulp relative.
#[test]
fn zoh_scalar_closed_form() {
    for &(a, b, h) in &[
        (-0.5, 2.0, 0.1),
        (1.3, -0.7, 0.4),
        (-20.0, 1.0, 0.05),
        (1e-3, 1.0, 2.0),
    ] {
        let sys = ContinuousStateSpace::new(mat![[a]], mat![[b]], mat![[1.0]], None).unwrap();
        let d = c2d(&sys, h, Discretization::ZeroOrderHold).unwrap();
        let (ad, bd) = (f64::exp(a * h), f64::exp_m1(a * h) / a * b);
        assert!(
            (d.a()[(0, 0)] - ad).abs() <= 4.0 * f64::EPSILON * ad.abs(),
            "a = {a}"
        );
        assert!(
            (d.b()[(0, 0)] - bd).abs() <= 4.0 * f64::EPSILON * bd.abs(),
            "a = {a}"
        );
        assert_eq!(d.c()[(0, 0)], 1.0);
        assert_eq!(d.d()[(0, 0)], 0.0);
    }
}

/// Double integrator: F = [[1, h], [0, 1]], G = [h^2/2, h]' under ZOH; under FOH
/// B_d = [h^2/2, h]', D_d = C Γ2 with Γ2 = [h^2/6, h/2]'; to 1e-15 absolute.
#[test]
fn double_integrator_closed_form() {
    for &h in &[0.1, 0.4, 1.0, 3.0] {
        let sys = ContinuousStateSpace::new(
            mat![[0.0, 1.0], [0.0, 0.0]],
            mat![[0.0], [1.0]],
            mat![[1.0, 0.0]],
            None,
        )
        .unwrap();
        let z = c2d(&sys, h, Discretization::ZeroOrderHold).unwrap();
        assert_close("zoh a", z.a(), mat![[1.0, h], [0.0, 1.0]].as_ref(), 1e-15);
        assert_close("zoh b", z.b(), mat![[h * h / 2.0], [h]].as_ref(), 1e-15);
        let f = c2d(&sys, h, Discretization::FirstOrderHold).unwrap();
        // Γ1 + Φ Γ2 - Γ2 = [h²/2 + h·h/2, h]'.
        assert_close("foh a", f.a(), mat![[1.0, h], [0.0, 1.0]].as_ref(), 1e-15);
        assert_close("foh b", f.b(), mat![[h * h], [h]].as_ref(), 1e-15);
        assert_close("foh d", f.d(), mat![[h * h / 6.0]].as_ref(), 1e-15);
        // Tustin: M = [[1, -h/2], [0, 1]], A_d = [[1, h], [0, 1]].
        let t = c2d(&sys, h, Discretization::Tustin).unwrap();
        assert_close(
            "tustin a",
            t.a(),
            mat![[1.0, h], [0.0, 1.0]].as_ref(),
            1e-15,
        );
        let s = h.sqrt();
        assert_close("tustin b", t.b(), mat![[s * h / 2.0], [s]].as_ref(), 1e-15);
        assert_close("tustin c", t.c(), mat![[s, s * h / 2.0]].as_ref(), 1e-15);
        assert_close("tustin d", t.d(), mat![[h * h / 4.0]].as_ref(), 1e-15);
    }
}

/// ZOH passes C and D through unchanged, exactly.
#[test]
fn zoh_keeps_c_and_d() {
    let d = mat![[0.25, -1.0]];
    let sys = ContinuousStateSpace::new(
        mat![[-1.0, 2.0], [0.0, -3.0]],
        mat![[1.0, 0.0], [0.0, 1.0]],
        mat![[1.0, 1.0]],
        Some(d.clone()),
    )
    .unwrap();
    let z = c2d(&sys, 0.2, Discretization::ZeroOrderHold).unwrap();
    assert_eq!(z.c(), sys.c());
    assert_eq!(z.d(), d.as_ref());
}

/// Diagonal A = diag(a_i), any B, C, D: Φ = diag(e^{a_i h}), Γ1 = diag((e^{a_i h} - 1)/a_i) B,
/// Γ2 = diag((e^{a_i h} - 1 - a_i h)/(a_i^2 h)) B, so ZOH gives A_d = Φ, B_d = Γ1 and FOH
/// B_d = Γ1 + (Φ - I) Γ2, D_d = D + C Γ2; to 1e-13 (relative, max norm). Orders on both
/// sides of the stack buffer of `c2d` (augmented orders 5 and 7; 9 and 11).
#[test]
fn diagonal_closed_form_on_both_sides_of_the_stack_buffer() {
    let h = 0.4;
    for n in [3usize, 7] {
        let m = 2;
        let rates: Vec<f64> = (0..n).map(|i| -2.0 + 0.7 * i as f64).collect();
        let a = faer::Mat::from_fn(n, n, |i, j| if i == j { rates[i] } else { 0.0 });
        let b = faer::Mat::from_fn(n, m, |i, j| 1.0 + 0.5 * i as f64 - 0.75 * j as f64);
        let c = faer::Mat::from_fn(1, n, |_, j| 1.0 / (1.0 + j as f64));
        let d = faer::Mat::from_fn(1, m, |_, j| 0.1 * (j as f64 + 1.0));
        let sys = ContinuousStateSpace::new(a, b.clone(), c.clone(), Some(d.clone())).unwrap();
        let phi = |i: usize| (rates[i] * h).exp();
        let g1 = |i: usize| (rates[i] * h).exp_m1() / rates[i];
        let g2 = |i: usize| ((rates[i] * h).exp_m1() - rates[i] * h) / (rates[i] * rates[i] * h);
        let want_a = faer::Mat::from_fn(n, n, |i, j| if i == j { phi(i) } else { 0.0 });
        let gamma1 = faer::Mat::from_fn(n, m, |i, j| g1(i) * b[(i, j)]);
        let gamma2 = faer::Mat::from_fn(n, m, |i, j| g2(i) * b[(i, j)]);

        let z = c2d(&sys, h, Discretization::ZeroOrderHold).unwrap();
        assert_close(&format!("n={n} zoh a"), z.a(), want_a.as_ref(), 1e-13);
        assert_close(&format!("n={n} zoh b"), z.b(), gamma1.as_ref(), 1e-13);

        let f = c2d(&sys, h, Discretization::FirstOrderHold).unwrap();
        let want_b = faer::Mat::from_fn(n, m, |i, j| {
            gamma1[(i, j)] + (phi(i) - 1.0) * gamma2[(i, j)]
        });
        let want_d = &d + &c * &gamma2;
        assert_close(&format!("n={n} foh a"), f.a(), want_a.as_ref(), 1e-13);
        assert_close(&format!("n={n} foh b"), f.b(), want_b.as_ref(), 1e-13);
        assert_close(&format!("n={n} foh d"), f.d(), want_d.as_ref(), 1e-13);
    }
}

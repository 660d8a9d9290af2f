//! The LQG servo loop on the paper's model, noise free, with the test observer.

use crate::common::{TestObserver, allocations, output, paper, plant_step};
use faer::{Mat, mat};
use lqg_control::{Lqg, ServoMap, dlqr};
use lqg_estimation::Observer;

fn paper_lqg(xhat0: &[f64]) -> (crate::common::Paper, Lqg<TestObserver>, Mat<f64>) {
    let p = paper();
    let k = dlqr(
        p.f.as_ref(),
        p.g.as_ref(),
        Mat::identity(4, 4).as_ref(),
        mat![[0.2]].as_ref(),
        None,
    )
    .unwrap()
    .k;
    let servo = ServoMap::new(
        p.f.as_ref(),
        p.g.as_ref(),
        mat![[0.0, 0.0, 1.0, 0.0]].as_ref(),
        None,
    )
    .unwrap();
    let obs = TestObserver::new(&p.f, &p.g, &p.c, &p.m, xhat0);
    let lqg = Lqg::new(obs, k.as_ref(), servo).unwrap();
    (p, lqg, k)
}

/// Servo 0 -> 100 from rest with a matched initial estimate: the loop equals state
/// feedback u = -K(x - x_ref) (1e-9 relative per sample), the position reaches 100 and the
/// angle 0 to 1e-8 by k = 100, and the estimate equals the state throughout (1e-9).
#[test]
fn noise_free_servo_tracks_100() {
    let (p, mut lqg, k) = paper_lqg(&[0.0; 4]);
    let mut x = vec![0.0; 4];
    let mut xs = vec![0.0; 4];
    for step in 0..100 {
        let y = output(&p.c, &x);
        let u = lqg.step(&y, &[100.0]).to_vec();
        // Reference state feedback.
        let us = -(0..4)
            .map(|j| k[(0, j)] * (xs[j] - if j == 2 { 100.0 } else { 0.0 }))
            .sum::<f64>();
        assert!(
            (u[0] - us).abs() <= 1e-9 * us.abs().max(1.0),
            "k {step}: {} vs {us}",
            u[0]
        );
        x = plant_step(&p.f, &p.g, &x, &u);
        xs = plant_step(&p.f, &p.g, &xs, &[us]);
        for i in 0..4 {
            assert!((lqg.observer().prediction()[i] - x[i]).abs() < 1e-9 * 100.0);
        }
    }
    assert!((x[2] - 100.0).abs() < 1e-8, "position {}", x[2]);
    assert!(x[0].abs() < 1e-8, "angle {}", x[0]);
    assert!(lqg.input()[0].abs() < 1e-8);
}

/// From a wrong initial estimate the loop still settles at 100 (the observer is fed the
/// applied input, so its error decays regardless of x_ref): |position - 100| < 1e-6 and
/// estimate error < 1e-6 by k = 150.
#[test]
fn wrong_initial_estimate_still_converges() {
    let (p, mut lqg, _) = paper_lqg(&[1.0, -0.5, -20.0, 2.0]);
    let mut x = vec![0.0; 4];
    for _ in 0..150 {
        let y = output(&p.c, &x);
        let u = lqg.step(&y, &[100.0]).to_vec();
        x = plant_step(&p.f, &p.g, &x, &u);
    }
    assert!((x[2] - 100.0).abs() < 1e-6, "position {}", x[2]);
    for i in 0..4 {
        assert!((lqg.observer().prediction()[i] - x[i]).abs() < 1e-6);
    }
}

/// `set_reference` + `step_fixed` give the same inputs as `step` (1e-12 relative); `reset`
/// restarts the observer; the accessors return what was passed.
#[test]
fn fixed_reference_matches_step() {
    let (p, mut a, k) = paper_lqg(&[0.0; 4]);
    let (_, mut b, _) = paper_lqg(&[0.0; 4]);
    b.set_reference(&[100.0]).unwrap();
    let mut x = vec![0.0; 4];
    for _ in 0..30 {
        let y = output(&p.c, &x);
        let ua = a.step(&y, &[100.0])[0];
        let ub = b.step_fixed(&y)[0];
        assert!((ua - ub).abs() <= 1e-12 * ua.abs().max(1.0));
        x = plant_step(&p.f, &p.g, &x, &[ua]);
    }
    assert_eq!(a.gain(), k);
    // N_r = N_u + K N_x = K[:, 2] for the position target.
    assert!((a.reference_gain()[(0, 0)] - k[(0, 2)]).abs() < 1e-14);
    a.reset(&[1.0, 2.0, 3.0, 4.0]);
    assert_eq!(a.observer().prediction(), &[1.0, 2.0, 3.0, 4.0]);
    assert_eq!(a.input(), &[0.0]);
    assert_eq!(a.servo().references(), 1);
    let obs = a.into_observer();
    assert_eq!(obs.states(), 4);
}

/// `try_step` gives `step`'s input for good arguments, and rejects a wrong length or a
/// non-finite entry of `y` or `r` by name, leaving the controller unchanged: the next
/// good step equals that of a controller that never saw the bad call.
#[test]
fn try_step_checks_its_arguments() {
    let (p, mut a, _) = paper_lqg(&[0.0; 4]);
    let (_, mut b, _) = paper_lqg(&[0.0; 4]);
    let y = output(&p.c, &[0.1, 0.0, 2.0, 0.0]);
    let bad: [(&[f64], &[f64], &str); 5] = [
        (&y[..1], &[100.0], "y: expected length 2, found 1"),
        (&y, &[], "r: expected length 1, found 0"),
        (&[f64::NAN, 0.0], &[100.0], "y"),
        (&y, &[f64::INFINITY], "r"),
        (&[0.0, 0.0, 0.0], &[100.0], "y"),
    ];
    for (yb, rb, what) in bad {
        let e = a.try_step(yb, rb).unwrap_err().to_string();
        assert!(e.starts_with(what), "{e}");
    }
    for _ in 0..3 {
        let ua = a.try_step(&y, &[100.0]).unwrap()[0];
        let ub = b.step(&y, &[100.0])[0];
        assert_eq!(ua.to_bits(), ub.to_bits());
    }
}

/// `step` and `step_fixed` do not allocate (counting allocator, this thread).
#[test]
fn step_does_not_allocate() {
    let (p, mut lqg, _) = paper_lqg(&[0.0; 4]);
    lqg.set_reference(&[100.0]).unwrap();
    let y = output(&p.c, &[0.1, 0.2, 0.3, 0.4]);
    let r = [100.0];
    let before = allocations();
    let mut acc = 0.0;
    for _ in 0..1000 {
        acc += lqg.step(&y, &r)[0];
        acc += lqg.step_fixed(&y)[0];
    }
    let after = allocations();
    assert!(acc.is_finite());
    assert_eq!(after - before, 0);
}

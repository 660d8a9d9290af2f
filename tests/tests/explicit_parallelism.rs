//! No lqg library crate reads faer's global parallelism setting: they call faer's kernels
//! with the parallelism named (sequential), through `lqg_linalg::seq` where faer's
//! high-level methods would read the setting. With it disabled
//! (`faer::disable_global_parallelism`), those methods panic, so this binary disables it
//! and drives the crates' routines through the paths that used them: Tustin
//! discretization, the PBH structure checks, the Van Loan integrals, dlqr / dlqe (with a
//! noise input and a cross covariance), the finite-horizon laws, the servo targets
//! (square and least-squares), the Kalman filter with a noise input, Gaussian noise with a
//! semidefinite covariance, and every built-in scenario, run and in a Monte Carlo.
//!
//! (The `lqg-linalg` routines have their own such binary,
//! `crates/linalg/tests/explicit_parallelism.rs`.) A single test, so that no other test
//! of the binary runs with the setting disabled.

use faer::Mat;
use lqg_control::{dlqr, finite_horizon_lqr, finite_horizon_tracking, servo_target};
use lqg_estimation::{KalmanFilter, KalmanModel, dlqe};
use lqg_plant::{
    Discretization, Helicopter, c2d, check_controllable, check_detectable, check_observable,
    check_stabilizable, discretize_cost, discretize_noise, is_stable,
};
use lqg_sim::{MonteCarloOptions, Scenario, Signal};

fn eye(n: usize, s: f64) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { s } else { 0.0 })
}

#[test]
fn no_crate_reads_faers_global_parallelism() {
    faer::disable_global_parallelism();

    let heli = Helicopter::default();
    let cont = heli.continuous().unwrap();
    let disc = heli.discrete(Helicopter::PAPER_SAMPLE_TIME).unwrap();
    for method in [
        Discretization::ZeroOrderHold,
        Discretization::FirstOrderHold,
        Discretization::Tustin,
    ] {
        let d = c2d(&cont, Helicopter::PAPER_SAMPLE_TIME, method).unwrap();
        assert_eq!(d.a().nrows(), 4, "{method:?}");
    }
    check_controllable(&disc).unwrap();
    check_observable(&disc).unwrap();
    check_stabilizable(&disc).unwrap();
    check_detectable(&disc).unwrap();
    assert!(!is_stable(&disc).unwrap());
    let (a, b) = (cont.a(), cont.b());
    discretize_noise(a, None, eye(4, 0.01).as_ref(), 0.4).unwrap();
    discretize_cost(a, b, eye(4, 1.0).as_ref(), eye(1, 0.2).as_ref(), None, 0.4).unwrap();

    let (f, g, cd) = (disc.a(), disc.b(), disc.c());
    let lqr = dlqr(f, g, eye(4, 1.0).as_ref(), eye(1, 0.2).as_ref(), None).unwrap();
    assert_eq!(lqr.gain().ncols(), 4);
    // A noise input of two columns and a cross covariance with the two outputs.
    let gw = Mat::<f64>::from_fn(4, 2, |i, j| if i == 2 * j { 1.0 } else { 0.1 });
    let nc = Mat::<f64>::from_fn(2, 2, |i, j| if i == j { 0.001 } else { 0.0 });
    dlqe(
        f,
        Some(gw.as_ref()),
        cd,
        eye(2, 0.01).as_ref(),
        eye(2, 0.01).as_ref(),
        Some(nc.as_ref()),
    )
    .unwrap();
    dlqe(
        f,
        None,
        cd,
        eye(4, 0.01).as_ref(),
        eye(2, 0.01).as_ref(),
        None,
    )
    .unwrap();

    let qf = Mat::<f64>::zeros(4, 4);
    finite_horizon_lqr(
        f,
        g,
        eye(4, 1.0).as_ref(),
        eye(1, 0.2).as_ref(),
        qf.as_ref(),
        20,
    )
    .unwrap();
    let x_ref = Mat::<f64>::from_fn(4, 21, |i, _| if i == 2 { 100.0 } else { 0.0 });
    let u_ref = Mat::<f64>::zeros(1, 20);
    finite_horizon_tracking(
        f,
        g,
        eye(4, 1.0).as_ref(),
        eye(1, 0.2).as_ref(),
        qf.as_ref(),
        x_ref.as_ref(),
        u_ref.as_ref(),
    )
    .unwrap();

    // Square (the position output: one reference, one input) and least-squares (both
    // outputs tracked with one input).
    let position = Mat::<f64>::from_fn(1, 4, |_, j| if j == 2 { 1.0 } else { 0.0 });
    let t = servo_target(f, g, position.as_ref(), None, &[100.0]).unwrap();
    assert!((t.x_ref[2] - 100.0).abs() < 1e-9, "{:?}", t.x_ref);
    // Angle 0 and position 100 are consistent: the least-squares target (through the SVD)
    // is the same equilibrium as the square one's.
    let both = servo_target(f, g, cd, None, &[0.0, 100.0]).unwrap();
    for (got, want) in both
        .x_ref
        .iter()
        .chain(&both.u_ref)
        .zip(t.x_ref.iter().chain(&t.u_ref))
    {
        assert!((got - want).abs() < 1e-9, "{both:?} against {t:?}");
    }

    let (qw, rv) = (eye(2, 0.01), eye(2, 0.01));
    let model = KalmanModel {
        f,
        g,
        c: cd,
        noise_input: Some(gw.as_ref()),
        q: qw.as_ref(),
        r: rv.as_ref(),
    };
    KalmanFilter::new(&model, &[0.0; 4], eye(4, 1.0).as_ref()).unwrap();

    // A semidefinite covariance that is not diagonal: the symmetric eigensolver.
    let v = [1.0, -0.5, 0.25];
    let cov = Mat::<f64>::from_fn(3, 3, |i, j| v[i] * v[j]);
    let noise = lqg_sim::GaussianNoise::new("w", cov.as_ref()).unwrap();
    assert_eq!(noise.rank(), 1);

    for name in Scenario::builtin_names() {
        let sim = Scenario::builtin(name).unwrap().build().unwrap();
        let t = sim.run(sim.seed());
        sim.metrics(&t);
        sim.monte_carlo(&MonteCarloOptions {
            runs: 8,
            signals: vec![Signal::X],
        })
        .unwrap();
    }
}

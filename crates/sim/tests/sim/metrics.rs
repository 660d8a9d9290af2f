//! Metrics: the nominal servo numbers, the realised cost, NEES / NIS consistency.

use lqg_sim::{MonteCarloOptions, ObserverKind, Scenario};

/// The noise-free servo 0 -> 100 with the computed dlqr gain reproduces the nominal
/// numbers: peak angle 10.43 (to 5e-3) at k = 2, overshoot 0.44 % (to 5e-3), 2 %
/// settling at k = 13 (5.2 s).
#[test]
fn noise_free_servo_nominal_numbers() {
    let sim = Scenario::builtin("paper-servo")
        .unwrap()
        .noise_free()
        .build()
        .unwrap();
    let k = sim.feedback_gain().unwrap();
    let expected = [1.364008, 0.215930, 0.134429, 0.233587];
    for j in 0..4 {
        assert!((k[(0, j)] - expected[j]).abs() < 5e-7);
    }
    let run = sim.run(sim.seed());
    let m = sim.metrics(&run).servo.unwrap();
    let angle = m.output_peaks[0];
    assert!(
        (angle.value - 10.43).abs() < 5e-3,
        "peak angle {}",
        angle.value
    );
    assert_eq!(angle.at.k, 2);
    assert!((angle.at.t - 0.8).abs() < 1e-12);
    assert!(
        (m.overshoot_percent - 0.44).abs() < 5e-3,
        "overshoot {}",
        m.overshoot_percent
    );
    let settling = m.settling.unwrap();
    assert_eq!(settling.k, 13);
    assert!((settling.t - 5.2).abs() < 1e-12);
    assert_eq!((m.initial, m.target), (0.0, 100.0));
    let rise = m.rise.unwrap();
    assert!(rise.to.k > rise.from.k && rise.seconds > 0.0);
    assert!(m.peak_control.value.abs() >= m.total_control_effort.sqrt() / 50.0);
    // No noise: the estimate equals the state (1e-9), NEES / NIS are ~0.
    for k in 0..run.steps() {
        for i in 0..4 {
            assert!((run.x_at(k)[i] - run.x_hat_at(k)[i]).abs() < 1e-9);
        }
    }
}

/// The realised cost of eq. (20) of the noise-free servo equals e0' S e0 of dlqr, with
/// e0 = x(0) - x_ref (1e-6 relative: the 50-sample tail is negligible).
#[test]
fn realised_cost_matches_riccati() {
    let scenario = Scenario::builtin("paper-servo").unwrap().noise_free();
    let sim = scenario.build().unwrap();
    let run = sim.run(0);
    let cost = sim.metrics(&run).servo.unwrap().cost;
    let lqr = lqg_control::dlqr(
        sim.f(),
        sim.g(),
        faer::Mat::<f64>::identity(4, 4).as_ref(),
        faer::mat![[0.2]].as_ref(),
        None,
    )
    .unwrap();
    let e0: Vec<f64> = run.x_ref_at(0).iter().map(|v| -v).collect();
    let want: f64 = (0..4)
        .flat_map(|i| (0..4).map(move |j| (i, j)))
        .map(|(i, j)| e0[i] * lqr.s[(i, j)] * e0[j])
        .sum();
    assert!(((cost - want) / want).abs() < 1e-6, "{cost} vs {want}");
}

fn observer_scenario(kind: ObserverKind, rw_scale: f64) -> Scenario {
    let mut s = Scenario::builtin("paper-observer").unwrap();
    s.observer.kind = kind;
    for row in s.observer.measurement.iter_mut() {
        for v in row.iter_mut() {
            *v *= rw_scale;
        }
    }
    s.horizon = 80;
    s
}

/// The matched filter is consistent (NEES and NIS inside their 95 % bounds over 200
/// runs on >= 90 % of the samples after burn-in), for the filtering, predictive and
/// time-varying Kalman observers; the RMS error of each state is within 15 % of
/// sqrt(diag Z).
#[test]
fn matched_filter_is_consistent() {
    for kind in [
        ObserverKind::Filtering,
        ObserverKind::Predictive,
        ObserverKind::Kalman,
    ] {
        let sim = observer_scenario(kind, 1.0).build().unwrap();
        let mc = sim.monte_carlo(&MonteCarloOptions::new(200)).unwrap();
        assert!(mc.nees.consistent, "{kind:?} NEES {:?}", mc.nees);
        assert!(mc.nis.consistent, "{kind:?} NIS {:?}", mc.nis);
        assert!(
            (mc.nees.mean - 4.0).abs() < 0.3,
            "{kind:?} {}",
            mc.nees.mean
        );
        assert!((mc.nis.mean - 2.0).abs() < 0.15, "{kind:?} {}", mc.nis.mean);
        let pred = sim.observer_metrics(&sim.run(1)).predicted_std;
        for i in 0..4 {
            let rms = mc.metrics[&format!("rms_error_x{}", i + 1)].mean;
            assert!(
                (rms / pred[i] - 1.0).abs() < 0.15,
                "{kind:?} x{}: {rms} vs {}",
                i + 1,
                pred[i]
            );
        }
    }
}

/// A filter designed with Rw 100x too large is inconsistent: NIS far below its lower
/// bound (and NEES outside its bounds).
#[test]
fn mismatched_filter_is_inconsistent() {
    for kind in [ObserverKind::Filtering, ObserverKind::Kalman] {
        let sim = observer_scenario(kind, 100.0).build().unwrap();
        let mc = sim.monte_carlo(&MonteCarloOptions::new(200)).unwrap();
        assert!(!mc.nis.consistent, "{kind:?} {:?}", mc.nis);
        assert!(mc.nis.mean < mc.nis.lower, "{kind:?} {:?}", mc.nis);
        assert!(!mc.nees.consistent, "{kind:?} {:?}", mc.nees);
    }
}

/// Outputs: CSV header and row count, JSON round-trips through serde_json.
#[test]
fn outputs() {
    let sim = Scenario::builtin("paper-servo").unwrap().build().unwrap();
    let run = sim.run(5);
    let csv = run.to_csv();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "k,t,x1,x2,x3,x4,xhat1,xhat2,xhat3,xhat4,xbar1,xbar2,xbar3,xbar4,y1,y2,u1,xref1,xref2,xref3,xref4,innov1,innov2,nees,nis"
    );
    assert_eq!(lines.count(), 50);
    let v: serde_json::Value = serde_json::from_str(&run.to_json()).unwrap();
    assert_eq!(v["x"].as_array().unwrap().len(), 50);
    assert_eq!(v["y"][3][1].as_f64().unwrap(), run.y_at(3)[1]);
    let m = serde_json::to_string(&sim.metrics(&run)).unwrap();
    let back: lqg_sim::RunMetrics = serde_json::from_str(&m).unwrap();
    assert_eq!(back, sim.metrics(&run));
    // Scenario JSON round trip.
    let s = Scenario::builtin("paper-observer").unwrap();
    assert_eq!(Scenario::from_json(&s.to_json()).unwrap(), s);
}

/// The servo metrics of noisy runs against the definitions evaluated directly, sample by
/// sample, from the recorded trajectory (the single-pass evaluation must give the same
/// values, bit for bit): rise, settling, overshoot, output and input peaks, effort and
/// the realised cost with the scenario's Q1 = I4, Q2 = 0.2.
#[test]
fn servo_metrics_match_their_definitions_on_noisy_runs() {
    let mut scenario = Scenario::builtin("paper-servo").unwrap();
    scenario.horizon = 100;
    let sim = scenario.build().unwrap();
    let c = sim.c();
    let (n, _, p) = sim.dims();
    for seed in [1, 2, 3, 99] {
        let t = sim.run(seed);
        let m = sim.metrics(&t).servo.unwrap();
        let s = t.steps();
        let y = |k: usize, i: usize| (0..n).map(|j| c[(i, j)] * t.x_at(k)[j]).sum::<f64>();
        let (initial, target) = (y(0, 1), t.r_at(s - 1)[0]);
        let step = target - initial;
        let first = |q: f64| (0..s).find(|&k| (y(k, 1) - initial) / step >= q);
        let (k10, k90) = (first(0.1).unwrap(), first(0.9).unwrap());
        let rise = m.rise.unwrap();
        assert_eq!((rise.from.k, rise.to.k), (k10, k90), "seed {seed}");
        assert_eq!(
            rise.seconds.to_bits(),
            ((k90 - k10) as f64 * t.dt()).to_bits()
        );
        let inside = |k: usize| (y(k, 1) - target).abs() <= 0.02 * step.abs();
        let settled = (0..s).find(|&k| (k..s).all(inside));
        assert_eq!(m.settling.map(|i| i.k), settled, "seed {seed}");
        let over = (0..s)
            .map(|k| (y(k, 1) - target) * step.signum() / step.abs() * 100.0)
            .fold(0.0f64, f64::max);
        assert_eq!(m.overshoot_percent.to_bits(), over.to_bits(), "seed {seed}");
        for i in 0..p {
            let k = (0..s).fold(0, |b, k| if y(k, i).abs() > y(b, i).abs() { k } else { b });
            assert_eq!(m.output_peaks[i].at.k, k, "seed {seed} output {i}");
            assert_eq!(m.output_peaks[i].value.to_bits(), y(k, i).to_bits());
        }
        let u = t.u();
        let ku = (0..s).fold(0, |b, k| if u[k].abs() > u[b].abs() { k } else { b });
        assert_eq!(
            m.peak_control.value.to_bits(),
            u[ku].to_bits(),
            "seed {seed}"
        );
        let effort: f64 = u.iter().map(|v| v * v).sum();
        assert_eq!(m.total_control_effort.to_bits(), effort.to_bits());
        // Per sample e'Q1 e + w'Q2 w, each as sum_j e_j (sum_i q_ij e_i), then summed over
        // the samples.
        let mut cost = 0.0;
        for k in 0..s {
            let e = |i: usize| t.x_at(k)[i] - t.x_ref_at(k)[i];
            let mut q = 0.0;
            for j in 0..n {
                let mut col = 0.0;
                for i in 0..n {
                    col += if i == j { 1.0 } else { 0.0 } * e(i);
                }
                q += e(j) * col;
            }
            let w = t.u_at(k)[0] - t.u_ref_at(k)[0];
            let mut col = 0.0;
            col += 0.2 * w;
            cost += q + (0.0 + w * col);
        }
        assert_eq!(
            m.cost.to_bits(),
            cost.to_bits(),
            "seed {seed}: {} vs {cost}",
            m.cost
        );
    }
}

/// What each Monte Carlo run computes, `metric_values_of` on the trajectory, is
/// `metric_values` of the full `metrics`, bit for bit: noisy servo runs (settled and, with
/// a 1e-6 band, never settled), a run whose input is all zero (the first peak kept), the
/// observer experiment (no servo metrics), and a diverging run with non-finite samples.
#[test]
fn metric_values_of_a_trajectory_equal_those_of_its_metrics() {
    let servo = Scenario::builtin("paper-servo").unwrap();
    let mut tight = servo.clone();
    tight.metrics.settling_band = 1e-6;
    // x(0) near f64::MAX overflows in the first step: NaN states from then on.
    let mut diverging = servo.clone();
    diverging.initial_state = vec![1e308, 1e308, -1e308, 1e308];
    let cases = [
        servo.clone().build().unwrap(),
        tight.build().unwrap(),
        servo.noise_free().build().unwrap(),
        Scenario::builtin("paper-observer")
            .unwrap()
            .build()
            .unwrap(),
        diverging.build().unwrap(),
    ];
    for (c, sim) in cases.iter().enumerate() {
        let names = sim.metric_names();
        for seed in [1, 7, 12345] {
            let t = sim.run(seed);
            if c == 4 {
                assert!(
                    t.x().iter().any(|v| v.is_nan()),
                    "the diverging case diverges"
                );
            }
            let (mut want, mut got) = (Vec::new(), Vec::new());
            sim.metric_values(&sim.metrics(&t), &mut want);
            sim.metric_values_of(&t, &mut got);
            assert_eq!(want.len(), names.len());
            assert_eq!(got.len(), names.len());
            for ((w, g), name) in want.iter().zip(&got).zip(&names) {
                assert_eq!(
                    w.to_bits(),
                    g.to_bits(),
                    "case {c} seed {seed} {name}: {w} vs {g}"
                );
            }
        }
    }
}

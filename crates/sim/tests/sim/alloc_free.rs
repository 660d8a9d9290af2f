//! The simulation loop does not allocate (counting global allocator, this thread).

use lqg_sim::Scenario;

#[path = "../../../../tests/support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::{CountingAlloc, allocations};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// `run_into` makes no allocation for the filtering and predictive observers, with the
/// servo, finite-horizon and open-loop laws (10 runs each, after a warm-up run).
#[test]
fn run_into_does_not_allocate() {
    let mut scenarios = Vec::new();
    for kind in ["filtering", "predictive"] {
        let mut s = Scenario::builtin("paper-servo").unwrap();
        s.observer.kind = serde_json::from_str(&format!("\"{kind}\"")).unwrap();
        scenarios.push(s.clone());
        let mut fh = s.clone();
        fh.controller = serde_json::from_str(
            r#"{"finite_horizon": {"q": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "r": [[0.2]], "tracked_outputs": [1]}}"#,
        )
        .unwrap();
        scenarios.push(fh);
        let mut ol = s.clone();
        ol.reference = None;
        ol.controller = lqg_sim::ControllerSpec::OpenLoop {
            inputs: vec![vec![0.01]; s.horizon],
        };
        scenarios.push(ol);
    }
    for s in scenarios {
        let sim = s.build().unwrap();
        let mut ws = sim.workspace();
        let mut traj = sim.trajectory();
        sim.run_into(0, &mut ws, &mut traj);
        let before = allocations();
        for seed in 1..=10 {
            sim.run_into(seed, &mut ws, &mut traj);
        }
        assert_eq!(allocations() - before, 0, "{:?}", s.controller);
        assert!(traj.x().iter().all(|v| v.is_finite()));
    }
}

/// `metric_values_of`, what each Monte Carlo run computes, makes no allocation once its
/// output has room: the servo (all metrics) and the observer experiment.
#[test]
fn metric_values_of_does_not_allocate() {
    for name in ["paper-servo", "paper-observer"] {
        let sim = Scenario::builtin(name).unwrap().build().unwrap();
        let traj = sim.run(3);
        let mut out = Vec::with_capacity(sim.metric_names().len());
        let before = allocations();
        for _ in 0..10 {
            out.clear();
            sim.metric_values_of(&traj, &mut out);
        }
        assert_eq!(allocations() - before, 0, "{name}");
        assert_eq!(out.len(), sim.metric_names().len());
    }
}

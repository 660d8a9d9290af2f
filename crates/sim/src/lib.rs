//! Closed-loop simulation of the lqg workspace: seeded noise, scenario files, metrics and
//! Monte Carlo studies of the LQG design of Rabbani & Khan (sections III-V, Figs. 4-8).
//!
//! - [`Scenario`]: one experiment as serde JSON (plant, noise, observer, controller,
//!   reference, horizon, initial conditions, seed), `deny_unknown_fields` throughout;
//!   [`Scenario::builtin`] ships the paper's two experiments, `paper-observer`
//!   (Figs. 4-5) and `paper-servo` (Figs. 6-8).
//! - [`Scenario::build`] validates everything once into a [`Simulation`]; errors are
//!   [`SimError`]s naming the field path (`controller.servo.q: expected 4x4 ..., got 3x4`).
//! - [`Simulation::run`] / [`Simulation::run_into`]: one closed-loop run
//!   $x(k+1) = F x + G u + v$, $y = C x + D u + w$ with the observer (eqs. 12-13) and the
//!   control law (eqs. 19-20) into a [`Trajectory`] (allocation-free in the loop). A run
//!   is a pure function of the simulation and the seed.
//! - [`GaussianNoise`]: $v = L z$ with $L L^T = R_v$ (semidefinite allowed), standard
//!   normals from rand_distr's ziggurat on a seeded `Xoshiro256PlusPlus`; [`run_seed`]
//!   derives the Monte Carlo streams.
//! - [`RunMetrics`]: [`ServoMetrics`] (rise, settling, overshoot, peak angle, control
//!   effort, the cost of eq. 20) and [`ObserverMetrics`] (RMS error against
//!   $\sqrt{\operatorname{diag} Z}$, NEES, NIS).
//! - [`Simulation::monte_carlo`] → [`MonteCarlo`]: $N$ runs in parallel (rayon), per-sample
//!   mean and 5/50/95 % [`Envelope`]s, metric [`Distribution`]s and the chi-square
//!   [`Consistency`] tests ([`chi2_quantile`]); independent of the thread count.
//! - Output: [`Trajectory::to_csv`], [`Trajectory::to_json`]; metrics are `Serialize`.
//!
//! ```
//! use lqg_sim::Scenario;
//!
//! // The paper's servo experiment 0 -> 100 (Figs. 6-8), noise switched off.
//! let sim = Scenario::builtin("paper-servo")?.noise_free().build()?;
//! let run = sim.run(sim.seed());
//! let servo = sim.metrics(&run).servo.ok_or("servo metrics")?;
//! let angle = servo.output_peaks[0];
//! assert!((angle.value - 10.43).abs() < 0.005 && angle.at.k == 2);
//! assert_eq!(servo.settling.map(|s| s.k), Some(13));
//! assert!(run.to_csv().starts_with("k,t,x1,x2,x3,x4,xhat1"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]
#![allow(non_snake_case)]

mod build;
mod chi2;
mod error;
mod metrics;
mod monte_carlo;
mod noise;
mod output;
mod scenario;
mod simulation;

pub use chi2::chi2_quantile;
pub use error::SimError;
pub use metrics::{Consistency, Instant, ObserverMetrics, Peak, Rise, RunMetrics, ServoMetrics};
pub use monte_carlo::{Distribution, Envelope, MonteCarlo, MonteCarloOptions, Signal};
pub use noise::{GaussianNoise, fill_standard_normal, run_seed, splitmix64};
pub use scenario::{
    Breakpoint, ControllerSpec, HelicopterParameters, Method, MetricsSpec, NoiseSpec, ObserverKind,
    ObserverSpec, PlantSpec, ReferenceSpec, Rows, Scenario,
};
pub use simulation::{Simulation, Trajectory, Workspace};

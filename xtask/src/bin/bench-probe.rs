//! The measurement harness of `cargo xtask bench-compare`, built with `--release`:
//!
//! - `bench-probe peak`: the machine's matmul rate with faer (2048 x 2048, one thread,
//!   and one such product on each of two threads at once), JSON on stdout;
//! - `bench-probe alloc`: heap allocations and bytes per call of every probed benchmark
//!   (a counting global allocator), JSON;
//! - `bench-probe info`: what the solvers did on the benchmark problems (doubling and
//!   Newton steps of each DARE, Padé degree and squarings of each exponential), JSON;
//! - `bench-probe run ID ITERS [RUNS]`: calls benchmark `ID` `ITERS` times after one
//!   warm-up call and nothing else, for callgrind (`RUNS` overrides the Monte Carlo's
//!   run count).
//!
//! The problems are the shared files of `problem_file.rs`, as in the criterion benches.
// The counting allocator must implement `GlobalAlloc`, an unsafe trait.
#![allow(unsafe_code)]

#[path = "../bench_compare/problem_file.rs"]
mod problem_file;

use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use faer::{Accum, Mat, Par};
use lqg_control::{Lqg, ServoMap, dlqr};
use lqg_estimation::{Dlqe, FilteringObserver, dlqe, dlqe_into};
use lqg_linalg::{DareParams, DareSolution, dare, dare_into, expm, expm_into, expm_with_info};
use lqg_plant::{ContinuousStateSpace, Discretization, c2d};
use lqg_sim::{MonteCarloOptions, Scenario, Signal, Simulation, Trajectory, Workspace};
use problem_file as pf;
use serde_json::{Value, json};

struct Counting;

static ALLOCS: AtomicU64 = AtomicU64::new(0);
static BYTES: AtomicU64 = AtomicU64::new(0);

// SAFETY: every method forwards to `System` with the caller's arguments unchanged, so
// `System`'s guarantees hold; the counters are atomics and never touch the memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(layout.size() as u64, Ordering::Relaxed);
        // SAFETY: forwarded unchanged (see the impl).
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(layout.size() as u64, Ordering::Relaxed);
        // SAFETY: forwarded unchanged (see the impl).
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged (see the impl).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(new_size as u64, Ordering::Relaxed);
        // SAFETY: forwarded unchanged (see the impl).
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The benchmarks the probe knows, with the criterion id each mirrors.
const IDS: &[&str] = &[
    "expm/5x5",
    "expm_into/5x5",
    "c2d/paper",
    "dare/paper",
    "dare_into/paper",
    "dare/random_n16",
    "dare/random_n64",
    "dare/random_n256",
    "dlqe/paper",
    "dlqe_into/paper",
    "dlqr/paper",
    "lqg_step/paper",
    "sim/paper_servo_100",
    "monte_carlo/paper_servo_10000x100",
];

struct Dare {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
}

/// One benchmark's prepared data; [`Case::call`] is one timed call of the criterion bench.
enum Case {
    Expm(Mat<f64>),
    ExpmInto(Mat<f64>, Mat<f64>),
    C2d(Box<ContinuousStateSpace>, f64),
    Dare(Dare),
    /// The problem and the storage `dare_into` writes into (an earlier solution).
    DareInto(Dare, Box<DareSolution>),
    Dlqe(Dare, Mat<f64>),
    /// The problem, `G` and the storage `dlqe_into` writes into (an earlier design).
    DlqeInto(Dare, Mat<f64>, Box<Dlqe>),
    Dlqr(Dare),
    Step(Box<Lqg<FilteringObserver>>, Vec<f64>, Vec<f64>),
    Sim(Box<(Simulation, Workspace, Trajectory)>, u64),
    MonteCarlo(Box<Simulation>, MonteCarloOptions),
}

/// `dare` on `d`.
fn solve(d: &Dare, params: &DareParams) -> Result<DareSolution, lqg_linalg::LinalgError> {
    dare(
        d.a.as_ref(),
        d.b.as_ref(),
        d.q.as_ref(),
        d.r.as_ref(),
        None,
        params,
    )
}

fn dare_of(v: &Value) -> Dare {
    Dare {
        a: pf::mat(v, "a"),
        b: pf::mat(v, "b"),
        q: pf::mat(v, "q"),
        r: pf::mat(v, "r"),
    }
}

/// `dare/paper` = `dlqr/paper`: dlqr(F, G, Q, R) of the paper.
fn paper_dare(p: &Value) -> Dare {
    Dare {
        a: pf::mat(p, "discrete/f"),
        b: pf::mat(p, "discrete/g"),
        q: pf::mat(p, "lqr/q"),
        r: pf::mat(p, "lqr/r"),
    }
}

fn paper_sim(p: &Value) -> Result<Simulation, String> {
    Scenario::from_json(&pf::at(p, "sim/scenario").to_string())
        .and_then(|s| s.build())
        .map_err(|e| e.to_string())
}

/// The LQG servo of plant (F, G, C) with a problem file's `controller` (as
/// crates/control/benches/control.rs builds it).
fn controller(
    v: &Value,
    f: Mat<f64>,
    g: Mat<f64>,
    cm: Mat<f64>,
) -> Result<Lqg<FilteringObserver>, String> {
    let cr = pf::try_mat(v, "controller/cr")?;
    let servo =
        ServoMap::new(f.as_ref(), g.as_ref(), cr.as_ref(), None).map_err(|e| e.to_string())?;
    let observer = FilteringObserver::new(
        f.as_ref(),
        g.as_ref(),
        cm.as_ref(),
        pf::try_mat(v, "controller/m")?.as_ref(),
        &pf::vector(v, "controller/x0_prediction"),
    )
    .map_err(|e| e.to_string())?;
    Lqg::new(observer, pf::try_mat(v, "controller/l")?.as_ref(), servo).map_err(|e| e.to_string())
}

/// The paper's Kalman design data as `dlqe/paper` takes it: (F, C, Q, R) in the fields of
/// a [`Dare`] (`b` holds C), and G.
fn paper_dlqe(paper: &Value) -> Result<(Dare, Mat<f64>), String> {
    Ok((
        Dare {
            a: pf::try_mat(paper, "discrete/f")?,
            b: pf::try_mat(paper, "discrete/c")?,
            q: pf::try_mat(paper, "kalman/q")?,
            r: pf::try_mat(paper, "kalman/r")?,
        },
        pf::try_mat(paper, "kalman/g")?,
    ))
}

/// `dlqe` on the data of [`paper_dlqe`].
fn design(d: &Dare, g: &Mat<f64>) -> Result<Dlqe, lqg_estimation::EstimationError> {
    dlqe(
        d.a.as_ref(),
        Some(g.as_ref()),
        d.b.as_ref(),
        d.q.as_ref(),
        d.r.as_ref(),
        None,
    )
}

impl Case {
    fn new(id: &str, mc_runs: Option<usize>) -> Result<Self, String> {
        let paper = pf::try_load("paper")?;
        Ok(match id {
            "expm/5x5" => Case::Expm(pf::try_mat(&paper, "expm_input")?),
            "expm_into/5x5" => Case::ExpmInto(pf::try_mat(&paper, "expm_input")?, Mat::zeros(5, 5)),
            "c2d/paper" => Case::C2d(
                Box::new(
                    ContinuousStateSpace::new(
                        pf::try_mat(&paper, "continuous/a")?,
                        pf::try_mat(&paper, "continuous/b")?,
                        pf::try_mat(&paper, "continuous/c")?,
                        Some(pf::try_mat(&paper, "continuous/d")?),
                    )
                    .map_err(|e| e.to_string())?,
                ),
                pf::at(&paper, "dt").as_f64().ok_or("paper: no `dt`")?,
            ),
            "dare/paper" => Case::Dare(paper_dare(&paper)),
            "dare_into/paper" => {
                let d = paper_dare(&paper);
                let out = solve(&d, &DareParams::default()).map_err(|e| e.to_string())?;
                Case::DareInto(d, Box::new(out))
            }
            "dlqr/paper" => Case::Dlqr(paper_dare(&paper)),
            "dlqe/paper" => {
                let (d, g) = paper_dlqe(&paper)?;
                Case::Dlqe(d, g)
            }
            "dlqe_into/paper" => {
                let (d, g) = paper_dlqe(&paper)?;
                let out = design(&d, &g).map_err(|e| e.to_string())?;
                Case::DlqeInto(d, g, Box::new(out))
            }
            "lqg_step/paper" => Case::Step(
                Box::new(controller(
                    &paper,
                    pf::try_mat(&paper, "discrete/f")?,
                    pf::try_mat(&paper, "discrete/g")?,
                    pf::try_mat(&paper, "discrete/c")?,
                )?),
                pf::vector(&paper, "step/y"),
                pf::vector(&paper, "step/r"),
            ),
            "sim/paper_servo_100" => {
                let sim = paper_sim(&paper)?;
                let (ws, traj) = (sim.workspace(), sim.trajectory());
                Case::Sim(Box::new((sim, ws, traj)), 0)
            }
            "monte_carlo/paper_servo_10000x100" => {
                let sim = paper_sim(&paper)?;
                let runs = mc_runs
                    .or_else(|| {
                        pf::at(&paper, "monte_carlo/runs")
                            .as_u64()
                            .map(|r| r as usize)
                    })
                    .ok_or("paper: no `monte_carlo/runs`")?;
                Case::MonteCarlo(
                    Box::new(sim),
                    MonteCarloOptions {
                        runs,
                        signals: vec![Signal::Y, Signal::U],
                    },
                )
            }
            _ => {
                if let Some(n) = id.strip_prefix("dare/random_n") {
                    Case::Dare(dare_of(&pf::try_load(&format!("random_n{n}"))?))
                } else if let Some(n) = id.strip_prefix("lqg_step/random_n") {
                    let v = pf::try_load(&format!("random_n{n}"))?;
                    Case::Step(
                        Box::new(controller(
                            &v,
                            pf::try_mat(&v, "a")?,
                            pf::try_mat(&v, "b")?,
                            pf::try_mat(&v, "c")?,
                        )?),
                        pf::vector(&v, "step/y"),
                        pf::vector(&v, "step/r"),
                    )
                } else {
                    return Err(format!("unknown benchmark id `{id}`"));
                }
            }
        })
    }

    fn call(&mut self) {
        let params = DareParams::default();
        match self {
            Case::Expm(m) => {
                black_box(expm(black_box(m.as_ref())).unwrap());
            }
            Case::ExpmInto(m, out) => {
                expm_into(black_box(m.as_ref()), out.as_mut()).unwrap();
                black_box(&*out);
            }
            Case::C2d(sys, dt) => {
                black_box(c2d(black_box(sys), *dt, Discretization::ZeroOrderHold).unwrap());
            }
            Case::Dare(d) => {
                black_box(
                    dare(
                        black_box(d.a.as_ref()),
                        d.b.as_ref(),
                        d.q.as_ref(),
                        d.r.as_ref(),
                        None,
                        &params,
                    )
                    .unwrap(),
                );
            }
            Case::DareInto(d, out) => {
                dare_into(
                    black_box(d.a.as_ref()),
                    d.b.as_ref(),
                    d.q.as_ref(),
                    d.r.as_ref(),
                    None,
                    &params,
                    out,
                )
                .unwrap();
                black_box(&*out);
            }
            Case::Dlqr(d) => {
                black_box(
                    dlqr(
                        black_box(d.a.as_ref()),
                        d.b.as_ref(),
                        d.q.as_ref(),
                        d.r.as_ref(),
                        None,
                    )
                    .unwrap(),
                );
            }
            Case::Dlqe(d, g) => {
                black_box(design(black_box(d), g).unwrap());
            }
            Case::DlqeInto(d, g, out) => {
                let d = black_box(&*d);
                dlqe_into(
                    d.a.as_ref(),
                    Some(g.as_ref()),
                    d.b.as_ref(),
                    d.q.as_ref(),
                    d.r.as_ref(),
                    None,
                    out,
                )
                .unwrap();
                black_box(&*out);
            }
            Case::Step(lqg, y, r) => {
                black_box(lqg.step(black_box(y), black_box(r))[0]);
            }
            Case::Sim(b, seed) => {
                *seed += 1;
                let (sim, ws, traj) = &mut **b;
                sim.run_into(black_box(*seed), ws, traj);
                black_box(traj.y()[10]);
            }
            Case::MonteCarlo(sim, opts) => {
                black_box(sim.monte_carlo(opts).unwrap());
            }
        }
    }
}

/// The loop callgrind measures (kept out of line so it shows as one function).
#[inline(never)]
fn probe_work(case: &mut Case, iters: usize) {
    for _ in 0..iters {
        case.call();
    }
}

fn peak() -> Value {
    let n = 2048;
    let a = Mat::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 17) as f64 / 17.0 - 0.5);
    let b = Mat::from_fn(n, n, |i, j| ((i * 5 + j * 3) % 11) as f64 / 11.0 - 0.5);
    let flops = 2.0 * (n as f64).powi(3);
    let product = |a: &Mat<f64>, b: &Mat<f64>| {
        let mut c = Mat::<f64>::zeros(n, n);
        faer::linalg::matmul::matmul(
            c.as_mut(),
            Accum::Replace,
            a.as_ref(),
            b.as_ref(),
            1.0,
            Par::Seq,
        );
        black_box(c[(0, 0)]);
    };
    // Best of 5 on one thread, after a warm-up.
    product(&a, &b);
    let mut best1 = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        product(&a, &b);
        best1 = best1.min(t.elapsed().as_secs_f64());
    }
    // Two threads at once, each its own product: the aggregate rate of the two cores.
    let mut best2 = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        std::thread::scope(|s| {
            let h1 = s.spawn(|| product(&a, &b));
            let h2 = s.spawn(|| product(&b, &a));
            let _ = (h1.join(), h2.join());
        });
        best2 = best2.min(t.elapsed().as_secs_f64());
    }
    json!({
        "n": n,
        "one_thread_gflops": flops / best1 / 1e9,
        "two_threads_gflops": 2.0 * flops / best2 / 1e9,
    })
}

fn alloc() -> Result<Value, String> {
    let mut out = serde_json::Map::new();
    for &id in IDS {
        let mut case = Case::new(id, None)?;
        let iters = if id.starts_with("monte_carlo") || id.ends_with("n256") {
            2
        } else {
            20
        };
        case.call();
        let (a0, b0) = (ALLOCS.load(Ordering::SeqCst), BYTES.load(Ordering::SeqCst));
        probe_work(&mut case, iters);
        let (a1, b1) = (ALLOCS.load(Ordering::SeqCst), BYTES.load(Ordering::SeqCst));
        out.insert(
            id.to_string(),
            json!({
                "allocations_per_call": (a1 - a0) as f64 / iters as f64,
                "bytes_per_call": (b1 - b0) as f64 / iters as f64,
            }),
        );
    }
    Ok(Value::Object(out))
}

fn info() -> Result<Value, String> {
    let params = DareParams::default();
    let paper = pf::try_load("paper")?;
    let mut out = serde_json::Map::new();
    let dare_info = |d: &Dare| {
        solve(d, &params)
            .map(|s| {
                json!({
                    "n": d.a.nrows(), "m": d.b.ncols(),
                    "iterations": s.info.iterations,
                    "low_rank_steps": s.info.low_rank_steps,
                    "refinement_steps": s.info.refinement_steps,
                    "smith_steps": s.info.smith_steps,
                    "residual_evaluations": s.info.residual_evaluations,
                })
            })
            .map_err(|e| e.to_string())
    };
    let paper_lqr = dare_info(&paper_dare(&paper))?;
    out.insert("dare/paper".into(), paper_lqr.clone());
    out.insert("dare_into/paper".into(), paper_lqr.clone());
    out.insert("dlqr/paper".into(), paper_lqr);
    // dlqe solves the dual DARE (F', C', G Q G', R).
    let g = pf::try_mat(&paper, "kalman/g")?;
    let dual = Dare {
        a: pf::try_mat(&paper, "discrete/f")?.transpose().to_owned(),
        b: pf::try_mat(&paper, "discrete/c")?.transpose().to_owned(),
        q: &g * pf::try_mat(&paper, "kalman/q")? * g.transpose(),
        r: pf::try_mat(&paper, "kalman/r")?,
    };
    let dual = dare_info(&dual)?;
    out.insert("dlqe/paper".into(), dual.clone());
    out.insert("dlqe_into/paper".into(), dual);
    for n in pf::SIZES {
        let v = dare_info(&dare_of(&pf::try_load(&format!("random_n{n}"))?))?;
        out.insert(format!("dare/random_n{n}"), v);
    }
    // The hard problem: what the solver did and its error against the closed form.
    let mixed = pf::try_load("mixed_n12")?;
    let d = dare_of(&mixed);
    let want = pf::try_mat(&mixed, "x")?;
    let s = solve(&d, &params).map_err(|e| format!("mixed_n12: {e}"))?;
    out.insert(
        "dare/mixed_n12".into(),
        json!({
            "n": d.a.nrows(), "m": d.b.ncols(),
            "method": format!("{:?}", s.info.method),
            "residual": s.residual,
            "error": (&s.x - &want).norm_l2() / want.norm_l2(),
        }),
    );
    let e =
        expm_with_info(pf::try_mat(&paper, "expm_input")?.as_ref()).map_err(|e| e.to_string())?;
    let expm_info = json!({
        "n": 5, "pade_degree": e.info.pade_degree, "squarings": e.info.squarings,
    });
    out.insert("expm/5x5".into(), expm_info.clone());
    out.insert("expm_into/5x5".into(), expm_info.clone());
    out.insert("c2d/paper".into(), expm_info);
    let sim = paper_sim(&paper)?;
    let (n, m, p) = sim.dims();
    out.insert(
        "sim/paper_servo_100".into(),
        json!({"n": n, "m": m, "p": p, "horizon": sim.horizon()}),
    );
    Ok(Value::Object(out))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let result = match args.as_slice() {
        ["peak"] => Ok(peak()),
        ["alloc"] => alloc(),
        ["info"] => info(),
        ["ids"] => Ok(json!(IDS)),
        ["run", id, iters, rest @ ..] => {
            let runs = rest.first().and_then(|r| r.parse().ok());
            match (iters.parse::<usize>(), Case::new(id, runs)) {
                (Ok(iters), Ok(mut case)) => {
                    case.call();
                    probe_work(&mut case, iters);
                    Ok(json!({"id": id, "iters": iters}))
                }
                (Err(e), _) => Err(format!("ITERS: {e}")),
                (_, Err(e)) => Err(e),
            }
        }
        _ => Err("usage: bench-probe peak | alloc | info | ids | run ID ITERS [RUNS]".into()),
    };
    match result {
        Ok(v) => {
            println!("{v}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: bench-probe: {e}");
            ExitCode::FAILURE
        }
    }
}

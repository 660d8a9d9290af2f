//! `cargo xtask bench-compare`: our criterion benchmarks and the same problems in SciPy,
//! SLICOT (slycot), python-control, numpy and GNU Octave's control package, the scaling
//! series, flop counts against the machine's measured peak, instruction profiles and
//! allocation counts, written to `docs/performance.md` and `docs/figures/scaling_*.svg`.
//!
//! Steps, in order (each printed as it starts):
//! 1. write the problem files (`problems.rs`) into `<target>/bench-problems/`;
//! 2. build `bench-probe` (release) and measure the one-thread matmul peak, then build and
//!    run the criterion benches with short warm-up and measurement times;
//! 3. `bench-probe`: the matmul peaks again (the page compares the one-thread peak with
//!    the first: a drop means other processes took the core while the medians were
//!    taken), solver step counts, allocations per call;
//! 4. the peers: a venv under `~/.cache/lqg/` (created and pip-installed when missing,
//!    reused after), `scripts/peers/bench_peers.py`, and `scripts/peers/bench_octave.m`
//!    when `octave-cli` is installed; a missing peer is a note on the page, never a
//!    number;
//! 5. callgrind profiles of the goals' benchmarks (`profile.rs`);
//! 6. the page and the figures, and `<target>/bench-compare/results.json`.
//!
//! Benchmarks are not allowed in CI: nothing runs this there. `cargo xtask
//! bench-problems` only writes the problem files (the benches call it when they find
//! none).

pub mod criterion;
pub mod figure;
pub mod flops;
pub mod machine;
pub mod page;
pub mod peers;
pub mod problem_file;
pub mod problems;
pub mod profile;
pub mod results;
pub mod stats;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::{Instant, SystemTime};

use results::{Alloc, Peak, Results};
use serde_json::Value;

/// Command-line options of `bench-compare`.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Shortened measurements (a smoke test; the page says so).
    pub quick: bool,
    /// Skip the peers.
    pub no_peers: bool,
    /// Skip the callgrind profiles.
    pub no_profile: bool,
}

/// Parses the arguments after `bench-compare`.
pub fn parse_args(args: &[&str]) -> Result<Options, String> {
    let mut o = Options {
        quick: false,
        no_peers: false,
        no_profile: false,
    };
    for a in args {
        match *a {
            "--quick" => o.quick = true,
            "--no-peers" => o.no_peers = true,
            "--no-profile" => o.no_profile = true,
            _ => return Err(format!("unknown option `{a}`")),
        }
    }
    Ok(o)
}

fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(t) if Path::new(&t).is_absolute() => PathBuf::from(t),
        Some(t) => root.join(t),
        None => root.join("target"),
    }
}

/// `cargo xtask bench-problems`.
pub fn bench_problems() -> ExitCode {
    let dir = problem_file::problems_dir();
    match problems::write_all(&dir) {
        Ok(names) => {
            println!("bench-problems: {} files in {}", names.len(), dir.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: bench-problems: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `cargo xtask bench-compare [--quick] [--no-peers] [--no-profile]`.
pub fn bench_compare(root: &Path, opts: &Options) -> ExitCode {
    match run(root, opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: bench-compare: {e}");
            ExitCode::FAILURE
        }
    }
}

fn step(start: &Instant, what: &str) {
    println!("[{:>5.0} s] {what}", start.elapsed().as_secs_f64());
}

fn probe_json(probe: &Path, problems: &Path, arg: &str) -> Result<Value, String> {
    let out = Command::new(probe)
        .arg(arg)
        .env(problem_file::ENV_DIR, problems)
        .output()
        .map_err(|e| format!("{}: {e}", probe.display()))?;
    if !out.status.success() {
        return Err(format!(
            "bench-probe {arg} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("bench-probe {arg}: {e}"))
}

/// Builds `bench-probe` (release) and returns its path.
fn build_probe(root: &Path, start: &Instant, log: &Path) -> Result<PathBuf, String> {
    step(
        start,
        "bench-probe: build (release), peak before the benchmarks",
    );
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let logf = || criterion::append_to(log);
    let status = Command::new(&cargo)
        .current_dir(root)
        .args(["build", "--release", "-p", "xtask", "--bin", "bench-probe"])
        .stdout(logf()?)
        .stderr(logf()?)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err(format!(
            "building bench-probe failed; see {}",
            log.display()
        ));
    }
    Ok(target_dir(root).join("release").join("bench-probe"))
}

fn run(root: &Path, opts: &Options) -> Result<(), String> {
    let start = Instant::now();
    let load = machine::LoadSampler::start();
    let target = target_dir(root);
    let work = target.join("bench-compare");
    std::fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
    let log = work.join("cargo.log");
    let _ = std::fs::remove_file(&log);
    let problems_dir = problem_file::problems_dir();
    let mut notes = Vec::new();

    step(
        &start,
        &format!("problem files -> {}", problems_dir.display()),
    );
    problems::write_all(&problems_dir).map_err(|e| format!("problem files: {e}"))?;

    let (warm, meas) = if opts.quick { (0.2, 0.5) } else { (0.5, 2.0) };
    step(
        &start,
        &format!(
            "criterion benches (warm-up {warm} s, measurement {meas} s; log {})",
            log.display()
        ),
    );
    let since = SystemTime::now();
    let probe = build_probe(root, &start, &log)?;
    // The one-thread peak before and after the criterion run: how much the host's state
    // moved while the medians were taken (see `Peak::swing`).
    let peak_before = probe_json(&probe, &problems_dir, "peak")?;
    let filter = criterion::combined_filter();
    criterion::run(root, &problems_dir, warm, meas, &filter, &log)?;
    let mut ours = criterion::read_results(&target.join("criterion"), since)?;
    let missing: Vec<&str> = results::GOALS
        .iter()
        .map(|g| g.id)
        .filter(|id| !ours.contains_key(*id))
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "criterion wrote no result for {}; see {}",
            missing.join(", "),
            log.display()
        ));
    }

    step(&start, "bench-probe: peak, solver info, allocations");
    let peak_v = probe_json(&probe, &problems_dir, "peak")?;
    let info_v = probe_json(&probe, &problems_dir, "info")?;
    let alloc_v = probe_json(&probe, &problems_dir, "alloc")?;
    let num = |v: &Value, k: &str| v.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
    let mut peak = Peak {
        faer_one: num(&peak_v, "one_thread_gflops"),
        faer_one_before: Some(num(&peak_before, "one_thread_gflops")),
        recorded_best: None,
        faer_two: num(&peak_v, "two_threads_gflops"),
        numpy_one: None,
    };
    let info = match info_v {
        Value::Object(m) => m.into_iter().collect(),
        _ => Default::default(),
    };
    let allocs = match alloc_v {
        Value::Object(m) => m
            .into_iter()
            .map(|(k, v)| {
                (
                    k,
                    Alloc {
                        allocations: num(&v, "allocations_per_call"),
                        bytes: num(&v, "bytes_per_call"),
                    },
                )
            })
            .collect(),
        _ => Default::default(),
    };

    let mut versions = machine::rust_versions(root);
    let mut peer_timings = Vec::new();
    let mut venv = None;
    if opts.no_peers {
        notes.push("peers not run (`--no-peers`)".into());
    } else {
        step(&start, "peers: Python venv");
        match peers::ensure_venv(&mut notes) {
            Err(e) => notes.push(format!(
                "Python peers (SciPy, SLICOT, python-control, numpy) skipped: {e}"
            )),
            Ok(v) => {
                step(
                    &start,
                    &format!(
                        "peers: SciPy, SLICOT, python-control, numpy ({})",
                        v.python.display()
                    ),
                );
                match peers::run_python(
                    &v.python,
                    root,
                    &problems_dir,
                    &work.join("peers_python.json"),
                    opts.quick,
                ) {
                    Ok(run) => {
                        for k in ["python", "numpy", "scipy", "control", "slycot"] {
                            if let Some(ver) = run.versions.get(k) {
                                let name = match k {
                                    "python" => "Python",
                                    "scipy" => "SciPy",
                                    "control" => "python-control",
                                    k => k,
                                };
                                versions.push((name.into(), ver.clone()));
                            }
                        }
                        notes.extend(run.notes);
                        peak.numpy_one = run.numpy_gflops;
                        peer_timings.extend(run.results);
                    }
                    Err(e) => notes.push(format!("Python peers skipped: {e}")),
                }
                venv = Some(v);
            }
        }
        step(&start, "peers: GNU Octave");
        match peers::run_octave(
            root,
            &problems_dir,
            &work.join("peers_octave.json"),
            opts.quick,
        ) {
            Ok(Some(run)) => {
                for (k, name) in [("octave", "Octave"), ("octave_control", "Octave control")] {
                    if let Some(ver) = run.versions.get(k) {
                        versions.push((name.into(), ver.clone()));
                    }
                }
                peer_timings.extend(run.results);
            }
            Ok(None) => notes
                .push("GNU Octave (`octave-cli`) is not installed: its column is skipped".into()),
            Err(e) => notes.push(format!("Octave skipped: {e}")),
        }
    }

    // The ids of `criterion::second_round_filter` once more, minutes after the first round.
    step(
        &start,
        "criterion: second round of the goals, the DARE series and the parts",
    );
    let since = SystemTime::now();
    let goal_ids: Vec<&str> = results::GOALS.iter().map(|g| g.id).collect();
    let filter = criterion::second_round_filter(&goal_ids);
    criterion::run(root, &problems_dir, warm, meas, &filter, &log)?;
    let second = criterion::read_results(&target.join("criterion"), since)?;
    let rounds = criterion::keep_lower(&mut ours, second);

    let mut profiles = Default::default();
    if opts.no_profile {
        notes.push("no instruction profiles (`--no-profile`)".into());
    } else if !profile::available() {
        notes.push("valgrind (callgrind) is not installed: no instruction profiles".into());
    } else {
        step(&start, "callgrind profiles (two at a time)");
        let (p, errors) = profile::run(&probe, &problems_dir, &profile::out_dir(&target));
        profiles = p;
        for e in errors {
            notes.push(format!("profile: {e}"));
        }
    }

    let m = machine::machine();
    // The best peak earlier runs recorded on this machine, then this run's, appended.
    let history_path = work.join("peak_history.json");
    let mut history = machine::read_peak_history(&history_path);
    peak.recorded_best =
        machine::best_recorded(&history, &m).map(|r| (r.one_thread_gflops, r.date.clone()));
    let run_best = peak.faer_best();
    if run_best.is_finite() && run_best > 0.0 {
        history.push(machine::PeakRecord {
            date: machine::today(),
            cpu: m.cpu.clone(),
            cores: m.cores,
            one_thread_gflops: run_best,
        });
        let json = serde_json::to_vec_pretty(&history).map_err(|e| e.to_string())?;
        std::fs::write(&history_path, json)
            .map_err(|e| format!("{}: {e}", history_path.display()))?;
    }
    let mc_threads = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&t: &usize| t > 0)
        .unwrap_or(m.cores);
    if m.cores < 2 {
        notes.push(format!(
            "this machine has {} core(s); the Monte Carlo goal is stated for 2",
            m.cores
        ));
    }
    step(&start, "page and figures");
    let mut results = Results {
        date: machine::today(),
        duration_s: 0.0,
        quick: opts.quick,
        machine: m,
        versions,
        load: load.finish(),
        criterion_times: (warm, meas),
        ours,
        peers: peer_timings,
        notes,
        peak: Some(peak),
        info,
        allocs,
        profiles,
        venv,
        mc_threads,
        rounds,
    };
    results.duration_s = start.elapsed().as_secs_f64();
    let json = serde_json::to_string_pretty(&results).map_err(|e| e.to_string())?;
    let rpath = work.join("results.json");
    std::fs::write(&rpath, json).map_err(|e| format!("{}: {e}", rpath.display()))?;
    write_outputs(root, &results)?;
    step(&start, &format!("done; raw results in {}", rpath.display()));
    for v in results.verdicts() {
        println!(
            "  {:<36} {:>10}  {}",
            v.goal.id,
            v.median_s.map(page::fmt_time).unwrap_or_default(),
            match v.met {
                Some(true) => "met",
                Some(false) => "not met",
                None => "not measured",
            }
        );
    }
    Ok(())
}

/// Writes the page and the figures from `results`.
pub fn write_outputs(root: &Path, r: &Results) -> Result<(), String> {
    let write = |rel: &str, bytes: &[u8]| -> Result<(), String> {
        let p = root.join(rel);
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
        }
        std::fs::write(&p, bytes).map_err(|e| format!("{}: {e}", p.display()))?;
        println!("  wrote {rel}");
        Ok(())
    };
    write("docs/performance.md", page::render(r).as_bytes())?;
    let dare = figure::curves(
        r,
        "dare/random_n",
        &[("scipy", "SciPy"), ("slicot", "SLICOT SB02OD")],
    );
    match figure::render("DARE, random systems (m = p = n/4): time per solve", &dare) {
        Ok(svg) => write("docs/figures/scaling_dare.svg", &svg)?,
        Err(e) => eprintln!("warning: scaling_dare.svg: {e}"),
    }
    let stepc = figure::curves(
        r,
        "lqg_step/random_n",
        &[
            ("numpy", "numpy (hand step)"),
            ("scipy", "SciPy dlsim"),
            ("slicot", "SLICOT TF01MD"),
        ],
    );
    match figure::render(
        "One closed-loop LQG step, random systems: time per step",
        &stepc,
    ) {
        Ok(svg) => write("docs/figures/scaling_step.svg", &svg)?,
        Err(e) => eprintln!("warning: scaling_step.svg: {e}"),
    }
    Ok(())
}

/// `cargo xtask bench-compare --render`: rewrites the page and figures from the last
/// run's `results.json` (no measurement).
pub fn rerender(root: &Path) -> ExitCode {
    let p = target_dir(root).join("bench-compare").join("results.json");
    let r: Result<Results, String> = std::fs::read_to_string(&p)
        .map_err(|e| format!("{}: {e}", p.display()))
        .and_then(|t| serde_json::from_str(&t).map_err(|e| format!("{}: {e}", p.display())));
    match r.and_then(|r| write_outputs(root, &r)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: bench-compare --render: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options() {
        assert_eq!(
            parse_args(&[]).unwrap(),
            Options {
                quick: false,
                no_peers: false,
                no_profile: false
            }
        );
        let o = parse_args(&["--quick", "--no-peers"]).unwrap();
        assert!(o.quick && o.no_peers && !o.no_profile);
        assert!(parse_args(&["--fast"]).unwrap_err().contains("--fast"));
    }
}

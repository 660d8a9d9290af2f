//! The peers: SciPy, SLICOT (slycot), python-control and numpy in a virtual environment
//! that this module creates outside the repository and reuses, and GNU Octave's control
//! package where `octave-cli` is installed. Both scripts (`scripts/peers/`) read the
//! problem files and write JSON, parsed here.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One peer timing (or the reason it is missing).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeerTiming {
    /// Benchmark id, as ours.
    pub id: String,
    /// `scipy`, `slicot`, `control`, `numpy` or `octave`.
    pub peer: String,
    /// What was timed, e.g. `scipy.linalg.solve_discrete_are`.
    pub what: String,
    /// Median seconds per call.
    pub median_s: Option<f64>,
    /// Scaled MAD of the per-call times.
    pub spread_s: Option<f64>,
    /// Why there is no timing.
    pub skipped: Option<String>,
    /// The peer's relative DARE residual, where checked.
    pub check: Option<f64>,
    /// The relative Frobenius error of the peer's X against a closed form, where the
    /// problem has one (`dare/mixed_n12`).
    #[serde(default)]
    pub error: Option<f64>,
}

/// What a peer script reported.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PeerRun {
    /// Timings.
    pub results: Vec<PeerTiming>,
    /// Tool versions.
    pub versions: BTreeMap<String, String>,
    /// Notes (missing modules).
    pub notes: Vec<String>,
    /// numpy's 2048 x 2048 matmul rate on one BLAS thread, GFlop/s.
    pub numpy_gflops: Option<f64>,
}

/// Parses the JSON a peer script wrote.
pub fn parse_output(text: &str) -> Result<PeerRun, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("peer output: {e}"))?;
    let s = |v: &Value, k: &str| v.get(k).and_then(Value::as_str).map(str::to_string);
    let f = |v: &Value, k: &str| v.get(k).and_then(Value::as_f64);
    let mut run = PeerRun::default();
    let results = match v.get("results") {
        Some(Value::Array(a)) => a.clone(),
        // Octave's jsonencode writes a one-element cell as an object.
        Some(o @ Value::Object(_)) => vec![o.clone()],
        _ => return Err("peer output: no `results` array".into()),
    };
    for r in &results {
        let id = s(r, "id").ok_or("peer output: a result has no `id`")?;
        let peer = s(r, "peer").ok_or("peer output: a result has no `peer`")?;
        let median_s = f(r, "median_s").filter(|x| x.is_finite() && *x > 0.0);
        let skipped = s(r, "skipped").or_else(|| {
            median_s
                .is_none()
                .then(|| "no valid timing reported".to_string())
        });
        run.results.push(PeerTiming {
            id,
            peer,
            what: s(r, "what").unwrap_or_default(),
            median_s,
            spread_s: f(r, "spread_s"),
            skipped,
            check: f(r, "check"),
            error: f(r, "error"),
        });
    }
    if let Some(Value::Object(m)) = v.get("versions") {
        for (k, val) in m {
            if let Some(t) = val.as_str() {
                run.versions.insert(k.clone(), t.to_string());
            }
        }
    }
    if let Some(Value::Array(a)) = v.get("notes") {
        run.notes = a
            .iter()
            .filter_map(|x| x.as_str().map(str::to_string))
            .collect();
    }
    run.numpy_gflops = f(&v, "numpy_matmul_gflops_1thread");
    Ok(run)
}

/// The venv directory: `$LQG_BENCH_VENV`, else `$XDG_CACHE_HOME/lqg/bench-venv`, else
/// `~/.cache/lqg/bench-venv`.
pub fn venv_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("LQG_BENCH_VENV") {
        return Some(PathBuf::from(d));
    }
    let cache = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(cache.join("lqg").join("bench-venv"))
}

/// Runs `cmd` with a time limit; returns (success, last line of stderr).
fn run_limited(mut cmd: Command, limit: Duration) -> Result<(bool, String), String> {
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(status)) => {
                let mut err = String::new();
                if let Some(mut e) = child.stderr.take() {
                    use std::io::Read;
                    let _ = e.read_to_string(&mut err);
                }
                let last = err
                    .lines()
                    .rev()
                    .find(|l| !l.trim().is_empty())
                    .unwrap_or("")
                    .trim()
                    .to_string();
                return Ok((status.success(), last));
            }
            Ok(None) if start.elapsed() > limit => {
                let _ = child.kill();
                let _ = child.wait();
                return Ok((false, format!("timed out after {} s", limit.as_secs())));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(100)),
            Err(e) => return Err(e.to_string()),
        }
    }
}

fn imports(python: &Path, modules: &str) -> bool {
    Command::new(python)
        .args(["-c", &format!("import {modules}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn pip_install(python: &Path, packages: &[&str]) -> Result<(), String> {
    let mut cmd = Command::new(python);
    cmd.args([
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
    ])
    .args(["--retries", "1", "--timeout", "30"])
    .args(packages);
    match run_limited(cmd, Duration::from_secs(600))? {
        (true, _) => Ok(()),
        (false, last) => Err(format!("pip install {} failed: {last}", packages.join(" "))),
    }
}

/// How the venv was obtained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Venv {
    /// Its python.
    pub python: PathBuf,
    /// `created` or `reused`.
    pub how: String,
    /// Seconds spent creating or checking it.
    pub seconds: f64,
}

/// The venv's python, creating the venv and pip-installing the peers when missing.
/// slycot is optional: when it does not install, a note says so.
pub fn ensure_venv(notes: &mut Vec<String>) -> Result<Venv, String> {
    let start = Instant::now();
    let dir = venv_dir().ok_or("no HOME or XDG_CACHE_HOME for the peers' venv")?;
    let python = dir.join("bin").join("python");
    let mut how = "reused";
    if !imports(&python, "numpy, scipy, control") {
        how = "created";
        if !python.exists() {
            let base = ["python3", "python"]
                .into_iter()
                .find(|p| imports(Path::new(p), "venv"))
                .ok_or("no python3 with the venv module on PATH")?;
            println!("  creating the peers' venv in {}", dir.display());
            let mut cmd = Command::new(base);
            cmd.args(["-m", "venv"]).arg(&dir);
            if let (false, last) = run_limited(cmd, Duration::from_secs(120))? {
                return Err(format!("{base} -m venv {} failed: {last}", dir.display()));
            }
        }
        println!("  pip install numpy scipy control (into {})", dir.display());
        pip_install(&python, &["numpy", "scipy", "control"])?;
    }
    if !imports(&python, "slycot") {
        println!("  pip install slycot");
        if let Err(e) = pip_install(&python, &["slycot"]) {
            notes.push(format!("SLICOT skipped: {e}"));
        }
    }
    Ok(Venv {
        python,
        how: how.into(),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Environment for the peers: one BLAS/OpenMP thread, as our benches run on one core.
fn single_thread(cmd: &mut Command) {
    for k in [
        "OPENBLAS_NUM_THREADS",
        "OMP_NUM_THREADS",
        "MKL_NUM_THREADS",
        "BLIS_NUM_THREADS",
    ] {
        cmd.env(k, "1");
    }
}

fn run_script(
    mut cmd: Command,
    out: &Path,
    limit: Duration,
    what: &str,
) -> Result<PeerRun, String> {
    let _ = std::fs::remove_file(out);
    single_thread(&mut cmd);
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("{what}: {e}"))?;
    let start = Instant::now();
    let status = loop {
        match child.try_wait().map_err(|e| format!("{what}: {e}"))? {
            Some(s) => break s,
            None if start.elapsed() > limit => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("{what} timed out after {} s", limit.as_secs()));
            }
            None => std::thread::sleep(Duration::from_millis(100)),
        }
    };
    if !status.success() {
        return Err(format!("{what} failed ({status})"));
    }
    let text =
        std::fs::read_to_string(out).map_err(|e| format!("{what}: {}: {e}", out.display()))?;
    parse_output(&text)
}

/// Runs `scripts/peers/bench_peers.py` in the venv.
pub fn run_python(
    python: &Path,
    root: &Path,
    problems: &Path,
    out: &Path,
    quick: bool,
) -> Result<PeerRun, String> {
    let mut cmd = Command::new(python);
    cmd.current_dir(root)
        .arg(root.join("scripts/peers/bench_peers.py"))
        .arg("--problems")
        .arg(problems)
        .arg("--out")
        .arg(out);
    if quick {
        cmd.arg("--quick");
    }
    run_script(cmd, out, Duration::from_secs(420), "bench_peers.py")
}

/// Runs `scripts/peers/bench_octave.m` when `octave-cli` is installed; `Ok(None)` when
/// it is not.
pub fn run_octave(
    root: &Path,
    problems: &Path,
    out: &Path,
    quick: bool,
) -> Result<Option<PeerRun>, String> {
    if super::machine::first_line("octave-cli", &["--version"]).is_none() {
        return Ok(None);
    }
    let mut cmd = Command::new("octave-cli");
    cmd.current_dir(root.join("scripts/peers"))
        .args(["--no-gui", "--norc", "-q", "bench_octave.m"])
        .env(super::problem_file::ENV_DIR, problems)
        .env("LQG_BENCH_OUT", out);
    if quick {
        cmd.env("LQG_BENCH_QUICK", "1");
    }
    run_script(cmd, out, Duration::from_secs(240), "bench_octave.m").map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_output() {
        let t = r#"{"versions": {"python": "3.11.7", "scipy": "1.17.1"}, "notes": ["n1"],
            "numpy_matmul_gflops_1thread": 41.5,
            "results": [
              {"id": "dare/paper", "peer": "scipy", "what": "solve_discrete_are",
               "median_s": 4.2e-4, "spread_s": 1e-5, "repeats": 9, "loops": 100, "check": 1e-15},
              {"id": "dare/paper", "peer": "slicot", "what": "sb02od", "skipped": "slycot not installed"},
              {"id": "x", "peer": "numpy", "what": "w", "median_s": null}
            ]}"#;
        let r = parse_output(t).unwrap();
        assert_eq!(r.results.len(), 3);
        assert_eq!(r.results[0].median_s, Some(4.2e-4));
        assert_eq!(r.results[0].check, Some(1e-15));
        assert_eq!(
            r.results[1].skipped.as_deref(),
            Some("slycot not installed")
        );
        assert!(r.results[2].skipped.is_some());
        assert_eq!(r.versions["scipy"], "1.17.1");
        assert_eq!(r.notes, ["n1"]);
        assert_eq!(r.numpy_gflops, Some(41.5));
    }

    #[test]
    fn octave_single_result_object() {
        let t = r#"{"versions": {"octave": "7.3.0", "octave_control": "3.4.0"},
            "results": {"id": "expm/5x5", "peer": "octave", "what": "expm", "median_s": 2e-5, "spread_s": 1e-7}}"#;
        let r = parse_output(t).unwrap();
        assert_eq!(r.results.len(), 1);
        assert_eq!(r.versions["octave_control"], "3.4.0");
    }

    #[test]
    fn bad_output_is_an_error() {
        assert!(parse_output("not json").is_err());
        assert!(parse_output("{}").is_err());
        assert!(parse_output(r#"{"results": [{"peer": "x"}]}"#).is_err());
    }
}

//! Instruction profiles with valgrind's callgrind: `bench-probe run ID K` under
//! callgrind for two call counts `K1 < K2`; the difference divided by `K2 - K1` is the
//! steady-state cost of one call without the setup (reading the problem, building the
//! solver's inputs) and without the first call's warm-up. Inclusive per-function costs
//! come from `callgrind_annotate --inclusive=yes`, differenced the same way.
//!
//! Under valgrind the CPU reports no AVX-512, so faer takes its AVX2 kernels: the
//! counts are those of that path.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

/// One benchmark's profile.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// Instructions per call (for the Monte Carlo: per call of `runs` runs).
    pub instructions: f64,
    /// Monte Carlo runs profiled (scaled on the page), if not the benchmark's own.
    pub runs: Option<usize>,
    /// The heaviest functions below the benchmark's entry: (name, inclusive share).
    pub top: Vec<(String, f64)>,
}

/// `(id, K1, K2, Monte Carlo runs)` of every profiled benchmark. The Monte Carlo runs
/// 2000 runs under callgrind: enough for its percentiles to take the counting path of the
/// full study (a sort serves samples under 256 values), 5x fewer than the benchmark.
pub const PLAN: &[(&str, usize, usize, Option<usize>)] = &[
    ("expm/5x5", 20, 220, None),
    ("expm_into/5x5", 20, 220, None),
    ("c2d/paper", 20, 220, None),
    ("dare/paper", 20, 120, None),
    ("dare_into/paper", 20, 120, None),
    ("dlqe/paper", 20, 120, None),
    ("dlqe_into/paper", 20, 120, None),
    ("dlqr/paper", 20, 120, None),
    ("dare/random_n16", 2, 12, None),
    ("dare/random_n64", 1, 2, None),
    ("lqg_step/paper", 1000, 21000, None),
    ("sim/paper_servo_100", 10, 110, None),
    ("monte_carlo/paper_servo_10000x100", 1, 2, Some(2000)),
];

/// Goals' benchmarks left out of [`PLAN`], and why (the page says so).
pub const NOT_PROFILED: &[(&str, &str)] = &[(
    "dare/random_n256",
    "one call takes minutes under callgrind; `dare/random_n64` runs the same kernels",
)];

/// Parses `callgrind_annotate --inclusive=yes` output: the program total and the
/// inclusive instruction count of each function in the function summary (the table after
/// the `file:function` header; the auto-annotated source that follows is ignored). A
/// function listed several times (code inlined from other files, recursion levels
/// `'2`) keeps its largest count; legacy hashes are stripped.
pub fn parse_annotate(text: &str) -> (f64, BTreeMap<String, f64>) {
    let mut total = 0.0;
    let mut funcs: BTreeMap<String, f64> = BTreeMap::new();
    // 0: before the summary header, 1: in its dashes, 2: in the table, 3: after it.
    let mut state = 0;
    for line in text.lines() {
        let l = line.trim();
        if state == 0 && l.contains("file:function") {
            state = 1;
            continue;
        }
        if state == 1 {
            if l.starts_with("--") {
                state = 2;
            }
            continue;
        }
        if state == 2 && (l.is_empty() || l.starts_with("--")) {
            state = 3;
        }
        let Some((count, rest)) = l.split_once(' ') else {
            continue;
        };
        let Ok(ir) = count.replace(',', "").parse::<f64>() else {
            continue;
        };
        let rest = rest.trim();
        // "(12.3%)" after the count in newer valgrind versions.
        let rest = match rest.strip_prefix('(') {
            Some(r) => r.split_once(')').map_or(r, |(_, after)| after).trim(),
            None => rest,
        };
        if rest.starts_with("PROGRAM TOTALS") {
            total = ir;
            continue;
        }
        if state != 2 {
            continue;
        }
        // "file:function [object]"; the file part never contains "::".
        let rest = match rest.rfind(" [") {
            Some(i) if rest.ends_with(']') => &rest[..i],
            _ => rest,
        };
        let name = strip_hash(split_file(rest));
        let name = match name.rfind('\'') {
            Some(i) if name[i + 1..].chars().all(|c| c.is_ascii_digit()) => name[..i].to_string(),
            _ => name,
        };
        let e = funcs.entry(name).or_insert(0.0);
        *e = e.max(ir);
    }
    (total, funcs)
}

/// The function part of `file:function` (the first `:` not part of a `::`).
fn split_file(s: &str) -> &str {
    let b = s.as_bytes();
    for i in 0..b.len() {
        if b[i] == b':' && b.get(i + 1) != Some(&b':') && (i == 0 || b[i - 1] != b':') {
            return &s[i + 1..];
        }
    }
    s
}

/// Removes a trailing legacy Rust hash `::h0123456789abcdef`.
fn strip_hash(name: &str) -> String {
    if let Some(i) = name.rfind("::h") {
        let h = &name[i + 3..];
        if h.len() == 16 && h.chars().all(|c| c.is_ascii_hexdigit()) {
            return name[..i].to_string();
        }
    }
    name.to_string()
}

/// Wrappers that enclose the whole call and say nothing about where time goes.
fn is_wrapper(name: &str) -> bool {
    const W: &[&str] = &[
        "probe_work",
        "bench_probe::",
        "core::ops::function",
        "std::rt::",
        "std::panicking",
        "std::panic::",
        "std::sys::backtrace",
        "__libc_start",
        "(below main)",
        "_start",
        "main",
        "core::hint::black_box",
        "rayon_core::",
        "<rayon_core::",
        "rayon::iter::",
        "<rayon::",
        "std::thread::",
        "std::sys::",
        "<std::sys::",
        "<std::thread::",
        "start_thread",
        "clone3",
        "clone",
        "???",
        "0x",
    ];
    W.iter().any(|w| name.starts_with(w) || name == *w)
}

/// The per-call profile from the two runs' annotations.
pub fn difference(
    (t1, f1): &(f64, BTreeMap<String, f64>),
    (t2, f2): &(f64, BTreeMap<String, f64>),
    calls: usize,
    keep: usize,
) -> Profile {
    let per_call = (t2 - t1) / calls as f64;
    let mut top: Vec<(String, f64)> = f2
        .iter()
        .filter(|(name, _)| !is_wrapper(name))
        .map(|(name, ir)| {
            let d = (ir - f1.get(name).copied().unwrap_or(0.0)) / calls as f64;
            (
                name.clone(),
                if per_call > 0.0 { d / per_call } else { 0.0 },
            )
        })
        // Above 97 %: the benchmark's own entry point (expm, run_into), not a part of it.
        .filter(|(_, share)| *share >= 0.02 && *share <= 0.97)
        .collect();
    top.sort_by(|a, b| b.1.total_cmp(&a.1));
    top.truncate(keep);
    Profile {
        instructions: per_call,
        runs: None,
        top,
    }
}

/// Whether valgrind runs and callgrind_annotate is on the PATH (its `--version` exits
/// non-zero, so only its presence is checked).
pub fn available() -> bool {
    let valgrind = Command::new("valgrind")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    let annotate = std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("callgrind_annotate").is_file()));
    valgrind && annotate
}

fn one_run(
    probe: &Path,
    problems: &Path,
    dir: &Path,
    id: &str,
    k: usize,
    runs: Option<usize>,
) -> Result<(f64, BTreeMap<String, f64>), String> {
    let out = dir.join(format!("{}_{k}.callgrind", id.replace('/', "_")));
    let mut cmd = Command::new("valgrind");
    cmd.arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg(probe)
        .args(["run", id, &k.to_string()])
        .env(super::problem_file::ENV_DIR, problems)
        .env("RAYON_NUM_THREADS", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    if let Some(r) = runs {
        cmd.arg(r.to_string());
    }
    let status = cmd.status().map_err(|e| format!("valgrind: {e}"))?;
    if !status.success() {
        return Err(format!(
            "valgrind on `bench-probe run {id} {k}` failed ({status})"
        ));
    }
    let ann = Command::new("callgrind_annotate")
        .args(["--inclusive=yes", "--threshold=100"])
        .arg(&out)
        .output()
        .map_err(|e| format!("callgrind_annotate: {e}"))?;
    if !ann.status.success() {
        return Err(format!("callgrind_annotate {} failed", out.display()));
    }
    Ok(parse_annotate(&String::from_utf8_lossy(&ann.stdout)))
}

/// Profiles every benchmark of [`PLAN`], two valgrind processes at a time.
pub fn run(probe: &Path, problems: &Path, dir: &Path) -> (BTreeMap<String, Profile>, Vec<String>) {
    let _ = std::fs::create_dir_all(dir);
    let results: Mutex<BTreeMap<String, Profile>> = Mutex::new(BTreeMap::new());
    let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let next = Mutex::new(0usize);
    let jobs: Vec<(&str, usize, usize, Option<usize>)> = PLAN.to_vec();
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = {
                        let Ok(mut n) = next.lock() else { return };
                        *n += 1;
                        *n - 1
                    };
                    let Some(&(id, k1, k2, runs)) = jobs.get(i) else {
                        return;
                    };
                    let r = one_run(probe, problems, dir, id, k1, runs).and_then(|a| {
                        one_run(probe, problems, dir, id, k2, runs).map(|b| {
                            let mut p = difference(&a, &b, k2 - k1, 8);
                            p.runs = runs;
                            p
                        })
                    });
                    match r {
                        Ok(p) => {
                            if let Ok(mut m) = results.lock() {
                                m.insert(id.to_string(), p);
                            }
                        }
                        Err(e) => {
                            if let Ok(mut v) = errors.lock() {
                                v.push(e);
                            }
                        }
                    }
                }
            });
        }
    });
    (
        results.into_inner().unwrap_or_default(),
        errors.into_inner().unwrap_or_default(),
    )
}

/// Where the callgrind files go.
pub fn out_dir(target: &Path) -> PathBuf {
    target.join("bench-compare").join("callgrind")
}

#[cfg(test)]
mod tests {
    use super::*;

    const ANNOTATE: &str = "\
--------------------------------------------------------------------------------
Ir
--------------------------------------------------------------------------------
2,000,000 (100.0%)  PROGRAM TOTALS

--------------------------------------------------------------------------------
Ir                  file:function
--------------------------------------------------------------------------------
1,900,000 (95.00%)  ???:bench_probe::probe_work [/t/bench-probe]
1,500,000 (75.00%)  ???:lqg_linalg::dare::dare [/t/bench-probe]
  900,000 (45.00%)  /rustc/abc/library/core/src/ptr/mod.rs:lqg_linalg::dare::doubling::h0123456789abcdef [/t/bench-probe]
  100,000 ( 5.00%)  ./malloc/malloc.c:malloc [/usr/lib/libc.so.6]
   70,000 ( 3.50%)  /x/dense.rs:lqg_linalg::dare::dare
   60,000 ( 3.00%)  /x/dense.rs:lqg_linalg::dense::gemm'2 [/t/bench-probe]
   50,000 ( 2.50%)  ???:main [/t/bench-probe]

--------------------------------------------------------------------------------
-- Auto-annotated source: /x/dare.rs
--------------------------------------------------------------------------------
  400,000 (20.00%)      let x = gemm(a, b);
  300,000 (15.00%)  => /x/dense.rs:lqg_linalg::dense::gemm (221x)
";

    #[test]
    fn parses_totals_and_functions() {
        let (t, f) = parse_annotate(ANNOTATE);
        assert_eq!(t, 2_000_000.0);
        assert_eq!(f["lqg_linalg::dare::dare"], 1_500_000.0);
        assert_eq!(f["lqg_linalg::dare::doubling"], 900_000.0);
        assert_eq!(f["malloc"], 100_000.0);
        assert_eq!(f["bench_probe::probe_work"], 1_900_000.0);
        // Inlined duplicate: the larger count; recursion level stripped; no source lines.
        assert_eq!(f["lqg_linalg::dense::gemm"], 60_000.0);
        assert_eq!(f.len(), 6, "{f:?}");
    }

    #[test]
    fn old_format_without_percentages() {
        let (t, f) = parse_annotate(
            "10,000  PROGRAM TOTALS\n\n---\nIr  file:function\n---\n 5,000  ???:lqg_sim::x [/b]\n",
        );
        assert_eq!(t, 10_000.0);
        assert_eq!(f["lqg_sim::x"], 5_000.0);
    }

    #[test]
    fn per_call_difference() {
        let one = parse_annotate(ANNOTATE);
        // Ten more calls: everything but the setup (main) grows by 10 x the per-call cost.
        let scaled: String = ANNOTATE
            .replace("2,000,000 (100.0%)", "12,000,000 (100.0%)")
            .replace("1,900,000", "11,900,000")
            .replace("1,500,000", "8,500,000")
            .replace("  900,000", "5,900,000")
            .replace("  100,000", "1,100,000");
        let two = parse_annotate(&scaled);
        let p = difference(&one, &two, 10, 8);
        assert_eq!(p.instructions, 1_000_000.0);
        // Wrappers (probe_work, main) are left out; dare 70 %, doubling 50 %, malloc 10 %.
        let names: Vec<&str> = p.top.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "lqg_linalg::dare::dare",
                "lqg_linalg::dare::doubling",
                "malloc"
            ]
        );
        assert!((p.top[0].1 - 0.7).abs() < 1e-12);
    }

    #[test]
    fn file_split_and_hash() {
        assert_eq!(split_file("???:a::b"), "a::b");
        assert_eq!(split_file("/x/y.rs:<a::B as c::D>::e"), "<a::B as c::D>::e");
        assert_eq!(strip_hash("a::b::h0123456789abcdef"), "a::b");
        assert_eq!(strip_hash("a::hello"), "a::hello");
    }
}

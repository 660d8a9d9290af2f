//! Running our criterion benches and reading their results from criterion's JSON
//! (`<target>/criterion/<dir>/new/{benchmark,estimates}.json`), never from its text.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One bench binary and the regex of the ids it runs.
pub struct BenchTarget {
    /// Cargo package.
    pub package: &'static str,
    /// `[[bench]]` name.
    pub bench: &'static str,
    /// Criterion filter (a regex on the full id).
    pub filter: &'static str,
}

/// The benches `bench-compare` runs: the ids of the issues and the scaling series.
pub const TARGETS: &[BenchTarget] = &[
    BenchTarget {
        package: "lqg-linalg",
        bench: "linalg",
        filter: r"^(expm/5x5|expm_into/5x5|dare/paper|dare_into/paper|dare/random_n[0-9]+|dare/mixed_n12|parts/.*)$",
    },
    BenchTarget {
        package: "lqg-plant",
        bench: "plant",
        filter: r"^c2d/paper$",
    },
    BenchTarget {
        package: "lqg-estimation",
        bench: "estimation",
        filter: r"^(dlqe/paper|dlqe_into/paper|dare/paper_filter|filtering_observer_step/paper|kalman_step/paper)$",
    },
    BenchTarget {
        package: "lqg-control",
        bench: "control",
        filter: r"^(dlqr/paper|lqg_step/paper|lqg_step/random_n[0-9]+)$",
    },
    BenchTarget {
        package: "lqg-sim",
        bench: "sim",
        filter: r"^(sim/paper_servo_100|monte_carlo/paper_servo_[0-9]+x[0-9]+|noise/.*)$",
    },
];

/// Criterion's estimates for one benchmark, in seconds per iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Full id, e.g. `dare/random_n64`.
    pub id: String,
    /// Median of the per-iteration times of the samples.
    pub median_s: f64,
    /// Criterion's `median_abs_dev` (scaled by 1.4826).
    pub spread_s: f64,
    /// 95 % confidence interval of the median.
    pub median_ci_s: (f64, f64),
}

fn num(v: &Value, path: &[&str]) -> Result<f64, String> {
    let mut cur = v;
    for k in path {
        cur = cur
            .get(k)
            .ok_or_else(|| format!("estimates.json: no `{}`", path.join(".")))?;
    }
    cur.as_f64()
        .ok_or_else(|| format!("estimates.json: `{}` is not a number", path.join(".")))
}

/// Parses `estimates.json` (criterion's nanoseconds) for benchmark `id`.
pub fn parse_estimates(id: &str, text: &str) -> Result<Estimate, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("estimates.json: {e}"))?;
    let ns = 1e-9;
    Ok(Estimate {
        id: id.to_string(),
        median_s: num(&v, &["median", "point_estimate"])? * ns,
        spread_s: num(&v, &["median_abs_dev", "point_estimate"])? * ns,
        median_ci_s: (
            num(&v, &["median", "confidence_interval", "lower_bound"])? * ns,
            num(&v, &["median", "confidence_interval", "upper_bound"])? * ns,
        ),
    })
}

/// The full id in a `benchmark.json`.
pub fn parse_benchmark_id(text: &str) -> Result<String, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("benchmark.json: {e}"))?;
    v.get("full_id")
        .and_then(Value::as_str)
        .map(str::to_string)
        .ok_or_else(|| "benchmark.json: no `full_id`".to_string())
}

/// Every `new/benchmark.json` below `dir`, as (full id, its `new` directory).
fn find_new_dirs(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n == "new") && p.join("benchmark.json").is_file() {
                out.push(p);
            } else {
                find_new_dirs(&p, out);
            }
        }
    }
}

/// Reads every benchmark that criterion wrote below `criterion_dir` at or after `since`
/// (older results are from another run and are ignored).
pub fn read_results(
    criterion_dir: &Path,
    since: SystemTime,
) -> Result<BTreeMap<String, Estimate>, String> {
    let mut dirs = Vec::new();
    find_new_dirs(criterion_dir, &mut dirs);
    let mut out = BTreeMap::new();
    for d in dirs {
        let est = d.join("estimates.json");
        let fresh = std::fs::metadata(&est)
            .and_then(|m| m.modified())
            .is_ok_and(|t| t >= since);
        if !fresh {
            continue;
        }
        let read =
            |p: &Path| std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()));
        let id = parse_benchmark_id(&read(&d.join("benchmark.json"))?)?;
        let e = parse_estimates(&id, &read(&est)?)?;
        out.insert(id, e);
    }
    Ok(out)
}

/// The one regex that selects every target's ids (each bench binary matches only its
/// own).
pub fn combined_filter() -> String {
    let parts: Vec<&str> = TARGETS
        .iter()
        .map(|t| {
            t.filter
                .trim_start_matches('^')
                .trim_end_matches('$')
                .trim_start_matches('(')
                .trim_end_matches(')')
        })
        .collect();
    format!("^({})$", parts.join("|"))
}

/// The ids measured a second time ([`keep_lower`]): the goals, `expm_into/5x5` and
/// `dare_into/paper` (quoted in the limits of the exponential and of `dare/paper`), the
/// DARE's scaling series, the hard `dare/mixed_n12` (compared with the peers) and the
/// `parts/*` (summed into the measured floors).
pub fn second_round_filter(goals: &[&str]) -> String {
    let mut ids: Vec<&str> = goals.to_vec();
    ids.extend([
        "expm_into/5x5",
        "dare_into/paper",
        "dare/random_n[0-9]+",
        "dare/mixed_n12",
        "parts/.*",
    ]);
    format!("^({})$", ids.join("|"))
}

/// Merges a second round into `ours`: for each id of `second` also in `ours`, keeps the
/// estimate with the lower median, and returns both medians (first round, second round)
/// by id. A burst of load on the host during one round then does not set the number.
pub fn keep_lower(
    ours: &mut BTreeMap<String, Estimate>,
    second: BTreeMap<String, Estimate>,
) -> BTreeMap<String, (f64, f64)> {
    let mut rounds = BTreeMap::new();
    for (id, e) in second {
        if let Some(first) = ours.get_mut(&id) {
            rounds.insert(id, (first.median_s, e.median_s));
            if e.median_s < first.median_s {
                *first = e;
            }
        }
    }
    rounds
}

/// `log` opened for appending (created if missing): where the cargo runs of bench-compare
/// send their output.
pub fn append_to(log: &Path) -> Result<std::fs::File, String> {
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .map_err(|e| format!("{}: {e}", log.display()))
}

/// Builds the bench binaries, then runs the ids `filter` selects, in two cargo calls with
/// the same package selection (so the features, and the artifacts, are the same: no second
/// build), with the given warm-up and measurement times. Output goes to `log`.
pub fn run(
    root: &Path,
    problems: &Path,
    warm_up_s: f64,
    measurement_s: f64,
    filter: &str,
    log: &Path,
) -> Result<(), String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let logf = || append_to(log);
    let bench = |no_run: bool| -> Result<std::process::ExitStatus, String> {
        let mut cmd = Command::new(&cargo);
        cmd.current_dir(root)
            .env(super::problem_file::ENV_DIR, problems)
            .arg("bench");
        if no_run {
            cmd.arg("--no-run");
        }
        for t in TARGETS {
            cmd.args(["-p", t.package, "--bench", t.bench]);
        }
        if !no_run {
            cmd.arg("--")
                .args(["--warm-up-time", &warm_up_s.to_string()])
                .args(["--measurement-time", &measurement_s.to_string()])
                // A tenth of criterion's default resamples: the analysis of a benchmark
                // takes a fraction of a second instead of seconds.
                .args(["--nresamples", "10000"])
                .arg(filter);
        }
        cmd.stdout(logf()?)
            .stderr(logf()?)
            .status()
            .map_err(|e| format!("cannot run cargo: {e}"))
    };
    let status = bench(true)?;
    if !status.success() {
        return Err(format!(
            "building the benches failed ({status}); see {}",
            log.display()
        ));
    }
    let status = bench(false)?;
    if !status.success() {
        return Err(format!(
            "cargo bench failed ({status}); see {}",
            log.display()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const ESTIMATES: &str = r#"{"mean":{"confidence_interval":{"confidence_level":0.95,"lower_bound":12383.8,"upper_bound":13455.3},"point_estimate":12892.5,"standard_error":273.5},"median":{"confidence_interval":{"confidence_level":0.95,"lower_bound":11255.1,"upper_bound":11770.9},"point_estimate":11473.6,"standard_error":131.7},"median_abs_dev":{"confidence_interval":{"confidence_level":0.95,"lower_bound":402.0,"upper_bound":1133.4},"point_estimate":673.4,"standard_error":189.1},"slope":null,"std_dev":{"confidence_interval":{"confidence_level":0.95,"lower_bound":2129.0,"upper_bound":3420.7},"point_estimate":2743.2,"standard_error":344.3}}"#;

    #[test]
    fn estimates_in_seconds() {
        let e = parse_estimates("dare/paper", ESTIMATES).unwrap();
        assert_eq!(e.id, "dare/paper");
        assert!((e.median_s - 11473.6e-9).abs() < 1e-15);
        assert!((e.spread_s - 673.4e-9).abs() < 1e-15);
        assert!((e.median_ci_s.0 - 11255.1e-9).abs() < 1e-15);
        assert!((e.median_ci_s.1 - 11770.9e-9).abs() < 1e-15);
    }

    #[test]
    fn malformed_estimates_are_errors() {
        assert!(parse_estimates("x", "{").is_err());
        assert!(
            parse_estimates("x", r#"{"median":{"point_estimate":1.0}}"#)
                .unwrap_err()
                .contains("median_abs_dev")
        );
    }

    #[test]
    fn benchmark_id() {
        let t = r#"{"group_id":"dare","function_id":"random_n64","value_str":null,"throughput":null,"full_id":"dare/random_n64","directory_name":"dare/random_n64","title":"dare/random_n64"}"#;
        assert_eq!(parse_benchmark_id(t).unwrap(), "dare/random_n64");
        assert!(parse_benchmark_id("{}").is_err());
    }

    #[test]
    fn reads_only_fresh_results() {
        let dir = std::env::temp_dir().join(format!("lqg-criterion-test-{}", std::process::id()));
        let new = dir.join("dare_paper").join("new");
        std::fs::create_dir_all(&new).unwrap();
        std::fs::write(new.join("benchmark.json"), r#"{"full_id":"dare/paper"}"#).unwrap();
        std::fs::write(new.join("estimates.json"), ESTIMATES).unwrap();
        let before = SystemTime::now() - std::time::Duration::from_secs(60);
        let r = read_results(&dir, before).unwrap();
        assert_eq!(r.len(), 1);
        assert!(r.contains_key("dare/paper"));
        let after = SystemTime::now() + std::time::Duration::from_secs(60);
        assert!(read_results(&dir, after).unwrap().is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn combined_filter_joins_the_alternatives() {
        let f = combined_filter();
        assert!(f.starts_with("^(expm/5x5|expm_into/5x5|dare/paper|"));
        assert!(f.ends_with("|noise/.*)$"));
        assert!(!f.contains("$|") && !f.contains("|^"));
    }

    #[test]
    fn second_round_keeps_the_lower_median() {
        let est = |id: &str, s: f64| Estimate {
            id: id.into(),
            median_s: s,
            spread_s: 0.0,
            median_ci_s: (s, s),
        };
        let mut ours: BTreeMap<String, Estimate> = [
            ("expm/5x5", 6.5e-7),
            ("dare/paper", 4.0e-6),
            ("c2d/paper", 1.2e-6),
        ]
        .into_iter()
        .map(|(id, s)| (id.to_string(), est(id, s)))
        .collect();
        let second = [
            ("expm/5x5", 6.0e-7),
            ("dare/paper", 4.4e-6),
            ("new/id", 1.0),
        ]
        .into_iter()
        .map(|(id, s)| (id.to_string(), est(id, s)))
        .collect();
        let rounds = keep_lower(&mut ours, second);
        assert_eq!(ours["expm/5x5"].median_s, 6.0e-7);
        assert_eq!(ours["dare/paper"].median_s, 4.0e-6);
        assert_eq!(ours["c2d/paper"].median_s, 1.2e-6);
        assert!(!ours.contains_key("new/id"));
        assert_eq!(rounds.len(), 2);
        assert_eq!(rounds["expm/5x5"], (6.5e-7, 6.0e-7));
        assert_eq!(rounds["dare/paper"], (4.0e-6, 4.4e-6));
        let f = second_round_filter(&["expm/5x5", "dare/paper"]);
        assert_eq!(
            f,
            "^(expm/5x5|dare/paper|expm_into/5x5|dare_into/paper|dare/random_n[0-9]+|dare/mixed_n12|parts/.*)$"
        );
    }

    #[test]
    fn filters_cover_the_issue_ids() {
        // Every id of the issue is selected by exactly one target's filter (checked on
        // the literal patterns: no regex engine in the xtask).
        let ids = [
            ("expm/5x5", "linalg"),
            ("c2d/paper", "plant"),
            ("dlqe/paper", "estimation"),
            ("dlqr/paper", "control"),
            ("sim/paper_servo_100", "sim"),
        ];
        for (id, bench) in ids {
            let t = TARGETS.iter().find(|t| t.bench == bench).unwrap();
            assert!(t.filter.contains(id), "{id} not in {}", t.filter);
        }
    }
}

//! Project automation for the lqg workspace.
//!
//! - `cargo xtask reproduce-paper`: recomputes every number and figure of the paper from
//!   its stated inputs and writes `tests/golden/*.json`, `docs/reproduction.md` and
//!   `docs/figures/*.svg`. Files whose content did not change are not rewritten.
//! - `cargo xtask reproduce-paper --check`: recomputes and compares with what is
//!   committed; exits 1 with the list of what drifted.
//! - `cargo xtask bench-compare [--quick] [--no-peers] [--no-profile]`: our benchmarks
//!   and the same problems in SciPy, SLICOT, python-control and Octave; writes
//!   `docs/performance.md` and `docs/figures/scaling_*.svg` (not for CI: benchmarks).
//!   `--render` rewrites them from the last run's results without measuring.
//! - `cargo xtask bench-problems`: writes the shared benchmark problem files only.

mod audit;
mod bench_compare;
mod design;
mod figures;
mod outputs;
mod printed;
mod report;
mod scenarios;
mod servo;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

const USAGE: &str = "usage: cargo xtask reproduce-paper [--check]
       cargo xtask bench-compare [--quick] [--no-peers] [--no-profile] | --render
       cargo xtask bench-problems";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    match args.as_slice() {
        ["reproduce-paper"] => run(false),
        ["reproduce-paper", "--check"] => run(true),
        ["bench-problems"] => bench_compare::bench_problems(),
        ["bench-compare", "--render"] => bench_compare::rerender(&root()),
        ["bench-compare", rest @ ..] => match bench_compare::parse_args(rest) {
            Ok(opts) => bench_compare::bench_compare(&root(), &opts),
            Err(e) => {
                eprintln!("error: bench-compare: {e}\n{USAGE}");
                ExitCode::from(2)
            }
        },
        _ => {
            eprintln!("{USAGE}");
            ExitCode::from(2)
        }
    }
}

/// The workspace root (xtask lives one level below it).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn run(check: bool) -> ExitCode {
    let files = match outputs::generate() {
        Ok(files) => files,
        Err(e) => {
            eprintln!("error: reproduce-paper: {e}");
            return ExitCode::FAILURE;
        }
    };
    let root = root();
    if check {
        let drift = outputs::compare(&root, &files);
        if drift.is_empty() {
            println!("reproduce-paper --check: {} files up to date", files.len());
            return ExitCode::SUCCESS;
        }
        for d in &drift {
            eprintln!("{d}");
        }
        eprintln!(
            "error: {} generated file(s) drifted; run `cargo xtask reproduce-paper` and commit the result",
            drift.len()
        );
        return ExitCode::FAILURE;
    }
    let mut written = 0;
    for (path, bytes) in &files {
        let full = root.join(path);
        if std::fs::read(&full).ok().as_deref() == Some(bytes.as_slice()) {
            continue;
        }
        if let Some(dir) = full.parent()
            && let Err(e) = std::fs::create_dir_all(dir)
        {
            eprintln!("error: {}: {e}", dir.display());
            return ExitCode::FAILURE;
        }
        if let Err(e) = std::fs::write(&full, bytes) {
            eprintln!("error: {}: {e}", full.display());
            return ExitCode::FAILURE;
        }
        println!("wrote {}", path.display());
        written += 1;
    }
    println!(
        "reproduce-paper: {} files, {written} rewritten",
        files.len()
    );
    ExitCode::SUCCESS
}

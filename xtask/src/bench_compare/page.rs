//! `docs/performance.md`, rendered from one run's [`Results`]: every number on the page
//! comes from the struct, so the page is as fresh as the run.

use std::fmt::Write;

use super::flops;
use super::problems::{MC_RUNS, SIM_NORMALS_PER_STEP};
use super::results::{GOALS, MC_ID, Peak, Results, SIM_STEPS, Verdict};
use super::stats::power_fit;

/// The peers in column order: (key, heading).
pub const PEERS: &[(&str, &str)] = &[
    ("scipy", "SciPy"),
    ("slicot", "SLICOT"),
    ("control", "python-control"),
    ("octave", "Octave"),
    ("numpy", "numpy"),
];

/// Orders of the scaling series.
pub const SIZES: [usize; 8] = [4, 8, 16, 32, 64, 128, 256, 400];
/// Smallest order in the exponent fits (below it, fixed costs dominate).
pub const FIT_FROM: usize = 64;

/// Three significant digits with a time unit.
pub fn fmt_time(s: f64) -> String {
    if !s.is_finite() {
        return "–".into();
    }
    let (v, unit) = if s < 1e-6 {
        (s * 1e9, "ns")
    } else if s < 1e-3 {
        (s * 1e6, "µs")
    } else if s < 1.0 {
        (s * 1e3, "ms")
    } else {
        (s, "s")
    };
    format!("{} {unit}", sig3(v))
}

/// Three significant digits, no exponent (for values from 0.001 to 999 999).
pub fn sig3(v: f64) -> String {
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// A count with k / M / G.
pub fn fmt_count(x: f64) -> String {
    if !x.is_finite() {
        return "–".into();
    }
    let a = x.abs();
    if a >= 1e9 {
        format!("{} G", sig3(x / 1e9))
    } else if a >= 1e6 {
        format!("{} M", sig3(x / 1e6))
    } else if a >= 1e4 {
        format!("{} k", sig3(x / 1e3))
    } else if a == a.round() {
        format!("{x:.0}")
    } else {
        sig3(x)
    }
}

/// A ratio: two significant digits and "×".
pub fn fmt_ratio(r: f64) -> String {
    if r >= 10.0 {
        format!("{r:.0}×")
    } else if r >= 1.0 {
        format!("{r:.1}×")
    } else {
        format!("{r:.2}×")
    }
}

fn pct(f: f64) -> String {
    if f >= 0.1 {
        format!("{:.0} %", 100.0 * f)
    } else if f >= 0.001 {
        format!("{:.1} %", 100.0 * f)
    } else {
        format!("{:.2} %", 100.0 * f)
    }
}

/// How much slower than a quiet host (see `Peak::swing` and `Peak::shortfall`) the run's
/// peaks may read before the page says the host was not quiet.
const QUIET_MARGIN: f64 = 0.05;

/// What the peaks say about the verdicts: the one-thread peak before and after the
/// criterion run, and the best recorded on this machine by earlier runs (a host busy for
/// the whole run lowers both alike). With the larger of the swing and the shortfall at
/// most [`QUIET_MARGIN`], that the host was quiet (or, without a record, that only a swing
/// would have shown); above it, which verdicts lie within that margin of their limit (a
/// median taken on a busy core can be that much slower, so those verdicts are not settled
/// by the run). `None` without the measurement before.
fn host_state(
    peak: Option<&Peak>,
    verdicts: &[Verdict],
    rounds: &std::collections::BTreeMap<String, (f64, f64)>,
) -> Option<String> {
    let p = peak?;
    // The goal whose two criterion rounds disagree most: a burst of load inside the run,
    // which the peaks before and after it do not see.
    let burst = verdicts
        .iter()
        .filter_map(|v| {
            let (a, b) = rounds.get(v.goal.id)?;
            Some((v.goal.id, a.max(*b) / a.min(*b) - 1.0))
        })
        .filter(|(_, gap)| *gap > QUIET_MARGIN)
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(id, gap)| {
            format!(
                "the two rounds of `{id}` differ by {:.0} %: other processes took the core during the run (each goal keeps the lower of its two medians)",
                100.0 * gap
            )
        });
    let before = p.faer_one_before?;
    let mut head = format!(
        "Host state: faer's one-thread peak read {} GFlop/s before the benchmarks and {} after them",
        sig3(before),
        sig3(p.faer_one)
    );
    match &p.recorded_best {
        Some((best, date)) => {
            let _ = write!(
                head,
                "; the best recorded on this machine is {} ({date})",
                sig3(*best)
            );
        }
        None => head.push_str("; no earlier run recorded a peak on this machine"),
    }
    let margin = p.swing().max(p.shortfall());
    if margin <= QUIET_MARGIN {
        if let Some(burst) = burst {
            return Some(format!(
                "{head}. Both within {:.0} %, but {burst}.",
                100.0 * QUIET_MARGIN
            ));
        }
        let verdict = if p.recorded_best.is_some() {
            "the host was quiet"
        } else {
            "but with no record to compare with, a host busy for the whole run would not show here"
        };
        return Some(format!(
            "{head}. All within {:.0} %: {verdict}.",
            100.0 * QUIET_MARGIN
        ));
    }
    let close: Vec<String> = verdicts
        .iter()
        .filter(|v| {
            v.speedup_needed()
                .is_some_and(|x| (x - 1.0).abs() <= margin)
        })
        .map(|v| format!("`{}`", v.goal.id))
        .collect();
    let which = if close.is_empty() {
        "none of the verdicts lies that close to its limit".to_string()
    } else {
        format!(
            "so the verdicts within that of their limit are not settled by this run: {}",
            close.join(", ")
        )
    };
    let burst = burst.map(|b| format!(" Also, {b}.")).unwrap_or_default();
    Some(format!(
        "{head}. The host was not quiet (other processes took the core): the peaks read up to {:.0} % low, {which}.{burst}",
        100.0 * margin
    ))
}

/// The ids of the "our benchmarks" table, in order.
fn our_ids(r: &Results) -> Vec<String> {
    let mut ids: Vec<String> = [
        "expm/5x5",
        "expm_into/5x5",
        "c2d/paper",
        "dare/paper",
        "dare_into/paper",
        "dare/paper_filter",
        "dlqe/paper",
        "dlqe_into/paper",
        "dlqr/paper",
        "lqg_step/paper",
        "filtering_observer_step/paper",
        "kalman_step/paper",
        "sim/paper_servo_100",
        MC_ID,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for n in SIZES {
        ids.push(format!("dare/random_n{n}"));
    }
    ids.push(MIXED_BENCH.to_string());
    for n in SIZES {
        ids.push(format!("lqg_step/random_n{n}"));
    }
    ids.retain(|id| r.ours.contains_key(id));
    ids
}

/// The bench id of the hard DARE (`problems::MIXED_ID`).
const MIXED_BENCH: &str = "dare/mixed_n12";

/// The accuracy line of `dare/mixed_n12`: the relative Frobenius errors of X against the
/// problem's closed form, ours (`bench-probe info`) and each peer's that reported one.
fn mixed_errors(r: &Results) -> Option<String> {
    let info = r.info.get(MIXED_BENCH)?;
    let ours = info.get("error")?.as_f64()?;
    let method = info
        .get("method")
        .and_then(serde_json::Value::as_str)
        .unwrap_or("?");
    let peers = r.peers.iter().filter(|p| p.id == MIXED_BENCH);
    let parts: Vec<String> = std::iter::once(format!("ours {ours:.1e} (`{method}`)"))
        .chain(peers.filter_map(|p| match (&p.error, &p.skipped) {
            (Some(e), _) => Some(format!("{} {e:.1e}", p.peer)),
            (None, Some(why)) => Some(format!("{} failed ({why})", p.peer)),
            (None, None) => None,
        }))
        .collect();
    Some(format!(
        "Accuracy on `{MIXED_BENCH}` (twelve scalar DAREs of magnitudes 1e-8 to 1e8 mixed by a reflection, whose X is known in closed form; see `xtask/src/bench_compare/problems.rs`), relative Frobenius error of X: {}.",
        parts.join(", ")
    ))
}

fn verdict_word(v: &Verdict) -> &'static str {
    match v.met {
        Some(true) => "**met**",
        Some(false) => "**not met**",
        None => "not measured",
    }
}

/// The peer that times the reference implementation of a `parts/*` id (LAPACK through
/// SciPy, OpenBLAS's product through numpy), if one did.
fn reference_peer(r: &Results, id: &str) -> Option<&'static str> {
    ["scipy", "numpy"]
        .into_iter()
        .find(|peer| r.peer(id, peer).is_some_and(|p| p.median_s.is_some()))
}

fn peer_cell(r: &Results, id: &str, peer: &str) -> String {
    let Some(p) = r.peer(id, peer) else {
        return "–".into();
    };
    let Some(m) = p.median_s else {
        return "skipped".into();
    };
    let spread = p
        .spread_s
        .map(|s| format!(" ±{:.0} %", 100.0 * s / m))
        .unwrap_or_default();
    match r.median(id) {
        Some(ours) => format!("{}{spread} ({})", fmt_time(m), fmt_ratio(m / ours)),
        None => format!("{}{spread}", fmt_time(m)),
    }
}

/// `floor` as a share of the goal's `limit`: either what the goal is below (`what` alone),
/// or what it leaves for `rest`.
fn share_of_goal(floor: f64, limit: f64, what: &str, rest: &str) -> String {
    if floor >= limit {
        format!(
            "{} of the goal: the goal is below what {what} alone take",
            pct(floor / limit)
        )
    } else {
        format!(
            "{} of the goal, leaving {} for {rest}",
            pct(floor / limit),
            fmt_time(limit - floor)
        )
    }
}

/// The time the normals of a closed-loop benchmark take alone at the measured rate of
/// rand_distr's ziggurat (`noise/standard_normal_ziggurat_x1000`, a tight loop of
/// 1000 draws), against the goal `limit` (seconds).
fn sampling_floor(out: &mut String, r: &Results, id: &str, limit: f64) {
    let Some(zig) = r.ours.get("noise/standard_normal_ziggurat_x1000") else {
        return;
    };
    let per_draw = zig.median_s / 1000.0;
    let steps = if id == MC_ID {
        (MC_RUNS * SIM_STEPS) as f64
    } else {
        SIM_STEPS as f64
    };
    let threads = r.threads(id) as f64;
    let draws = steps * SIM_NORMALS_PER_STEP as f64;
    let floor = draws * per_draw / threads;
    let verdict = share_of_goal(floor, limit, "the normals", "everything else");
    let _ = writeln!(
        out,
        "  - Normal sampling: {} draws a call ({SIM_NORMALS_PER_STEP} a step) at {:.2} ns a draw{} take {} alone, {verdict}.",
        fmt_count(draws),
        per_draw * 1e9,
        if threads > 1.0 {
            format!(" on {threads} threads")
        } else {
            String::new()
        },
        fmt_time(floor),
    );
}

/// The parts timed inside a goal's floor part, quoted under the floor: for `dare/paper`,
/// the closed-loop eigenvalues and the allocation of X and K that
/// `parts/dare_paper_without_newton` includes.
fn within_the_floor(out: &mut String, r: &Results, id: &str) {
    if id != "dare/paper" {
        return;
    }
    let (Some(eig), Some(alloc)) = (
        r.median("parts/eigenvalues_paper"),
        r.median("parts/alloc_dare_paper"),
    ) else {
        return;
    };
    let reference = reference_peer(r, "parts/eigenvalues_paper")
        .and_then(|peer| r.peer("parts/eigenvalues_paper", peer)?.median_s)
        .map(|m| format!(" (LAPACK on the same matrix: {})", fmt_time(m)))
        .unwrap_or_default();
    let _ = writeln!(
        out,
        "  - Within that part, timed alone: the closed-loop eigenvalues (the public `eigenvalues` on the solution's A − BK: its input checks, the fixed-size Francis QR the solver runs, and the returned vector), `parts/eigenvalues_paper` {}{reference}, and the allocation of the returned X and K, `parts/alloc_dare_paper` {}; the doubling steps, the residual evaluation and the checks take the rest.",
        fmt_time(eig),
        fmt_time(alloc),
    );
}

/// The arithmetic of goal `id`'s call that its floor's `parts` (and the order-`n`
/// `kernels`, when counted) do not cover: the call's flop model (`flops.rs`, a count of
/// what the algorithm needs at the least) less the model's flops of the eigenvalue parts
/// and of the kernels, as `(flops, rate, seconds at that rate)`, at the fastest one-thread
/// rate measured in the run (GFlop/s): the matmul peak, or a `parts/matmul_n*` product
/// if one ran faster. The call's kernels are smaller (4 x 4 arrays, products with `m` or
/// `r` columns, triangular solves) and do not reach the large products' rate (the parts
/// and goals tables show theirs), so this is a lower bound on the time that work takes.
/// `None` without a flop model, a peak, or any work left.
fn rest_at_peak(
    r: &Results,
    id: &str,
    parts: &[&str],
    kernels: Option<(usize, flops::Kernels)>,
) -> Option<(f64, f64, f64)> {
    let total = r.flops(id)?;
    let peak = r
        .ours
        .keys()
        .filter_map(|k| {
            let n = k.strip_prefix("parts/matmul_n")?.parse().ok()?;
            Some(flops::gemm(n, n, n) / r.median(k)? / 1e9)
        })
        .fold(r.peak.as_ref()?.one_core(), f64::max);
    let mut covered = kernels.map_or(0.0, |(n, k)| k.flops(n));
    for part in parts {
        if part.starts_with("parts/eigenvalues_") {
            covered += flops::eigenvalues(r.info_usize(id, "n")?);
        } else if part.ends_with("_without_newton") {
            // The same call with the doubling's result evaluated once.
            let once = flops::Refinement {
                smith_steps: 0,
                residual_evaluations: 1,
            };
            covered += flops::dare(
                r.info_usize(id, "n")?,
                r.info_usize(id, "m")?,
                r.info_usize(id, "iterations")?,
                r.info_usize(id, "low_rank_steps")?,
                once,
            );
        }
    }
    let rest = total - covered;
    (rest > 0.0 && peak > 0.0).then(|| (rest, peak, rest / (peak * 1e9)))
}

/// The `parts/*` ids summed into each goal's measured floor: (goal, parts, what they are).
const FLOOR_PARTS: &[(&str, &[&str], &str)] = &[
    (
        "expm/5x5",
        &["parts/alloc_expm_5x5"],
        "the allocation of the returned 5 × 5 faer `Mat` (glibc's aligned-allocation path)",
    ),
    (
        "dare/paper",
        &["parts/dare_paper_without_newton"],
        "the call without its Newton step (the same call with `DareParams::max_refinement_steps` = 0, a strict subset of its work: the same transformation and doubling steps, one residual evaluation, the closed-loop eigenvalues and the returned X and K)",
    ),
    (
        "dare/random_n64",
        &["parts/eigenvalues_n64"],
        "the closed-loop eigenvalues the solution reports (the public `eigenvalues` on the solution's A − BK)",
    ),
    (
        "dare/random_n256",
        &["parts/eigenvalues_n256"],
        "the closed-loop eigenvalues the solution reports (the public `eigenvalues` on the solution's A − BK)",
    ),
];

/// The measured floor of a goal's call: the `parts/*` it cannot avoid, timed alone, plus
/// for the large DAREs the order-`n` kernels it certainly runs (`flops::certain_kernels`:
/// products, LU factorizations, LU solves), each at its time alone at that order
/// (`parts/matmul_n{n}`, `parts/lu_n{n}`, `parts/solve_n{n}`), plus the call's other
/// arithmetic at the measured one-thread peak ([`rest_at_peak`]).
fn measured_floor(out: &mut String, r: &Results, id: &str, limit: f64) {
    let Some((_, parts, what)) = FLOOR_PARTS.iter().find(|(g, _, _)| *g == id) else {
        return;
    };
    let times: Option<Vec<f64>> = parts.iter().map(|p| r.median(p)).collect();
    let Some(times) = times else {
        return;
    };
    let mut floor: f64 = times.iter().sum();
    let named: Vec<String> = parts
        .iter()
        .zip(&times)
        .map(|(p, t)| {
            let reference = reference_peer(r, p)
                .and_then(|peer| r.peer(p, peer)?.median_s)
                .map(|m| format!(" (LAPACK on the same matrix: {})", fmt_time(m)))
                .unwrap_or_default();
            format!("`{p}` {}{reference}", fmt_time(*t))
        })
        .collect();
    let mut text = format!("{what}: {}", named.join(" + "));
    let kernels = || {
        let n = r.info_usize(id, "n").filter(|&n| n >= 64)?;
        let steps = r.info_usize(id, "iterations")?;
        let woodbury = r.info_usize(id, "low_rank_steps")?;
        let refinement = r.refinement(id)?;
        let time = |part: &str| r.median(&format!("parts/{part}_n{n}"));
        Some((
            n,
            steps,
            refinement,
            flops::certain_kernels(steps, woodbury, refinement),
            [time("matmul")?, time("lu")?, time("solve")?],
        ))
    };
    let kernels = kernels();
    let rest = rest_at_peak(r, id, parts, kernels.as_ref().map(|k| (k.0, k.3)));
    floor += rest.map_or(0.0, |(_, _, t)| t);
    let mut alternative = None;
    if let Some((n, steps, refinement, k, [t_mul, t_lu, t_solve])) = kernels {
        let t = k.products * t_mul + k.lus as f64 * t_lu + k.solves as f64 * t_solve;
        floor += t;
        let rate = |flops: f64, t: f64| sig3(flops / t / 1e9);
        text.push_str(&format!(
            "; and the order-{n} kernels the call certainly runs (`flops::certain_kernels`: the updates of H and A in each of the {steps} doubling steps, W = I + GH, its LU and the solve for A in each general one, G's update in each general one but the last, and the products of the {} residual evaluation(s) and {} Smith step(s)), each timed alone: {} products (`parts/matmul_n{n}`, {} each, {} GFlop/s; a symmetric one counts a half), {} LU factorization(s) (`parts/lu_n{n}`, {}, {} GFlop/s) and {} solve(s) with {n} right-hand sides (`parts/solve_n{n}`, {}, {} GFlop/s): {}",
            refinement.residual_evaluations,
            refinement.smith_steps,
            k.products,
            fmt_time(t_mul),
            rate(flops::gemm(n, n, n), t_mul),
            k.lus,
            fmt_time(t_lu),
            rate(flops::lu(n), t_lu),
            k.solves,
            fmt_time(t_solve),
            rate(flops::lu_solve(n, n), t_solve),
            fmt_time(t)
        ));
        // The same kernels by OpenBLAS: where one is faster, the floor with the faster
        // implementation of each is lower than ours.
        let reference = |part: &str| {
            let id = format!("parts/{part}_n{n}");
            r.peer(&id, reference_peer(r, &id)?)?.median_s
        };
        if let (Some(o_mul), Some(o_lu), Some(o_solve)) =
            (reference("matmul"), reference("lu"), reference("solve"))
        {
            let best = k.products * t_mul.min(o_mul)
                + k.lus as f64 * t_lu.min(o_lu)
                + k.solves as f64 * t_solve.min(o_solve);
            let verdict = share_of_goal(
                floor - t + best,
                limit,
                "these parts",
                "the rest of the call",
            );
            let faster = if best < t {
                format!(
                    "With the faster of the two for each kernel they take {}, and the floor is {} ({verdict}).",
                    fmt_time(best),
                    fmt_time(floor - t + best),
                )
            } else {
                "Ours are the faster for each kernel.".into()
            };
            alternative = Some(format!(
                " The same kernels by OpenBLAS on the same matrices (through numpy's and SciPy's wrappers, their overhead included): product {}, LU {}, solve {}. {faster}",
                fmt_time(o_mul),
                fmt_time(o_lu),
                fmt_time(o_solve),
            ));
        }
    }
    if let Some((flops, peak, t)) = rest {
        text.push_str(&format!(
            "; and the rest of the call's arithmetic in the flop model (`flops.rs`: {} flops that the parts above do not cover, such as {}) at the fastest one-thread rate measured here, {} GFlop/s (that of the large matrix products, above what the call's smaller kernels reach): {}",
            fmt_count(flops),
            if id.starts_with("expm") {
                "the Padé approximant's products and its solve"
            } else if parts.iter().any(|p| p.ends_with("_without_newton")) {
                "the Newton step's Smith steps and its residual evaluation"
            } else if kernels.is_some() {
                "the products with the factors of G in the Woodbury steps and with the m columns of B, and the transformation"
            } else {
                "the doubling steps, the Newton step and the residual evaluations"
            },
            sig3(peak),
            fmt_time(t)
        ));
    }
    let verdict = share_of_goal(floor, limit, "these parts", "the rest of the call");
    // The parts are a subset of the call's work: a floor above the call's own median
    // means they were timed in a slower moment (load), and the floor is not to be read.
    let noisy = match r.median(id) {
        Some(call) if floor > call => format!(
            " **This floor is above the call's own median ({}): its parts were timed while other processes slowed them (see the host state); rerun before reading it.**",
            fmt_time(call)
        ),
        _ => String::new(),
    };
    let _ = writeln!(
        out,
        "  - Measured floor, {text}. Together {}, {verdict}.{}{noisy}",
        fmt_time(floor),
        alternative.unwrap_or_default()
    );
    within_the_floor(out, r, id);
}

/// A goal whose work also runs without allocating, quoted in its limits.
struct AllocationFree {
    /// The goal's id.
    goal: &'static str,
    /// The allocation-free call's id.
    into: &'static str,
    /// What that call is.
    what: &'static str,
    /// What the goal's call returns (and allocates), and the subject of "add(s)".
    returns: (&'static str, &'static str),
    /// The part that times the returned storage alone, and what it covers.
    alloc_part: (&'static str, &'static str),
}

const ALLOCATION_FREE: [AllocationFree; 2] = [
    AllocationFree {
        goal: "expm/5x5",
        into: "expm_into/5x5",
        what: "the same exponential into a preallocated matrix",
        returns: ("matrix", "the allocation adds"),
        alloc_part: ("parts/alloc_expm_5x5", ""),
    },
    AllocationFree {
        goal: "dare/paper",
        into: "dare_into/paper",
        what: "the same solve into an earlier solution's storage",
        returns: ("X, K and eigenvalues", "the allocations add"),
        alloc_part: ("parts/alloc_dare_paper", "X and K "),
    },
];

fn limits(out: &mut String, r: &Results, v: &Verdict) {
    let id = v.goal.id;
    let (Some(m), Some(l)) = (v.median_s, v.limit_s) else {
        return;
    };
    let _ = writeln!(
        out,
        "- **`{id}`** ({}, goal {}): needs {} less time.",
        fmt_time(m),
        fmt_time(l),
        fmt_ratio(m / l)
    );
    if let (Some(f), Some((g, frac))) = (r.flops(id), r.rate(id)) {
        let peak = r
            .peak
            .as_ref()
            .map(|p| p.cores(r.threads(id)))
            .unwrap_or(f64::NAN);
        let cores = if r.threads(id) > 1 {
            format!("the measured {}-thread", r.threads(id))
        } else {
            "the measured one-thread".into()
        };
        let floor = f / (peak * 1e9);
        let verdict = if floor > l {
            "more than the goal allows: it needs fewer flops (a cheaper algorithm, or exploiting the symmetry of the iterates), not faster kernels".to_string()
        } else if l / floor < 1.5 {
            format!(
                "only {} below the goal: it needs kernels at nearly the peak and nothing else; fewer flops (exploiting the symmetry of the iterates, fewer steps) are the surer way",
                fmt_ratio(l / floor)
            )
        } else if frac < 0.1 {
            format!(
                "{} below the goal: the time goes to work that is not floating-point arithmetic (call and loop overhead, small-kernel dispatch, checks, allocation; see the profile)",
                fmt_ratio(l / floor)
            )
        } else {
            format!(
                "{} below the goal: kernels running nearer the peak can reach it",
                fmt_ratio(l / floor)
            )
        };
        let _ = writeln!(
            out,
            "  - Flops: about {} a call (model, `flops.rs`), so {} GFlop/s, {} of {cores} peak ({} GFlop/s). At that peak the flops alone take {}, {verdict}.",
            fmt_count(f),
            sig3(g),
            pct(frac),
            sig3(peak),
            fmt_time(floor),
        );
    }
    if let Some(p) = r.profiles.get(id) {
        let (scale, note) = match p.runs {
            Some(runs) => (
                10_000.0 / runs as f64,
                format!(" (profiled with {runs} runs, scaled to 10 000)"),
            ),
            None => (1.0, String::new()),
        };
        let ins = p.instructions * scale;
        let per_ns = ins / (m * 1e9) / r.threads(id) as f64;
        let _ = write!(
            out,
            "  - Profile (callgrind): {} instructions a call{note}, {} per nanosecond of the median (instructions per cycle × GHz){}",
            fmt_count(ins),
            sig3(per_ns),
            if r.threads(id) > 1 { " per core" } else { "" }
        );
        if id == MC_ID || id == "sim/paper_servo_100" {
            let steps = if id == MC_ID {
                10_000.0 * SIM_STEPS as f64
            } else {
                SIM_STEPS as f64
            };
            let _ = write!(out, ", {} a closed-loop step", fmt_count(ins / steps));
        }
        if p.top.is_empty() {
            let _ = writeln!(out, ".");
        } else {
            let top: Vec<String> = p
                .top
                .iter()
                .map(|(f, s)| format!("`{}` {:.0} %", short_name(f), 100.0 * s))
                .collect();
            let _ = writeln!(out, "; inclusive: {}.", top.join(", "));
        }
    }
    if id == MC_ID || id == "sim/paper_servo_100" {
        sampling_floor(out, r, id, l);
    }
    measured_floor(out, r, id, l);
    if let Some(a) = ALLOCATION_FREE.iter().find(|a| a.goal == id)
        && let Some(into) = r.median(a.into)
    {
        let (part, covers) = a.alloc_part;
        let alone = match r.median(part) {
            Some(t) if t > m - into => format!(
                " ({covers}{} timed alone: in the call it overlaps the kernel)",
                fmt_time(t)
            ),
            Some(t) => format!(" ({covers}{} timed alone)", fmt_time(t)),
            None => String::new(),
        };
        let _ = writeln!(
            out,
            "  - Without the returned {}: `{}` ({}, no allocation) takes {}, {} of the goal; {} {} to the call{alone}.",
            a.returns.0,
            a.into,
            a.what,
            fmt_time(into),
            pct(into / l),
            a.returns.1,
            fmt_time(m - into),
        );
    }
    if let Some((_, why)) = super::profile::NOT_PROFILED.iter().find(|(i, _)| *i == id)
        && !r.profiles.is_empty()
    {
        let _ = writeln!(out, "  - Profile: not run ({why}).");
    }
    if let Some(a) = r.allocs.get(id) {
        let _ = writeln!(
            out,
            "  - Allocations: {} a call ({} bytes).",
            fmt_count(a.allocations),
            fmt_count(a.bytes)
        );
    }
    if let Some(info) = r.info.get(id) {
        let get = |k: &str| info.get(k).and_then(|v| v.as_u64());
        if let (Some(it), Some(rs)) = (get("iterations"), get("refinement_steps")) {
            let form = match get("low_rank_steps") {
                Some(w) if w > 0 => format!(" ({w} in Woodbury form)"),
                _ => String::new(),
            };
            // Without a Newton step tried (one evaluation, no Smith step) there is nothing
            // to add; a tried step whose correction was negligible ran Smith steps but no
            // evaluation.
            let work = match (get("smith_steps"), get("residual_evaluations")) {
                (Some(sm), Some(ev)) if sm > 0 || ev > 1 => {
                    format!(" ({sm} Smith steps in the refinement, {ev} residual evaluations)")
                }
                _ => String::new(),
            };
            let _ = writeln!(
                out,
                "  - Solver: {it} doubling steps{form} and {rs} Newton step(s){work} on this problem."
            );
        }
        if let (Some(d), Some(s)) = (get("pade_degree"), get("squarings")) {
            let _ = writeln!(out, "  - Solver: Padé degree {d}, {s} squarings.");
        }
    }
}

/// Shortens a demangled Rust path for the page: `<T as Trait>::f` becomes `T::f`,
/// generic arguments and `<impl T>` blocks are dropped, and a path longer than three
/// segments keeps its crate and its last two segments.
pub fn short_name(name: &str) -> String {
    let mut s = name.to_string();
    // <A as B>::rest -> A::rest
    if s.starts_with('<')
        && let Some(k) = matching(&s, 0)
    {
        let inner = &s[1..k];
        if let Some((ty, _)) = inner.split_once(" as ") {
            s = format!("{ty}{}", &s[k + 1..]);
        }
    }
    // Drop generic arguments: `<` right after an identifier opens them.
    let mut out = String::new();
    let b: Vec<char> = s.chars().collect();
    let mut i = 0;
    while i < b.len() {
        if b[i] == '<' && i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_') {
            let mut depth = 0;
            while i < b.len() {
                match b[i] {
                    '<' => depth += 1,
                    '>' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
                i += 1;
            }
        } else {
            out.push(b[i]);
        }
        i += 1;
    }
    // `<impl a::b::T>` -> `T`.
    while let Some(p) = out.find("<impl ") {
        let Some(end) = out[p..].find('>') else { break };
        let ty = out[p + 6..p + end]
            .rsplit("::")
            .next()
            .unwrap_or("")
            .to_string();
        out.replace_range(p..p + end + 1, &ty);
    }
    let segs: Vec<&str> = out.split("::").collect();
    let out = if segs.len() > 3 {
        format!(
            "{}::{}::{}",
            segs[0],
            segs[segs.len() - 2],
            segs[segs.len() - 1]
        )
    } else {
        out
    };
    out.replace('`', "'")
}

/// The index of the `>` closing the `<` at `open`.
fn matching(s: &str, open: usize) -> Option<usize> {
    let mut depth = 0;
    for (i, c) in s.char_indices().skip(open) {
        match c {
            '<' => depth += 1,
            '>' => {
                depth -= 1;
                if depth == 0 {
                    return Some(i);
                }
            }
            _ => {}
        }
    }
    None
}

fn scaling(out: &mut String, r: &Results) {
    let series = |prefix: &str, peer: Option<&str>| -> Vec<(f64, f64)> {
        SIZES
            .iter()
            .filter_map(|&n| {
                let id = format!("{prefix}{n}");
                let t = match peer {
                    None => r.median(&id),
                    Some(p) => r.peer(&id, p).and_then(|t| t.median_s),
                };
                t.map(|t| (n as f64, t))
            })
            .collect()
    };
    let fit = |pts: &[(f64, f64)]| {
        power_fit(pts, FIT_FROM as f64)
            .map(|f| format!("n^{:.2}", f.exponent))
            .unwrap_or_else(|| "–".into())
    };
    let cols: [(&str, &str, Option<&str>); 7] = [
        ("DARE, ours", "dare/random_n", None),
        ("DARE, SciPy", "dare/random_n", Some("scipy")),
        ("DARE, SLICOT", "dare/random_n", Some("slicot")),
        ("step, ours", "lqg_step/random_n", None),
        ("step, numpy", "lqg_step/random_n", Some("numpy")),
        ("step, SciPy", "lqg_step/random_n", Some("scipy")),
        ("step, SLICOT", "lqg_step/random_n", Some("slicot")),
    ];
    let _ = writeln!(
        out,
        "| n | {} | DARE steps (doubling + Newton) |",
        cols.map(|c| c.0).join(" | ")
    );
    let _ = writeln!(out, "|---|{}---|", "---|".repeat(cols.len()));
    for n in SIZES {
        let cells: Vec<String> = cols
            .iter()
            .map(|(_, prefix, peer)| {
                let id = format!("{prefix}{n}");
                match peer {
                    None => r.median(&id).map(fmt_time),
                    Some(p) => r.peer(&id, p).and_then(|t| t.median_s).map(fmt_time),
                }
                .unwrap_or_else(|| "–".into())
            })
            .collect();
        let steps = r
            .info
            .get(&format!("dare/random_n{n}"))
            .and_then(|i| {
                Some(format!(
                    "{} + {}",
                    i.get("iterations")?,
                    i.get("refinement_steps")?
                ))
            })
            .unwrap_or_else(|| "–".into());
        let _ = writeln!(out, "| {n} | {} | {steps} |", cells.join(" | "));
    }
    let fits: Vec<String> = cols
        .iter()
        .map(|(_, prefix, peer)| fit(&series(prefix, *peer)))
        .collect();
    let _ = writeln!(out, "| fit, n ≥ {FIT_FROM} | {} | |\n", fits.join(" | "));
}

/// The whole page.
pub fn render(r: &Results) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "# Performance\n");
    let _ = writeln!(
        o,
        "Generated by `cargo xtask bench-compare` on {} in {:.1} minutes; every number on this page comes from that run. Do not edit: rerun the command (it must not run in CI).{}\n",
        r.date,
        r.duration_s / 60.0,
        if r.quick {
            " **Quick mode (`--quick`): shortened measurements for a smoke test; the numbers are not reliable.**"
        } else {
            ""
        }
    );

    let _ = writeln!(o, "## Machine and method\n");
    let m = &r.machine;
    let _ = writeln!(
        o,
        "- Machine: {}, {} logical cores{}, {:.1} GiB; {}.",
        m.cpu,
        m.cores,
        if m.simd.is_empty() {
            String::new()
        } else {
            format!(" ({})", m.simd.join(", "))
        },
        m.memory_gib,
        m.os
    );
    let _ = writeln!(
        o,
        "- Load average (1 min) during the run: {:.2} to {:.2}, mean {:.2} ({} samples). Another process loading the cores shows here.",
        r.load.min, r.load.max, r.load.mean, r.load.samples
    );
    let versions: Vec<String> = r.versions.iter().map(|(k, v)| format!("{k} {v}")).collect();
    let _ = writeln!(o, "- Versions: {}.", versions.join(", "));
    let _ = writeln!(
        o,
        "- Ours: criterion, warm-up {} s, measurement {} s per benchmark; median of the samples' per-iteration times and spread = criterion's median absolute deviation (× 1.4826), read from `target/criterion/*/new/estimates.json`. One thread (faer `Par::Seq`), except the Monte Carlo on rayon's pool ({} threads).",
        r.criterion_times.0, r.criterion_times.1, r.mc_threads
    );
    if !r.rounds.is_empty() {
        let _ = writeln!(
            o,
            "- Two rounds: the goals, `expm_into/5x5`, `dare_into/paper`, the DARE's scaling series (`dare/random_n*`), `dare/mixed_n12` and the `parts/*` ran a second time after the peers, minutes after the first round; each is quoted with the lower of its two medians, so that a burst of load during one round does not set its number (the goals table lists both rounds)."
        );
    }
    let _ = writeln!(
        o,
        "- Peers: the same matrices, read from the same problem files (`cargo xtask bench-problems`, one generator with fixed seeds; the paper's problems from `lqg_plant::Helicopter`), timed in-process (Python `time.perf_counter` loops, Octave `tic`/`toc`), median of the repeats and the same scaled MAD; one BLAS thread (`OPENBLAS_NUM_THREADS=1` and the like). The Python peers run in a venv outside the repository{}.",
        match &r.venv {
            Some(v) => format!(
                " (`{}`, {} in {:.0} s)",
                v.python.display(),
                v.how,
                v.seconds
            ),
            None => String::new(),
        }
    );
    if let Some(p) = &r.peak {
        let _ = writeln!(
            o,
            "- Peak (measured, 2048 × 2048 matmul): faer {} GFlop/s on one thread{}, {} GFlop/s on two threads{}. The fractions of peak below use the fastest one-thread rate ({} GFlop/s), and for the Monte Carlo the two-thread rate (or the one-thread rate if the two threads measured less: the cores were busy).",
            sig3(p.faer_one),
            p.faer_one_before
                .map(|b| format!(" after the benchmarks ({} before them)", sig3(b)))
                .unwrap_or_default(),
            sig3(p.faer_two),
            p.numpy_one
                .map(|g| format!(", numpy (its BLAS) {} GFlop/s on one thread", sig3(g)))
                .unwrap_or_default(),
            sig3(p.one_core())
        );
    }
    for n in &r.notes {
        let _ = writeln!(o, "- Note: {n}");
    }
    let _ = writeln!(o);

    let _ = writeln!(o, "## Goals\n");
    let _ = writeln!(o, "| id | goal | limit | median | rounds | verdict |");
    let _ = writeln!(o, "|---|---|---|---|---|---|");
    let verdicts = r.verdicts();
    let host = host_state(r.peak.as_ref(), &verdicts, &r.rounds);
    for v in &verdicts {
        let median = v
            .median_s
            .map(|s| {
                if let super::results::Target::PerStep(steps, _) = v.goal.target {
                    format!("{} ({} a step)", fmt_time(s), fmt_time(s / steps as f64))
                } else {
                    fmt_time(s)
                }
            })
            .unwrap_or_else(|| "–".into());
        let _ = writeln!(
            o,
            "| `{}` | {} | {} | {} | {} | {}{} |",
            v.goal.id,
            v.goal.text,
            v.limit_s.map(fmt_time).unwrap_or_else(|| "–".into()),
            median,
            r.rounds
                .get(v.goal.id)
                .map(|(a, b)| format!("{}, {}", fmt_time(*a), fmt_time(*b)))
                .unwrap_or_else(|| "–".into()),
            verdict_word(v),
            match (v.met, v.speedup_needed()) {
                (Some(false), Some(x)) => format!(" (needs {})", fmt_ratio(x)),
                (Some(true), Some(x)) => format!(" ({:.0} % of the limit)", 100.0 * x),
                _ => String::new(),
            }
        );
    }
    let met = verdicts.iter().filter(|v| v.met == Some(true)).count();
    let _ = writeln!(o, "\n{met} of {} goals met.\n", GOALS.len());
    if let Some(line) = host {
        let _ = writeln!(o, "{line}\n");
    }

    let _ = writeln!(o, "## Our benchmarks\n");
    let _ = writeln!(
        o,
        "Flops: the model of `xtask/src/bench_compare/flops.rs` with the step counts the solvers reported on these problems; % of peak against the measured matmul peak. Instructions: callgrind, per call; allocations: a counting allocator, per call (`bench-probe`).\n"
    );
    let _ = writeln!(
        o,
        "| id | median | spread | flops | GFlop/s | % of peak | instructions | allocations |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|---|");
    for id in our_ids(r) {
        let e = &r.ours[&id];
        let (g, f) = r
            .rate(&id)
            .map(|(g, f)| (sig3(g), pct(f)))
            .unwrap_or(("–".into(), "–".into()));
        let ins = r
            .profiles
            .get(&id)
            .map(|p| fmt_count(p.instructions * p.runs.map_or(1.0, |k| 10_000.0 / k as f64)))
            .unwrap_or_else(|| "–".into());
        let al = r
            .allocs
            .get(&id)
            .map(|a| fmt_count(a.allocations))
            .unwrap_or_else(|| "–".into());
        let _ = writeln!(
            o,
            "| `{id}` | {} | ±{:.1} % | {} | {g} | {f} | {ins} | {al} |",
            fmt_time(e.median_s),
            100.0 * e.spread_s / e.median_s,
            r.flops(&id).map(fmt_count).unwrap_or_else(|| "–".into()),
        );
    }
    if our_ids(r)
        .iter()
        .any(|id| r.rate(id).is_some_and(|(_, f)| f > 1.0))
    {
        let _ = writeln!(
            o,
            "\nA fraction above 100 % means the flop model counts more than the solver did on this problem (e.g. fewer or cheaper steps than modelled) or the peak was measured while other processes slowed it (see the load average)."
        );
    }
    let noise: Vec<&String> = r.ours.keys().filter(|k| k.starts_with("noise/")).collect();
    if !noise.is_empty() {
        let _ = writeln!(o, "\nNormal sampling in lqg-sim (1000 draws a call):\n");
        let _ = writeln!(o, "| sampler | ns a draw |");
        let _ = writeln!(o, "|---|---|");
        for k in noise {
            let _ = writeln!(
                o,
                "| `{}` | {:.2} |",
                k.trim_start_matches("noise/"),
                r.ours[k].median_s * 1e9 / 1000.0
            );
        }
    }
    let parts: Vec<&String> = r.ours.keys().filter(|k| k.starts_with("parts/")).collect();
    if !parts.is_empty() {
        let _ = writeln!(
            o,
            "\nWork the goals' calls cannot avoid, timed alone (`parts/*`; summed into the measured floors below):\n"
        );
        let _ = writeln!(
            o,
            "The reference column: LAPACK and OpenBLAS on the same matrices (through SciPy's and numpy's wrappers, whose overhead is included; what each ran is listed under the peers), with in parentheses its time over ours.\n"
        );
        let _ = writeln!(o, "| id | median | spread | reference |");
        let _ = writeln!(o, "|---|---|---|---|");
        for k in parts {
            let e = &r.ours[k];
            let _ = writeln!(
                o,
                "| `{k}` | {} | ±{:.1} % | {} |",
                fmt_time(e.median_s),
                100.0 * e.spread_s / e.median_s,
                reference_peer(r, k).map_or_else(|| "–".into(), |peer| peer_cell(r, k, peer))
            );
        }
    }
    let _ = writeln!(o);

    let _ = writeln!(o, "## Peers\n");
    let _ = writeln!(
        o,
        "Each cell: the peer's median, its spread, and in parentheses the peer's time over ours (above 1×: we are faster). `–`: not timed for this id; `skipped`: the peer failed or is missing (see the notes).\n"
    );
    let _ = writeln!(
        o,
        "| id | ours | {} |",
        PEERS.iter().map(|p| p.1).collect::<Vec<_>>().join(" | ")
    );
    let _ = writeln!(o, "|---|---|{}", "---|".repeat(PEERS.len()));
    let mut peer_ids: Vec<String> = Vec::new();
    for id in our_ids(r) {
        if r.peers.iter().any(|p| p.id == id) && !id.starts_with("lqg_step/random") {
            peer_ids.push(id);
        }
    }
    for id in &peer_ids {
        let cells: Vec<String> = PEERS.iter().map(|(k, _)| peer_cell(r, id, k)).collect();
        let _ = writeln!(
            o,
            "| `{id}` | {} | {} |",
            r.median(id).map(fmt_time).unwrap_or_else(|| "–".into()),
            cells.join(" | ")
        );
    }
    let _ = writeln!(o, "\nWhat each peer ran:\n");
    let mut whats: Vec<(String, String)> = Vec::new();
    for p in &r.peers {
        let key = (p.peer.clone(), p.what.clone());
        if !whats.contains(&key) {
            whats.push(key);
        }
    }
    for (peer, what) in &whats {
        let ids: Vec<String> = r
            .peers
            .iter()
            .filter(|p| &p.peer == peer && &p.what == what)
            .map(|p| format!("`{}`", p.id))
            .collect();
        let ids = if ids.len() > 4 {
            format!("{} and {} more", ids[..3].join(", "), ids.len() - 3)
        } else {
            ids.join(", ")
        };
        let _ = writeln!(o, "- {peer}: {what} ({ids})");
    }
    let skipped: Vec<String> = r
        .peers
        .iter()
        .filter_map(|p| {
            p.skipped
                .as_ref()
                .map(|s| format!("{} on `{}`: {s}", p.peer, p.id))
        })
        .collect();
    if !skipped.is_empty() {
        let _ = writeln!(o, "\nSkipped:\n");
        for s in skipped {
            let _ = writeln!(o, "- {s}");
        }
    }
    let checks: Vec<String> = r
        .peers
        .iter()
        .filter_map(|p| {
            p.check
                .map(|c| format!("{} on `{}`: {c:.1e}", p.peer, p.id))
        })
        .collect();
    if !checks.is_empty() {
        let _ = writeln!(
            o,
            "\nRelative DARE residuals of the peers' solutions (a sanity check that they solved the same problem): {}.",
            checks.join("; ")
        );
    }
    if let Some(line) = mixed_errors(r) {
        let _ = writeln!(o, "\n{line}");
    }
    let _ = writeln!(o);

    let _ = writeln!(o, "## Scaling\n");
    let _ = writeln!(
        o,
        "Random stabilizable systems (`random_n{{N}}`: m = p = max(1, n/4), fixed seeds), the DARE and one closed-loop LQG step (the controller of eqs. 12-13, 19 with gains designed for each system), ours against SciPy and SLICOT, and for the step also a hand-written numpy step. Exponents: least-squares fit of log t against log n for n ≥ {FIT_FROM}.\n"
    );
    let _ = writeln!(o, "![DARE scaling](figures/scaling_dare.svg)\n");
    let _ = writeln!(o, "![LQG step scaling](figures/scaling_step.svg)\n");
    scaling(&mut o, r);

    let _ = writeln!(o, "## What limits each goal not met (measured)\n");
    let unmet: Vec<&Verdict> = verdicts.iter().filter(|v| v.met == Some(false)).collect();
    if unmet.is_empty() {
        let _ = writeln!(o, "Every measured goal is met.\n");
    } else {
        let _ = writeln!(
            o,
            "From this run: the flop model against the measured peak, callgrind's instruction count and inclusive per-function shares (valgrind hides AVX-512, so faer runs its AVX2 kernels there), the counting allocator, and what the solver did.\n"
        );
        for v in unmet {
            limits(&mut o, r, v);
        }
        let _ = writeln!(o);
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench_compare::results::tests::sample;

    #[test]
    fn formats() {
        assert_eq!(fmt_time(1.53e-6), "1.53 µs");
        assert_eq!(fmt_time(24.5e-9), "24.5 ns");
        assert_eq!(fmt_time(0.0969), "96.9 ms");
        assert_eq!(fmt_time(1.2), "1.20 s");
        assert_eq!(fmt_time(f64::NAN), "–");
        assert_eq!(fmt_count(160_000.0), "160 k");
        assert_eq!(fmt_count(2.5e6), "2.50 M");
        assert_eq!(fmt_count(40.0), "40");
        assert_eq!(fmt_count(0.5), "0.500");
        assert_eq!(fmt_ratio(35.2), "35×");
        assert_eq!(fmt_ratio(1.26), "1.3×");
        assert_eq!(fmt_ratio(0.456), "0.46×");
    }

    #[test]
    fn host_state_names_the_verdicts_within_the_peak_margin() {
        // The sample's medians over their limits: dlqr 19/18 (5.6 % over), sim 39/40
        // (2.5 % under), lqg_step 24/20, dlqe 14/18 (20-22 % away), the rest further.
        let mut r = sample();
        let line = |r: &Results| host_state(r.peak.as_ref(), &r.verdicts(), &r.rounds);
        // 31 then 30 GFlop/s: a 3.2 % swing, no record.
        let quiet = line(&r).unwrap();
        assert!(quiet.contains("31.0 GFlop/s before") && quiet.contains("30.0 after"));
        assert!(quiet.contains("no earlier run recorded"), "{quiet}");
        assert!(
            quiet.ends_with("a host busy for the whole run would not show here."),
            "{quiet}"
        );
        let mut set = |before: f64, best: Option<f64>| {
            let p = r.peak.as_mut().unwrap();
            p.faer_one_before = Some(before);
            p.recorded_best = best.map(|b| (b, "2026-12-17".to_string()));
            line(&r).unwrap()
        };
        // 33 then 30: a 9.1 % swing, which covers dlqr and sim only.
        let busy = set(33.0, None);
        assert!(busy.contains("up to 9 % low"), "{busy}");
        assert!(
            busy.ends_with("`dlqr/paper`, `sim/paper_servo_100`."),
            "{busy}"
        );
        // 31 then 30, but 34 recorded earlier: the whole run read 8.8 % low.
        let slow = set(31.0, Some(34.0));
        assert!(slow.contains("the best recorded on this machine is 34.0 (2026-12-17)"));
        assert!(
            slow.ends_with("`dlqr/paper`, `sim/paper_servo_100`."),
            "{slow}"
        );
        // A record below the run's peaks changes nothing.
        assert!(set(31.0, Some(29.0)).ends_with("the host was quiet."));

        // 40 then 30: 25 %, which also covers lqg_step and dlqe.
        let busier = set(40.0, None);
        for id in [
            "lqg_step/paper",
            "dlqe/paper",
            "dlqr/paper",
            "sim/paper_servo_100",
        ] {
            assert!(busier.contains(&format!("`{id}`")), "{id}: {busier}");
        }
        assert!(!busier.contains("`expm/5x5`") && !busier.contains("`dare/paper`"));
        // Peaks that agree, but two rounds 80 % apart: not quiet.
        let mut q = sample();
        q.rounds.insert("dlqe/paper".into(), (9e-6, 5e-6));
        q.rounds.insert("dare/paper".into(), (12e-6, 12.1e-6));
        let burst = line(&q).unwrap();
        assert!(
            burst.ends_with("Both within 5 %, but the two rounds of `dlqe/paper` differ by 80 %: other processes took the core during the run (each goal keeps the lower of its two medians)."),
            "{burst}"
        );
        // Far from every limit.
        let mut far = sample();
        far.ours.clear();
        far.peak.as_mut().unwrap().faer_one_before = Some(40.0);
        let none = line(&far).unwrap();
        assert!(
            none.ends_with("none of the verdicts lies that close to its limit."),
            "{none}"
        );
        // No measurement before the run: no line.
        far.peak.as_mut().unwrap().faer_one_before = None;
        assert_eq!(line(&far), None);
    }

    #[test]
    fn expm_limit_quotes_the_allocation_free_call() {
        let mut r = sample();
        let line = |r: &Results| {
            render(r)
                .lines()
                .find(|l| l.contains("Without the returned matrix"))
                .map(str::to_string)
        };
        assert_eq!(line(&r), None, "no expm_into/5x5 median, no line");
        r.ours.insert(
            "expm_into/5x5".into(),
            crate::bench_compare::results::tests::est("expm_into/5x5", 1.2e-6),
        );
        let l = line(&r).unwrap();
        // The sample's expm/5x5 takes 1.5 us against a 0.5 us goal.
        assert!(l.contains("takes 1.20 µs, 240 % of the goal"), "{l}");
        assert!(
            l.ends_with("the allocation adds 300 ns to the call."),
            "{l}"
        );
        r.ours.insert(
            "parts/alloc_expm_5x5".into(),
            crate::bench_compare::results::tests::est("parts/alloc_expm_5x5", 4e-7),
        );
        let l = line(&r).unwrap();
        assert!(
            l.ends_with(
                "adds 300 ns to the call (400 ns timed alone: in the call it overlaps the kernel)."
            ),
            "{l}"
        );
    }

    #[test]
    fn dare_limit_quotes_the_allocation_free_call() {
        let mut r = sample();
        let line = |r: &Results| {
            render(r)
                .lines()
                .find(|l| l.contains("Without the returned X"))
                .map(str::to_string)
        };
        assert_eq!(line(&r), None, "no dare_into/paper median, no line");
        r.ours.insert(
            "dare_into/paper".into(),
            crate::bench_compare::results::tests::est("dare_into/paper", 11.5e-6),
        );
        r.ours.insert(
            "parts/alloc_dare_paper".into(),
            crate::bench_compare::results::tests::est("parts/alloc_dare_paper", 2e-7),
        );
        let l = line(&r).unwrap();
        // The sample's dare/paper takes 12 us against a 2 us goal: 500 ns of allocation,
        // more than X and K alone take.
        assert!(
            l.starts_with("  - Without the returned X, K and eigenvalues: `dare_into/paper` (the same solve into an earlier solution's storage, no allocation) takes 11.5 µs, 575 % of the goal"),
            "{l}"
        );
        assert!(
            l.ends_with("the allocations add 500 ns to the call (X and K 200 ns timed alone)."),
            "{l}"
        );
    }

    #[test]
    fn page_has_every_goal_and_section() {
        let r = sample();
        let p = render(&r);
        for g in GOALS {
            assert!(
                p.contains(&format!("| `{}` | {}", g.id, g.text)),
                "{}",
                g.id
            );
        }
        for s in [
            "## Machine and method",
            "## Goals",
            "## Our benchmarks",
            "## Peers",
            "## Scaling",
            "## What limits each goal not met (measured)",
        ] {
            assert!(p.contains(s), "{s}");
        }
        assert!(p.contains("Test CPU, 2 logical cores (avx2), 24.0 GiB; Test OS."));
        assert!(p.contains("2026-12-13"));
        assert!(p.contains("Note: Octave not installed: skipped"));
        assert!(p.contains("slicot on `dare/random_n64`: slycot not installed"));
        // dare/paper: SciPy 420 us against our 12 us is 35x.
        assert!(p.contains("420 µs ±5 % (35×)"));
        // Limits of dare/paper (not met: 12 us against 2 us).
        assert!(p.contains("- **`dare/paper`** (12.0 µs, goal 2.00 µs): needs 6.0× less time."));
        assert!(p.contains("Allocations: 40 a call (6000 bytes)."));
        // The Monte Carlo's normals alone: 6 M draws at 3.6 ns on 2 threads.
        assert!(
            p.contains("Normal sampling: 6.00 M draws a call (6 a step) at 3.60 ns a draw on 2 threads take 10.8 ms alone, 72 % of the goal, leaving 4.20 ms for everything else."),
            "{p}"
        );
        assert!(p.contains("`lqg_linalg::dare::doubling` 55 %"));
        assert!(p.contains(
            "Solver: 8 doubling steps and 1 Newton step(s) (5 Smith steps in the refinement, 2 residual evaluations)"
        ));
        assert!(p.contains(
            "Solver: 7 doubling steps (2 in Woodbury form) and 0 Newton step(s) on this problem."
        ));
        // Met goals have no limits entry.
        assert!(!p.contains("- **`dlqe/paper`**"));
        assert!(p.contains("2 of 9 goals met."));
        // Exponent fits: ours t = 1e-8 n^3, SciPy 3e-8 n^3, numpy step flat.
        assert!(p.contains("| fit, n ≥ 64 | n^3.00 | n^3.00 | – | n^2.00 | n^0.00 | – | – | |"));
        assert!(p.contains("| 64 | 2.62 ms |") && p.contains("| 7 + 0 |"));
    }

    /// The sample with the order-64 parts (eigenvalues 300 us, products at 40 GFlop/s,
    /// LU 16 us, solve 25 us) and `extra`.
    fn sample_with_parts(extra: &[(&str, f64)]) -> Results {
        let mut r = sample();
        let n64 = [
            ("parts/eigenvalues_n64", 0.3e-3),
            // 2 * 64^3 flops in 13.1072 us: 40 GFlop/s.
            ("parts/matmul_n64", 2.0 * 64f64.powi(3) / 40e9),
            ("parts/lu_n64", 16e-6),
            ("parts/solve_n64", 25e-6),
        ];
        for &(id, t) in n64.iter().chain(extra) {
            r.ours
                .insert(id.into(), crate::bench_compare::results::tests::est(id, t));
        }
        r
    }

    #[test]
    fn measured_floors_sum_the_parts() {
        let mut r = sample_with_parts(&[
            ("parts/dare_paper_without_newton", 1.9e-6),
            ("parts/eigenvalues_paper", 1.2e-6),
            ("parts/alloc_dare_paper", 0.3e-6),
        ]);
        let p = render(&r);
        // dare/paper: the call without Newton, 1.9 us, and the Newton step's arithmetic
        // at the peak (40 GFlop/s, the sample's numpy and its order-64 product): the
        // model with 5 Smith steps and 2 residuals (320 and 312 flops each at n = 4)
        // less the model with one residual, 1912 flops in 47.8 ns.
        assert!(
            p.contains("`parts/dare_paper_without_newton` 1.90 µs; and the rest of the call's arithmetic in the flop model (`flops.rs`: 1912 flops that the parts above do not cover, such as the Newton step's Smith steps and its residual evaluation) at the fastest one-thread rate measured here, 40.0 GFlop/s (that of the large matrix products, above what the call's smaller kernels reach): 47.8 ns. Together 1.95 µs, 97 % of the goal, leaving 52.2 ns for the rest of the call."),
            "{p}"
        );
        assert!(
            p.contains("`parts/eigenvalues_paper` 1.20 µs, and the allocation of the returned X and K, `parts/alloc_dare_paper` 300 ns; the doubling steps"),
            "{p}"
        );
        // n = 64, 7 steps (2 Woodbury), one evaluation: 7 * 2.5 + 5 + 4 * 1.5 + 1.5 = 30
        // products of 13.1 us (393 us), 5 LUs of 16 us (80 us) and 9 solves of 25 us
        // (225 us): 698 us, plus 300 us of eigenvalues, plus the model's other flops at
        // 40 GFlop/s: 26.71 M (86.69 n^3 of doubling, 4.875 n^3 of residual, 10 n^3 of
        // eigenvalues and 83.3 k of transformation) less the eigenvalues (2.62 M) and the
        // kernels (21.32 M), 2.77 M in 69.2 us.
        assert!(p.contains("each timed alone: 30 products (`parts/matmul_n64`, 13.1 µs each, 40.0 GFlop/s; a symmetric one counts a half), 5 LU factorization(s) (`parts/lu_n64`, 16.0 µs, 10.9 GFlop/s) and 9 solve(s) with 64 right-hand sides (`parts/solve_n64`, 25.0 µs, 21.0 GFlop/s): 698 µs; and the rest of the call's arithmetic in the flop model (`flops.rs`: 2.77 M flops that the parts above do not cover, such as the products with the factors of G in the Woodbury steps and with the m columns of B, and the transformation) at the fastest one-thread rate measured here, 40.0 GFlop/s (that of the large matrix products, above what the call's smaller kernels reach): 69.2 µs. Together 1.07 ms, 107 % of the goal: the goal is below what these parts alone take."), "{p}");
        assert!(p.contains("| `parts/matmul_n64` | 13.1 µs |"), "{p}");
        // expm/5x5 has no part timed in the sample: no floor line.
        assert!(!p.contains("returned 5 × 5 faer `Mat`"));
        // Sets part `id` to `t` seconds and renders.
        let mut with = |id: &str, t: f64| {
            let est = crate::bench_compare::results::tests::est(id, t);
            r.ours.insert(id.into(), est);
            render(&r)
        };
        // Parts above the goal: 2.2 us + 47.8 ns against 2 us.
        let p = with("parts/dare_paper_without_newton", 2.2e-6);
        assert!(
            p.contains("Together 2.25 µs, 112 % of the goal: the goal is below what these parts alone take."),
            "{p}"
        );
        assert!(
            !p.contains("This floor is above the call's own median"),
            "{p}"
        );
        // A floor above the call itself (the sample's dare/paper takes 12 us): flagged.
        let p = with("parts/dare_paper_without_newton", 13e-6);
        assert!(
            p.contains("Together 13.0 µs, 652 % of the goal: the goal is below what these parts alone take. **This floor is above the call's own median (12.0 µs): its parts were timed while other processes slowed them (see the host state); rerun before reading it.**"),
            "{p}"
        );
        // The exponential: the allocation alone and its 1333 model flops at the peak.
        let p = with("parts/alloc_expm_5x5", 0.4e-6);
        assert!(
            p.contains("`parts/alloc_expm_5x5` 400 ns; and the rest of the call's arithmetic in the flop model (`flops.rs`: 1333 flops that the parts above do not cover, such as the Padé approximant's products and its solve) at the fastest one-thread rate measured here, 40.0 GFlop/s (that of the large matrix products, above what the call's smaller kernels reach): 33.3 ns. Together 433 ns, 87 % of the goal, leaving 66.7 ns for the rest of the call."),
            "{p}"
        );
    }

    /// LAPACK / OpenBLAS references of the parts: quoted in the parts table and the floor,
    /// and the floor with the faster implementation of each kernel.
    #[test]
    fn measured_floors_quote_the_lapack_references() {
        let mut r = sample_with_parts(&[]);
        let peer = |id: &str, peer: &str, s: f64| crate::bench_compare::peers::PeerTiming {
            id: id.into(),
            peer: peer.into(),
            what: format!("{peer} reference"),
            median_s: Some(s),
            spread_s: Some(0.0),
            skipped: None,
            check: None,
            error: None,
        };
        r.peers.extend([
            peer("parts/eigenvalues_n64", "scipy", 0.6e-3),
            peer("parts/matmul_n64", "numpy", 15e-6),
            peer("parts/lu_n64", "scipy", 30e-6),
            peer("parts/solve_n64", "scipy", 20e-6),
        ]);
        let p = render(&r);
        assert!(
            p.contains("`parts/eigenvalues_n64` 300 µs (LAPACK on the same matrix: 600 µs)"),
            "{p}"
        );
        assert!(
            p.contains("| `parts/lu_n64` | 16.0 µs | ±2.0 % | 30.0 µs ±0 % (1.9×) |"),
            "{p}"
        );
        // Ours for the products (13.1 us) and LUs, OpenBLAS for the 9 solves (20 us):
        // 393 + 80 + 180 = 653 us, and with the eigenvalues and the rest at the peak
        // (69.2 us) 1.02 ms.
        let mut slow = r.clone();
        for p in slow.peers.iter_mut().filter(|p| p.id == "parts/solve_n64") {
            p.median_s = Some(30e-6);
        }
        // With OpenBLAS slower for every kernel, no second floor.
        assert!(render(&slow).contains("solve 30.0 µs. Ours are the faster for each kernel."));
        assert!(
            p.contains("69.2 µs. Together 1.07 ms, 107 % of the goal: the goal is below what these parts alone take. The same kernels by OpenBLAS on the same matrices (through numpy's and SciPy's wrappers, their overhead included): product 15.0 µs, LU 30.0 µs, solve 20.0 µs. With the faster of the two for each kernel they take 653 µs, and the floor is 1.02 ms (102 % of the goal: the goal is below what these parts alone take)."),
            "{p}"
        );
    }

    /// The two criterion rounds: both medians in the goals table, and the rule stated.
    /// The hard DARE's accuracy line: ours from `bench-probe info`, each peer's error or
    /// why it failed, in that order; no line without our number.
    #[test]
    fn mixed_problem_errors_are_quoted() {
        let mut r = sample();
        assert!(!render(&r).contains("Accuracy on `dare/mixed_n12`"));
        r.info.insert(
            MIXED_BENCH.into(),
            serde_json::json!({"error": 2.4e-15, "method": "GeneralizedSchur"}),
        );
        let peer = |name: &str, error: Option<f64>, skipped: Option<&str>| {
            crate::bench_compare::peers::PeerTiming {
                id: MIXED_BENCH.into(),
                peer: name.into(),
                what: String::new(),
                median_s: error.map(|_| 1e-4),
                spread_s: None,
                skipped: skipped.map(str::to_string),
                check: None,
                error,
            }
        };
        r.peers.extend([
            peer("scipy", Some(8.5e-7), None),
            peer("slicot", None, Some("SB02OD: info 3")),
        ]);
        let p = render(&r);
        assert!(
            p.contains("relative Frobenius error of X: ours 2.4e-15 (`GeneralizedSchur`), scipy 8.5e-7, slicot failed (SB02OD: info 3)."),
            "{p}"
        );
        assert_eq!(
            MIXED_BENCH,
            format!("dare/{}", super::super::problems::MIXED_ID)
        );
    }

    #[test]
    fn goals_table_shows_both_rounds() {
        let mut r = sample();
        let p = render(&r);
        assert!(!p.contains("- Two rounds:"));
        assert!(
            p.contains("| `dare/paper` | ≤ 2 µs | 2.00 µs | 12.0 µs | – |"),
            "{p}"
        );
        r.rounds.insert("dare/paper".into(), (12e-6, 13.5e-6));
        let p = render(&r);
        assert!(p.contains("- Two rounds:"));
        assert!(
            p.contains(
                "| `dare/paper` | ≤ 2 µs | 2.00 µs | 12.0 µs | 12.0 µs, 13.5 µs | **not met**"
            ),
            "{p}"
        );
    }

    #[test]
    fn short_names() {
        assert_eq!(
            short_name(
                "<lqg_estimation::filtering::FilteringObserver as lqg_estimation::observer::Observer>::correct"
            ),
            "lqg_estimation::FilteringObserver::correct"
        );
        assert_eq!(
            short_name("lqg_control::lqg::Lqg<O>::step"),
            "lqg_control::Lqg::step"
        );
        assert_eq!(
            short_name(
                "faer::linalg::solvers::<impl faer::mat::generic::Mat<faer::mat::matref::Ref<C>>>::eigenvalues"
            ),
            "faer::Mat::eigenvalues"
        );
        assert_eq!(
            short_name("faer::linalg::evd::schur::real_schur::multishift_qr"),
            "faer::real_schur::multishift_qr"
        );
        assert_eq!(short_name("calloc"), "calloc");
    }

    #[test]
    fn quick_mode_is_flagged() {
        let mut r = sample();
        r.quick = true;
        assert!(render(&r).contains("Quick mode"));
    }
}

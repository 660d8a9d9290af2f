"""Peer timings for `cargo xtask bench-compare`: the problems of our criterion benches,
read from the same JSON files, solved by SciPy, SLICOT (through slycot), python-control
and plain numpy, timed in-process with time.perf_counter loops.

Usage (the xtask runs this with its own venv and one BLAS thread):
    python scripts/peers/bench_peers.py --problems DIR --out FILE.json [--quick]

Each result: {"id", "peer", "what", "median_s", "spread_s", "repeats", "loops"} with
spread_s the median absolute deviation scaled by 1.4826 (as criterion's), per call; or
{"id", "peer", "what", "skipped": reason}. Problem layout: xtask/src/bench_compare/problems.rs.
"""
import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
import traceback

import numpy as np
import scipy
import scipy.linalg as sla
from scipy.linalg import lapack
import scipy.signal as ssig

try:
    import slycot
    HAVE_SLYCOT = True
except Exception:  # pragma: no cover - reported as a skip
    HAVE_SLYCOT = False

try:
    import control
    HAVE_CONTROL = True
except Exception:  # pragma: no cover
    HAVE_CONTROL = False

SIZES = [4, 8, 16, 32, 64, 128, 256, 400]
# Ids of the issue that python-control is timed on (the scaling runs only SciPy and SLICOT).
CONTROL_DARE_SIZES = [16, 64, 256]


def load(d, name):
    with open(os.path.join(d, name + ".json")) as f:
        return json.load(f)


def m(x):
    return np.array(x, dtype=float)


def measure(fn, target=0.05, repeats=9, max_total=2.0, per=1):
    """Median and scaled MAD of the per-call time of fn, in seconds (divided by `per`,
    the number of benchmark units one call does)."""
    t0 = time.perf_counter()
    fn()  # warm-up, and a first estimate
    one = time.perf_counter() - t0
    if one < 0.5:
        fn()
        t0 = time.perf_counter()
        fn()
        one = time.perf_counter() - t0
    loops = max(1, int(target / max(one, 1e-9)))
    per_rep = one * loops
    reps = repeats if per_rep * repeats <= max_total else max(3, int(max_total / per_rep))
    times = []
    if one >= 1.0:
        # Seconds a call (SciPy's DARE at n = 400): the first call is a sample too.
        times.append(one / per)
        reps -= 1
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(loops):
            fn()
        times.append((time.perf_counter() - t0) / loops / per)
    med = statistics.median(times)
    mad = 1.4826 * statistics.median([abs(t - med) for t in times])
    return {"median_s": med, "spread_s": mad, "repeats": reps, "loops": loops}


def dare_residual(A, B, Q, R, X):
    N = A.T @ X @ B
    W = R + B.T @ X @ B
    res = A.T @ X @ A - X - N @ np.linalg.solve(W, N.T) + Q
    return float(np.linalg.norm(res) / max(np.linalg.norm(X), 1e-300))


class Runner:
    def __init__(self, quick):
        self.results = []
        self.quick = quick

    def time(self, id_, peer, what, fn, check=None, error=None, **kw):
        if self.quick:
            kw.setdefault("repeats", 3)
            kw.setdefault("max_total", 0.3)
        try:
            r = measure(fn, **kw)
            r.update({"id": id_, "peer": peer, "what": what})
            if check is not None:
                r["check"] = check()
            if error is not None:
                r["error"] = error()
            self.results.append(r)
            print("  %-36s %-15s %12.3e s" % (id_, peer, r["median_s"]), file=sys.stderr)
        except Exception as e:  # a failing peer is reported, not fatal
            self.skip(id_, peer, what, "%s: %s" % (type(e).__name__, str(e).splitlines()[0] if str(e) else ""))

    def skip(self, id_, peer, what, reason):
        self.results.append({"id": id_, "peer": peer, "what": what, "skipped": reason})
        print("  %-36s %-15s skipped: %s" % (id_, peer, reason), file=sys.stderr)


def slicot_dare(A, B, Q, R):
    n, mm = B.shape
    return slycot.sb02od(n, mm, A, B, Q, R, "D")[0]


def lqg_stepper(F, G, C, M, L, ff, y, r):
    """One step of the LQG servo, as lqg-control's Lqg::step. Fed the same measurement
    over and over (as the criterion bench is), the controller alone need not be stable:
    its state may grow to inf/NaN, at no cost on x86 (growth makes no subnormals) and
    exactly as in our bench; numpy's overflow warnings are silenced."""
    xbar = np.zeros(F.shape[0])
    nr = ff @ r

    def step():
        nonlocal xbar
        with np.errstate(all="ignore"):
            return _step()

    def _step():
        nonlocal xbar
        xhat = xbar + M @ (y - C @ xbar)
        u = nr - L @ xhat
        xbar = F @ xhat + G @ u
        return u

    return step


def closed_loop(F, G, C, M, L, ff):
    """The LQG loop of lqg-sim as one state-space system: state [x; xbar], input
    [w; v; r], output [y; u] (see problems.rs for the step)."""
    n, p = F.shape[0], C.shape[0]
    nr = ff.shape[1]
    I = np.eye(n)
    Mc = M @ C
    GL = G @ L
    A = np.block([[F - GL @ Mc, -GL @ (I - Mc)], [F @ Mc - GL @ Mc, (F - GL) @ (I - Mc)]])
    B = np.block([[-GL @ M, I, G @ ff], [F @ M - GL @ M, np.zeros((n, n)), G @ ff]])
    Cc = np.block([[C, np.zeros((p, n))], [-L @ Mc, -L @ (I - Mc)]])
    D = np.block([[np.eye(p), np.zeros((p, n)), np.zeros((p, nr))],
                  [-L @ M, np.zeros((L.shape[0], n)), ff]])
    return A, B, Cc, D


def controller_system(F, G, C, M, L, ff):
    """The LQG controller (filtering observer + servo law, lqg-control's Lqg::step) as one
    discrete state-space system: state xbar, input [y; r], output u:
    xbar+ = (F - G L)(I - M C) xbar + (F - G L) M y + G ff r,  u = -L (I - M C) xbar - L M y + ff r."""
    n = F.shape[0]
    IMC = np.eye(n) - M @ C
    FGL = F - G @ L
    return (FGL @ IMC, np.hstack([FGL @ M, G @ ff]), -L @ IMC, np.hstack([-L @ M, ff]))


STEPS = 200  # samples per dlsim / TF01MD call when timing one controller step


def step_peers(run, id_, F, G, C, M, L, ff, y, r, dt=1.0):
    """One controller step: numpy by hand, SciPy dlsim and SLICOT TF01MD of the controller
    system over STEPS samples (time per sample)."""
    run.time(id_, "numpy", "one step in numpy (@ on the controller's matrices)",
             lqg_stepper(F, G, C, M, L, ff, y, r))
    Ac, Bc, Cc, Dc = controller_system(F, G, C, M, L, ff)
    U = np.tile(np.concatenate([y, r]), (STEPS, 1))
    x0 = np.zeros(F.shape[0])
    run.time(id_, "scipy", "scipy.signal.dlsim of the controller system, per sample",
             lambda: ssig.dlsim((Ac, Bc, Cc, Dc, dt), U, x0=x0), per=STEPS)
    if HAVE_SLYCOT:
        n, mi, po = Ac.shape[0], Bc.shape[1], Cc.shape[0]
        Ut = np.asfortranarray(U.T)
        run.time(id_, "slicot", "slycot.tf01md (SLICOT TF01MD) of the controller system, per sample",
                 lambda: slycot.tf01md(n, mi, po, STEPS, Ac, Bc, Cc, Dc, Ut, x0), per=STEPS)
    else:
        run.skip(id_, "slicot", "slycot.tf01md", "slycot not installed")


def paper_peers(run, d):
    P = load(d, "paper")
    A, B, Cc, D = (m(P["continuous"][k]) for k in "abcd")
    dt = float(P["dt"])
    E = m(P["expm_input"])
    F, G, C = (m(P["discrete"][k]) for k in ("f", "g", "c"))
    Fe = F
    Q, R = m(P["lqr"]["q"]), m(P["lqr"]["r"])
    Gn, Qn, Rn = (m(P["kalman"][k]) for k in ("g", "q", "r"))
    L, M, ff = (m(P["controller"][k]) for k in ("l", "m", "feedforward"))

    run.time("expm/5x5", "scipy", "scipy.linalg.expm", lambda: sla.expm(E))
    run.time("c2d/paper", "scipy", "scipy.signal.cont2discrete(zoh)",
             lambda: ssig.cont2discrete((A, B, Cc, D), dt, method="zoh"))
    if HAVE_CONTROL:
        sys_c = control.ss(A, B, Cc, D)
        run.time("c2d/paper", "control", "control.c2d(ss, h, 'zoh')",
                 lambda: control.c2d(sys_c, dt, "zoh"))

    def scipy_dlqr():
        X = sla.solve_discrete_are(F, G, Q, R)
        return np.linalg.solve(R + G.T @ X @ G, G.T @ X @ F)

    run.time("dare/paper", "scipy", "scipy.linalg.solve_discrete_are",
             lambda: sla.solve_discrete_are(F, G, Q, R),
             check=lambda: dare_residual(F, G, Q, R, sla.solve_discrete_are(F, G, Q, R)))
    run.time("dlqr/paper", "scipy", "solve_discrete_are + gain solve", scipy_dlqr)
    parts_peers(run, "paper", F, G, Q, R, kernels=False)
    GQG = Gn @ Qn @ Gn.T

    def scipy_dlqe():
        Pm = sla.solve_discrete_are(Fe.T, C.T, GQG, Rn)
        return Pm @ C.T @ np.linalg.inv(C @ Pm @ C.T + Rn)

    run.time("dlqe/paper", "scipy", "solve_discrete_are (dual) + gain", scipy_dlqe)
    if HAVE_SLYCOT:
        run.time("dare/paper", "slicot", "slycot.sb02od (SLICOT SB02OD)",
                 lambda: slicot_dare(F, G, Q, R),
                 check=lambda: dare_residual(F, G, Q, R, slicot_dare(F, G, Q, R)))

        def slicot_dlqr():
            X = slicot_dare(F, G, Q, R)
            return np.linalg.solve(R + G.T @ X @ G, G.T @ X @ F)

        def slicot_dlqe():
            Pm = slicot_dare(Fe.T, C.T, GQG, Rn)
            return Pm @ C.T @ np.linalg.inv(C @ Pm @ C.T + Rn)

        run.time("dlqr/paper", "slicot", "sb02od + gain solve", slicot_dlqr)
        run.time("dlqe/paper", "slicot", "sb02od (dual) + gain", slicot_dlqe)
    else:
        for id_ in ("dare/paper", "dlqr/paper", "dlqe/paper"):
            run.skip(id_, "slicot", "slycot", "slycot not installed")
    if HAVE_CONTROL:
        run.time("dare/paper", "control", "control.dare", lambda: control.dare(F, G, Q, R))
        run.time("dlqr/paper", "control", "control.dlqr", lambda: control.dlqr(F, G, Q, R))
        run.time("dlqe/paper", "control", "control.dlqe",
                 lambda: control.dlqe(Fe, Gn, C, Qn, Rn))

    y, r = m(P["step"]["y"]), m(P["step"]["r"])
    step_peers(run, "lqg_step/paper", F, G, C, M, L, ff, y, r, dt)

    # The closed loop with noise: 100 steps (lqg-sim's sim/paper_servo_100).
    S = P["sim"]
    N = int(S["horizon"])
    n, p = F.shape[0], C.shape[0]
    Lv = np.linalg.cholesky(m(S["process"]))
    Lw = np.linalg.cholesky(m(S["measurement"]))
    ref = m(S["reference"])
    x0 = m(S["x0"])
    Acl, Bcl, Ccl, Dcl = closed_loop(F, G, C, M, L, ff)
    rng = np.random.default_rng(1)
    rr = np.tile(ref, (N, 1))

    def inputs():
        z = rng.standard_normal((N, p + n))
        return np.hstack([z[:, :p] @ Lw.T, z[:, p:] @ Lv.T, rr])

    z0 = np.concatenate([x0, np.zeros(n)])
    run.time("sim/paper_servo_100", "scipy", "noise + scipy.signal.dlsim of the closed loop",
             lambda: ssig.dlsim((Acl, Bcl, Ccl, Dcl, dt), inputs(), x0=z0))
    if HAVE_CONTROL:
        sys_cl = control.ss(Acl, Bcl, Ccl, Dcl, dt)
        T = np.arange(N) * dt
        run.time("sim/paper_servo_100", "control", "noise + control.forced_response",
                 lambda: control.forced_response(sys_cl, T=T, U=inputs().T, X0=z0))
    nr = ff @ ref

    def numpy_loop():
        z = rng.standard_normal((N, p + n))
        W = z[:, :p] @ Lw.T
        V = z[:, p:] @ Lv.T
        x = x0.copy()
        xbar = np.zeros(n)
        Y = np.empty((N, p))
        U = np.empty((N, L.shape[0]))
        for k in range(N):
            yk = C @ x + W[k]
            xhat = xbar + M @ (yk - C @ xbar)
            u = nr - L @ xhat
            xbar = F @ xhat + G @ u
            x = F @ x + G @ u + V[k]
            Y[k] = yk
            U[k] = u
        return Y, U

    run.time("sim/paper_servo_100", "numpy", "noise + a numpy loop", numpy_loop)

    runs_full = int(P["monte_carlo"]["runs"])
    runs = runs_full
    if run.quick:
        runs = min(runs, 1000)

    def monte_carlo():
        X = np.tile(x0, (runs, 1))
        Xb = np.zeros((runs, n))
        Ys = np.empty((N, runs, p))
        Us = np.empty((N, runs, L.shape[0]))
        for k in range(N):
            Wk = rng.standard_normal((runs, p)) @ Lw.T
            Vk = rng.standard_normal((runs, n)) @ Lv.T
            Yk = X @ C.T + Wk
            Xh = Xb + (Yk - Xb @ C.T) @ M.T
            Uk = nr - Xh @ L.T
            Xb = Xh @ F.T + Uk @ G.T
            X = X @ F.T + Uk @ G.T + Vk
            Ys[k] = Yk
            Us[k] = Uk
        # The envelopes lqg-sim reports: mean and 5/50/95 % per sample.
        return (Ys.mean(axis=1), np.percentile(Ys, [5, 50, 95], axis=1),
                Us.mean(axis=1), np.percentile(Us, [5, 50, 95], axis=1))

    run.time("monte_carlo/paper_servo_%dx%d" % (runs_full, N), "numpy",
             "vectorised numpy over the runs, envelopes (1 thread)%s"
             % (" [quick: %d runs, scaled]" % runs if runs != runs_full else ""),
             monte_carlo, repeats=5, max_total=3.0)
    if runs != runs_full:
        r_ = run.results[-1]
        if "median_s" in r_:
            f = runs_full / runs
            r_["median_s"] *= f
            r_["spread_s"] *= f


# Orders whose `parts/*` (the kernels summed into the measured floors) get a LAPACK
# reference; the paper's closed loop always does.
PARTS_SIZES = [64, 256]


def parts_peers(run, suffix, A, B, Q, R, kernels):
    """LAPACK and OpenBLAS on the matrices of our `parts/*` benches (crates/linalg/benches):
    the eigenvalues of the closed loop A - B K (K from SciPy's X: the same matrix as ours
    to rounding) and, with `kernels`, the product A Ac, the LU of W = I + Ac Ac' and the
    solve W^{-1} A with n right-hand sides. Through SciPy's wrappers, whose own overhead
    (argument checks, the output arrays) is included."""
    X = sla.solve_discrete_are(A, B, Q, R)
    K = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A)
    Ac = np.asfortranarray(A - B @ K)
    run.time("parts/eigenvalues_" + suffix, "scipy",
             "scipy.linalg.lapack.dgeev without eigenvectors (LAPACK dgebal, dgehrd, dhseqr)",
             lambda: lapack.dgeev(Ac, compute_vl=0, compute_vr=0))
    if not kernels:
        return
    A = np.asfortranarray(A)
    C = np.empty_like(A, order="F")
    run.time("parts/matmul_" + suffix, "numpy", "numpy.matmul into a preallocated array (OpenBLAS dgemm)",
             lambda: np.matmul(A, Ac, out=C))
    W = np.asfortranarray(np.eye(A.shape[0]) + Ac @ Ac.T)
    run.time("parts/lu_" + suffix, "scipy", "scipy.linalg.lapack.dgetrf (LAPACK, OpenBLAS)",
             lambda: lapack.dgetrf(W))
    lu, piv, _ = lapack.dgetrf(W)
    run.time("parts/solve_" + suffix, "scipy", "scipy.linalg.lapack.dgetrs, n right-hand sides",
             lambda: lapack.dgetrs(lu, piv, A))


def mixed_peers(run, d):
    """The hard DARE of `mixed_n12` (xtask/src/bench_compare/problems.rs: twelve scalar
    DAREs of magnitudes 1e-8 to 1e8 mixed by a reflection, whose X is known in closed
    form): each peer's time and the relative Frobenius error of its X against that X."""
    P = load(d, "mixed_n12")
    A, B, Q, R, X = (m(P[k]) for k in ("a", "b", "q", "r", "x"))
    id_ = "dare/mixed_n12"

    def error(solve):
        return lambda: float(np.linalg.norm(solve() - X) / np.linalg.norm(X))

    scipy_x = lambda: sla.solve_discrete_are(A, B, Q, R)
    run.time(id_, "scipy", "scipy.linalg.solve_discrete_are", scipy_x, error=error(scipy_x))
    if HAVE_SLYCOT:
        slicot_x = lambda: slicot_dare(A, B, Q, R)
        run.time(id_, "slicot", "slycot.sb02od (SLICOT SB02OD)", slicot_x, error=error(slicot_x))
    else:
        run.skip(id_, "slicot", "slycot", "slycot not installed")


def random_peers(run, d, sizes):
    for n in sizes:
        P = load(d, "random_n%d" % n)
        A, B, C, Q, R = (m(P[k]) for k in ("a", "b", "c", "q", "r"))
        id_ = "dare/random_n%d" % n
        big = dict(repeats=5, max_total=3.0) if n >= 128 else {}
        run.time(id_, "scipy", "scipy.linalg.solve_discrete_are",
                 lambda: sla.solve_discrete_are(A, B, Q, R), **big)
        if HAVE_SLYCOT:
            run.time(id_, "slicot", "slycot.sb02od (SLICOT SB02OD)",
                     lambda: slicot_dare(A, B, Q, R), **big)
        else:
            run.skip(id_, "slicot", "slycot", "slycot not installed")
        if HAVE_CONTROL and n in CONTROL_DARE_SIZES:
            run.time(id_, "control", "control.dare", lambda: control.dare(A, B, Q, R), **big)
        L, M, ff = (m(P["controller"][k]) for k in ("l", "m", "feedforward"))
        y, r = m(P["step"]["y"]), m(P["step"]["r"])
        step_peers(run, "lqg_step/random_n%d" % n, A, B, C, M, L, ff, y, r)
        if n in PARTS_SIZES:
            parts_peers(run, "n%d" % n, A, B, Q, R, kernels=True)


def numpy_peak():
    n = 2048
    a = np.random.default_rng(0).standard_normal((n, n))
    b = np.random.default_rng(1).standard_normal((n, n))
    a @ b
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t0)
    return 2.0 * n ** 3 / best / 1e9


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--problems", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--quick", action="store_true", help="few repeats (smoke test)")
    ap.add_argument("--sizes", default=",".join(map(str, SIZES)))
    a = ap.parse_args()
    run = Runner(a.quick)
    versions = {"python": platform.python_version(), "numpy": np.__version__,
                "scipy": scipy.__version__}
    if HAVE_CONTROL:
        versions["control"] = control.__version__
    if HAVE_SLYCOT:
        versions["slycot"] = slycot.__version__
    blas_threads = {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    notes = []
    if not HAVE_SLYCOT:
        notes.append("slycot is not importable: SLICOT timings skipped")
    if not HAVE_CONTROL:
        notes.append("python-control is not importable: its timings skipped")
    try:
        paper_peers(run, a.problems)
        random_peers(run, a.problems, [int(s) for s in a.sizes.split(",") if s])
        mixed_peers(run, a.problems)
        peak = numpy_peak()
    except FileNotFoundError as e:
        print("error: bench_peers.py: %s" % e, file=sys.stderr)
        return 2
    except Exception:
        traceback.print_exc()
        return 1
    out = {"versions": versions, "blas_threads": blas_threads, "notes": notes,
           "numpy_matmul_gflops_1thread": peak, "results": run.results}
    with open(a.out, "w") as f:
        json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

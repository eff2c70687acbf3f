"""Side-by-side: contikin against what a user would write instead, on the same targets.

    python benches/compare.py [--random N] [--reference-subset M] [--repeats R]

References, written here from the paper: (1) eq. (12) in plain numpy, X += pinv(J) e with
numpy.linalg.pinv and J by central differences of eq. (10), ε = 1e-6 mm, N = 100, started from
the straight robot (cold) or the previous answer (warm); (2) scipy.optimize.least_squares
(trf) with the bend limits as bounds (started 0.1 rad from straight, where it stalls). Targets: the dense Fig. 8 line (10 000 points, warm
started) and N random reachable targets (tips of random configurations inside the limits, a
tenth near straight, seed 2026), cold. Every answer is checked by contikin's FK: success means
within 1e-6 mm with 0 <= theta <= pi/2. The slow references run on the first M targets of each
set; times are medians per point. The Rust figure for the same work comes from
`target/release/timing` (built here with cargo), so the Python overhead shows. The 2-thread
speed-up of solve_batch comes from interleaved 1- and 2-thread pairs (so that both runs of a
pair see the same load): the best 1-thread run over the best 2-thread run, the median of all
the pairs' ratios, and the median over the pairs that had the cores they asked for (process CPU
time / wall time >= 0.8 for 1 thread, >= 1.6 for 2). On a shared VM the pairs' ratios are
bimodal: about 1.8-2x, or about 1x when the VM runs both workers on one core (each then does
half the work at half speed), so the median of all pairs says more about the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# The references solve one 4-variable point at a time, where OpenBLAS's threads do not help;
# left on, they spin on both cores for about 0.1 s after import, under contikin's timings.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import contikin  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
L = 155.0
THETA_MAX = np.pi / 2
TOL = 1e-6


def fk(x: np.ndarray) -> np.ndarray:
    """Paper eq. (10): the chained eq. (2) transforms of two segments (theta = 0 by its limit)."""
    p1, t1, p2, t2 = x
    T = np.eye(4)
    for phi, theta in ((p1, t1), (p2, t2)):
        c, s, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
        if abs(theta) < 1e-12:
            p = [0.0, 0.0, L]
        else:
            r = L / theta
            p = [r * c * (1 - ct), r * s * (1 - ct), r * st]
        A = np.array([[c * ct, -s, c * st, p[0]], [s * ct, c, s * st, p[1]], [-st, 0, ct, p[2]], [0, 0, 0, 1.0]])
        T = T @ A
    return T[:3, 3]


def jacobian(x: np.ndarray, h: float = 1e-7) -> np.ndarray:
    J = np.empty((3, 4))
    for k in range(4):
        d = np.zeros(4)
        d[k] = h
        J[:, k] = (fk(x + d) - fk(x - d)) / (2 * h)
    return J


def numpy_paper(target: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, int]:
    """Eq. (12) with numpy.linalg.pinv, as the paper describes it."""
    x = x0.copy()
    for k in range(100):
        e = target - fk(x)
        if np.linalg.norm(e) < TOL:
            return x, k
        x = x + np.linalg.pinv(jacobian(x)) @ e
        if not np.all(np.isfinite(x)):
            return x, k + 1
    return x, 100


def scipy_lsq(target: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, int]:
    from scipy.optimize import least_squares

    lo = [-np.inf, 0.0, -np.inf, 0.0]
    hi = [np.inf, THETA_MAX, np.inf, THETA_MAX]
    # Exactly straight is a stationary point for it (theta on its bound, phi without effect):
    # start it 0.1 rad away instead.
    x0 = np.where(np.abs(x0) < 1e-9, 0.1, x0)
    r = least_squares(lambda x: fk(x) - target, np.clip(x0, lo, hi), bounds=(lo, hi), method="trf",
                      xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=400)
    return r.x, int(r.nfev)


def verified(robot: contikin.Robot, q: np.ndarray, targets: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    # A runaway iterate (eq. 12 from a bad start reaches 1e9 rad) is no answer, and the
    # package refuses angles beyond 1e6 rad (contikin.MAX_ANGLE_RAD in Rust).
    finite = np.all(np.isfinite(q), axis=1) & np.all(np.abs(q) <= 1e6, axis=1)
    ok = np.zeros(len(q), dtype=bool)
    if finite.any():
        tips = robot.position(q[finite])
        inside = (q[finite, 1::2] >= 0).all(axis=1) & (q[finite, 1::2] <= THETA_MAX + 1e-12).all(axis=1)
        ok[finite] = (np.linalg.norm(tips - targets[finite], axis=1) < TOL) & inside
    return ok


def run_reference(solve, targets: np.ndarray, warm: bool, first: np.ndarray | None = None) -> dict:
    """Solves one target at a time; warm: from the previous answer, the first from `first`."""
    x = np.zeros(4) if first is None else first
    qs, iters, times = [], [], []
    for t in targets:
        start = time.perf_counter()
        q, it = solve(t, x if warm else np.zeros(4))
        times.append(time.perf_counter() - start)
        qs.append(q)
        iters.append(it)
        if warm and np.all(np.isfinite(q)) and np.linalg.norm(fk(q) - t) < TOL:
            x = q
    return {"q": np.array(qs), "iterations": np.array(iters), "median_s": float(np.median(times))}


def median_call(f, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - start)
    return float(np.median(times)), out


def rust_timing(random_targets: np.ndarray, line: np.ndarray, repeats: int) -> dict:
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "contikin-benches", "--bin", "timing"], cwd=ROOT, check=True)
    with tempfile.TemporaryDirectory() as d:
        a, b = Path(d) / "random.f64", Path(d) / "line.f64"
        random_targets.astype("<f8").tofile(a)
        line.astype("<f8").tofile(b)
        out = subprocess.run([str(ROOT / "target/release/timing"), str(a), str(b), str(repeats)],
                             check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--random", type=int, default=10_000, help="random reachable targets (default %(default)s)")
    p.add_argument("--reference-subset", type=int, default=500, help="targets per set for numpy/scipy (default %(default)s)")
    p.add_argument("--repeats", type=int, default=7, help="repeats of each contikin call per round (default %(default)s)")
    args = p.parse_args()

    robot = contikin.Robot.paper()
    rng = np.random.default_rng(2026)
    q = np.empty((args.random, 4))
    q[:, 0::2] = rng.uniform(0, 2 * np.pi, (args.random, 2))
    q[:, 1::2] = rng.uniform(0, THETA_MAX, (args.random, 2))
    q[::10, 1::2] = rng.uniform(0, 1e-3, (len(q[::10]), 2))
    random_targets = robot.position(q)
    line = contikin.line([201, 139, 104], [228, -68, 104], 10_000)
    m = args.reference_subset

    rows = []

    def row(name: str, targets: np.ndarray, qs: np.ndarray, iters: np.ndarray, per_point_s: float) -> None:
        ok = verified(robot, qs, targets)
        rows.append((name, len(targets), 100 * ok.mean(), float(np.median(iters)), per_point_s))

    print(f"contikin {contikin.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}, {os.cpu_count()} cores", file=sys.stderr)
    # contikin from Python and the same work in Rust, measured back to back (three rounds,
    # interleaved, medians) before the slow references run, so both see the same machine.
    # The 1- and 2-thread batches run in interleaved pairs (order alternating), so that both
    # runs of a pair see the same load on a shared machine.
    py_traj, py_b1, py_b2, py_speedups, py_cores, rust_runs = [], [], [], [], [], []
    for _ in range(3):
        t_traj, traj = median_call(lambda: robot.solve_trajectory(line), args.repeats)
        py_traj.append(t_traj)
        for k in range(args.repeats):
            seconds, batches, cores = {}, {}, {}
            for threads in (1, 2) if k % 2 == 0 else (2, 1):
                start, cpu = time.perf_counter(), time.process_time()
                batches[threads] = robot.solve_batch(random_targets, threads=threads)
                seconds[threads] = time.perf_counter() - start
                cores[threads] = (time.process_time() - cpu) / seconds[threads]
            py_b1.append(seconds[1]), py_b2.append(seconds[2]), py_speedups.append(seconds[1] / seconds[2])
            py_cores.append((cores[1], cores[2]))
        b1, b2 = batches[1], batches[2]
        rust_runs.append(rust_timing(random_targets, line, args.repeats))
    t_traj, t_b1, t_b2 = float(np.median(py_traj)), float(np.median(py_b1)), float(np.median(py_b2))
    speedup = float(np.median(py_speedups))
    # Pairs that had the cores they asked for: process CPU time over wall time of at least 0.8
    # for the 1-thread run and 1.6 for the 2-thread run. (When the shared VM runs both workers
    # on one core, each does half the work at half speed and the ratio is about 1, whatever
    # the code does.)
    two_cores = [r for r, (c1, c2) in zip(py_speedups, py_cores) if c1 >= 0.8 and c2 >= 1.6]
    best_speedup = min(py_b1) / min(py_b2)
    rust = {k: float(np.median([r[k] for r in rust_runs])) for k in rust_runs[0]}
    rust_traj = rust["trajectory_s"] / rust["trajectory_points"]
    rust_b1 = rust["batch_1_thread_s"] / rust["batch_points"]
    rust_b2 = rust["batch_2_threads_s"] / rust["batch_points"]

    row("contikin solve_trajectory", line, traj.q, traj.iterations, t_traj / len(line))
    rows.append(("  same work in Rust", len(line), 100 * rust["trajectory_converged"] / len(line), float("nan"), rust_traj))
    # The warm references start their first point where contikin's answer is, as the paper
    # starts from a good guess.
    first = traj.q[0]
    ref = run_reference(numpy_paper, line[:m], warm=True, first=first)
    row("numpy eq. (12), warm", line[:m], ref["q"], ref["iterations"], ref["median_s"])
    line_numpy = ref["median_s"]
    ref = run_reference(scipy_lsq, line[:m], warm=True, first=first)
    row("scipy least_squares, warm", line[:m], ref["q"], ref["iterations"], ref["median_s"])
    row("contikin solve_batch, 1 thread", random_targets, b1.q, b1.iterations, t_b1 / len(random_targets))
    rows.append(("  same work in Rust, 1 thread", len(random_targets), 100 * rust["batch_converged"] / len(random_targets), float("nan"), rust_b1))
    row("contikin solve_batch, 2 threads", random_targets, b2.q, b2.iterations, t_b2 / len(random_targets))
    rows.append(("  same work in Rust, 2 threads", len(random_targets), float("nan"), float("nan"), rust_b2))
    ref = run_reference(numpy_paper, random_targets[:m], warm=False)
    row("numpy eq. (12), from straight", random_targets[:m], ref["q"], ref["iterations"], ref["median_s"])
    random_numpy = ref["median_s"]
    ref = run_reference(scipy_lsq, random_targets[:m], warm=False)
    row("scipy least_squares, from straight", random_targets[:m], ref["q"], ref["iterations"], ref["median_s"])

    print("| solver | targets | success % | median iterations | median time per point |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, n, ok, it, s in rows:
        ok_s = "" if np.isnan(ok) else f"{ok:.2f}"
        it_s = "" if np.isnan(it) else f"{it:g}"
        unit = f"{s * 1e9:.0f} ns" if s < 1e-5 else f"{s * 1e6:.0f} µs"
        print(f"| {name} | {n} | {ok_s} | {it_s} | {unit} |")
    print()
    print(f"- contikin vs numpy eq. (12), dense line: {line_numpy / (t_traj / len(line)):,.0f}x faster per point")
    print(f"- contikin vs numpy eq. (12), random targets (1 thread): {random_numpy / (t_b1 / len(random_targets)):,.0f}x faster per point")
    print(f"- Python solve_trajectory / the same work in Rust: {(t_traj / len(line)) / rust_traj:.2f}x")
    print(f"- Python solve_batch / the same work in Rust (1 thread): {(t_b1 / len(random_targets)) / rust_b1:.2f}x")
    print(f"- solve_batch speed-up, 2 threads over 1, best run over best run of {len(py_speedups)} interleaved pairs: "
          f"{best_speedup:.2f}x (Rust alone: {min(r['batch_best_speedup'] for r in rust_runs):.2f}x to "
          f"{max(r['batch_best_speedup'] for r in rust_runs):.2f}x over its 3 runs)")
    print(f"- the same, median of all the pairs' ratios: {speedup:.2f}x (Rust alone: {rust['batch_speedup']:.2f}x); "
          f"median over the {len(two_cores)} pairs that had their cores (CPU time / wall >= 0.8 and >= 1.6): "
          + (f"{np.median(two_cores):.2f}x" if two_cores else "none"))
    print()
    import compare_statics

    print("| statics solver (tdcr robot) | cases | converged % | median time per solve |")
    print("| --- | ---: | ---: | ---: |")
    statics = compare_statics.rows()
    for name, n, ok, s in statics:
        print(f"| {name} | {n} | {ok:.0f} | {s * 1e3:.2f} ms |")
    print(f"- contikin vs scipy on the statics: {statics[1][3] / statics[0][3]:,.0f}x faster per solve")
    return 0


if __name__ == "__main__":
    sys.exit(main())

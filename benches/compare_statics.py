"""The Cosserat statics as a Python user would write it, against contikin, on the same cases.

    python benches/compare_statics.py [--cases M]

The reference (written here from Rucker & Webster 2011, the equations of
crates/contikin/src/statics/rod.rs): scipy's solve_ivp (RK45, rtol 1e-10, atol 1e-12) through
each segment, the tendons tied there handed over as a jump of the internal wrench, and
scipy.optimize.least_squares (Levenberg-Marquardt) on the base force and moment, cold from the
straight rod's equilibrium as contikin starts. Cases: M of the 40 seeded cases of
crates/contikin/tests/data/tdcr_reference.csv (tdcr-modeling's robot, tensions up to 5 N, tip
forces up to 0.5 N), every eighth from the first, so that tendon-only and tip-loaded ones mix. Prints the largest tip difference between the two and the median time per
solve of each; compare.py calls `rows()` for its table.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import contikin  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
E, NU, RADIUS = 60e3, 0.3, 0.5  # MPa, -, mm: the tdcr-modeling NiTi rod
LENGTHS = (100.0, 100.0)
HOLES = np.radians([90.0, -30.0, 210.0])
OFFSETS = [d * np.array([np.cos(a), np.sin(a), 0.0]) for d in (8.0, 6.0) for a in HOLES]
LAST_SEGMENT = [0, 0, 0, 1, 1, 1]
G = E / (2 * (1 + NU))
AREA, INERTIA = np.pi * RADIUS**2, np.pi * RADIUS**4 / 4
KSE = np.array([G * AREA, G * AREA, E * AREA])
KBT = np.array([E * INERTIA, E * INERTIA, 2 * G * INERTIA])
E3 = np.array([0.0, 0.0, 1.0])
#: Shots scipy may take per solve (each a full solve_ivp): a cold solve that needs more has
#: failed, as some of the C++ reference's do.
MAX_EVALUATIONS = 200


def hat(x: np.ndarray) -> np.ndarray:
    return np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])


def derivative(segment: int, y: np.ndarray, tensions: np.ndarray) -> np.ndarray:
    """The rod's state derivative: p' = R v, R' = R u^, and (v', u') from the 6 x 6 system."""
    R, v, u = y[3:12].reshape(3, 3), y[12:15], y[15:18]
    A = np.zeros((3, 3)); Gm = np.zeros((3, 3)); H = np.zeros((3, 3)); a = np.zeros(3); b = np.zeros(3)
    for r, last, tau in zip(OFFSETS, LAST_SEGMENT, tensions):
        if last < segment or tau == 0.0:
            continue
        w = v + np.cross(u, r)
        nw = np.linalg.norm(w)
        t = w / nw
        Ai = tau / nw * (np.eye(3) - np.outer(t, t))
        rh = hat(r)
        A += Ai; Gm -= Ai @ rh; H -= rh @ Ai @ rh
        ai = Ai @ np.cross(u, w)
        a += ai; b += np.cross(r, ai)
    d = -np.cross(u, KSE * (v - E3)) - a
    c = -np.cross(u, KBT * u) - np.cross(v, KSE * (v - E3)) - b
    M = np.block([[np.diag(KSE) + A, Gm], [Gm.T, np.diag(KBT) + H]])
    dvu = np.linalg.solve(M, np.concatenate([d, c]))
    return np.concatenate([R @ v, (R @ hat(u)).ravel(), dvu])


def end_loads(segment: int, y: np.ndarray, tensions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    R, v, u = y[3:12].reshape(3, 3), y[12:15], y[15:18]
    force, moment = np.zeros(3), np.zeros(3)
    for r, last, tau in zip(OFFSETS, LAST_SEGMENT, tensions):
        if last == segment and tau != 0.0:
            w = R @ (v + np.cross(u, r))
            f = -tau * w / np.linalg.norm(w)
            force += f
            moment += np.cross(R @ r, f)
    return force, moment


def shoot(x: np.ndarray, tensions: np.ndarray, tip_force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from scipy.integrate import solve_ivp

    total = sum(LENGTHS)
    n, m = x[:3], x[3:] * total
    y = np.concatenate([np.zeros(3), np.eye(3).ravel(), E3 + n / KSE, m / KBT])
    for k, length in enumerate(LENGTHS):
        sol = solve_ivp(lambda s, y: derivative(k, y, tensions), (0, length), y, rtol=1e-10, atol=1e-12)
        y = sol.y[:, -1]
        R = y[3:12].reshape(3, 3)
        force, moment = end_loads(k, y, tensions)
        n, m = R @ (KSE * (y[12:15] - E3)), R @ (KBT * y[15:18])
        if k + 1 < len(LENGTHS):
            n, m = n - force, m - moment
            y = np.concatenate([y[:12], E3 + R.T @ n / KSE, R.T @ m / KBT])
        else:
            return np.concatenate([n - force - tip_force, (m - moment) / total]), y[:3]
    raise AssertionError("unreachable")


def scipy_statics(tensions: np.ndarray, tip_force: np.ndarray) -> tuple[np.ndarray, bool]:
    from scipy.optimize import least_squares

    total = sum(LENGTHS)
    n0 = tip_force - np.sum(tensions) * E3
    m0 = np.cross([0, 0, total], tip_force) + sum(np.cross(r, -t * E3) for r, t in zip(OFFSETS, tensions))
    x0 = np.concatenate([n0, m0 / total])
    sol = least_squares(lambda x: shoot(x, tensions, tip_force)[0], x0, method="lm", xtol=1e-14, ftol=1e-14,
                        gtol=1e-14, max_nfev=MAX_EVALUATIONS)
    residual, tip = shoot(sol.x, tensions, tip_force)
    return tip, bool(np.abs(residual).max() < 1e-8)


def cases() -> np.ndarray:
    path = ROOT / "crates/contikin/tests/data/tdcr_reference.csv"
    rows = [line.split(",") for line in path.read_text().splitlines() if not line.startswith(("#", "tau1"))]
    return np.array(rows, dtype=float)


def rows(count: int = 5) -> list[tuple[str, int, float, float]]:
    """(solver, cases, converged %, median seconds per solve), and prints the agreement."""
    data = cases()[::8][:count]
    robot = contikin.Robot.tdcr_modeling()
    ours, theirs, t_ours, t_theirs, ok_ours, ok_theirs = [], [], [], [], 0, 0
    converged = []
    for row in data:
        tensions, force = row[:6], row[6:9]
        start = time.perf_counter()
        r = robot.statics(tensions_n=tensions, loads={"tip_force_n": force})
        t_ours.append(time.perf_counter() - start)
        ours.append(r.tip_mm)
        ok_ours += bool(r.converged)
        start = time.perf_counter()
        tip, ok = scipy_statics(tensions, force)
        t_theirs.append(time.perf_counter() - start)
        theirs.append(tip)
        converged.append(ok)
        ok_theirs += ok
    both = np.linalg.norm(np.array(ours) - np.array(theirs), axis=1)[np.array(converged)]
    print(f"statics, {count} cases: scipy converged on {len(both)}; there the largest tip difference "
          f"contikin vs scipy is {both.max():.2e} mm (median {np.median(both):.1e} mm)")
    return [
        ("contikin Robot.statics, cold", count, 100 * ok_ours / count, float(np.median(t_ours))),
        ("scipy solve_ivp + least_squares, cold", count, 100 * ok_theirs / count, float(np.median(t_theirs))),
    ]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=5, help="how many of the reference cases (default: %(default)s)")
    args = p.parse_args()
    print("| statics solver (tdcr robot) | cases | converged % | median time per solve |")
    print("| --- | ---: | ---: | ---: |")
    for name, n, ok, s in rows(args.cases):
        print(f"| {name} | {n} | {ok:.0f} | {s * 1e3:.2f} ms |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

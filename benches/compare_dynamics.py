"""contikin's dynamics against PyElastica (the most used Python Cosserat simulator) on Till's
steel cantilever, a step tip load from rest: accuracy (the first mode's period against
Euler-Bernoulli's) and the time to simulate the same seconds.

    pip install pyelastica==1.0.0 && python benches/compare_dynamics.py [--duration S]

The rod: E = 200 GPa, G = E / 2.6, r = 1 mm, L = 500 mm, rho = 8000 kg/m^3 (12.6 g), fixed
at its base, no damping, no gravity; at t = 0 a tip force of 0.01 N across it is switched on
(it then swings between straight and twice its static deflection about the static one).
Euler-Bernoulli: f1 = (1.8751^2 / 2 pi) sqrt(EI / (rho A L^4)) = 5.596 Hz. PyElastica: 40
elements (Till's N), position Verlet at dt = 0.25 us, the largest of 1.25, 0.5 and 0.25 us
that stays stable for this steel rod (1.25 us, its examples' 1e-4 of an element's length,
and 0.5 us blew up within 20 ms, measured here); its first call includes numba's
compilation, timed apart. contikin: BDF2 at dt = 1 ms, 8 arc-length steps.
The period: the mean time between the tip's upward crossings of its mean deflection.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import contikin

E_PA, RADIUS_M, LENGTH_M, DENSITY = 200e9, 1e-3, 0.5, 8000.0
FORCE_N = 0.01


def euler_bernoulli_period_s() -> float:
    area = np.pi * RADIUS_M**2
    inertia = np.pi * RADIUS_M**4 / 4
    f1 = 1.8751**2 / (2 * np.pi) * np.sqrt(E_PA * inertia / (DENSITY * area * LENGTH_M**4))
    return 1.0 / f1


def period_s(t: np.ndarray, x: np.ndarray, skip_s: float) -> float:
    """Mean time between upward crossings of x's mean, after `skip_s` (higher modes die down)."""
    keep = t >= skip_s
    t, x = t[keep], x[keep] - x[keep].mean()
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    times = t[up] + (t[up + 1] - t[up]) * (-x[up]) / (x[up + 1] - x[up])
    return float(np.mean(np.diff(times)))


def contikin_run(duration_s: float) -> tuple[np.ndarray, np.ndarray, float]:
    third = 2 * np.pi / 3
    seg = {"length_mm": LENGTH_M * 1e3, "tendon_radius_mm": 0.5, "bend_limit_rad": np.pi,
           "hole_angles_rad": [0.0, third, 2 * third], "mass_g": DENSITY * np.pi * RADIUS_M**2 * LENGTH_M * 1e3}
    robot = contikin.Robot([seg], "torsion-free",
                           backbone={"youngs_modulus_mpa": E_PA * 1e-6, "poisson_ratio": 0.3, "radius_mm": RADIUS_M * 1e3})
    force = lambda t: [FORCE_N, 0.0, 0.0] if t > 0 else [0.0, 0.0, 0.0]  # noqa: E731
    start = time.perf_counter()
    r = robot.simulate(duration_s, 1e-3, tensions_n=[0.0, 0.0, 0.0], loads={"tip_force_n": force}, steps_per_segment=8)
    wall = time.perf_counter() - start
    assert r.all_converged
    return r.time_s, r.tip_mm[:, 0] * 1e-3, wall


def elastica_run(duration_s: float) -> tuple[np.ndarray, np.ndarray, float, float]:
    import elastica as ea

    class Cantilever(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.CallBacks):
        pass

    n = 40
    dt = 2.5e-7  # s: 1.25 and 0.5 us blow up on this steel rod
    steps = int(round(duration_s / dt))
    every = max(1, int(round(1e-3 / dt)))  # record each millisecond

    class Tip(ea.CallBackBaseClass):
        def __init__(self, log: dict) -> None:
            super().__init__()
            self.log = log

        def make_callback(self, system, time, current_step: int) -> None:  # noqa: ANN001
            if current_step % every == 0:
                self.log["t"].append(float(time))
                self.log["x"].append(float(system.position_collection[0, -1]))

    def build() -> tuple[Cantilever, dict]:
        sim = Cantilever()
        rod = ea.CosseratRod.straight_rod(n, np.zeros(3), np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]),
                                          LENGTH_M, RADIUS_M, DENSITY, youngs_modulus=E_PA, shear_modulus=E_PA / 2.6)
        sim.append(rod)
        sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,))
        sim.add_forcing_to(rod).using(ea.EndpointForces, np.zeros(3), np.array([FORCE_N, 0.0, 0.0]), ramp_up_time=1e-9)
        log: dict = {"t": [], "x": []}
        sim.collect_diagnostics(rod).using(Tip, log=log)
        sim.finalize()
        return sim, log

    # numba compiles on the first call: a short run first, timed apart.
    start = time.perf_counter()
    warm, _ = build()
    ea.integrate(ea.PositionVerlet(), warm, 10 * dt, 10, progress_bar=False)
    compile_s = time.perf_counter() - start
    sim, log = build()
    start = time.perf_counter()
    ea.integrate(ea.PositionVerlet(), sim, duration_s, steps, progress_bar=False)
    wall = time.perf_counter() - start
    return np.array(log["t"]), np.array(log["x"]), wall, compile_s


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=0.6, help="simulated time (s, default 0.6)")
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # numba's and PyElastica's deprecation notices
    exact = euler_bernoulli_period_s()
    t_c, x_c, wall_c = contikin_run(args.duration)
    t_e, x_e, wall_e, compile_e = elastica_run(args.duration)
    skip = 0.1
    p_c, p_e = period_s(t_c, x_c, skip), period_s(t_e, x_e, skip)
    print(f"Euler-Bernoulli first period {exact * 1e3:.3f} ms; {args.duration:g} s simulated")
    print("| simulator | time step | period error | wall time | simulated / wall |")
    print("| --- | ---: | ---: | ---: | ---: |")
    print(f"| contikin (BDF2, 8 arc steps) | 1 ms | {100 * (p_c - exact) / exact:+.3f} % | {wall_c:.3f} s | {args.duration / wall_c:.1f}x |")
    print(f"| PyElastica 1.0 (position Verlet, 40 elements) | 0.25 us | "
          f"{100 * (p_e - exact) / exact:+.3f} % | {wall_e:.2f} s (+{compile_e:.1f} s numba) | {args.duration / wall_e:.2f}x |")
    print(f"- contikin {wall_e / wall_c:,.0f}x faster for the same simulated time")
    print(f"- tip deflection at the end: contikin {x_c[-1] * 1e3:.3f} mm, PyElastica {x_e[-1] * 1e3:.3f} mm "
          f"(static: {FORCE_N * LENGTH_M**3 / (3 * E_PA * np.pi * RADIUS_M**4 / 4) * 1e3:.3f} mm)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

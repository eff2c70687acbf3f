"""The live view's update time, server side: the solve plus the scene update it sends.

    .venv/bin/python benches/compare_view.py            # make bench runs it

Targets (the view issue): at most 16 ms for a constant-curvature update, 50 ms for one with
the statics. No browser is connected, so this is the server's work: the solve, the drawing of
backbone, disks, tendons and tips, and the messages queued for the page. Medians (and 95th
percentiles) of 200 updates on random configurations and 50 targets.
"""

from __future__ import annotations

import socket
import statistics
import time

import numpy as np

import contikin
from contikin.live_view import Viewer


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def timed(f, n):
    times = []
    for k in range(n):
        t = time.perf_counter()
        f(k)
        times.append(1e3 * (time.perf_counter() - t))
    return statistics.median(times), float(np.percentile(times, 95))


def main() -> None:
    rng = np.random.default_rng(0)
    q = np.column_stack([rng.uniform(0, 2 * np.pi, 200), rng.uniform(0, 1.4, 200),
                         rng.uniform(0, 2 * np.pi, 200), rng.uniform(0, 1.4, 200)])
    paper = contikin.Robot.paper()
    targets = paper.position(q[:50])
    spring = contikin.Robot(paper.segments, paper.convention, "pass-through", backbone=contikin.assumed_paper_spring())
    print(f"# contikin view update benchmarks, {time.strftime('%Y-%m-%d')}")
    for name, robot, loads in (("paper robot (CC)", paper, None),
                               ("paper robot on the assumed spring, under gravity (statics)", spring,
                                {"gravity_mps2": [0.0, 0.0, -9.81]})):
        viewer = Viewer(robot, port=free_port())
        try:
            if loads:
                viewer.set_loads(**loads)
            median, p95 = timed(lambda k: viewer.set_configuration(q[k]), 200)
            print(f"{name}: a slider move  median {median:6.2f} ms, p95 {p95:6.2f} ms")
            median, p95 = timed(lambda k: viewer.set_target(targets[k]), 50)
            print(f"{name}: a target       median {median:6.2f} ms, p95 {p95:6.2f} ms"
                  + (" (IK, inverse statics, statics)" if loads else " (IK)"))
        finally:
            viewer.close()


if __name__ == "__main__":
    main()

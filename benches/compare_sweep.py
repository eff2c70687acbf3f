"""Design sweeps on Dask against the plain batch API, and how they scale with worker processes.

    .venv/bin/python benches/compare_sweep.py            # make bench runs it

Measures, in one run, on the tdcr-modeling robot (its NiTi backbone) under a 0.1 N tip load:
1. solves per core-second of the batch API for CC and for statics (the sweep's own work: the
   sample chunks of `contikin.workspace_map.sample_chunk`);
2. the Dask path's overhead: `contikin.sweep` on the local threads against the same chunks
   called directly in a loop, same cores (CC in chunks of 10 000 and 50 000 configurations;
   statics in chunks of 2 000, the same in both);
3. scaling: the same sweep on a `distributed.LocalCluster` of 1 and of 2 worker processes
   (one thread each, the batch API's threads pinned to 1 by RAYON_NUM_THREADS);
4. the projected wall time of a 10^8-statics sweep per core count.
Every timing is the median of `--rounds` rounds (default 3), and every sweep's numbers are
checked equal to the direct loop's before they count.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import contikin
from contikin.workspace_map import sample_chunk


def timed(f, rounds):
    times, out = [], None
    for _ in range(rounds):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def direct(robot, vary_values, model, loads, samples, chunk, compliance):
    """The sweep's work without Dask: every design's chunks in a loop, then its metrics."""
    from contikin.design_sweep import _chunk_task, _design_task, design_robot

    out = []
    for value in vary_values:
        toml = design_robot(robot, {"segments[0].length_mm": value}).to_toml()
        metrics = [m for m, (_, s) in contikin.workspace_map.METRICS.items() if model == "statics" or not s]
        parts = [_chunk_task(toml, model, loads, 0, start, min(samples, start + chunk), 10.0, compliance)
                 for start in range(0, samples, chunk)]
        out.append(_design_task(0, metrics, 10.0, None, *parts))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    robot = contikin.Robot.tdcr_modeling()
    loads = {"tip_force_n": [0.1, 0.0, -0.1]}
    print(f"# contikin sweep benchmarks, {time.strftime('%Y-%m-%d')}, {cores} cores, rounds {args.rounds}")

    # 1. Solves per core-second, one chunk on all cores.
    for model, n, load, compliance in (("cc", 200_000, {}, False), ("statics", 4_000, loads, False),
                                       ("statics", 4_000, loads, True)):
        t, _ = timed(lambda: sample_chunk(robot, model, load, 0, 0, n, compliance), args.rounds)
        label = model + (" + tip compliance" if compliance else "")
        print(f"{label:<28} {n:>7} samples {t:8.3f} s  {n / t / cores:10.0f} samples per core-second")
        if model == "statics" and not compliance:
            per_core_second = n / t / cores
    for c in (1, 2, 8, 64, 512):
        hours = 1e8 / (per_core_second * c) / 3600
        print(f"  projected 10^8 statics (no compliance) on {c:>3} cores: {hours:8.2f} h")

    # 2. Dask overhead on this machine's threads, against the direct loop.
    vary = [80.0, 90.0, 100.0, 110.0, 120.0, 130.0]
    for model, samples, chunk, load in (("cc", 40_000, 10_000, {}), ("cc", 200_000, 50_000, {}),
                                        ("statics", 2_000, 2_000, loads)):
        kw = dict(samples_per_design=samples, model=model, loads=load or None, chunk_samples=chunk, progress=False,
                  seed=0, voxel_mm=10.0)
        compliance = model == "statics"
        t_direct, expected = timed(lambda: direct(robot, vary, model, load, samples, chunk, compliance), args.rounds)
        t_dask, ds = timed(lambda: contikin.sweep(robot, {"segments[0].length_mm": vary}, **kw), args.rounds)
        for i, row in enumerate(expected):
            for m, v in row.items():
                assert float(ds[m].values[i]) == v or (np.isnan(v) and np.isnan(float(ds[m].values[i]))), (m, i)
        print(f"{model:<8} {len(vary)} designs x {samples} samples in chunks of {chunk}: direct {t_direct:.3f} s, "
              f"dask threads {t_dask:.3f} s, overhead {100 * (t_dask / t_direct - 1):+.1f} %")

    # 3. Scaling over worker processes (one thread each).
    from distributed import Client, LocalCluster

    kw = dict(samples_per_design=1_000, model="statics", loads=loads, chunk_samples=500, progress=False, seed=0)
    vary12 = {"segments[0].length_mm": [70.0 + 5 * k for k in range(12)]}
    reference = contikin.sweep(robot, vary12, **kw)
    times = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                          env={"RAYON_NUM_THREADS": "1"}) as cluster, Client(cluster) as client:
            contikin.sweep(robot, {"segments[0].length_mm": [100.0]}, **dict(kw, samples_per_design=50),
                           client=client)  # warm the workers
            times[workers], ds = timed(lambda: contikin.sweep(robot, vary12, client=client, **kw), args.rounds)
        for m in ds.data_vars:
            assert np.array_equal(ds[m].values, reference[m].values, equal_nan=True), m
        print(f"LocalCluster {workers} worker process(es): 12 designs x 1000 statics {times[workers]:.3f} s")
    print(f"scaling 1 -> 2 workers: {times[1] / times[2]:.2f}x")


if __name__ == "__main__":
    main()

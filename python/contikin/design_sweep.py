"""Design sweeps: the workspace metrics of many candidate designs of one robot, as a Dask
graph run on this machine's threads by default or on a Dask cluster unchanged.

A sweep varies numbers of the robot's description by their paths in the robot files' schema:
``segments[0].length_mm``, ``segments[*].tendon_radius_mm`` (every segment),
``backbone.radius_mm``, ``actuator.pulley_radius_mm`` (the robot-wide actuator),
``segments[1].tendons[2].actuator.pulley_radius_mm`` (``*`` for every index). Every design
is built (and so checked) before anything runs. Each design's samples are split into chunks:
one task per (design, chunk) calls the batch API (GIL released), one task per design reduces
its chunks to the metrics (:data:`contikin.workspace_map.METRICS`). Every design uses the same
samples of the seed, so the same seed gives bitwise the same numbers whatever the scheduler,
the chunking or the number of workers.

With ``out=`` the results stream into a Zarr store as designs finish (each design's task
writes its own entries, then marks it done); ``resume=True`` computes only the designs not
yet marked done. Needs the ``dask`` extra: ``pip install "contikin[dask]"``.
"""

from __future__ import annotations

import copy
import functools
import itertools
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from contikin._contikin import Robot
from contikin.schema import Loads
from contikin.workspace_map import (METRICS, PER_SAMPLE, Model, _check_loads, check_model, check_samples,
                                check_seed, check_voxel, reached, sample_chunk, summarize, voxels)

if TYPE_CHECKING:
    import xarray

__all__ = ["sweep", "check", "design_robot", "pareto_front", "EXTRA"]

#: What ``pip install`` needs for sweeps.
EXTRA = 'pip install "contikin[dask]"'

_TOKEN = re.compile(r"^([a-z_][a-z0-9_]*)(?:\[(\*|\d+)\])?$")

#: Designs in one sweep, at most.
MAX_DESIGNS = 1_000_000


def _need_dask() -> None:
    try:
        import dask  # noqa: F401
        import xarray  # noqa: F401
    except ImportError as e:
        raise ImportError(f"sweeps run on Dask and return xarray: {EXTRA} (missing: {e.name})") from None


def _expand_tendons(segment: dict[str, Any], actuator: Mapping[str, Any] | None) -> None:
    """A shorthand segment (``hole_angles_rad``) written out as its tendons, each with the
    actuator it uses (the segment's own, or the robot-wide one)."""
    if "tendons" in segment or "hole_angles_rad" not in segment:
        return
    own = segment.pop("actuator", None) or actuator or {}
    segment["tendons"] = [{"hole_angle_rad": a, "actuator": copy.deepcopy(dict(own))}
                          for a in segment.pop("hole_angles_rad")]


def _set(node: Any, tokens: list[tuple[str, str | None]], value: float, path: str, root: dict[str, Any]) -> None:
    name, index = tokens[0]
    if not isinstance(node, dict):
        raise ValueError(f"{path}: {name!r} is not inside a table of the robot description")
    if len(tokens) == 1:
        if index is not None:
            raise ValueError(f"{path}: the last part must name a number, not an entry of a list")
        if name in node and (isinstance(node[name], (dict, list, str, bool)) or node[name] is None):
            raise ValueError(f"{path}: {name!r} is not a number of the robot description")
        node[name] = float(value)
        return
    if name == "tendons" and isinstance(node, dict):
        _expand_tendons(node, root.get("actuator"))
    if index is None:
        if name in ("segments", "tendons"):
            raise ValueError(f"{path}: {name} is a list: say which entry, {name}[k] or {name}[*]")
        # A table the description lacks (a backbone, say) is made; the robot's check says
        # whether what it then holds is complete.
        _set(node.setdefault(name, {}), tokens[1:], value, path, root)
        return
    items = node.get(name)
    if not isinstance(items, list):
        raise ValueError(f"{path}: {name!r} is not a list of the robot description")
    chosen = range(len(items)) if index == "*" else [int(index)]
    for k in chosen:
        if not 0 <= k < len(items):
            raise ValueError(f"{path}: {name}[{k}] does not exist (there are {len(items)})")
        _set(items[k], tokens[1:], value, path, root)


def _tokens(path: str) -> list[tuple[str, str | None]]:
    if not isinstance(path, str) or not path:
        raise ValueError(f"a design variable is a path such as 'segments[0].length_mm', got {path!r}")
    out = []
    for part in path.split("."):
        m = _TOKEN.match(part)
        if m is None:
            raise ValueError(f"{path}: cannot read {part!r} (expected name or name[k] or name[*])")
        out.append((m.group(1), m.group(2)))
    return out


def design_robot(base: Robot, values: Mapping[str, float]) -> Robot:
    """``base`` with each path of ``values`` set to its number (see the module): a new robot,
    checked as a robot file is; an error names the path."""
    description = json.loads(base.to_json())
    for path, value in values.items():
        _set(description, _tokens(path), value, path, description)
    try:
        return Robot.from_json(json.dumps(description))
    except ValueError as e:
        shown = ", ".join(f"{k} = {v:g}" for k, v in values.items())
        raise ValueError(f"the design {shown} is not a valid robot: {e}") from None


def _grid(vary: Mapping[str, Sequence[float]]) -> tuple[list[str], list[NDArray[np.float64]], NDArray[np.float64]]:
    names, axes = [], []
    for path, values in vary.items():
        v = np.asarray(values, dtype=np.float64) if not isinstance(values, (str, bytes)) else np.array([])
        if v.ndim != 1 or len(v) == 0:
            raise ValueError(f"vary[{path!r}]: give a non-empty list of numbers, got {values!r}")
        if not np.isfinite(v).all():
            raise ValueError(f"vary[{path!r}]: every value must be finite, got {values!r}")
        if len(np.unique(v)) != len(v):
            raise ValueError(f"vary[{path!r}]: a value is repeated in {values!r}")
        names.append(path)
        axes.append(v)
    table = np.array(list(itertools.product(*axes)), dtype=np.float64).reshape(-1, len(names))
    return names, axes, table


def _latin_hypercube(vary: Mapping[str, Sequence[float]], designs: int, seed: int
                     ) -> tuple[list[str], NDArray[np.float64]]:
    from scipy.stats import qmc  # type: ignore[import-untyped]

    names, lo, hi = [], [], []
    for path, bounds in vary.items():
        b = np.asarray(bounds, dtype=np.float64) if not isinstance(bounds, (str, bytes)) else np.array([])
        if b.shape != (2,) or not np.isfinite(b).all() or not b[0] < b[1]:
            raise ValueError(f"vary[{path!r}]: a Latin hypercube takes [low, high] with low < high, got {bounds!r}")
        names.append(path)
        lo.append(b[0])
        hi.append(b[1])
    unit = qmc.LatinHypercube(d=len(names), rng=np.random.default_rng([seed, 1 << 32])).random(designs)
    return names, qmc.scale(unit, lo, hi)


@functools.lru_cache(maxsize=64)
def _robot_of(toml: str) -> Robot:
    """The robot of a design's TOML, parsed once per worker process for all its chunks."""
    return Robot.from_toml(toml)


def _chunk_task(toml: str, model: Model, loads: dict[str, list[float]], seed: int, start: int, stop: int,
                voxel_mm: float, compliance: bool) -> dict[str, NDArray[Any]]:
    robot = _robot_of(toml)
    s = sample_chunk(robot, model, loads, seed, start, stop, compliance)
    part = {k: s[k] for k in PER_SAMPLE}
    part["voxels"], part["voxel_counts"] = voxels(s["tip_mm"][reached(s)], voxel_mm)
    return part


def _design_task(index: int, metrics: list[str], voxel_mm: float, store: str | None,
                 *parts: dict[str, NDArray[Any]]) -> dict[str, float]:
    values = summarize(parts, voxel_mm, metrics)
    if store is not None:
        import zarr

        group = zarr.open_group(store, mode="r+")
        for m in metrics:
            _array(group, m)[index] = values[m]
        _array(group, "done")[index] = True
    return values


def _spec(base: Robot, names: list[str], table: NDArray[np.float64], metrics: list[str], model: str,
          loads: dict[str, list[float]], samples: int, seed: int, voxel_mm: float) -> dict[str, Any]:
    return {"robot": base.to_toml(), "variables": names, "designs": table.tolist(), "metrics": metrics,
            "model": model, "loads": loads, "samples_per_design": samples, "seed": seed, "voxel_mm": voxel_mm}


def _array(group: Any, name: str) -> Any:
    """The Zarr array ``name`` of ``group`` (refusing a group or a missing one)."""
    import zarr

    found = group.get(name)
    if not isinstance(found, zarr.Array):
        raise ValueError(f"the sweep store has no array {name!r}: it was not written by contikin.sweep")
    return found


def _open_store(out: str, spec: dict[str, Any], resume: bool) -> NDArray[np.bool_]:
    """The store at ``out`` for ``spec``: created (refusing to overwrite one unless
    resuming), or reopened to resume (refusing another sweep's). Returns which designs are
    done."""
    import zarr

    n = len(spec["designs"])
    path = Path(out)
    if path.exists():
        if not resume:
            raise FileExistsError(f"{out} exists: resume=True (--resume) finishes it, or remove it first")
        group = zarr.open_group(out, mode="r+")
        if group.attrs.get("contikin_sweep") != spec:
            raise ValueError(f"{out} holds another sweep (robot, variables, metrics, loads, samples or seed "
                             "differ): it cannot be resumed with these settings")
        return np.asarray(_array(group, "done")[:], dtype=bool)
    group = zarr.open_group(out, mode="w")
    group.attrs["contikin_sweep"] = spec
    for m in spec["metrics"]:
        group.create_array(m, shape=(n,), chunks=(1,), dtype="float64", fill_value=np.nan)
    group.create_array("done", shape=(n,), chunks=(1,), dtype="bool", fill_value=False)
    return np.zeros(n, dtype=bool)


@dataclass(frozen=True)
class _Plan:
    """A sweep checked and laid out: its designs built, nothing run."""

    names: list[str]
    axes: list[NDArray[np.float64]] | None
    table: NDArray[np.float64]
    robots: list[str]
    spec: dict[str, Any]


def _plan(base_robot: Robot, vary: Mapping[str, Sequence[float]], metrics: Sequence[str] | None, *,
          samples_per_design: int, model: Model, loads: Loads | Mapping[str, Any] | None, seed: int, design: str,
          designs: int | None, voxel_mm: float, chunk_samples: int) -> _Plan:
    if not isinstance(base_robot, Robot):
        raise TypeError(f"base_robot must be a contikin.Robot, got {type(base_robot).__name__}")
    if not isinstance(vary, Mapping) or not vary:
        raise ValueError("vary: give at least one design variable, e.g. {'segments[0].length_mm': [100, 150]}")
    chosen = ([m for m, (_, s) in METRICS.items() if model == "statics" or not s] if metrics is None
              else [metrics] if isinstance(metrics, str) else list(metrics))
    if not chosen:
        raise ValueError("metrics: give at least one metric")
    check_model(base_robot, model, chosen)
    samples = check_samples("samples_per_design", samples_per_design)
    check_samples("chunk_samples", chunk_samples)
    seed = check_seed(seed)
    voxel_mm = check_voxel(voxel_mm, base_robot.reach_mm)
    checked = {k: v.tolist() for k, v in _check_loads(loads).items()}
    if model == "cc" and checked:
        raise ValueError("loads need model='statics' (the constant-curvature model has no loads)")
    axes: list[NDArray[np.float64]] | None = None
    if design == "grid":
        if designs is not None:
            raise ValueError("designs= is the size of a Latin hypercube (design='lhs'); a grid has every combination")
        names, axes, table = _grid(vary)
    elif design == "lhs":
        if isinstance(designs, bool) or not isinstance(designs, int) or not 1 <= designs <= MAX_DESIGNS:
            raise ValueError(f"design='lhs' needs designs= an int in [1, {MAX_DESIGNS}], got {designs!r}")
        names, table = _latin_hypercube(vary, designs, seed)
    else:
        raise ValueError(f"design must be 'grid' or 'lhs', got {design!r}")
    if len(table) > MAX_DESIGNS:
        raise ValueError(f"{len(table)} designs: at most {MAX_DESIGNS} per sweep")
    # Every design built, so checked, before anything runs.
    robots = []
    for row in table:
        robot = design_robot(base_robot, dict(zip(names, row)))
        try:
            check_model(robot, model, chosen)
            check_voxel(voxel_mm, robot.reach_mm)
        except ValueError as e:
            shown = ", ".join(f"{k} = {v:g}" for k, v in zip(names, row))
            raise ValueError(f"the design {shown}: {e}") from None
        robots.append(robot.to_toml())
    spec = _spec(base_robot, names, table, chosen, model, checked, samples, seed, voxel_mm)
    return _Plan(names, axes, table, robots, spec)


def check(base_robot: Robot, vary: Mapping[str, Sequence[float]], metrics: Sequence[str] | None = None, *,
          samples_per_design: int = 1000, model: Model = "cc", loads: Loads | Mapping[str, Any] | None = None,
          seed: int = 0, design: str = "grid", designs: int | None = None, voxel_mm: float = 10.0,
          chunk_samples: int = 10_000) -> int:
    """Checks a sweep as :func:`sweep` would (every design built) without running it; returns
    the number of designs. Raises ValueError naming what is wrong."""
    return len(_plan(base_robot, vary, metrics, samples_per_design=samples_per_design, model=model, loads=loads,
                     seed=seed, design=design, designs=designs, voxel_mm=voxel_mm,
                     chunk_samples=chunk_samples).table)


def sweep(base_robot: Robot, vary: Mapping[str, Sequence[float]], metrics: Sequence[str] | None = None, *,
          samples_per_design: int = 1000, model: Model = "cc", loads: Loads | Mapping[str, Any] | None = None,
          seed: int = 0, design: Literal["grid", "lhs"] = "grid", designs: int | None = None,
          voxel_mm: float = 10.0, chunk_samples: int = 10_000, client: Any = None, scheduler: str = "threads",
          out: str | Path | None = None, resume: bool = False, progress: bool = True) -> xarray.Dataset:
    """The metrics of every design (see the module) as an ``xarray.Dataset``: one dimension
    per variable for ``design="grid"`` (the listed values of each), or a ``design``
    dimension with the variables as coordinates for ``design="lhs"`` (``designs`` points of
    a Latin hypercube over each variable's [low, high]); one data variable per metric
    (:data:`contikin.workspace_map.METRICS`; by default every one the model has).

    ``samples_per_design`` configurations per design (``contikin.workspace``) under
    ``model`` and ``loads``, split into chunks of ``chunk_samples``; ``voxel_mm`` (mm) is the
    side of the voxels counting the reachable volume. Runs on ``client`` (a
    ``dask.distributed.Client``) when given, else on the local ``scheduler`` ("threads",
    "synchronous" or "processes"); ``progress`` shows Dask's progress bar. ``out``: a Zarr
    store the results stream into, ``resume``: finish the one there.

    >>> import contikin
    >>> ds = contikin.sweep(contikin.Robot.paper(), {"segments[*].length_mm": [120.0, 155.0]},
    ...                     samples_per_design=500, progress=False)
    >>> ds["reachable_volume_mm3"].dims
    ('segments[*].length_mm',)
    >>> bool(ds["reachable_volume_mm3"][0] < ds["reachable_volume_mm3"][1])
    True
    """
    _need_dask()
    import dask
    import xarray as xr

    if scheduler not in ("threads", "synchronous", "processes"):
        raise ValueError(f"scheduler must be 'threads', 'synchronous' or 'processes' (or give client=), got {scheduler!r}")
    plan = _plan(base_robot, vary, metrics, samples_per_design=samples_per_design, model=model, loads=loads,
                 seed=seed, design=design, designs=designs, voxel_mm=voxel_mm, chunk_samples=chunk_samples)
    spec, table, names = plan.spec, plan.table, plan.names
    chosen, samples, voxel_mm, seed, checked = (spec["metrics"], spec["samples_per_design"], spec["voxel_mm"],
                                                spec["seed"], spec["loads"])
    store = None if out is None else str(out)
    done = np.zeros(len(table), dtype=bool) if store is None else _open_store(store, spec, resume)
    compliance = "mean_tip_compliance_mm_per_n" in chosen
    todo = np.flatnonzero(~done)
    tasks = []
    # Pure tasks: each key is a hash of the task's inputs, so two sweeps on one cluster share
    # a key only where they compute the same thing.
    chunk_of = dask.delayed(_chunk_task, pure=True)
    design_of = dask.delayed(_design_task, pure=True)
    for d in todo:
        parts = [chunk_of(plan.robots[d], model, checked, seed, start, min(samples, start + chunk_samples), voxel_mm,
                          compliance) for start in range(0, samples, chunk_samples)]
        tasks.append(design_of(int(d), chosen, voxel_mm, store, *parts))
    if store is not None and done.any() and progress:
        print(f"resuming {store}: {int(done.sum())} of {len(table)} designs already written, {len(todo)} to go")
    results = _run(tasks, client, scheduler, progress)
    values = np.full((len(chosen), len(table)), np.nan)
    for d, r in zip(todo, results):
        values[:, d] = [r[m] for m in chosen]
    if store is not None and done.any():
        import zarr

        group = zarr.open_group(store, mode="r")
        for i, m in enumerate(chosen):
            values[i, done] = np.asarray(_array(group, m)[:])[done]
    attrs = {"model": model, "samples_per_design": samples, "seed": seed, "voxel_mm": voxel_mm,
             "loads": json.dumps(checked), **{f"about_{m}": METRICS[m][0] for m in chosen}}
    if plan.axes is not None:
        shape = tuple(len(a) for a in plan.axes)
        return xr.Dataset({m: (tuple(names), values[i].reshape(shape)) for i, m in enumerate(chosen)},
                          coords={n: a for n, a in zip(names, plan.axes)}, attrs=attrs)
    return xr.Dataset({m: (("design",), values[i]) for i, m in enumerate(chosen)},
                      coords={"design": np.arange(len(table)), **{n: ("design", table[:, j]) for j, n in enumerate(names)}},
                      attrs=attrs)


def _run(tasks: list[Any], client: Any, scheduler: str, progress: bool) -> list[dict[str, float]]:
    import dask

    if not tasks:
        return []
    if client is not None:
        from distributed import progress as distributed_progress

        futures = client.compute(tasks)
        if progress:
            distributed_progress(futures)
        return list(client.gather(futures))
    if progress:
        import sys

        from dask.diagnostics import ProgressBar

        # On stderr, redrawn every second (a log gets a line a second, not ten).
        with ProgressBar(dt=1.0, out=sys.stderr):
            return list(dask.compute(*tasks, scheduler=scheduler))
    return list(dask.compute(*tasks, scheduler=scheduler))


def pareto_front(ds: xarray.Dataset, maximize: Sequence[str] = (), minimize: Sequence[str] = ()) -> NDArray[np.bool_]:
    """Which designs of a sweep are on the Pareto front of the metrics (no other design at
    least as good in every one and better in one), shaped like the metrics; designs with a
    NaN metric are never on it."""
    names = list(maximize) + list(minimize)
    if not names:
        raise ValueError("pareto_front: name at least one metric to maximize or minimize")
    for n in names:
        if n not in ds.data_vars:
            raise ValueError(f"pareto_front: {n!r} is not a metric of this sweep ({', '.join(map(str, ds.data_vars))})")
    shape = ds[names[0]].shape
    # Minimize every column: maximized metrics negated.
    cost = np.stack([(-1.0 if n in maximize else 1.0) * ds[n].values.ravel() for n in names], axis=1)
    finite = np.isfinite(cost).all(axis=1)
    front = np.zeros(len(cost), dtype=bool)
    idx = np.flatnonzero(finite)
    c = cost[idx]
    for k, row in enumerate(c):
        dominated = ((c <= row).all(axis=1) & (c < row).any(axis=1)).any()
        front[idx[k]] = not dominated
    return front.reshape(shape)


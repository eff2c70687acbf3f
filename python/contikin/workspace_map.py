"""Workspace maps of one robot: where the tip goes over sampled configurations, with what
tendon tensions, how far it sags under the loads and how compliant it is there.

The samples are configurations q: each segment's bending plane ``phi`` uniform on
[0, 2 pi) and its bend ``theta = theta_max * sqrt(u)`` (u uniform on [0, 1]: uniform over the
disc of (theta cos phi, theta sin phi)). Their servo angles follow (paper eq. 8); samples a
servo cannot reach are kept but marked (``in_range``) and left out of every summary. Under
``model="statics"`` each in-range sample's servo angles are solved as the load-aware statics
(displacement control, every tendon taut or slack) under the loads.

Sample i of a seed is the same whatever the number of samples asked for, the chunking or
the machine: random numbers come in fixed blocks of 4096 samples, block b from
``numpy.random.default_rng([seed, b])``.

>>> import contikin
>>> ws = contikin.workspace(contikin.Robot.paper(), samples=2000, seed=1, voxel_mm=10.0)
>>> ws.tip_mm.shape, bool(ws.in_range.all())
((2000, 3), True)
>>> bool(ws.tip_mm[:, 2].max() <= ws.reach_mm)
True
"""

from __future__ import annotations

import math
import threading
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from contikin._contikin import Robot
from contikin.schema import Loads

if TYPE_CHECKING:
    import xarray

__all__ = ["Workspace", "workspace", "METRICS", "summarize", "voxels", "voxel_indices"]

#: Samples per random block (see the module's doc): fixed, so that a sample's numbers do not
#: depend on how the samples are split.
BLOCK_SAMPLES = 4096

#: The largest number of samples one call maps (memory: about 0.4 KB per sample).
MAX_SAMPLES = 5_000_000

#: Summary metrics: name -> (what it is, whether it needs the statics).
METRICS: dict[str, tuple[str, bool]] = {
    "reachable_volume_mm3": ("voxels (voxel_mm on a side) holding a reached tip, times a voxel's volume (mm^3)", False),
    "voxel_coverage": ("Good-Turing estimate of the share of the reached tips' probability that falls in voxels "
                       "already seen (1 - voxels hit once / reached samples): near 1, more samples add little "
                       "volume; well below, the volume is a lower bound that grows with the samples", False),
    "reachable_share": ("share of the samples the servos reach (and, for the statics, that converge with no tendon "
                        "past its rated load)", False),
    "max_tension_n": ("largest tendon tension over the reached samples (N)", True),
    "max_sag_mm": ("largest distance of a loaded tip from the constant-curvature tip of the same servo angles (mm)", True),
    "mean_tip_compliance_mm_per_n": ("mean over the reached samples of the tip compliance's largest singular value "
                                     "(mm/N: how far a newton at the tip moves it, the tendons held)", True),
    "slack_share": ("share of the reached samples with a slack tendon", True),
    "over_limit_share": ("share of the solved samples (in range, converged) with a tendon past its max_tension_n: "
                         "commands the board refuses, so not reached", True),
}

#: The per-sample flags and values the metrics reduce (besides the voxels).
PER_SAMPLE = ("in_range", "converged", "over_limit", "max_tension_n", "slack", "sag_mm", "tip_compliance_mm_per_n")

#: Serialises the statics of robots with rated loads: their over-limit warning is silenced
#: (the map counts those samples instead) by a filter, which is global state.
_WARNINGS = threading.Lock()

Model = Literal["cc", "statics"]


def unit_samples(seed: int, start: int, stop: int, width: int) -> NDArray[np.float64]:
    """The uniform numbers on [0, 1) of samples ``start`` to ``stop`` (``width`` per sample):
    the same for a sample whatever the range it is asked in."""
    if stop <= start:
        return np.empty((0, width))
    first, last = start // BLOCK_SAMPLES, (stop - 1) // BLOCK_SAMPLES
    blocks = [np.random.default_rng([seed, b]).random((BLOCK_SAMPLES, width)) for b in range(first, last + 1)]
    stacked = np.concatenate(blocks)
    offset = first * BLOCK_SAMPLES
    return stacked[start - offset:stop - offset]


def configurations(robot: Robot, u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Configurations (rad, ``(n, dof)``) of uniform numbers ``u`` ``(n, dof)``: phi = 2 pi u,
    theta = theta_max sqrt(u), segment by segment."""
    q = np.empty_like(u)
    limits = np.asarray(robot.bend_limits_rad)
    q[:, 0::2] = 2.0 * math.pi * u[:, 0::2]
    q[:, 1::2] = limits * np.sqrt(u[:, 1::2])
    return q


def _servo_ranges(robot: Robot) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    lo, hi = [], []
    for segment in robot.segments:
        for tendon in segment["tendons"]:
            lo.append(tendon["actuator"]["min_deg"])
            hi.append(tendon["actuator"]["max_deg"])
    return np.asarray(lo), np.asarray(hi)


def _check_loads(loads: Loads | Mapping[str, Any] | None) -> dict[str, NDArray[np.float64]]:
    """The loads as (3,) arrays, every name checked."""
    known = ("tip_force_n", "tip_moment_nmm", "gravity_mps2")
    out: dict[str, NDArray[np.float64]] = {}
    for name, value in dict(loads or {}).items():
        if name not in known:
            raise ValueError(f"loads: unknown load {name!r} (known: {', '.join(known)})")
        v = np.asarray(value, dtype=np.float64)
        if v.shape != (3,) or not np.isfinite(v).all():
            raise ValueError(f"loads: {name} must be 3 finite numbers (one load for every sample), got {value!r}")
        out[name] = v
    return out


def has_backbone(robot: Robot) -> bool:
    """True when the statics can use ``robot`` as it is: a robot-wide backbone, or one per
    segment."""
    return robot.backbone_description is not None or all("backbone" in seg for seg in robot.segments)


def check_model(robot: Robot, model: str, metrics: Sequence[str]) -> None:
    """Refuses an unknown model or metric, a statics metric of the CC model, or the statics of
    a robot without a backbone, naming what is wrong."""
    if model not in ("cc", "statics"):
        raise ValueError(f"model must be 'cc' or 'statics', got {model!r}")
    for m in metrics:
        if m not in METRICS:
            raise ValueError(f"unknown metric {m!r} (known: {', '.join(METRICS)})")
        if METRICS[m][1] and model == "cc":
            raise ValueError(f"metric {m!r} needs model='statics' (tensions, sag and compliance come from the statics)")
    if model == "statics" and not has_backbone(robot):
        raise ValueError("model='statics' needs a backbone stiffness: give the robot a backbone "
                         "(backbone=, or the robot file's [backbone])")


def sample_chunk(robot: Robot, model: Model, loads: Mapping[str, Any] | None, seed: int, start: int, stop: int,
                 compliance: bool) -> dict[str, NDArray[Any]]:
    """Samples ``start`` to ``stop`` of a seed on one robot: every per-sample array of
    :class:`Workspace` (the statics ones NaN or False under the CC model)."""
    u = unit_samples(seed, start, stop, robot.dof)
    q = configurations(robot, u)
    n, width = len(q), robot.n_tendons
    cc_tip = robot.position(q).reshape(n, 3)
    angles = robot.servo_angles(q, check=False).reshape(n, width)
    lo, hi = _servo_ranges(robot)
    in_range: NDArray[np.bool_] = np.asarray(((angles >= lo) & (angles <= hi)).all(axis=1), dtype=bool)
    out: dict[str, NDArray[Any]] = {
        "q": q, "servo_angles_deg": angles, "cc_tip_mm": cc_tip, "in_range": in_range,
        "tip_mm": cc_tip.copy(), "converged": in_range.copy(),
        "over_limit": np.zeros(n, dtype=bool), "max_tension_n": np.full(n, np.nan), "slack": np.zeros(n, dtype=bool),
        "sag_mm": np.full(n, np.nan), "tip_compliance_mm_per_n": np.full(n, np.nan),
    }
    if model == "statics" and in_range.any():
        rows = np.flatnonzero(in_range)

        def solve() -> Any:
            return robot.statics(servo_angles_deg=angles[rows], loads=dict(loads or {}),  # type: ignore[arg-type]
                                 tip_compliance=compliance)

        if _has_limits(robot):
            with _WARNINGS, warnings.catch_warnings():
                warnings.filterwarnings("ignore", message="statics: tendon .* above its max_tension_n",
                                        category=UserWarning)
                r = solve()
        else:
            r = solve()
        converged = np.asarray(r.converged, dtype=bool)
        tensions = np.asarray(r.tensions_n)
        out["tip_mm"][rows] = r.tip_mm
        out["converged"][rows] = converged
        ok = rows[converged]
        out["max_tension_n"][ok] = tensions[converged].max(axis=1)
        out["slack"][ok] = (tensions[converged] <= 0.0).any(axis=1)
        out["over_limit"][ok] = np.asarray(r.over_limit)[converged].any(axis=1)
        out["sag_mm"][ok] = np.linalg.norm(r.tip_mm[converged] - cc_tip[ok], axis=1)
        if compliance and r.tip_compliance_mm_per_n is not None:
            c = r.tip_compliance_mm_per_n[converged]
            out["tip_compliance_mm_per_n"][ok] = np.linalg.svd(c, compute_uv=False)[:, 0] if len(c) else []
        out["tip_mm"][rows[~converged]] = np.nan
    return out


#: Voxel indices per axis lie in [-2^20, 2^20): three pack into one int64 key.
_VOXEL_BITS = 21
_VOXEL_OFFSET = 1 << (_VOXEL_BITS - 1)


def _has_limits(robot: Robot) -> bool:
    return any("max_tension_n" in t for s in robot.segments for t in s["tendons"])


def reached(part: Mapping[str, NDArray[Any]]) -> NDArray[np.bool_]:
    """The samples every summary counts: within the servos' ranges, converged, and no tendon
    past its rated load."""
    return np.asarray(part["in_range"] & part["converged"] & ~part["over_limit"], dtype=bool)


def voxels(tip_mm: NDArray[np.float64], voxel_mm: float) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The distinct voxels of cubes ``voxel_mm`` on a side holding the tips (sorted keys,
    each voxel's three integer indices packed into one int64) and how many tips each holds.
    Refuses voxels so small that an index passes 2^20 (a tip a million voxels away)."""
    if len(tip_mm) == 0:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    index = np.floor(tip_mm / voxel_mm)
    if np.abs(index).max() >= _VOXEL_OFFSET:
        raise ValueError(f"voxel_mm = {voxel_mm:g} is too small for tips {np.abs(tip_mm).max():.4g} mm away "
                         f"(at most {_VOXEL_OFFSET} voxels from the base per axis)")
    shifted = index.astype(np.int64) + _VOXEL_OFFSET
    packed = (shifted[:, 0] << (2 * _VOXEL_BITS)) | (shifted[:, 1] << _VOXEL_BITS) | shifted[:, 2]
    keys, counts = np.unique(packed, return_counts=True)
    return keys, counts.astype(np.int64)


def voxel_indices(keys: NDArray[np.int64]) -> NDArray[np.int64]:
    """The (k, 3) integer voxel indices of packed keys (:func:`voxels`)."""
    mask = (1 << _VOXEL_BITS) - 1
    return np.stack([(keys >> (2 * _VOXEL_BITS)) & mask, (keys >> _VOXEL_BITS) & mask, keys & mask],
                    axis=1) - _VOXEL_OFFSET


def _merged_voxels(parts: Sequence[Mapping[str, NDArray[Any]]]) -> NDArray[np.int64]:
    """The tips per distinct voxel over every part."""
    keys = np.concatenate([p["voxels"] for p in parts])
    counts = np.concatenate([p["voxel_counts"] for p in parts])
    if len(keys) == 0:
        return np.empty(0, dtype=np.int64)
    _, inverse = np.unique(keys, return_inverse=True)
    return np.bincount(inverse, weights=counts).astype(np.int64)


def summarize(parts: Sequence[Mapping[str, NDArray[Any]]], voxel_mm: float,
              metrics: Sequence[str]) -> dict[str, float]:
    """The summary metrics of the samples in ``parts`` (in sample order; each with a
    ``voxels`` array and the per-sample arrays): the same numbers however the samples were
    split, since every sum is taken over all of them at once."""
    def joined(name: str) -> NDArray[Any]:
        return np.concatenate([p[name] for p in parts])

    valid = np.concatenate([reached(p) for p in parts])
    count = int(valid.sum())
    solved = joined("in_range") & joined("converged")
    out: dict[str, float] = {}
    per_voxel = _merged_voxels(parts) if {"reachable_volume_mm3", "voxel_coverage"} & set(metrics) else None
    for m in metrics:
        if m == "reachable_volume_mm3":
            assert per_voxel is not None
            out[m] = float(len(per_voxel)) * voxel_mm ** 3
        elif m == "voxel_coverage":
            assert per_voxel is not None
            out[m] = 1.0 - float((per_voxel == 1).sum()) / count if count else math.nan
        elif m == "reachable_share":
            out[m] = count / len(valid) if len(valid) else math.nan
        elif m == "over_limit_share":
            out[m] = float(joined("over_limit")[solved].mean()) if solved.any() else math.nan
        elif m == "slack_share":
            out[m] = float(joined("slack")[valid].mean()) if count else math.nan
        else:
            name = {"max_tension_n": "max_tension_n", "max_sag_mm": "sag_mm",
                    "mean_tip_compliance_mm_per_n": "tip_compliance_mm_per_n"}[m]
            values = joined(name)[valid]
            if not count:
                out[m] = math.nan
            elif m == "mean_tip_compliance_mm_per_n":
                out[m] = float(values.mean())
            else:
                out[m] = float(values.max())
    return out


@dataclass(frozen=True)
class Workspace:
    """The sampled workspace of one robot (``workspace(...)``): per-sample arrays (sample
    axis first) and their summaries."""

    model: Model
    voxel_mm: float
    seed: int
    reach_mm: float
    q: NDArray[np.float64]
    """Configurations (rad, (N, dof))."""
    servo_angles_deg: NDArray[np.float64]
    """Their servo angles (deg, (N, n_tendons); eq. 8, unclipped)."""
    in_range: NDArray[np.bool_]
    """Whether every servo angle is within its servo's range."""
    tip_mm: NDArray[np.float64]
    """Tip (mm, base frame): the CC tip, or the loaded one under model="statics" (NaN where
    the statics did not converge)."""
    cc_tip_mm: NDArray[np.float64]
    """The constant-curvature tip of the same configuration (mm)."""
    converged: NDArray[np.bool_]
    """The statics converged (to a stable equilibrium); the CC model: in range."""
    over_limit: NDArray[np.bool_]
    """A tendon carries more than its max_tension_n (the board refuses the command)."""
    max_tension_n: NDArray[np.float64]
    """Largest tendon tension (N; NaN where not solved)."""
    slack: NDArray[np.bool_]
    """Whether a tendon is slack."""
    sag_mm: NDArray[np.float64]
    """Distance of the loaded tip from the CC tip (mm; NaN where not solved)."""
    tip_compliance_mm_per_n: NDArray[np.float64]
    """Largest singular value of the tip compliance (mm/N, the tendons held); NaN where not
    solved or not asked for."""
    loads: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    @property
    def reached(self) -> NDArray[np.bool_]:
        """The samples every summary counts: in range, converged, no tendon past its rated
        load."""
        return reached({name: getattr(self, name) for name in PER_SAMPLE})

    def summary(self, metrics: Sequence[str] | None = None) -> dict[str, float]:
        """The sweep's metrics of this map (``METRICS``; by default all the model has)."""
        names = list(metrics) if metrics is not None else [m for m, (_, s) in METRICS.items()
                                                           if self.model == "statics" or not s]
        part = {name: getattr(self, name) for name in PER_SAMPLE}
        part["voxels"], part["voxel_counts"] = voxels(self.tip_mm[self.reached], self.voxel_mm)
        return summarize([part], self.voxel_mm, names)

    @property
    def reachable_volume_mm3(self) -> float:
        """Voxels of ``voxel_mm`` holding a reached tip, times a voxel's volume (mm^3): an
        estimate that grows with the samples towards the volume (a 3-D workspace) or toward
        area x voxel_mm (a one-segment robot's surface)."""
        return self.summary(["reachable_volume_mm3"])["reachable_volume_mm3"]

    @property
    def voxel_coverage(self) -> float:
        """Good-Turing coverage of the voxel map (``METRICS["voxel_coverage"]``): near 1 the
        reachable volume has converged; well below it, give more samples or larger voxels."""
        return self.summary(["voxel_coverage"])["voxel_coverage"]

    def slice(self, z_mm: float, thickness_mm: float | None = None) -> NDArray[np.float64]:
        """The reached tips (mm, (k, 3)) within thickness_mm / 2 (default: voxel_mm / 2) of
        the height z_mm."""
        half = (self.voxel_mm if thickness_mm is None else thickness_mm) / 2.0
        tips = self.tip_mm[self.reached]
        return tips[np.abs(tips[:, 2] - z_mm) <= half]

    def __len__(self) -> int:
        return len(self.q)

    def to_xarray(self) -> xarray.Dataset:
        """The per-sample arrays as an ``xarray.Dataset`` (dimension ``sample``; needs the
        ``dask`` extra's xarray)."""
        import xarray as xr

        data = {name: (("sample",) + tuple(f"{name}_{i}" for i in range(getattr(self, name).ndim - 1)),
                       getattr(self, name))
                for name in ("q", "servo_angles_deg", "tip_mm", "cc_tip_mm") + PER_SAMPLE}
        return xr.Dataset(data, attrs={"model": self.model, "voxel_mm": self.voxel_mm, "seed": self.seed,
                                       **{k: v.tolist() for k, v in self.loads.items()}})


def check_samples(name: str, samples: object) -> int:
    """A positive sample count, as an int (a bool or a float is refused)."""
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {type(samples).__name__}")
    if not 1 <= samples <= MAX_SAMPLES:
        raise ValueError(f"{name} must be in [1, {MAX_SAMPLES}], got {samples}")
    return int(samples)


def check_seed(seed: object) -> int:
    """A seed in [0, 2^63) as an int."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2 ** 63:
        raise ValueError(f"seed must be an int in [0, 2^63), got {seed!r}")
    return int(seed)


def check_voxel(voxel_mm: object, reach_mm: float) -> float:
    """A positive, finite voxel side (mm), large enough to index the tips of a robot of
    ``reach_mm`` (mm)."""
    if isinstance(voxel_mm, bool) or not isinstance(voxel_mm, (int, float, np.floating, np.integer)) \
            or not (math.isfinite(voxel_mm) and voxel_mm > 0):
        raise ValueError(f"voxel_mm must be a positive number of mm, got {voxel_mm!r}")
    if reach_mm / voxel_mm >= _VOXEL_OFFSET - 1:
        raise ValueError(f"voxel_mm = {voxel_mm:g} is too small for tips {reach_mm:.4g} mm away "
                         f"(at most {_VOXEL_OFFSET - 1} voxels from the base per axis)")
    return float(voxel_mm)


def workspace(robot: Robot, samples: int = 10_000, model: Model = "cc", loads: Loads | None = None, *,
              seed: int = 0, voxel_mm: float = 10.0, tip_compliance: bool = True, chunk_samples: int = 10_000,
              progress: Callable[[int, int], object] | None = None) -> Workspace:
    """The workspace of ``robot`` over ``samples`` sampled configurations (see the module):
    under ``model="cc"`` the constant-curvature tips, under ``"statics"`` the loaded ones
    (``loads``: ``tip_force_n``, ``tip_moment_nmm``, ``gravity_mps2``, each (3,)), with the
    tensions, the sag and (``tip_compliance``) the compliance of each. Runs in chunks of
    ``chunk_samples`` on all cores (the batch API's threads), calling ``progress(done,
    samples)`` after each; Ctrl-C stops it between chunks. ``voxel_mm`` (mm) is the side of
    the voxels that count the reachable volume: a lower bound that grows with the samples
    until ``voxel_coverage`` nears 1."""
    samples = check_samples("samples", samples)
    chunk_samples = check_samples("chunk_samples", chunk_samples)
    seed = check_seed(seed)
    voxel_mm = check_voxel(voxel_mm, robot.reach_mm)
    checked_loads = _check_loads(loads)
    check_model(robot, model, [])
    if model == "cc" and checked_loads:
        raise ValueError("loads need model='statics' (the constant-curvature model has no loads)")
    parts = []
    for start in range(0, samples, chunk_samples):
        stop = min(samples, start + chunk_samples)
        parts.append(sample_chunk(robot, model, checked_loads, seed, start, stop, tip_compliance))
        if progress is not None:
            progress(stop, samples)
    joined = {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}
    return Workspace(model=model, voxel_mm=voxel_mm, seed=seed, reach_mm=robot.reach_mm, loads=checked_loads,
                     **joined)

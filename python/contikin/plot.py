"""Pictures of a robot, a trajectory and its servo angles (the paper's Figs. 6-8).

Needs matplotlib (``pip install contikin[plot]``). Every function draws into the axes it is
given (or new ones) and returns them; coordinates are in mm, time in s, servo angles in deg.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence, cast

import numpy as np

from contikin import Robot, TrajectoryResult

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.axes3d import Axes3D  # type: ignore[import-untyped]

__all__ = ["robot", "trajectory", "servo_angles", "save"]

_SEGMENT_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:purple"]


def _axes3d(ax: Axes3D | None) -> Axes3D:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6, 6))
    return fig.add_subplot(projection="3d")  # type: ignore[return-value]


def _equal_aspect(ax: Axes3D, points: np.ndarray) -> None:
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1.0)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(max(0.0, centre[2] - half), centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, (centre[2] + half - max(0.0, centre[2] - half)) / (2 * half)))
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")


def save(ax: Axes | Axes3D, path: str | Path, dpi: int = 110) -> Path:
    """Writes the figure that holds ``ax`` to ``path`` (PNG by its suffix) and returns it."""
    figure = cast("Figure", ax.figure)
    figure.savefig(path, dpi=dpi)
    return Path(path)


def robot(
    model: Robot,
    q: Sequence[float] | np.ndarray,
    ax: Axes3D | None = None,
    *,
    disks_per_segment: int = 5,
    tendons: bool = True,
    alpha: float = 1.0,
    label: str | None = None,
) -> Axes3D:
    """Draws the robot at configuration ``q`` (rad): backbone, disks and tendons (Fig. 6)."""
    ax = _axes3d(ax)
    q = np.asarray(q, dtype=float)
    frames = model.disk_frames(q, disks_per_segment)
    backbone = model.backbone(q, points_per_segment=10 * disks_per_segment)
    segments = model.segments
    per = 10 * disks_per_segment
    for i in range(model.n_segments):
        part = backbone[i * per : (i + 1) * per + 1]
        ax.plot(*part.T, color=_SEGMENT_COLOURS[i % 4], lw=2.5, alpha=alpha, label=label if i == 0 else None)
    circle = np.linspace(0.0, 2 * np.pi, 40)
    for k, frame in enumerate(frames):
        index = min(max(k - 1, 0) // disks_per_segment, model.n_segments - 1)
        r = 1.15 * segments[index]["tendon_radius_mm"]
        ring = np.stack([r * np.cos(circle), r * np.sin(circle), 0 * circle, 1 + 0 * circle])
        ax.plot(*(frame @ ring)[:3], color="0.4", lw=0.8, alpha=alpha)
    if tendons:
        for i, seg in enumerate(segments):
            last = (i + 1) * disks_per_segment + 1
            for psi in seg["hole_angles_rad"]:
                hole = np.array([seg["tendon_radius_mm"] * np.cos(psi), seg["tendon_radius_mm"] * np.sin(psi), 0.0, 1.0])
                path = np.array([f @ hole for f in frames[:last]])[:, :3]
                ax.plot(*path.T, color=_SEGMENT_COLOURS[i % 4], lw=0.7, ls="--", alpha=0.8 * alpha)
    _equal_aspect(ax, np.vstack([backbone, [[0.0, 0.0, 0.0]]]))
    return ax


def trajectory(
    model: Robot,
    result: TrajectoryResult | np.ndarray,
    targets: np.ndarray,
    ax: Axes3D | None = None,
    *,
    instants: int = 5,
) -> Axes3D:
    """Draws the targets, the tip path of ``result`` (a TrajectoryResult or its ``q``,
    ``(N, dof)``) and the robot at ``instants`` points spread along it (Fig. 7)."""
    ax = _axes3d(ax)
    targets = np.asarray(targets, dtype=float)
    q = np.asarray(getattr(result, "q", result), dtype=float)
    tips = model.position(q)
    ax.plot(*targets.T, color="k", lw=1, ls=":", label="targets")
    ax.plot(*tips.T, color="tab:red", lw=1.5, label="tip")
    picks = np.unique(np.linspace(0, len(targets) - 1, max(instants, 1)).round().astype(int))
    for j, k in enumerate(picks):
        robot(model, q[k], ax, tendons=False, alpha=0.35 + 0.65 * (j + 1) / len(picks))
    _equal_aspect(ax, np.vstack([targets, tips, [[0.0, 0.0, 0.0]]]))
    ax.legend(loc="upper left")
    return ax


def servo_angles(result: TrajectoryResult | np.ndarray, dt: float, ax: Axes | None = None) -> Axes:
    """Plots every servo angle (deg) against time (s), ``dt`` seconds between points (Fig. 8);
    ``result`` is a TrajectoryResult or its ``servo_angles``, ``(N, n_tendons)``."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4))
    angles = np.asarray(getattr(result, "servo_angles", result), dtype=float)
    t = np.arange(len(angles)) * dt
    for i, column in enumerate(angles.T):
        ax.plot(t, column, marker="o" if len(t) <= 30 else None, label=f"servo {i + 1}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("servo angle (deg)")
    ax.grid(alpha=0.3)
    ax.legend(ncol=3, fontsize="small")
    return ax

"""Pictures of a robot, a trajectory and its servo angles (the paper's Figs. 6-8), the loaded
shape, a calibration, a closed-loop run and a simulated motion.

Needs matplotlib (``pip install contikin[plot]``). Every function draws into the axes it is
given (or new ones) and returns them; coordinates are in mm, time in s, servo angles in deg.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Sequence, cast

import numpy as np

from contikin import BatchResult, CalibrationResult, ControlRun, DynamicsResult, Robot, StaticsResult, Workspace

if TYPE_CHECKING:
    import xarray
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.axes3d import Axes3D  # type: ignore[import-untyped]

__all__ = ["robot", "trajectory", "servo_angles", "statics", "calibration", "control", "dynamics", "hysteresis", "workspace",
           "pareto", "save"]

_SEGMENT_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:purple"]


def _axes3d(ax: Axes3D | None) -> Axes3D:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6, 6))
    return fig.add_subplot(projection="3d")  # type: ignore[return-value]


def _equal_aspect(ax: Axes3D, points: np.ndarray, margin: float = 0.08) -> None:
    """Equal scales on every axis around ``points`` (mm), with ``margin`` (a share of the
    span) on every side so that nothing sits on the edge of the box."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1.0) * (1.0 + margin)
    z_lo = max(0.0, centre[2] - half) if lo[2] >= 0.0 else centre[2] - half
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(z_lo, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, (centre[2] + half - z_lo) / (2 * half)))
    from matplotlib.ticker import MaxNLocator

    # Few ticks: where the x and y axes meet, dense labels run together ("150-150").
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(nbins=4))
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")


def _tendons(model: Robot) -> list[tuple[int, int, float]]:
    """(segment, tendon within it, hole angle in rad) of every tendon, in robot order."""
    return [(i, k, t["hole_angle_rad"]) for i, seg in enumerate(model.segments) for k, t in enumerate(seg["tendons"])]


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
    legend: bool = True,
) -> Axes3D:
    """Draws the robot at configuration ``q`` (rad): backbone (one colour per segment),
    disks and tendons (dashed, in their segment's colour) (Fig. 6). With ``legend``, the
    segments are named in the legend."""
    ax = _axes3d(ax)
    q = np.asarray(q, dtype=float)
    frames = model.disk_frames(q, disks_per_segment)
    backbone = model.backbone(q, points_per_segment=10 * disks_per_segment)
    segments = model.segments
    per = 10 * disks_per_segment
    for i in range(model.n_segments):
        part = backbone[i * per : (i + 1) * per + 1]
        name = f"segment {i + 1}" if legend else None
        ax.plot(*part.T, color=_SEGMENT_COLOURS[i % 4], lw=2.5, alpha=alpha, label=name)
    circle = np.linspace(0.0, 2 * np.pi, 40)
    for k, frame in enumerate(frames):
        index = min(max(k - 1, 0) // disks_per_segment, model.n_segments - 1)
        r = 1.15 * segments[index]["tendon_radius_mm"]
        ring = np.stack([r * np.cos(circle), r * np.sin(circle), 0 * circle, 1 + 0 * circle])
        ax.plot(*(frame @ ring)[:3], color="0.4", lw=0.8, alpha=alpha)
    if tendons:
        for i, k, psi in _tendons(model):
            d = segments[i]["tendon_radius_mm"]
            last = (i + 1) * disks_per_segment + 1
            hole = np.array([d * np.cos(psi), d * np.sin(psi), 0.0, 1.0])
            path = np.array([f @ hole for f in frames[:last]])[:, :3]
            name = "tendons" if legend and i == 0 and k == 0 else None
            ax.plot(*path.T, color=_SEGMENT_COLOURS[i % 4], lw=0.7, ls="--", alpha=0.8 * alpha, label=name)
    _equal_aspect(ax, np.vstack([backbone, [[0.0, 0.0, 0.0]]]))
    return ax


def trajectory(
    model: Robot,
    result: BatchResult | np.ndarray,
    targets: np.ndarray,
    ax: Axes3D | None = None,
    *,
    instants: int = 5,
    dt_s: float | None = None,
) -> Axes3D:
    """Draws the targets (rings), the tip path of ``result`` (a TrajectoryResult or its
    ``q``, ``(N, dof)``) and the robot at ``instants`` points spread along it, each labelled
    with its time (``dt_s`` seconds between points) or its point number (Fig. 7). Points that
    did not converge are crossed out. On a closed path (one that ends where it starts, or a
    step before) the poses are spread over one lap."""
    ax = _axes3d(ax)
    targets = np.asarray(targets, dtype=float)
    q = np.asarray(getattr(result, "q", result), dtype=float)
    tips = model.position(q)
    n = len(targets)
    # A closed path ends at (or one step before) its start: spread the poses over one lap.
    step = float(np.median(np.linalg.norm(np.diff(targets, axis=0), axis=1))) if n > 1 else 0.0
    closed = n > 2 and float(np.linalg.norm(targets[0] - targets[-1])) <= 1.5 * step
    picks = np.unique(np.linspace(0, n - 1, max(instants, 1), endpoint=not closed).round().astype(int))
    for j, k in enumerate(picks):
        robot(model, q[k], ax, tendons=False, alpha=0.35 + 0.65 * (j + 1) / len(picks), legend=j == len(picks) - 1)
        when = f"t = {k * dt_s:g} s" if dt_s is not None else f"point {k}"
        ax.text(*tips[k], "  " + when, fontsize="small", color="0.2")
    ax.plot(*tips.T, color="tab:red", lw=1.5, label="tip path", zorder=4)
    every = max(1, n // 40)
    ax.plot(*targets[::every].T, ls="none", marker="o", ms=4, mfc="none", mec="k", mew=0.8,
            label="targets" if every == 1 else f"targets (every {every}th)", zorder=5)
    converged = getattr(result, "converged", None)
    if converged is not None and not np.all(converged):
        bad = ~np.asarray(converged)
        ax.plot(*targets[bad].T, ls="none", marker="x", ms=7, color="tab:red", label=f"not converged ({bad.sum()})", zorder=6)
    _equal_aspect(ax, np.vstack([targets, tips, [[0.0, 0.0, 0.0]]]))
    ax.legend(loc="upper left", fontsize="small")
    return ax


_TENDON_STYLES = ["-", "--", ":", "-.", (0, (5, 1)), (0, (1, 1)), (0, (3, 1, 1, 1)), (0, (5, 3))]


def servo_angles(
    result: BatchResult | np.ndarray,
    dt_s: float | None = None,
    ax: Axes | None = None,
    *,
    model: Robot | None = None,
    dt: float | None = None,
) -> Axes:
    """Plots every servo angle (deg) against time (s), ``dt_s`` seconds between points (Fig. 8;
    ``dt`` is its deprecated name);
    ``result`` is a TrajectoryResult or its ``servo_angles_deg``, ``(N, n_tendons)``. With the
    ``model``, each curve is named and coloured by its segment and tendon (hole angle) and the
    servos' ranges are drawn."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7.5, 4.5))
    if dt is not None:
        warnings.warn("'dt' is deprecated, use 'dt_s' (the name carries the unit)", DeprecationWarning, stacklevel=2)
        dt_s = dt if dt_s is None else dt_s
    if dt_s is None:
        raise TypeError("servo_angles() missing required argument 'dt_s' (s between points)")
    angles = np.asarray(getattr(result, "servo_angles_deg", result), dtype=float)
    t = np.arange(len(angles)) * dt_s
    marker = "o" if len(t) <= 30 else None
    if model is not None:
        for column, (i, k, psi) in zip(angles.T, _tendons(model)):
            ax.plot(t, column, marker=marker, color=_SEGMENT_COLOURS[i % 4], ls=_TENDON_STYLES[k % 8],
                    label=f"segment {i + 1}, tendon {k + 1} ({np.degrees(psi):.0f}°)")
        ranges = {(a["min_deg"], a["max_deg"]) for seg in model.segments for a in (t["actuator"] for t in seg["tendons"])}
        for j, (lo, hi) in enumerate(sorted(ranges)):
            for limit in (lo, hi):
                ax.axhline(limit, color="0.3", lw=1, ls=(0, (6, 3)), label="servo range" if j == 0 and limit == lo else None)
    else:
        for i, column in enumerate(angles.T):
            ax.plot(t, column, marker=marker, label=f"servo {i + 1}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("servo angle (deg)")
    ax.grid(alpha=0.3)
    ax.legend(ncol=2, fontsize="x-small", loc="best")
    return ax


def statics(
    model: Robot,
    q: Sequence[float] | np.ndarray,
    loaded: StaticsResult | Sequence[StaticsResult],
    ax: Axes3D | None = None,
    *,
    labels: Sequence[str] | None = None,
    target: Sequence[float] | np.ndarray | None = None,
) -> Axes3D:
    """Draws the constant-curvature shape of ``q`` (rad, dashed) beside the load-aware
    backbones of ``loaded`` (``Robot.statics`` results of one row each, solid), with their
    tips and the ``target`` (mm) when given: how far the loads move the robot. On a figure of
    its own, a zoom on the tips beside it gives each miss in millimetres."""
    own_figure = ax is None
    ax = _axes3d(ax)
    results = [loaded] if isinstance(loaded, StaticsResult) else list(loaded)
    names = list(labels) if labels is not None else [f"load-aware {k + 1}" for k in range(len(results))]
    cc = model.backbone(np.asarray(q, dtype=float), points_per_segment=40)
    ax.plot(*cc.T, color="0.35", lw=2, ls="--", label="constant curvature")
    points = [cc]
    for k, (result, name) in enumerate(zip(results, names)):
        backbone = np.asarray(result.backbone_mm)
        ax.plot(*backbone.T, color=_SEGMENT_COLOURS[(k + 1) % 4], lw=2.5, label=name)
        ax.scatter(*backbone[-1], color=_SEGMENT_COLOURS[(k + 1) % 4], s=18)
        points.append(backbone)
    if target is not None:
        ax.scatter(*np.asarray(target, dtype=float), color="tab:red", marker="*", s=60, label="target", zorder=5)
        points.append(np.asarray(target, dtype=float)[None, :])
    _equal_aspect(ax, np.vstack(points + [np.zeros((1, 3))]))
    fig = ax.get_figure()
    assert fig is not None
    # The legend below the box, clear of the backbones.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.02), ncol=2, fontsize="small", frameon=False)
    if target is not None and own_figure:
        fig.set_size_inches(11, 6)
        ax.set_position((0.0, 0.1, 0.58, 0.84))
        _tip_zoom(fig, cc[-1], [np.asarray(r.backbone_mm)[-1] for r in results], names, np.asarray(target, dtype=float))
    return ax


def _tip_zoom(fig: Figure, cc_tip: np.ndarray, tips: list[np.ndarray], names: list[str], target: np.ndarray) -> None:
    """An inset of the tips around ``target`` (mm, seen from the side, x–z), each tip's miss
    in numbers: millimetres that the whole robot's scale hides."""
    inset = fig.add_axes((0.66, 0.42, 0.3, 0.48))
    everything = [cc_tip, *tips]
    span = max(float(np.max(np.abs(np.array(everything) - target))), 0.5) * 1.3
    inset.scatter(target[0], target[2], color="tab:red", marker="*", s=120, zorder=1, label="target")
    inset.scatter(cc_tip[0], cc_tip[2], facecolors="none", edgecolors="0.35", s=60, lw=1.5, zorder=2,
                  label="constant curvature")
    lines = [f"constant curvature: {np.linalg.norm(cc_tip - target):.2g} mm"]
    markers = ["o", "s", "x", "^"]
    for k, (tip, name) in enumerate(zip(tips, names)):
        inset.scatter(tip[0], tip[2], color=_SEGMENT_COLOURS[(k + 1) % 4], marker=markers[k % 4], s=30, zorder=3)
        lines.append(f"{name}: {np.linalg.norm(tip - target):.2g} mm")
    inset.set_xlim(target[0] - span, target[0] + span)
    inset.set_ylim(target[2] - span, target[2] + span)
    inset.set_aspect("equal")
    inset.set_xlabel("x (mm)", fontsize="small")
    inset.set_ylabel("z (mm)", fontsize="small")
    inset.tick_params(labelsize="small")
    inset.set_title("the tips near the target, from the side", fontsize="small")
    fig.text(0.66, 0.3, "\n".join(["each tip's miss from the target:"] + lines), fontsize="small", va="top")


def calibration(fit: CalibrationResult, tips_mm: np.ndarray, figure: Figure | None = None) -> Figure:
    """A calibration at a glance: each sample's tip error (mm) before and after (outliers
    circled, held-out samples marked), the errors after as arrows at the measured tips (3-D,
    scaled to be seen), and the table of parameters (nominal, fitted, +/- sigma)."""
    import matplotlib.pyplot as plt

    fig = figure if figure is not None else plt.figure(figsize=(13, 4.8))
    before = np.linalg.norm(fit.residuals_mm_before, axis=1)
    after = np.linalg.norm(fit.residuals_mm, axis=1)
    rows = np.arange(len(after))
    ax = fig.add_subplot(1, 3, 1)
    ax.semilogy(rows, before, ".", color="tab:gray", ms=3, label=f"nominal (RMS {fit.rms_mm_before:.2f} mm)")
    ax.semilogy(rows, after, ".", color="tab:blue", ms=3, label=f"calibrated (RMS {fit.rms_mm:.3f} mm)")
    if len(fit.held_out):
        ax.semilogy(fit.held_out, after[fit.held_out], "x", color="tab:green", ms=4,
                    label="held out" + (f" (RMS {fit.holdout_rms_mm:.3f} mm)" if fit.holdout_rms_mm is not None else ""))
    if len(fit.outliers):
        ax.semilogy(fit.outliers, after[fit.outliers], "o", mfc="none", color="tab:red", ms=8, label="outliers")
    ax.set_xlabel("sample")
    ax.set_ylabel("tip error (mm)")
    ax.set_title("tip error per sample")
    # Below the axes: between the two clouds of points it would cover some.
    ax.legend(fontsize="x-small", loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    ax3 = cast("Axes3D", fig.add_subplot(1, 3, 2, projection="3d"))
    tips = np.asarray(tips_mm, dtype=float)
    good = np.isfinite(after) & np.isfinite(tips).all(axis=1)
    inliers = good & ~np.isin(rows, fit.outliers)
    typical = float(np.median(after[inliers])) if inliers.any() else 1.0
    span = float(np.ptp(tips[good], axis=0).max()) if good.any() else 1.0
    scale = 0.05 * span / max(typical, 1e-12)
    r = fit.residuals_mm[inliers] * scale
    ax3.quiver(*tips[inliers].T, *r.T, color="tab:blue", linewidth=0.6, arrow_length_ratio=0.2)
    ax3.set_title(f"errors after, x{scale:.3g} (outliers left out)")
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    if good.any():
        _equal_aspect(ax3, tips[good])
    table = fig.add_subplot(1, 3, 3)
    table.axis("off")
    cells = []
    for group, value in fit.values.items():
        nominal, std = fit.nominal[group], fit.std[group]
        if group == "base_pose":
            names = [f"base_pose rotation {axis} (rad)" for axis in "xyz"] + [f"base_pose {axis} (mm)" for axis in "xyz"]
        elif np.ndim(value) == 0:
            names = [group]
        else:
            names = [f"{group}[{k}]" for k in range(len(np.atleast_1d(value)))]
        for name, n, v, s in zip(names, np.atleast_1d(nominal), np.atleast_1d(value), np.atleast_1d(std)):
            cells.append([name, f"{n:.6g}", f"{v:.6g}", "not seen" if not np.isfinite(s) else f"{s:.2g}"])
    shown = cells[:24]
    if shown:
        t = table.table(cellText=shown, colLabels=["parameter", "nominal", "fitted", "+/- sigma"], loc="center",
                        colWidths=[0.46, 0.18, 0.2, 0.16])
        t.auto_set_font_size(False)
        t.set_fontsize(7)
        t.scale(1.0, 1.1)
    table.set_title("parameters" + (f" (first 24 of {len(cells)})" if len(cells) > 24 else ""))
    fig.tight_layout()
    return fig


def control(run: ControlRun, open_loop: ControlRun | None = None, figure: Figure | None = None, *,
            model: Robot | None = None) -> Figure:
    """A closed-loop run at a glance: the tip error against the cycle (measured; the true one
    too for a simulated robot; ``open_loop``'s beside it when given, e.g. the same path played
    with ``feedback=False``), and for a tracked path the planned path against the measured
    tips in 3-D (mm). With ``model`` (the controller's robot), the cycles where a servo is
    commanded to the end of its range are shaded: the controller cannot correct there."""
    import matplotlib.pyplot as plt

    tracked = bool(np.any(run.points >= 0))
    fig = figure if figure is not None else plt.figure(figsize=(11 if tracked else 6, 4.5))
    ax = fig.add_subplot(1, 2 if tracked else 1, 1)
    cycles = np.arange(len(run))
    if open_loop is not None:
        # Path point k at the same place on both curves (the closed loop approaches first).
        shift = 0
        if tracked and np.any(open_loop.points >= 0):
            shift = int(np.argmax(run.points >= 0)) - int(np.argmax(open_loop.points >= 0))
        ax.semilogy(np.arange(len(open_loop)) + shift, open_loop.tip_errors_mm, color="tab:gray",
                    label="open loop" + (f" (RMS {open_loop.rms_error_mm:.2f} mm)" if open_loop.rms_error_mm else ""))
    ax.semilogy(cycles, run.tip_errors_mm, ".-", color="tab:blue", ms=3,
                label="measured" + (f" (RMS {run.rms_error_mm:.2f} mm)" if tracked and run.rms_error_mm else ""))
    if run.true_errors_mm is not None:
        ax.semilogy(cycles, run.true_errors_mm, color="tab:orange", lw=1, label="true (simulation)")
    held = [k for k, state in enumerate(run.states) if state not in ("moved", "reached", "done", "confirming")]
    if held:
        ax.axvline(held[0], color="tab:red", ls=":", label=f"safe stop: {run.states[held[0]]}")
    if tracked:
        first = int(np.argmax(run.points >= 0))
        if first > 0:
            ax.axvspan(0, first, color="0.92", label="approach")
    if model is not None and len(run):
        ranges = np.array([(t["actuator"]["min_deg"], t["actuator"]["max_deg"])
                           for seg in model.segments for t in seg["tendons"]])
        angles = np.asarray(run.servo_angles_deg)
        at_end = (angles <= ranges[:, 0] + 0.5) | (angles >= ranges[:, 1] - 0.5)
        limited = np.any(at_end, axis=1)
        if limited.any():
            which = ", ".join(str(i + 1) for i in np.flatnonzero(at_end.any(axis=0)))
            ax.fill_between(cycles, 0, 1, where=limited, color="tab:red", alpha=0.12, step="mid",
                            transform=ax.get_xaxis_transform(), label=f"a servo at its range's end (servo {which})")
    period = float(np.median(np.diff(run.time_s))) if len(run) > 1 else math.nan
    ax.set_xlabel(f"control cycle ({period * 1e3:.0f} ms each)" if math.isfinite(period) else "control cycle")
    ax.set_ylabel("tip error (mm)")
    what = "tracking a path" if tracked else "reaching a target"
    ax.set_title(f"Tip error {what}, closed loop" + (" and open loop" if open_loop is not None else "")
                 + f" (ended: {run.status})", fontsize="medium")
    ax.legend(fontsize="x-small", loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
    if tracked:
        ax3 = cast("Axes3D", fig.add_subplot(1, 2, 2, projection="3d"))
        on_path = run.points >= 0
        planned = run.targets_mm[on_path]
        ax3.plot(*planned.T, color="k", lw=1, ls="--", label="planned")
        if open_loop is not None:
            seen = open_loop.has_reading & (open_loop.points >= 0)
            ax3.plot(*open_loop.measured_mm[seen].T, color="tab:gray", lw=1, label="open loop")
        seen = run.has_reading & on_path
        ax3.plot(*run.measured_mm[seen].T, color="tab:blue", lw=1.5, label="tracked (measured)")
        shown = [planned, run.measured_mm[seen]] + ([open_loop.measured_mm[open_loop.has_reading]] if open_loop else [])
        _equal_aspect(ax3, np.vstack([p for p in shown if len(p)]))
        ax3.legend(loc="upper left", fontsize="x-small")
        ax3.set_title("path")
    fig.tight_layout()
    return fig


def dynamics(result: DynamicsResult, figure: Figure | None = None, *, instants: int = 5,
             title: str | None = None) -> Figure:
    """A simulated motion (``Robot.simulate``) at a glance: the tip's x, y and z against time
    (mm, s), its speed beneath, and the backbone at ``instants`` moments in 3-D (spread along
    the tip's path, lighter for earlier ones). Steps that did not converge are marked."""
    import matplotlib.pyplot as plt

    fig = figure if figure is not None else plt.figure(figsize=(11, 4.8))
    grid = fig.add_gridspec(2, 2, height_ratios=[2, 1], width_ratios=[1.3, 1])
    ax = fig.add_subplot(grid[0, 0])
    t, tip = result.time_s, result.tip_mm
    for axis, colour in zip(range(3), ("tab:blue", "tab:orange", "tab:green")):
        ax.plot(t, tip[:, axis], color=colour, lw=1.4, label="xyz"[axis])
    failed = ~result.converged
    if failed.any():
        ax.plot(t[failed], tip[failed, 0], "x", color="tab:red", ms=5, label="step not converged")
    ax.set_ylabel("tip (mm)")
    ax.legend(fontsize="x-small", ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.02), frameon=False)
    ax.tick_params(labelbottom=False)
    default = f"Tip over {t[-1]:.3g} s in {len(t) - 1} steps of {1e3 * (t[1] - t[0]):.3g} ms" if len(t) > 1 else "Tip"
    ax.set_title(title or default, fontsize="medium")
    speed_ax = fig.add_subplot(grid[1, 0], sharex=ax)
    speed_ax.plot(t, np.linalg.norm(result.tip_velocity_mm_per_s, axis=1), color="k", lw=1)
    speed_ax.set_xlabel("time (s)")
    speed_ax.set_ylabel("tip speed (mm/s)")
    ax3 = _axes3d(cast("Axes3D", fig.add_subplot(grid[:, 1], projection="3d")))
    # The instants spread along the tip's path, not the clock: where it moves, not where it rests.
    travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tip, axis=0), axis=1))])
    travelled = np.nan_to_num(travelled, nan=float(np.nanmax(travelled, initial=0.0)))
    marks = np.linspace(0.0, travelled[-1], max(2, instants))
    picks = np.unique(np.minimum(np.searchsorted(travelled, marks), len(t) - 1))
    for n, k in enumerate(picks):
        shade = 0.25 + 0.75 * n / max(1, len(picks) - 1)
        ax3.plot(*result.backbone_mm[k].T, color=(0.12, 0.47, 0.71, shade), lw=2, label=f"t = {t[k]:.3g} s")
    ax3.plot(*tip.T, color="tab:red", lw=0.8, label="tip path")
    _equal_aspect(ax3, result.backbone_mm[picks].reshape(-1, 3))
    ax3.legend(fontsize="x-small", loc="upper left")
    ax3.set_title("backbone", fontsize="medium")
    fig.tight_layout()
    return fig


def hysteresis(result: StaticsResult, command: np.ndarray, figure: Figure | None = None, *,
               tendon: int | None = None, label: str = "servo angle (deg)", title: str | None = None) -> Figure:
    """A hysteresis loop (``Robot.hysteresis``): the tip's lateral distance from the axis (mm)
    against the command of one tendon (column ``tendon`` of ``command``, ``(T, n_tendons)``;
    default the one that moves most), the loading stretches (command rising) and unloading
    ones (falling) in two colours; beneath, that tendon's tension at the servo and where it is
    tied (N), whose gap is what friction takes. Rows that did not converge are marked."""
    import matplotlib.pyplot as plt

    command = np.asarray(command, dtype=float)
    tips = np.asarray(result.tip_mm)
    if command.ndim != 2 or len(command) != len(tips) or len(tips) < 2:
        raise ValueError(f"command: expected shape ({len(tips)}, n_tendons) matching the result's rows, got {command.shape}")
    k = int(np.argmax(np.ptp(command, axis=0))) if tendon is None else tendon
    if not 0 <= k < command.shape[1]:
        raise ValueError(f"tendon must be in [0, {command.shape[1]}), got {tendon}")
    x = command[:, k]
    lateral = np.hypot(tips[:, 0], tips[:, 1])
    fig = figure if figure is not None else plt.figure(figsize=(7, 6))
    ax, tension_ax = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    rising = np.diff(x) >= 0
    for i in range(len(x) - 1):
        colour = "tab:blue" if rising[i] else "tab:orange"
        ax.plot(x[i:i + 2], lateral[i:i + 2], color=colour, lw=1.8)
    ax.plot([], [], color="tab:blue", lw=1.8, label="loading (command rising)")
    ax.plot([], [], color="tab:orange", lw=1.8, label="unloading (command falling)")
    failed = ~np.atleast_1d(result.converged)
    if failed.any():
        ax.plot(x[failed], lateral[failed], "x", color="tab:red", ms=6, label="not converged")
    ax.set_ylabel("tip distance from the axis (mm)")
    ax.legend(fontsize="small", loc="upper left")
    frictionless = " (no friction)" if result.wrap_angles_rad is None else ""
    ax.set_title(title or f"Hysteresis of tendon {k} over {len(x)} commands{frictionless}", fontsize="medium")
    tension_ax.plot(x, result.tensions_n[:, k], color="k", lw=1.2, label="at the servo")
    tension_ax.plot(x, result.distal_tensions_n[:, k], color="tab:green", lw=1.2, ls="--", label="where it is tied")
    tension_ax.set_xlabel(label)
    tension_ax.set_ylabel(f"tendon {k} tension (N)")
    tension_ax.legend(fontsize="small", loc="upper left")
    fig.tight_layout()
    return fig


_WORKSPACE_COLOURS = {
    "z": "tip height (mm)",
    "max_tension_n": "largest tendon tension (N)",
    "sag_mm": "sag from the CC tip (mm)",
    "tip_compliance_mm_per_n": "tip compliance (mm/N)",
}


def workspace(ws: Workspace, figure: Figure | None = None, *, color: str = "z", slices: int = 3,
              title: str | None = None) -> Figure:
    """A workspace map (``contikin.workspace``): the reached tips in 3-D coloured by
    ``color`` (``"z"``, ``"max_tension_n"``, ``"sag_mm"`` or ``"tip_compliance_mm_per_n"``),
    and beside it ``slices`` horizontal slices (x against y, one voxel thick) at evenly spread
    heights, in the same colours. The reachable volume and the voxel size are in the title."""
    import matplotlib.pyplot as plt

    if color not in _WORKSPACE_COLOURS:
        raise ValueError(f"color must be one of {', '.join(_WORKSPACE_COLOURS)}, got {color!r}")
    reached = ws.reached
    tips = ws.tip_mm[reached]
    if len(tips) == 0:
        raise ValueError("the workspace has no reached sample to draw")
    values = tips[:, 2] if color == "z" else getattr(ws, color)[reached]
    if not np.isfinite(values).any():
        raise ValueError(f"color={color!r}: no value in this map (it needs model='statics')")
    fig = figure if figure is not None else plt.figure(figsize=(11, 5))
    grid = fig.add_gridspec(slices, 2, width_ratios=[1.4, 1])
    ax = cast("Axes3D", fig.add_subplot(grid[:, 0], projection="3d"))
    norm = plt.Normalize(float(np.nanmin(values)), float(np.nanmax(values)))
    shown = ax.scatter(*tips.T, c=values, s=2, cmap="viridis", norm=norm, depthshade=False)
    ax.plot([0.0], [0.0], [0.0], "k^", ms=6)
    _equal_aspect(ax, np.vstack([tips, [[0.0, 0.0, 0.0]]]))
    fig.colorbar(shown, ax=ax, shrink=0.6, pad=0.1, label=_WORKSPACE_COLOURS[color])
    volume = ws.reachable_volume_mm3
    default = (f"{ws.model.upper()} workspace: {reached.sum()} of {len(ws)} samples reached,\n"
               f"{volume / 1e6:.3g} L in {ws.voxel_mm:g} mm voxels (coverage {ws.voxel_coverage:.2f})")
    ax.set_title(title or default, fontsize="medium")
    z_lo, z_hi = float(tips[:, 2].min()), float(tips[:, 2].max())
    half_span = float(np.abs(tips[:, :2]).max()) * 1.05
    for k, z in enumerate(np.linspace(z_lo, z_hi, slices + 2)[1:-1]):
        sa = fig.add_subplot(grid[k, 1])
        inside = np.abs(tips[:, 2] - z) <= ws.voxel_mm / 2
        sa.scatter(tips[inside, 0], tips[inside, 1], c=values[inside], s=3, cmap="viridis", norm=norm)
        sa.set_xlim(-half_span, half_span)
        sa.set_ylim(-half_span, half_span)
        sa.set_aspect("equal")
        sa.set_title(f"z = {z:.0f} mm ({inside.sum()} tips)", fontsize="small")
        sa.set_ylabel("y (mm)", fontsize="small")
        if k == slices - 1:
            sa.set_xlabel("x (mm)", fontsize="small")
        else:
            sa.tick_params(labelbottom=False)
    fig.tight_layout()
    return fig


def pareto(ds: xarray.Dataset, x: str, y: str, ax: Axes | None = None, *, maximize: Sequence[str] = (),
           minimize: Sequence[str] = ()) -> Axes:
    """A sweep's designs (``contikin.sweep``): metric ``y`` against metric ``x``, the Pareto
    front of ``maximize`` and ``minimize`` (``contikin.pareto_front``; by default x and y,
    the first maximized, the second minimized) drawn and labelled with its designs."""
    import matplotlib.pyplot as plt

    from contikin.design_sweep import pareto_front

    if not maximize and not minimize:
        maximize, minimize = (x,), (y,)
    for name in (x, y):
        if name not in ds.data_vars:
            raise ValueError(f"{name!r} is not a metric of this sweep ({', '.join(map(str, ds.data_vars))})")
    front = pareto_front(ds, maximize=maximize, minimize=minimize).ravel()
    xs, ys = ds[x].values.ravel(), ds[y].values.ravel()
    if ax is None:
        ax = plt.figure(figsize=(7, 5)).add_subplot()
    ax.scatter(xs[~front], ys[~front], s=14, color="0.6", label="designs")
    order = np.flatnonzero(front)[np.argsort(xs[front])]
    ax.plot(xs[order], ys[order], "o-", color="tab:red", ms=5, label="Pareto front")
    stacked = ds[x].stack(design_index=list(ds[x].dims)) if ds[x].ndim > 1 else ds[x]
    for k in order[:12]:
        labels = [f"{str(name).split('.')[-1]}={float(stacked[name].values.ravel()[k]):g}"
                  for name in stacked.coords if name not in ("design", "design_index")]
        right = xs[k] > np.nanmean(xs)
        ax.annotate(", ".join(labels), (xs[k], ys[k]), fontsize="xx-small", xytext=(-4 if right else 4, 4),
                    textcoords="offset points", ha="right" if right else "left")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.legend(fontsize="small", loc="best")
    goals = ([f"max {', '.join(maximize)}"] if maximize else []) + ([f"min {', '.join(minimize)}"] if minimize else [])
    ax.set_title(f"{front.sum()} of {len(xs)} designs on the Pareto front ({'; '.join(goals)})", fontsize="small")
    return ax

"""The ``contikin`` command: the paper's demo, one IK solve, or a whole trajectory.

Bad input exits with status 2 and one line on stderr; an unreachable target or a trajectory
with failed points exits with status 1 after reporting them. No traceback for a typo.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import warnings
from pathlib import Path
from typing import Any, Literal, NoReturn, Sequence, cast

import math
import os
import time

import numpy as np

import contikin
from contikin import Robot, TrajectoryResult
from contikin.schema import BackboneDescription, Damping, Segment
from contikin.workspace_map import has_backbone as _has_backbone

#: The spring backbone the demo assumes for the paper's robot (the paper gives no stiffness):
#: bending and torsion in N mm^2, extension and shear in N.
_ASSUMED_SPRING: BackboneDescription = contikin.assumed_paper_spring()
_ASSUMED_DAMPING: Damping = contikin.assumed_paper_damping()

#: Paths longer than this many points show a progress bar (when stderr is a terminal).
_PROGRESS_FROM = 20_000

#: Picture formats --plot can write (matplotlib's own backends).
_PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")

#: How many items a list in a message shows before "… (N more)".
_LIST_MAX = 10


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, not usage plus a message."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


class _Fail(Exception):
    """An error to report in one line."""


def _listed(values: Sequence[int]) -> str:
    """The first few values, then '… (N more)'."""
    shown = ", ".join(str(v) for v in values[:_LIST_MAX])
    more = len(values) - _LIST_MAX
    return f"{shown}, … ({more} more)" if more > 0 else shown


def _json_safe(value: Any) -> Any:
    """Non-finite floats as null (JSON has no NaN or Infinity)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _print_json(obj: dict[str, Any]) -> None:
    print(json.dumps(_json_safe(obj), allow_nan=False))


def _check_writable_file(path_text: str, option: str, suffixes: Sequence[str] | None = None) -> Path:
    """Fails now, before any work, if `path_text` cannot be written as a file."""
    if path_text == "-":
        raise _Fail(f"{option} -: give a file name (only `contikin trajectory --csv -` writes to stdout)")
    path = Path(path_text)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise _Fail(f"{option} {path}: unknown file type '{path.suffix}' (use {', '.join(suffixes)})")
    if path.is_dir():
        raise _Fail(f"{option} {path}: is a directory")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise _Fail(f"{option} {path}: folder {parent} does not exist")
    existed = path.exists()
    try:
        with open(path, "a"):
            pass
        with open(path, "rb+") as f:  # /dev/full and full disks fail on the first write
            f.seek(0, os.SEEK_END)
    except OSError as e:
        raise _Fail(f"{option} {path}: cannot write: {e.strerror or e}") from None
    finally:
        # The check leaves nothing behind: a run that fails later leaves no empty file.
        if not existed and path.is_file():
            path.unlink()
    return path


def _write_checked(path: Path, option: str, write: Any) -> None:
    try:
        write()
    except OSError as e:
        raise _Fail(f"{option} {path}: cannot write: {e.strerror or e}") from None


def _actuator_column(robot: Robot, field: Literal["speed_deg_per_s", "pulley_radius_mm"]) -> np.ndarray:
    """Each tendon's actuator ``field`` (robot order), e.g. ``"speed_deg_per_s"`` (deg/s) or
    ``"pulley_radius_mm"`` (mm)."""
    return np.array([t["actuator"][field] for seg in robot.segments for t in seg["tendons"]], dtype=float)


def _tendon_command(args: argparse.Namespace, n_tendons: int, what: str = "") -> tuple[str, list[float], str]:
    """The one tendon command given (--tensions, --displacements or --servo-angles): its
    argument name, its values (one per tendon, checked) and its option."""
    options = (("tensions_n", "--tensions", args.tensions), ("tendon_displacements_mm", "--displacements", args.displacements),
               ("servo_angles_deg", "--servo-angles", args.servo_angles))
    given = [(name, values, option) for name, option, values in options if values is not None]
    if len(given) != 1:
        raise _Fail("give exactly one of --tensions (N), --displacements (mm) and --servo-angles (deg)" + what)
    name, values, option = given[0]
    if len(values) != n_tendons:
        raise _Fail(f"{option}: expected {n_tendons} values (one per tendon), got {len(values)}")
    return name, values, option


def _write_csv(path: Path | None, to_stdout: bool, write_rows: Any) -> None:
    """The rows ``write_rows(file)`` writes, to ``path`` (``--csv FILE``: never left partial)
    or to stdout (``--csv -``)."""
    if path is not None:
        def write_csv() -> None:
            with open(path, "w", newline="") as f:
                write_rows(f)

        _write_checked(path, "--csv", write_csv)
    elif to_stdout:
        write_rows(sys.stdout)


def _robot(args: argparse.Namespace) -> Robot:
    if args.robot is None:
        return Robot.paper()
    return _robot_file(args.robot, "--robot")


def _robot_file(name: str, option: str) -> Robot:
    path = Path(name)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise _Fail(f"{option}: cannot read robot file {path}: {e.strerror}") from None
    except UnicodeDecodeError:
        raise _Fail(f"{option}: robot file {path}: not UTF-8 text (expected TOML or JSON)") from None
    try:
        if path.suffix.lower() == ".json":
            return Robot.from_json(text)
        return Robot.from_toml(text)
    except ValueError as e:
        raise _Fail(f"{option}: robot file {path}: {e}") from None


#: The largest coordinate a target may have (mm), as for paths (README, reliability rule 4).
_MAX_COORDINATE_MM = 1e9


def _fmt(values: Sequence[float] | np.ndarray, digits: int = 4) -> str:
    """Fixed-point with `digits` decimals; %g beyond a million (no 300-digit numbers)."""
    return "(" + ", ".join(f"{v:.{digits}f}" if abs(v) < 1e6 else f"{v:.7g}" for v in values) + ")"


def _solve_trajectory(robot: Robot, points: np.ndarray, name: str) -> TrajectoryResult:
    """Solves the whole path with one warm-started solver; a progress bar on stderr when it
    is a terminal and the path is long, driven by the solver's own progress calls (so the
    answer is the same with or without it)."""
    solver = cast(Literal["robust", "paper"], name)
    bar: Any = None
    if sys.stderr.isatty() and len(points) > _PROGRESS_FROM:
        try:
            from tqdm import tqdm  # type: ignore[import-untyped]

            bar = tqdm(total=len(points), unit="pt", desc="solving", file=sys.stderr)
        except ImportError:
            pass
    if bar is None:
        return robot.solve_trajectory(points, solver=solver)
    with bar:
        return robot.solve_trajectory(points, solver=solver, progress=lambda done, _total: bar.update(done - bar.n))


def _first_out_of_range(robot: Robot, result: TrajectoryResult) -> tuple[list[int], str]:
    """Rows whose servo angles leave their actuators' ranges, and the first one's message."""
    bad = np.flatnonzero(~result.servo_angles_in_range).tolist()
    if not bad:
        return [], ""
    try:
        robot.servo_angles(result.q[bad[0]])
    except ValueError as e:
        return bad, str(e)
    return bad, ""


def _columns(result: TrajectoryResult) -> dict[str, np.ndarray]:
    return {
        "q": result.q,
        "converged": result.converged,
        "iterations": result.iterations,
        "residual": result.residual_mm,
        "servo_angles": result.servo_angles_deg,
        "status": result.status,
    }


def _demo(args: argparse.Namespace) -> int:
    robot = _robot(args)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise _Fail(f"--out {out}: cannot make the folder: {e.strerror or e}") from None
    if not os.access(out, os.W_OK):
        raise _Fail(f"--out {out}: folder is not writable")
    print(f"contikin {contikin.__version__}: {robot!r}")
    # The paper's targets, for another robot scaled to its reach (the paper's is 310 mm).
    paper = args.robot is None
    scale = 1.0 if paper else robot.reach_mm / 310.0
    target = np.array([100.0, -100.0, 230.0]) * scale
    line_a, line_b = np.array([201.0, 139.0, 104.0]) * scale, np.array([228.0, -68.0, 104.0]) * scale
    center, radius = np.array([0.0, 0.0, 250.0]) * scale, 140.0 * scale
    whose = "the paper's" if paper else f"the paper's, scaled by {scale:.3g} to this robot's {robot.reach_mm:g} mm reach,"
    print(f"\nInverse kinematics of {whose} target {_fmt(target, 1)} mm:")
    r = robot.ik(target)
    print(f"  {r.status}, residual {r.residual_mm:.2e} mm, {r.iterations} iterations")
    print(f"  q = {_fmt(r.q)} rad")
    print(f"  servo angles = {_fmt(robot.servo_angles(r.q, check=False), 1)} deg")

    line = contikin.line(line_a, line_b, 6)
    tl = robot.solve_trajectory(line)
    line_name = f"Fig. 8 line A{_fmt(line_a, 0)} -> B{_fmt(line_b, 0)} mm"
    print(f"\n{line_name}, t = 0, 0.2, ..., 1 s:")
    print(f"  {'t (s)':>5}  {'target (mm)':>24}  {'residual (mm)':>13}  {'q (rad)':>34}  servo angles (deg)")
    for k in range(len(line)):
        print(
            f"  {0.2 * k:5.1f}  {_fmt(line[k], 1):>24}  {tl.residual_mm[k]:13.2e}  "
            f"{_fmt(tl.q[k]):>34}  {_fmt(tl.servo_angles_deg[k], 1)}"
        )
    print(f"  largest servo step {tl.max_servo_step_deg:.1f} deg in 0.2 s = {tl.max_servo_step_deg / 0.2:.0f} deg/s")

    circle = contikin.circle(center, radius, 400)
    tc = robot.solve_trajectory(circle)
    ok = int(tc.converged.sum())
    circle_name = f"Circle r = {radius:.4g} mm about {_fmt(center, 0)} mm"
    print(f"\n{circle_name}: {ok} of {len(tc)} points converged, "
          f"largest joint step {tc.max_joint_step_rad:.4f} rad, largest residual {tc.residual_mm.max():.1e} mm")

    # The robot under load: its own backbone, or for the paper's an assumed spring stiffness
    # (the paper gives none); the CC answer's servo commands, held by displacement-controlled
    # tendons.
    own = _has_backbone(robot)
    rod_robot = Robot(robot.segments, robot.convention, "pass-through",
                      backbone=robot.backbone_description if own else _ASSUMED_SPRING)
    commands = rod_robot.tendon_displacements(r.q)
    level = rod_robot.statics(tendon_displacements_mm=commands)
    weighed = rod_robot.statics(tendon_displacements_mm=commands, loads={"gravity_mps2": [0.0, 0.0, -9.81]})
    masses = ", ".join(f"{_segment_mass_g(s):g}" for s in robot.segments)
    backbone = ("its own backbone" if own else
                f"an assumed spring backbone of EI = {_ASSUMED_SPRING['bending_stiffness_nmm2']:g} N mm^2, "
                f"EA = {_ASSUMED_SPRING['axial_stiffness_n']:g} N (the robot gives no stiffness)")
    print(f"\nThe same target under load (Cosserat rod with tendons), on {backbone}, with {masses} g per segment,")
    print("  the constant-curvature answer's tendon displacements, held by the servos, put the tip")
    for name, result in (("without gravity", level), ("under its own weight", weighed)):
        miss = float(np.linalg.norm(result.tip_mm - target))
        print(f"    {name:>20}: {_fmt(result.tip_mm, 1)} mm, {miss:.1f} mm from the target "
              f"({result.status}; tensions {_fmt(result.tensions_n, 1)} N)")
    fixed = rod_robot.inverse_statics(target, loads={"gravity_mps2": [0.0, 0.0, -9.81]})
    shift = float(np.abs(fixed.servo_angles_deg - rod_robot.servo_angles(r.q, check=False)).max())
    print(f"  the load-aware answer (inverse statics, {fixed.iterations} iterations): residual {fixed.residual_mm:.1e} mm, "
          f"tensions {_fmt(fixed.tensions_n, 2)} N (at least the 0.1 N pretension); "
          f"servo angles {_fmt(fixed.servo_angles_deg, 1)} deg, up to {shift:.1f} deg from the CC ones")

    # Calibration: the paper never prints its pulley radius (25.5 mm is our fit to its table).
    # A simulated tracker watches a robot whose pulleys are really 26.0 mm and whose servos sit
    # a few degrees off, 0.1 mm noise and two bad readings; the fit recovers them.
    true_segments = robot.segments
    offsets = [[1.5, -2.0, 0.5, -1.0, 2.0, -1.0][k % 6] for k in range(robot.n_tendons)]
    for k, t in enumerate(t for s in true_segments for t in s["tendons"]):
        t["actuator"]["pulley_radius_mm"] = 26.0
        t["actuator"]["neutral_deg"] -= offsets[k]
    real = Robot(true_segments, robot.convention, robot.coupling)
    rng = np.random.default_rng(2026)
    commanded = 60.0 + 60.0 * rng.random((300, robot.n_tendons))
    measured = real.position(real.config_from_servo_angles(commanded)) + rng.normal(0.0, 0.1, (300, 3))
    measured[[40, 200]] += [15.0, -10.0, 5.0]
    cal = contikin.calibrate(robot, commanded, measured, fit=["pulley_radius_mm", "servo_offset_deg"], holdout=0.2)
    print("\nCalibration from 300 simulated tracker samples (0.1 mm noise, 2 bad readings, 20 % held out):")
    print(f"  pulley radius {cal.values['pulley_radius_mm']:.3f} +/- {cal.std['pulley_radius_mm']:.3f} mm "
          f"(nominal {cal.nominal['pulley_radius_mm']:.4g}, simulated 26.0); servo offsets {_fmt(np.atleast_1d(cal.values['servo_offset_deg']), 2)} deg "
          f"(simulated {_fmt(offsets, 2)}, up to a common offset per segment the model cannot see)")
    print(f"  tip error {cal.rms_mm_before:.2f} mm before, {cal.rms_mm:.3f} mm after, "
          f"{cal.holdout_rms_mm:.3f} mm on the held-out samples; outliers found: {cal.outliers.tolist()}")

    # Closed loop: the paper's future work. A simulated robot (pulleys 4 % larger, servo zeros
    # off by up to 3 deg, the assumed spring under gravity, commands through the Maestro's
    # bytes, a tracker with 0.1 mm noise) and a controller that knows only the paper's model.
    truth = _simulated_truth(robot)
    controller = contikin.TipController(robot, jacobian="broyden")
    gravity = _loads(gravity=[0.0, 0.0, -9.81])
    reached = controller.reach(contikin.SimulatedRobot(truth, gravity, seed=1), target)
    fig8 = contikin.line(line_a, line_b, 100)
    open_fig8 = contikin.TipController(robot, jacobian="broyden").track(contikin.SimulatedRobot(truth, gravity, seed=2),
                                                                        fig8,
                                                                        feedback=False)
    # Over the last quarter of the line the true robot needs servo 3 past its range: the error
    # rises to about 5 mm there, which a 6 mm track tolerance accepts.
    tracked = contikin.TipController(robot, jacobian="broyden", growth_mm=10.0).track(
        contikin.SimulatedRobot(truth, gravity, seed=2), fig8, track_tolerance_mm=6.0)
    print("\nClosed loop on a simulated robot (pulleys 4 % larger, servo zeros off by up to 3 deg, "
          f"{'its own backbone' if own else 'the assumed spring'} under gravity; commands through the Maestro's bytes, "
          "0.1 mm tracker noise, 20 ms period):")
    print(f"  reach {_fmt(target, 0)} mm: open loop {reached.open_loop_error_mm:.1f} mm off, {reached.status} "
          f"within {reached.final_error_mm:.2f} mm in {len(reached) - 1} corrections")
    open_rms, tracked_rms = open_fig8.rms_error_mm or math.nan, tracked.rms_error_mm or math.nan
    print(f"  track the Fig. 8 line (100 points, 2 s): RMS error {open_rms:.1f} mm open loop, "
          f"{tracked_rms:.2f} mm closed loop ({open_rms / tracked_rms:.0f}x smaller; {tracked.status})")

    # The robot in time (the paper's ref. [8]): the target's tendon commands, from the straight
    # robot, in one coordinated move at the servos' speed, under its weight.
    moving = rod_robot if rod_robot.damping is not None or own else Robot(
        rod_robot.segments, rod_robot.convention, rod_robot.coupling,
        backbone=rod_robot.backbone_description, damping=_ASSUMED_DAMPING)
    pulleys = _actuator_column(moving, "pulley_radius_mm")
    speeds = _actuator_column(moving, "speed_deg_per_s")
    turn_s = float(np.max(np.degrees(np.abs(commands) / pulleys) / speeds))
    start_s = 0.05

    def coordinated(t: float) -> np.ndarray:
        return commands * float(np.clip((t - start_s) / turn_s, 0.0, 1.0))

    moved = moving.simulate(1.0, 1e-3, tendon_displacements_mm=coordinated, loads=gravity, steps_per_segment=6)
    if moved.all_converged:
        final = moved.tip_mm[-1]
        toward = (final - moved.tip_mm[0]) / max(float(np.linalg.norm(final - moved.tip_mm[0])), 1e-12)
        overshoot = float(((moved.tip_mm - final) @ toward).max())
        settle = _settling_time_s(moved.time_s, moved.tip_mm, start_s)
        print(f"\nIn time (Cosserat dynamics, {'its own' if own else 'an assumed'} damping, 1 ms steps): the same commands in "
              f"one {turn_s:.2f} s move at the servos' speed overshoot by {overshoot:.1f} mm, settle within 2 % "
              f"{settle - start_s:.2f} s after the move starts, at {_fmt(final, 1)} mm "
              f"({np.linalg.norm(final - weighed.tip_mm):.2g} mm from the statics' answer)")
    else:
        first = int(np.flatnonzero(~moved.converged)[0])
        print(f"\nIn time: the simulation failed at t = {moved.time_s[first]:g} s ({moved.status[first]})")

    # Where the robot reaches (the paper's future work: design optimisation): the CC workspace,
    # the loaded one under its weight, and a small design sweep when Dask is installed.
    cc_map = contikin.workspace(robot, 100_000, seed=1)
    loaded_map = contikin.workspace(rod_robot, 3_000, "statics", gravity, seed=1)
    s = loaded_map.summary()
    print(f"\nWorkspace: {cc_map.reachable_volume_mm3 / 1e6:.1f} L in 10 mm voxels from 100 000 CC samples "
          f"(coverage {cc_map.voxel_coverage:.3f}); under its own weight ({len(loaded_map)} statics samples, "
          f"{100 * s['reachable_share']:.0f} % within the servos' ranges and converged): sag up to {s['max_sag_mm']:.1f} mm, tensions up to "
          f"{s['max_tension_n']:.1f} N, mean tip compliance {s['mean_tip_compliance_mm_per_n']:.2f} mm/N")
    sweep = None
    try:
        import dask  # noqa: F401
        import xarray  # noqa: F401
    except ImportError:
        print(f"  (no design sweep: {contikin.design_sweep.EXTRA})")
    else:
        stiffness = "backbone.bending_stiffness_nmm2" if not own else None
        vary: dict[str, list[float]] = {"segments[*].length_mm": [v * scale for v in (130.0, 155.0, 180.0)]}
        if stiffness is not None:
            vary[stiffness] = [2.5e4, 5e4, 1e5]
        sweep = contikin.sweep(rod_robot, vary, samples_per_design=300, model="statics", loads=gravity, seed=1,
                               progress=False)
        front = contikin.pareto_front(sweep, minimize=["max_tension_n", "max_sag_mm"])
        print(f"  design sweep ({' x '.join(f'{k} {v}' for k, v in vary.items())}, 300 samples each, on Dask): "
              f"{int(front.sum())} of {front.size} designs on the tension-sag Pareto front")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from contikin import plot
    except ImportError:
        print("\nmatplotlib is not installed: no pictures (pip install 'contikin[plot]')")
        return 0
    written = []
    ax = plot.robot(robot, r.q)
    ax.scatter(*target, color="tab:red", s=40, marker="*", label=f"target {_fmt(target, 0)} mm", zorder=5)
    ax.legend(loc="upper left", fontsize="small")
    ax.set_title(f"{'Paper' if paper else 'Scaled paper'}'s target reached: residual {r.residual_mm:.1e} mm")
    written.append(plot.save(ax, out / "paper_target.png"))
    ax = plot.trajectory(robot, tl, line, instants=6, dt_s=0.2)
    ax.set_title(f"{line_name.replace('->', '→')}, 1 s")
    written.append(plot.save(ax, out / "line_trajectory.png"))
    ax2 = plot.servo_angles(tl, 0.2, model=robot)
    ax2.set_title("Servo angles along the Fig. 8 line (paper eq. 8)")
    written.append(plot.save(ax2, out / "line_servo_angles.png"))
    ax = plot.trajectory(robot, tc, circle, instants=6)
    ax.set_title(f"{circle_name}: {ok} of {len(tc)} points converged")
    written.append(plot.save(ax, out / "circle_trajectory.png"))
    # The load-aware answer's shape: its commands held under the same weight.
    answer = rod_robot.statics(tendon_displacements_mm=fixed.tendon_displacements_mm,
                               loads={"gravity_mps2": [0.0, 0.0, -9.81]})
    ax = plot.statics(robot, r.q, [level, weighed, answer], target=target,
                      labels=["CC commands, no gravity", "CC commands, own weight", "inverse statics, own weight"])
    ax.set_title("CC answer held by the servos, on " + ("its own backbone" if own else "an assumed spring backbone"))
    written.append(plot.save(ax, out / "paper_statics.png"))
    figure = plot.calibration(cal, measured)
    figure.savefig(out / "calibration.png", dpi=110)
    written.append(out / "calibration.png")
    figure = plot.control(tracked, open_fig8, model=robot)
    figure.savefig(out / "closed_loop.png", dpi=110)
    written.append(out / "closed_loop.png")
    figure = plot.dynamics(moved, title=f"The target's commands in one {turn_s:.2f} s move at the servos' speed")
    figure.savefig(out / "paper_dynamics.png", dpi=110)
    written.append(out / "paper_dynamics.png")
    figure = plot.workspace(loaded_map, color="sag_mm", title=f"Under its own weight: {len(loaded_map)} samples, "
                            f"coloured by the sag from the CC tip")
    figure.savefig(out / "workspace.png", dpi=110)
    written.append(out / "workspace.png")
    if sweep is not None:
        ax = plot.pareto(sweep, "max_tension_n", "max_sag_mm", minimize=["max_tension_n", "max_sag_mm"])
        written.append(plot.save(ax, out / "pareto.png"))
    plt.close("all")
    print("\nWrote " + ", ".join(str(p) for p in written))
    return 0


def _target(args: argparse.Namespace) -> np.ndarray:
    """The X Y Z arguments (mm), checked finite."""
    target = np.array([args.x, args.y, args.z], dtype=float)
    if not np.all(np.isfinite(target)):
        raise _Fail(f"target {_fmt(target, 3)} must be finite numbers (mm)")
    if np.any(np.abs(target) > _MAX_COORDINATE_MM):
        raise _Fail(f"target {_fmt(target, 3)} mm: coordinates must be within ±{_MAX_COORDINATE_MM:g} mm")
    return target


def _ik(args: argparse.Namespace) -> int:
    robot, target = _robot(args), _target(args)
    q0 = None
    if args.q0 is not None:
        q0 = np.array(args.q0, dtype=float)
        if q0.shape != (robot.dof,) or not np.all(np.isfinite(q0)):
            raise _Fail(f"--q0: expected {robot.dof} finite numbers (rad), got {len(args.q0)}")
    try:
        r = robot.ik(target, q0=q0, solver=cast(Literal["robust", "paper"], args.solver))
    except ValueError as e:
        raise _Fail(str(e)) from None
    # A configuration the servos cannot take (outside the bend limits or the servo ranges, as
    # when the paper's eq. (12) runs away) gets no servo angles: they would mean nothing.
    servo: np.ndarray | None
    try:
        servo = robot.servo_angles(r.q) if r.status not in ("diverged", "outside-limits") else None
    except ValueError:
        servo = None
    if args.json:
        _print_json({
            "target_mm": target.tolist(), "status": r.status, "converged": r.converged,
            "residual_mm": r.residual_mm, "iterations": r.iterations, "restarts": r.restarts,
            "q_rad": r.q.tolist(), "servo_angles_deg": None if servo is None else servo.tolist(),
        })
    else:
        print(f"target   {_fmt(target, 3)} mm")
        print(f"status   {r.status} ({r.iterations} iterations, {r.restarts} restarts)")
        print(f"residual {r.residual_mm:.3e} mm")
        print(f"q        {_fmt(r.q)} rad (phi1, theta1, phi2, theta2, ...)")
        print(f"servo    {'none: q is outside what the servos can take' if servo is None else _fmt(servo, 2) + ' deg'}")
    if not r.converged:
        hint = ""
        if args.solver == "paper" and r.status in ("diverged", "outside-limits", "max-iterations"):
            hint = ("; the paper's eq. (12) ran away from this start (it loses rank at the straight pose): "
                    "start it nearer with --q0, or use --solver robust")
        print(f"contikin: target {_fmt(target, 3)} mm not reached ({r.status}): best residual {r.residual_mm:.3g} mm{hint}",
              file=sys.stderr)
        return 1
    return 0


def _statics(args: argparse.Namespace) -> int:
    robot = _robot(args) if args.robot is not None else Robot.tdcr_modeling()
    name, values, _ = _tendon_command(args, robot.n_tendons)
    try:
        loads = _loads(gravity=args.gravity, tip_force=args.tip_force, tip_moment=args.tip_moment)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", UserWarning)
            r = robot.statics(**cast(dict[str, Any], {name: np.array(values, dtype=float)}), loads=loads)
    except ValueError as e:
        raise _Fail(str(e)) from None
    for w in caught:
        print(f"contikin: warning: {w.message}", file=sys.stderr)
    mass_g = sum(_segment_mass_g(s) for s in robot.segments)
    if args.gravity is not None and any(args.gravity) and mass_g == 0.0:
        print("contikin: warning: --gravity changes nothing: the robot has no mass (give mass_g, end_mass_g or "
              "point_masses in the robot file)", file=sys.stderr)
    if args.json:
        _print_json({
            "status": r.status, "converged": r.converged, "residual_n": r.residual_n, "iterations": r.iterations,
            "stability": r.stability,
            "conjugate_at_mm": None if math.isnan(float(r.conjugate_at_mm)) else float(r.conjugate_at_mm),
            "tip_mm": r.tip_mm.tolist(), "tip_rotation": r.tip_rotation.tolist(), "tensions_n": r.tensions_n.tolist(),
            "tendon_displacements_mm": r.tendon_displacements_mm.tolist(), "over_limit": r.over_limit.tolist(),
        })
    else:
        print(f"status         {r.status} ({r.iterations} iterations, residual {r.residual_n:.1e} N)")
        if r.stability == "unstable":
            print(f"stability      unstable: the first point conjugate to the base is {float(r.conjugate_at_mm):.1f} mm "
                  "along the rod; nudged, it would not stay there")
        else:
            print(f"stability      {r.stability}")
        print(f"tip            {_fmt(r.tip_mm, 3)} mm")
        print(f"tensions       {_fmt(r.tensions_n, 3)} N")
        print(f"displacements  {_fmt(r.tendon_displacements_mm, 3)} mm (positive = pulled in)")
    if not r.converged:
        print(f"contikin: the statics did not converge ({r.status}, residual {r.residual_n:.3g} N)", file=sys.stderr)
        return 1
    return 0


def _workspace(args: argparse.Namespace) -> int:
    plot_path = _check_writable_file(args.plot, "--plot", _PLOT_SUFFIXES) if args.plot else None
    loads = _loads(gravity=args.gravity, tip_force=args.tip_force, tip_moment=args.tip_moment)
    if loads and args.model != "statics":
        raise _Fail("--gravity, --tip-force and --tip-moment need --model statics")
    robot = _robot(args)
    described = str(args.robot) if args.robot else "the paper's robot"
    if args.model == "statics" and not _has_backbone(robot):
        if args.robot is not None:
            raise _Fail(f"--robot: --model statics needs a backbone stiffness: give {args.robot} a [backbone]")
        robot = _with_spring(robot)
        described += " on the assumed spring backbone"
    if args.color != "z" and args.model != "statics":
        raise _Fail(f"--color {args.color} needs --model statics")

    def progress(done: int, of: int) -> None:
        if sys.stderr.isatty() or args.model == "statics":
            print(f"\rcontikin: mapping, {done} of {of} samples", end="\n" if done == of else "", file=sys.stderr)

    wall = time.perf_counter()
    try:
        ws = contikin.workspace(robot, args.samples, cast(Literal["cc", "statics"], args.model), loads, seed=args.seed,
                                voxel_mm=args.voxel_mm, tip_compliance=args.model == "statics",
                                progress=progress if args.samples > 10_000 or args.model == "statics" else None)
    except ValueError as e:
        raise _Fail(str(e)) from None
    wall = time.perf_counter() - wall
    summary = ws.summary()
    if args.json:
        _print_json({"robot": described, "model": args.model, "samples": len(ws), "seed": args.seed,
                     "voxel_mm": args.voxel_mm, "seconds": wall, **summary})
    else:
        print(f"{described}, {args.model.upper()} model, {len(ws)} samples (seed {args.seed}) in {wall:.2f} s")
        for name, value in summary.items():
            print(f"  {name:<30} {value:14.6g}")
    if summary["voxel_coverage"] < 0.9:
        print(f"contikin: warning: voxel coverage {summary['voxel_coverage']:.2f}: the reachable volume is a lower "
              "bound; give more --samples or a larger --voxel-mm", file=sys.stderr)
    if plot_path is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from contikin import plot

        try:
            figure = plot.workspace(ws, color=args.color)
        except ValueError as e:
            raise _Fail(f"--plot: {e}") from None
        _write_checked(plot_path, "--plot", lambda: figure.savefig(plot_path, dpi=110))
        plt.close(figure)
        print(f"Wrote {plot_path}")
    return 0


def _view(args: argparse.Namespace) -> int:
    try:
        import viser  # noqa: F401
    except ImportError:
        from contikin import live_view

        raise _Fail(f"view shows the robot in the browser with viser: {live_view.EXTRA}") from None
    from contikin import live_view

    robot = _robot(args)
    try:
        viewer = live_view.Viewer(robot, host=args.host, port=args.port)
    except OSError as e:
        raise _Fail(f"--port {args.port}: cannot serve there: {e.strerror or e}") from None
    print(f"contikin view: open {viewer.url} in a browser (Ctrl-C stops)", flush=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        print("\ncontikin view: stopped", file=sys.stderr)
    finally:
        viewer.close()
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from contikin import design_sweep

    try:
        import dask  # noqa: F401
        import xarray  # noqa: F401
        import zarr  # noqa: F401
    except ImportError as e:
        raise _Fail(f"sweep runs on Dask: {design_sweep.EXTRA} (missing: {e.name})") from None
    if args.resume and not args.out:
        raise _Fail("--resume needs --out STORE (the Zarr store to finish)")
    plot_path = _check_writable_file(args.plot, "--plot", _PLOT_SUFFIXES) if args.plot else None
    settings = _design_file(Path(args.design))
    client = None
    if args.scheduler is not None:
        from distributed import Client

        try:
            client = Client(args.scheduler, timeout="10s")
        except (OSError, TimeoutError) as e:
            raise _Fail(f"--scheduler {args.scheduler}: cannot reach the Dask scheduler: {e}") from None
    wall = time.perf_counter()
    try:
        ds = contikin.sweep(**settings, client=client, out=args.out, resume=args.resume)
    except (ValueError, FileExistsError) as e:
        raise _Fail(str(e)) from None
    except KeyboardInterrupt:
        print("\ncontikin: interrupted" + (f"; finish with --resume --out {args.out}" if args.out else ""),
              file=sys.stderr)
        return 130
    finally:
        if client is not None:
            client.close()
    wall = time.perf_counter() - wall
    n = int(np.prod([ds.sizes[d] for d in ds.dims]))
    if args.json:
        records = ds.to_dataframe().reset_index().to_dict(orient="records") if n else []
        _print_json({"designs": n, "seconds": wall, "results": records})
    else:
        print(f"{n} designs in {wall:.1f} s" + (f", written to {args.out}" if args.out else ""))
        print(ds.to_dataframe().to_string(float_format=lambda v: f"{v:.5g}"))
    if plot_path is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from contikin import plot

        metrics = [str(m) for m in ds.data_vars]
        x = "reachable_volume_mm3" if "reachable_volume_mm3" in metrics else metrics[0]
        others = [m for m in ("max_tension_n", "max_sag_mm", "mean_tip_compliance_mm_per_n") if m in metrics]
        y = others[0] if others else metrics[-1]
        ax = plot.pareto(ds, x, y, maximize=[x], minimize=others or [y])
        _write_checked(plot_path, "--plot", lambda: plot.save(ax, plot_path))
        plt.close("all")
        print(f"Wrote {plot_path}")
    return 0


#: The keys of a design file's [sweep] table, and what sweep() calls them.
_SWEEP_KEYS = {"model": "model", "samples_per_design": "samples_per_design", "seed": "seed", "metrics": "metrics",
               "voxel_mm": "voxel_mm", "design": "design", "designs": "designs", "chunk_samples": "chunk_samples"}


def _design_file(path: Path) -> dict[str, Any]:
    """The settings of a design file (TOML: ``robot`` = a robot file or a preset, ``[sweep]``,
    ``[vary]``, ``[loads]``), every key checked, every design built before anything runs."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef, import-not-found, unused-ignore]

    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise _Fail(f"cannot read design file {path}: {e.strerror}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise _Fail(f"design file {path}: {e}") from None
    unknown = set(data) - {"robot", "sweep", "vary", "loads"}
    if unknown:
        raise _Fail(f"design file {path}: unknown key(s) {', '.join(sorted(unknown))} "
                    "(known: robot, [sweep], [vary], [loads])")
    robot_name = data.get("robot", "paper")
    presets = {"paper": Robot.paper, "tdcr-modeling": Robot.tdcr_modeling, "till-tendon-robot": Robot.till_tendon_robot}
    if not isinstance(robot_name, str):
        raise _Fail(f"design file {path}: robot must be a robot file's path or one of {', '.join(presets)}")
    if robot_name in presets:
        robot = presets[robot_name]()
    else:
        robot = _robot_file(str((path.parent / robot_name)), f"design file {path}: robot")
    sweep = data.get("sweep", {})
    extra = set(sweep) - set(_SWEEP_KEYS)
    if extra:
        raise _Fail(f"design file {path}: [sweep] has unknown key(s) {', '.join(sorted(extra))} "
                    f"(known: {', '.join(_SWEEP_KEYS)})")
    vary = data.get("vary")
    if not isinstance(vary, dict) or not vary:
        raise _Fail(f"design file {path}: [vary] must list at least one design variable, e.g. "
                    "\"segments[0].length_mm\" = [100, 150]")
    loads = data.get("loads", {})
    if not isinstance(loads, dict):
        raise _Fail(f"design file {path}: [loads] must be a table (tip_force_n, tip_moment_nmm, gravity_mps2)")
    settings: dict[str, Any] = {"base_robot": robot, "vary": vary, "loads": loads,
                                **{_SWEEP_KEYS[k]: v for k, v in sweep.items()}}
    # Everything checked now: a dry run that builds every design and runs nothing.
    from contikin import design_sweep

    try:
        design_sweep.check(**settings)
    except (ValueError, TypeError) as e:
        raise _Fail(f"design file {path}: {e}") from None
    return settings


def _dynamic_robot(args: argparse.Namespace) -> tuple[Robot, str]:
    """The robot to simulate and how it is described: the file's (its backbone and damping),
    or the paper's on the assumed spring and damping (the paper gives neither)."""
    if args.robot is not None:
        robot = _robot_file(args.robot, "--robot")
        if not _has_backbone(robot):
            raise _Fail("--robot: the dynamics need a backbone stiffness: give the robot file a [backbone] "
                        "(or each segment its own)")
        if robot.damping is None:
            print("contikin: warning: the robot file gives no [damping]: the motion is undamped but for the "
                  "time scheme's numerical damping", file=sys.stderr)
        return robot, f"robot file {args.robot}"
    paper = Robot.paper()
    robot = Robot(paper.segments, paper.convention, "pass-through", backbone=_ASSUMED_SPRING, damping=_ASSUMED_DAMPING)
    return robot, (f"the paper's robot on an assumed spring (EI {_ASSUMED_SPRING['bending_stiffness_nmm2']:g} N mm^2) "
                   f"and damping ({_ASSUMED_DAMPING['bending_torsion_nmm2s']:g} N mm^2 s; the paper gives neither)")


def _settling_time_s(t: np.ndarray, tip: np.ndarray, after_s: float, share: float = 0.02) -> float:
    """The time after which the tip stays within ``share`` of its whole move of its final place
    (NaN when it never settles within the run)."""
    moved = float(np.linalg.norm(tip[-1] - tip[0]))
    off = np.linalg.norm(tip - tip[-1], axis=1) > max(share * moved, 1e-9)
    off &= t >= after_s
    if not off.any():
        return after_s
    last = int(np.flatnonzero(off)[-1])
    return float(t[last + 1]) if last + 1 < len(t) else math.nan


def _simulate(args: argparse.Namespace) -> int:
    robot, described = _dynamic_robot(args)
    n = robot.n_tendons
    name, values, option = _tendon_command(args, n, ": the command the tendons step or ramp to")
    if args.start is not None and len(args.start) != n:
        raise _Fail(f"--from: expected {n} values (one per tendon), got {len(args.start)}")
    if name == "servo_angles_deg":
        start = np.array(args.start if args.start is not None else robot.servo_angles(np.zeros(robot.dof)), dtype=float)
    else:
        start = np.array(args.start if args.start is not None else np.zeros(n), dtype=float)
    end = np.array(values, dtype=float)
    if not 0.0 <= args.at < args.duration:
        raise _Fail(f"--at: the change must start within the run, in [0, {args.duration:g}) s, got {args.at:g}")
    csv_to_stdout = args.csv == "-"
    csv_path = _check_writable_file(args.csv, "--csv") if args.csv and not csv_to_stdout else None
    plot_path = _check_writable_file(args.plot, "--plot", _PLOT_SUFFIXES) if args.plot else None
    at, ramp = args.at, args.ramp

    # Servos turn no faster than their speed (an MG996R 60 deg in 0.17 s): a step of servo
    # angles is each servo's turn at its speed, as the robot would make it.
    speeds = _actuator_column(robot, "speed_deg_per_s")

    def command(t: float) -> np.ndarray:
        share = 0.0 if t < at else 1.0 if ramp <= 0.0 or t >= at + ramp else (t - at) / ramp
        change = (end - start) * share
        if name == "servo_angles_deg":
            change = np.clip(change, -speeds * max(t - at, 0.0), speeds * max(t - at, 0.0))
        return start + change

    loads = _loads(gravity=args.gravity, tip_force=args.tip_force, tip_moment=args.tip_moment)
    total = int(round(args.duration / args.dt))
    shown = [0]

    def progress(done: int, of: int) -> None:
        if sys.stderr.isatty() and done - shown[0] >= max(of // 20, 1) or done == of and shown[0] > 0:
            print(f"\rcontikin: simulating, {done} of {of} steps", end="\n" if done == of else "", file=sys.stderr)
            shown[0] = done

    wall = time.perf_counter()
    try:
        result = robot.simulate(args.duration, args.dt, loads=loads, alpha=args.alpha,
                                steps_per_segment=args.steps_per_segment, progress=progress if total > 2000 else None,
                                **{name: command})
    except ValueError as e:
        raise _Fail(str(e)) from None
    wall = time.perf_counter() - wall
    t, tip = result.time_s, result.tip_mm
    failed = int((~result.converged).sum())
    moved = tip[-1] - tip[0]
    direction = moved / max(float(np.linalg.norm(moved)), 1e-12)
    beyond = (tip - tip[-1]) @ direction
    overshoot = float(beyond.max())
    settled = _settling_time_s(t, tip, at) if np.isfinite(tip[-1]).all() else math.nan
    summary = {
        "robot": described, "duration_s": args.duration, "dt_s": args.dt, "steps": total, "command": name,
        "from": start.tolist(), "to": end.tolist(), "at_s": at, "ramp_s": ramp,
        "converged_steps": total + 1 - failed, "failed_steps": failed,
        "tip_start_mm": tip[0].tolist(), "tip_final_mm": tip[-1].tolist(),
        "overshoot_mm": overshoot, "peak_speed_mm_per_s": float(np.linalg.norm(result.tip_velocity_mm_per_s, axis=1).max()),
        "settling_time_s": None if math.isnan(settled) else settled - at,
        "final_tensions_n": result.tensions_n[-1].tolist(), "wall_time_s": wall,
        "shooting_exponent": result.shooting_exponent,
    }

    def write_rows(f: Any) -> None:
        w = csv.writer(f)
        w.writerow(["t_s", "x_mm", "y_mm", "z_mm", "vx_mm_per_s", "vy_mm_per_s", "vz_mm_per_s", "status"]
                   + [f"tension{i + 1}_n" for i in range(n)] + [f"displacement{i + 1}_mm" for i in range(n)])
        for k in range(len(t)):
            w.writerow([f"{t[k]:.6g}", *tip[k], *result.tip_velocity_mm_per_s[k], result.status[k],
                        *result.tensions_n[k], *result.tendon_displacements_mm[k]])

    _write_csv(csv_path, csv_to_stdout, write_rows)
    if plot_path is not None:
        import matplotlib

        matplotlib.use("Agg")
        from contikin import plot

        kind = "step" if ramp <= 0.0 else f"{ramp:g} s ramp"
        figure = plot.dynamics(result, title=f"Tip after a {kind} of the {option[2:].replace('-', ' ')} at t = {at:g} s")
        _write_checked(plot_path, "--plot", lambda: figure.savefig(plot_path, dpi=110))
    out = sys.stderr if csv_to_stdout else sys.stdout
    if args.json and not csv_to_stdout:
        _print_json(summary)
    else:
        print(f"{described}", file=out)
        kind = "a step" if ramp <= 0.0 else f"a {ramp:g} s ramp"
        if name == "servo_angles_deg":
            kind += " (each servo at most " + "/".join(f"{v:.0f}" for v in np.unique(speeds)) + " deg/s)"
        print(f"{option[2:].replace('-', ' ')} from {_fmt(start, 3)} to {_fmt(end, 3)}, {kind} at t = {at:g} s; "
              f"{args.duration:g} s in {total} steps of {args.dt * 1e3:g} ms", file=out)
        print(f"steps converged  {total + 1 - failed} of {total + 1}", file=out)
        print(f"tip              {_fmt(tip[0], 2)} -> {_fmt(tip[-1], 2)} mm (moved {np.linalg.norm(moved):.2f} mm)", file=out)
        print(f"overshoot        {overshoot:.3f} mm past its final place, peak speed "
              f"{summary['peak_speed_mm_per_s']:.1f} mm/s", file=out)
        print("settles          " + (f"within 2 % of its move {settled - at:.3f} s after the change starts"
                                      if not math.isnan(settled) else "not within the run (lengthen --duration)"), file=out)
        print(f"final tensions   {_fmt(result.tensions_n[-1], 3)} N", file=out)
        print(f"took             {wall:.2f} s ({args.duration / max(wall, 1e-9):.1f}x real time)", file=out)
    if failed:
        first = int(np.flatnonzero(~result.converged)[0])
        print(f"contikin: {failed} of {total + 1} steps did not converge (first at t = {t[first]:g} s: "
              f"{result.status[first]}); the shooting exponent is {result.shooting_exponent:.1f} "
              "(past about 13 steps may fail: lengthen --dt)", file=sys.stderr)
        return 1
    return 0


def _trajectory(args: argparse.Namespace) -> int:
    robot = _robot(args)
    csv_to_stdout = args.csv == "-"
    csv_path = _check_writable_file(args.csv, "--csv") if args.csv and not csv_to_stdout else None
    plot_path = _check_writable_file(args.plot, "--plot", _PLOT_SUFFIXES) if args.plot else None
    try:
        if args.shape == "line":
            points = contikin.line(args.start, args.end, args.n)
        else:
            points = contikin.circle(args.center, args.radius, args.n, normal=args.normal)
    except ValueError as e:
        raise _Fail(str(e)) from None
    result = _solve_trajectory(robot, points, args.solver)
    cols = _columns(result)
    n_ok = int(cols["converged"].sum())
    out_of_range, why = _first_out_of_range(robot, result)
    if out_of_range:
        print(f"contikin: {len(out_of_range)} of {len(points)} points need servo angles outside their range "
              f"(points {_listed(out_of_range)}; first: {why}); nothing written", file=sys.stderr)
        return 1
    def write_rows(f: Any) -> None:
        w = csv.writer(f)
        dof, nt = robot.dof, robot.n_tendons
        w.writerow(["t_s", "x_mm", "y_mm", "z_mm", "status", "residual_mm"]
                   + [f"q{i}_rad" for i in range(dof)] + [f"servo{i + 1}_deg" for i in range(nt)])
        for k in range(len(points)):
            w.writerow([f"{k * args.dt:.6g}", *points[k], cols["status"][k], cols["residual"][k],
                        *cols["q"][k], *cols["servo_angles"][k]])

    _write_csv(csv_path, csv_to_stdout, write_rows)  # with "-" the summary goes to stderr
    if plot_path is not None:
        import matplotlib

        matplotlib.use("Agg")
        from contikin import plot

        every = max(1, len(points) // 2000)
        ax = plot.trajectory(robot, cols["q"][::every], points[::every], dt_s=args.dt * every)
        ax.set_title(f"{args.shape}: {n_ok} of {len(points)} points converged")
        _write_checked(plot_path, "--plot", lambda: plot.save(ax, plot_path))
    servo_step = result.max_servo_step_deg
    summary: dict[str, Any] = {
        "points": len(points), "converged": n_ok, "max_residual_mm": float(cols["residual"].max()),
        "max_servo_speed_deg_per_s": servo_step / args.dt, "dt_s": args.dt,
        "failed_points": np.flatnonzero(~cols["converged"]).tolist(),
    }
    if args.json and not csv_to_stdout:
        summary["q_rad"] = cols["q"].tolist()
        summary["servo_angles_deg"] = cols["servo_angles"].tolist()
        _print_json(summary)
    else:
        print(f"{n_ok} of {len(points)} points converged, largest residual {summary['max_residual_mm']:.2e} mm, "
              f"largest servo speed {summary['max_servo_speed_deg_per_s']:.1f} deg/s at dt = {args.dt} s",
              file=sys.stderr if csv_to_stdout else sys.stdout)
    limits = _actuator_column(robot, "speed_deg_per_s")
    speeds = np.abs(np.diff(cols["servo_angles"], axis=0)).max(axis=0) / args.dt if len(points) > 1 else 0 * limits
    if np.any(speeds > limits):
        k = int(np.argmax(speeds / limits))
        print(f"contikin: warning: at dt = {args.dt} s servo {k + 1} turns at {speeds[k]:.0f} deg/s, above its "
              f"actuator's {limits[k]:.0f} deg/s: the robot will lag the schedule (a larger --dt or more points help)",
              file=sys.stderr)
    if n_ok < len(points):
        print(f"contikin: {len(points) - n_ok} of {len(points)} points not reached: points "
              f"{_listed(summary['failed_points'])}", file=sys.stderr)
        return 1
    return 0


def _send(args: argparse.Namespace) -> int:
    robot, target = _robot(args), _target(args)
    r = robot.ik(target)
    if not r.converged:
        print(f"contikin: target {_fmt(target, 3)} mm not reached ({r.status}): best residual {r.residual_mm:.3g} mm; nothing sent",
              file=sys.stderr)
        return 1
    try:
        angles = robot.servo_angles(r.q)
    except ValueError as e:
        raise _Fail(f"servo angles out of range for this target: {e}") from None
    try:
        if args.port is None:
            board = contikin.Board.simulated(args.protocol, channels=robot.n_tendons, calibration=args.calibration)
        else:
            board = contikin.Board.open(args.port, args.protocol, baud=args.baud, calibration=args.calibration,
                                        channels=robot.n_tendons)
        board.set_angles(angles, robot=robot)  # the robot's ranges and rated loads checked first
        reported = board.angles()
    except (OSError, ValueError, TypeError, OverflowError) as e:
        raise _Fail(str(e)) from None
    where = args.port or f"a simulated {args.protocol} board"
    print(f"sent {_fmt(angles, 2)} deg to {where}")
    print(f"board reports {_fmt(reported, 2)} deg")
    return 0


def _read_calibration_csv(path: Path, n_tendons: int) -> tuple[np.ndarray, np.ndarray]:
    """The servo angles (M, n_tendons) and measured tips (M, 3) of a CSV with the columns
    servo1_deg..servoN_deg and x_mm, y_mm, z_mm (any order; other columns ignored; an empty
    cell is NaN, and its row is skipped by the fit; lines starting with # are comments)."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:  # a byte-order mark is not a header
            rows = list(csv.reader(f))
    except OSError as e:
        raise _Fail(f"cannot read {path}: {e.strerror}") from None
    except UnicodeDecodeError:
        raise _Fail(f"{path}: not UTF-8 text (expected CSV)") from None
    rows = [row for row in rows if not (row and row[0].lstrip().startswith("#"))]  # comment lines
    if not rows:
        raise _Fail(f"{path}: empty (expected a header servo1_deg, ..., x_mm, y_mm, z_mm)")
    header = [h.strip() for h in rows[0]]
    wanted = [f"servo{i + 1}_deg" for i in range(n_tendons)] + ["x_mm", "y_mm", "z_mm"]
    missing = [w for w in wanted if w not in header]
    if missing:
        raise _Fail(f"{path}: missing column(s) {', '.join(missing)} (the robot has {n_tendons} servos)")
    repeated = sorted({h for h in header if h and header.count(h) > 1})
    if repeated:
        raise _Fail(f"{path}: column(s) {', '.join(repeated)} given twice")
    extra = sorted(h for h in header if h.startswith("servo") and h.endswith("_deg") and h not in wanted)
    if extra:
        raise _Fail(f"{path}: column(s) {', '.join(extra)} beyond the robot's {n_tendons} servos")
    index = [header.index(w) for w in wanted]
    values = np.full((len(rows) - 1, len(wanted)), np.nan)
    for r, row in enumerate(rows[1:]):
        if not any(cell.strip() for cell in row):
            continue  # a blank line
        if len(row) != len(header):
            raise _Fail(f"{path}: line {r + 2} has {len(row)} cells, the header {len(header)}")
        for c, i in enumerate(index):
            cell = row[i].strip() if i < len(row) else ""
            if cell == "":
                continue
            try:
                values[r, c] = float(cell)
            except ValueError:
                raise _Fail(f"{path}: line {r + 2}, column {wanted[c]}: not a number: '{cell}'") from None
    return values[:, :n_tendons], values[:, n_tendons:]


def _calibrate(args: argparse.Namespace) -> int:
    robot = _robot(args)
    out = _check_writable_file(args.out, "--out", (".toml",)) if args.out else None
    plot_path = _check_writable_file(args.plot, "--plot", _PLOT_SUFFIXES) if args.plot else None
    angles, tips = _read_calibration_csv(Path(args.data), robot.n_tendons)
    try:
        loads = _loads(gravity=args.gravity, tip_force=args.tip_force)
        if loads and args.model != "statics":
            raise _Fail("--gravity and --tip-force need --model statics")
        def report(iteration: int, rms_mm: float) -> None:
            print(f"  iteration {iteration}: RMS tip error {rms_mm:.4f} mm", file=sys.stderr)

        fit = contikin.calibrate(robot, angles, tips, fit=args.fit, model=args.model,
                                 loads=loads if args.model == "statics" else None, holdout=args.holdout,
                                 loss=args.loss, loss_scale_mm=args.loss_scale, max_rms_mm=args.max_rms,
                                 progress=report if args.model == "statics" or sys.stderr.isatty() else None)
    except ValueError as e:
        raise _Fail(str(e)) from None
    used = len(tips) - fit.skipped - len(fit.held_out)
    print(f"calibrated {', '.join(args.fit)} from {used} samples ({fit.skipped} skipped, "
          f"{len(fit.held_out)} held out), {fit.iterations} iterations")
    print(f"  {'parameter':<28} {'nominal':>12} {'fitted':>12} {'+/- sigma':>12}")
    for group in args.fit:
        nominal, value, std = fit.nominal[group], fit.values[group], fit.std[group]
        values = np.atleast_1d(value)
        for k in range(len(values)):
            name = group if np.ndim(fit.values[group]) == 0 else f"{group}[{k}]"
            print(f"  {name:<28} {np.atleast_1d(nominal)[k]:12.5g} {values[k]:12.5g} {np.atleast_1d(std)[k]:12.3g}")
    print(f"  RMS tip error: {fit.rms_mm_before:.4f} mm before, {fit.rms_mm:.4f} mm after"
          + (f", {fit.holdout_rms_mm:.4f} mm on the held-out samples" if fit.holdout_rms_mm is not None else ""))
    if len(fit.outliers):
        print(f"  outliers (rows, 0 = first data row): {_listed([int(i) for i in fit.outliers])}")
    for w in fit.warnings:
        print(f"  warning: {w}")
    print(f"  status: {fit.status}")
    if not fit.converged:
        # Never a robot file from a fit that did not converge: its servos would be driven wrong.
        print(f"contikin: the calibration did not converge ({fit.status}): "
              + ("the robot file was not written" if out is not None else "do not use it"), file=sys.stderr)
        out = None
    if out is not None:
        text = fit.robot.to_toml()
        _write_checked(out, "--out", lambda: out.write_text(text, encoding="utf-8"))
        print(f"wrote the calibrated robot to {out}")
    if plot_path is not None:
        try:
            import matplotlib

            matplotlib.use("Agg")
            from contikin import plot
        except ImportError:
            raise _Fail("--plot needs matplotlib (pip install 'contikin[plot]')") from None
        figure = plot.calibration(fit, tips)
        _write_checked(plot_path, "--plot", lambda: figure.savefig(plot_path, dpi=110))
        print(f"wrote {plot_path}")
    return 0 if fit.converged else 1


#: What the simulated robot of `contikin control --sim` and the demo differs in from the model:
#: servo zeros (deg) and pulley radii (a factor), on the assumed spring under gravity.
_SIM_OFFSETS_DEG = [2.0, -3.0, 1.0, -1.5, 2.5, -1.0]
_SIM_PULLEY_FACTOR = 1.04


def _simulated_truth(model: Robot) -> Robot:
    """``model`` as the simulated robot really is: pulleys 4 % larger, servo zeros off by up
    to 3 deg, and on the demo's assumed spring unless it has a backbone of its own."""
    offsets = [_SIM_OFFSETS_DEG[k % len(_SIM_OFFSETS_DEG)] for k in range(model.n_tendons)]
    return _with_spring(model.with_actuator_errors(_SIM_PULLEY_FACTOR, offsets))


def _loads(gravity: Sequence[float] | None = None, tip_force: Sequence[float] | None = None,
           tip_moment: Sequence[float] | None = None) -> contikin.Loads:
    """The loads given (m/s^2, N, N mm; base frame), leaving out those not given."""
    loads: contikin.Loads = {}
    if gravity is not None:
        loads["gravity_mps2"] = gravity
    if tip_force is not None:
        loads["tip_force_n"] = tip_force
    if tip_moment is not None:
        loads["tip_moment_nmm"] = tip_moment
    return loads


def _segment_mass_g(segment: Segment) -> float:
    """A segment's whole mass (g): spread along it, at its end and at its points."""
    return (segment.get("mass_g", 0.0) + segment.get("end_mass_g", 0.0)
            + sum(p["mass_g"] for p in segment.get("point_masses", [])))


def _with_spring(model: Robot) -> Robot:
    """``model`` with the demo's assumed spring, unless it has a backbone."""
    if _has_backbone(model):
        return model
    return Robot(model.segments, model.convention, model.coupling, backbone=_ASSUMED_SPRING)


def _control(args: argparse.Namespace) -> int:
    if not args.sim:
        raise _Fail("--sim is required: the command line has no tip sensor. Drive a real board from Python: "
                    "contikin.TipController(robot).reach(contikin.Board.open(...), target, sensor=your_tracker)")
    csv_path = _check_writable_file(args.csv, "--csv") if args.csv else None
    plot_path = _check_writable_file(args.plot, "--plot", _PLOT_SUFFIXES) if args.plot else None
    model = _robot(args)
    truth = _robot_file(args.truth, "--truth") if args.truth else _simulated_truth(model)
    gravity = [0.0, 0.0, -9.81]
    if args.model == "statics":
        model = _with_spring(model)

    def simulated() -> contikin.SimulatedRobot:
        try:
            return contikin.SimulatedRobot(truth, loads=_loads(gravity=gravity), sensor_noise_mm=args.noise,
                                           latency_cycles=args.latency, deadband_deg=args.deadband,
                                           backlash_deg=args.backlash, protocol=args.protocol, seed=args.seed)
        except ValueError as e:
            raise _Fail(f"--truth: {e}") from None

    def controller() -> contikin.TipController:
        loads = _loads(gravity=gravity) if args.model == "statics" else None
        try:
            return contikin.TipController(model, model=args.model, jacobian=args.jacobian, gain=args.gain,
                                          period_s=args.period, latency_cycles=args.latency, loads=loads,
                                          integral_gain=args.integral,
                                          growth_mm=args.growth or (1.0 if args.task == "reach" else 10.0))
        except ValueError as e:
            raise _Fail(str(e)) from None

    def progress(k: int, error: float | None, state: str) -> None:
        if k % 10 == 0 or state != "moved":
            shown = "no reading" if error is None else f"{error:.3f} mm"
            print(f"cycle {k:4d}: {shown} ({state})", file=sys.stderr)

    open_loop: contikin.ControlRun | None = None
    try:
        if args.task == "reach":
            target = np.array([args.x, args.y, args.z])
            # The simulated sensor's noise is known: "reached" is confirmed against it.
            run = controller().reach(simulated(), target, cycles=args.cycles, tolerance_mm=args.tolerance,
                                     sensor_noise_mm=args.noise, progress=progress)
        else:
            if args.shape == "line":
                points = contikin.line(args.start, args.end, args.n)
            else:
                points = contikin.circle(args.center, args.radius, args.n, normal=args.normal)
            open_loop = controller().track(simulated(), points, feedback=False)
            run = controller().track(simulated(), points, cycles=args.cycles, tolerance_mm=args.tolerance,
                                     track_tolerance_mm=args.track_tolerance, sensor_noise_mm=args.noise,
                                     progress=progress)
    except ValueError as e:
        raise _Fail(str(e)) from None
    if csv_path is not None:
        _write_checked(csv_path, "--csv", lambda: run.write_csv(csv_path))
    if plot_path is not None:
        import matplotlib

        matplotlib.use("Agg")
        from contikin import plot

        figure = plot.control(run, open_loop)
        _write_checked(plot_path, "--plot", lambda: figure.savefig(plot_path, dpi=110))
    true_final = float(run.true_errors_mm[-1]) if run.true_errors_mm is not None and len(run) else None
    summary: dict[str, Any] = {
        "status": run.status, "converged": run.converged, "cycles": len(run),
        "open_loop_error_mm": run.open_loop_error_mm if open_loop is None else open_loop.rms_error_mm,
        "closed_loop_error_mm": run.final_error_mm if open_loop is None else run.rms_error_mm,
        "true_final_error_mm": true_final, "message": run.message,
    }
    if args.json:
        summary["tip_errors_mm"] = run.tip_errors_mm.tolist()
        summary["servo_angles_deg"] = run.servo_angles_deg.tolist()
        _print_json(summary)
    else:
        what = "error" if open_loop is None else "RMS error along the path"
        o, c = summary["open_loop_error_mm"], summary["closed_loop_error_mm"]
        print(f"{run.status} after {len(run)} cycles of {args.period} s"
              + (f": {run.message}" if run.message else ""))
        if o is not None and c is not None:
            print(f"  open-loop {what} {o:.3f} mm, closed-loop {c:.3f} mm ({o / max(c, 1e-12):.1f}x smaller)"
                  + (f"; true final error {true_final:.3f} mm" if true_final is not None else ""))
        if len(run):
            ranges = [(t["actuator"].get("min_deg", 0.0), t["actuator"].get("max_deg", 180.0))
                      for seg in model.segments for t in seg["tendons"]]
            last = run.servo_angles_deg[-1]
            pinned = [k + 1 for k, (a, (lo, hi)) in enumerate(zip(last, ranges)) if a <= lo or a >= hi]
            if pinned:
                print(f"  servo {_listed(pinned)} ended at the end of its range: the robot cannot follow further there")
    return 0 if run.converged else 1


#: The largest whole number an option takes: what the core's 64-bit counts and seeds hold.
_MOST_WHOLE = 2**63 - 1


def _whole_number(text: str, least: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if value < least:
        raise argparse.ArgumentTypeError(f"must be at least {least}, got {value}")
    if value > _MOST_WHOLE:
        raise argparse.ArgumentTypeError(f"must be at most {_MOST_WHOLE}, got {text}")
    return value


def _port(text: str) -> int:
    value = _whole_number(text, 1)
    if value > 65535:
        raise argparse.ArgumentTypeError(f"must be a port in [1, 65535], got {text}")
    return value


def _positive_int(text: str) -> int:
    return _whole_number(text, 1)


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return value


def _positive_float(text: str) -> float:
    value = _finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be finite and > 0, got {text}")
    return value


def _nonnegative_float(text: str) -> float:
    value = _finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be finite and >= 0, got {text}")
    return value


def _nonnegative_int(text: str) -> int:
    return _whole_number(text, 0)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="contikin", description="Kinematics of tendon-driven continuum robots (mm, rad, deg).")
    p.add_argument("--version", action="version", version=f"contikin {contikin.__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def robot_option(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--robot", metavar="FILE", help="robot description (.toml or .json); default: the paper's robot")

    def load_options(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--tip-force", nargs=3, type=_finite_float, metavar=("FX", "FY", "FZ"), help="force on the tip (N, base frame)")
        sp.add_argument("--tip-moment", nargs=3, type=_finite_float, metavar=("MX", "MY", "MZ"),
                        help="moment on the tip (N mm, base frame)")
        sp.add_argument("--gravity", nargs=3, type=_finite_float, metavar=("GX", "GY", "GZ"),
                        help="gravity (m/s^2, base frame), e.g. 0 0 -9.81; acts on each segment's mass_g")

    ws = sub.add_parser("workspace", help="map the reachable workspace: sampled tips, tensions, sag and compliance "
                        "under loads (--model statics), with the reachable volume")
    robot_option(ws)
    ws.add_argument("--samples", type=_positive_int, default=20_000, metavar="N",
                    help="configurations sampled (default: %(default)s)")
    ws.add_argument("--model", choices=("cc", "statics"), default="cc",
                    help="constant curvature, or the load-aware statics (default: %(default)s)")
    ws.add_argument("--seed", type=_nonnegative_int, default=0, help="random seed (default: %(default)s)")
    ws.add_argument("--voxel-mm", type=_positive_float, default=10.0, metavar="MM",
                    help="side of the voxels counting the reachable volume (mm, default: %(default)s)")
    load_options(ws)
    ws.add_argument("--plot", metavar="FILE.png", help="draw the tips in 3-D and three slices")
    ws.add_argument("--color", choices=("z", "max_tension_n", "sag_mm", "tip_compliance_mm_per_n"), default="z",
                    help="what colours the tips in --plot (default: %(default)s)")
    ws.add_argument("--json", action="store_true", help="print one JSON object")
    ws.set_defaults(run=_workspace)

    vw = sub.add_parser("view", help="the robot live in the browser: servo sliders, a draggable target, the CC and "
                        "loaded shapes, tensions, a trajectory player (needs the view extra)")
    robot_option(vw)
    vw.add_argument("--port", type=_port, default=8080, help="port to serve on (default: %(default)s)")
    vw.add_argument("--host", default="127.0.0.1",
                    help="address to bind (default: %(default)s, this machine only; 0.0.0.0 shares it on the network)")
    vw.set_defaults(run=_view)

    sw = sub.add_parser("sweep", help="workspace metrics of many designs (a design file), on Dask: this machine's "
                        "threads, or a cluster with --scheduler")
    sw.add_argument("design", metavar="DESIGN.toml",
                    help="the base robot, [vary] (paths in the robot schema and their values), [sweep], [loads]")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: local threads)")
    sw.add_argument("--out", metavar="STORE.zarr", help="stream the results into this Zarr store")
    sw.add_argument("--resume", action="store_true", help="finish the sweep in --out: compute only what is missing")
    sw.add_argument("--plot", metavar="FILE.png", help="draw the designs and their Pareto front")
    sw.add_argument("--json", action="store_true", help="print one JSON object")
    sw.set_defaults(run=_sweep)

    d = sub.add_parser("demo", help="reproduce the paper on its robot: tables and PNG pictures")
    d.add_argument("--out", default="contikin-demo", metavar="DIR", help="folder for the PNGs (default: %(default)s)")
    robot_option(d)
    d.set_defaults(run=_demo)

    i = sub.add_parser("ik", help="solve one target X Y Z (mm)")
    for axis in "xyz":
        i.add_argument(axis, type=_finite_float, help=f"target {axis} (mm)")
    i.add_argument("--solver", choices=["robust", "paper"], default="robust",
                   help="robust (default: damped least squares with restarts) or paper (eq. 12 as published)")
    i.add_argument("--q0", nargs="+", type=_finite_float, metavar="RAD",
                   help="start configuration phi1 theta1 phi2 theta2 ... (rad); default: straight")
    i.add_argument("--json", action="store_true", help="print one JSON object (null for non-finite numbers)")
    robot_option(i)
    i.set_defaults(run=_ik)

    s = sub.add_parser("send", help="solve X Y Z (mm) and send the servo angles to a board")
    for axis in "xyz":
        s.add_argument(axis, type=_finite_float, help=f"target {axis} (mm)")
    s.add_argument("--port", help="serial port of the board; default: a simulated board")
    s.add_argument("--protocol", choices=["maestro", "ssc32"], default="maestro", help="board protocol")
    s.add_argument("--baud", type=_positive_int, default=115200, help="baud rate (bits per second)")
    s.add_argument("--calibration", metavar="FILE", help="servo calibration (TOML, as servo-link reads)")
    robot_option(s)
    s.set_defaults(run=_send)

    st = sub.add_parser("statics", help="load-aware shape (Cosserat rod with tendons) for tendon tensions, "
                        "displacements or servo angles, with tip loads and gravity")
    st.add_argument("--tensions", nargs="+", type=_finite_float, metavar="N", help="one tension per tendon (N)")
    st.add_argument("--displacements", nargs="+", type=_finite_float, metavar="MM",
                    help="one shortening per tendon (mm, positive = pulled in); the tensions are found")
    st.add_argument("--servo-angles", nargs="+", type=_finite_float, metavar="DEG", help="one servo angle per tendon (deg)")
    load_options(st)
    st.add_argument("--json", action="store_true", help="print one JSON object (null for non-finite numbers)")
    st.add_argument("--robot", metavar="FILE",
                    help="robot description with a [backbone] (.toml or .json); default: the tdcr-modeling robot")
    st.set_defaults(run=_statics)

    sm = sub.add_parser("simulate", help="the robot in time (Cosserat rod dynamics): a step or ramp of tendon "
                        "tensions, displacements or servo angles, with tip loads and gravity")
    sm.add_argument("--tensions", nargs="+", type=_finite_float, metavar="N", help="tensions to go to, one per tendon (N)")
    sm.add_argument("--displacements", nargs="+", type=_finite_float, metavar="MM",
                    help="shortenings to go to, one per tendon (mm, positive = pulled in)")
    sm.add_argument("--servo-angles", nargs="+", type=_finite_float, metavar="DEG",
                    help="servo angles to go to, one per tendon (deg); each servo turns at most at its speed")
    sm.add_argument("--from", dest="start", nargs="+", type=_finite_float, metavar="VALUE",
                    help="the command before the change, same kind (default: zero, or the servos' straight angles)")
    sm.add_argument("--at", type=_finite_float, default=0.05, metavar="S", help="when the change starts (s, default 0.05)")
    sm.add_argument("--ramp", type=_finite_float, default=0.0, metavar="S",
                    help="how long the change takes (s; default 0: a step)")
    sm.add_argument("--duration", type=_positive_float, default=1.0, metavar="S", help="simulated time (s, default 1)")
    sm.add_argument("--dt", type=_positive_float, default=1e-3, metavar="S", help="time step (s, default 0.001)")
    sm.add_argument("--alpha", type=_finite_float, default=0.0,
                    help="BDF-alpha's alpha in [-0.3, 0] (default 0: BDF2, the most numerical damping)")
    sm.add_argument("--steps-per-segment", type=_positive_int, default=12, metavar="K",
                    help="arc-length integration steps per segment (order 6; default 12)")
    load_options(sm)
    sm.add_argument("--json", action="store_true", help="print a JSON summary (null for non-finite numbers)")
    sm.add_argument("--csv", metavar="FILE", help="write every step (t, tip, velocity, status, tensions, displacements); - for stdout")
    sm.add_argument("--plot", metavar="FILE", help="write a picture: the tip against time and the backbone (.png, .pdf, .svg, .jpg)")
    sm.add_argument("--robot", metavar="FILE",
                    help="robot description with a [backbone] and [damping] (.toml or .json); default: the paper's "
                         "robot on an assumed spring and damping")
    sm.set_defaults(run=_simulate)

    c = sub.add_parser("calibrate", help="fit the robot's parameters to measured tips (CSV) and write the calibrated robot")
    c.add_argument("data", metavar="DATA.csv",
                   help="samples: columns servo1_deg..servoN_deg (commanded) and x_mm, y_mm, z_mm (measured)")
    c.add_argument("--fit", nargs="+", default=["servo_offset_deg", "pulley_radius_mm"], metavar="GROUP",
                   choices=["length_mm", "tendon_radius_mm", "hole_angle_offset_rad", "pulley_radius_mm",
                            "pulley_radius_mm/tendon", "servo_offset_deg", "base_pose", "bending_stiffness",
                            "friction_coefficient"],
                   help="parameter groups (default: servo_offset_deg pulley_radius_mm): length_mm, tendon_radius_mm, "
                        "hole_angle_offset_rad, pulley_radius_mm, pulley_radius_mm/tendon, servo_offset_deg, base_pose, "
                        "bending_stiffness and friction_coefficient (with --model statics; friction from rows in the order "
                        "they were commanded)")
    c.add_argument("--model", choices=["cc", "statics"], default="cc",
                   help="cc (default: constant curvature) or statics (the load-aware rod; needs the robot's backbone)")
    c.add_argument("--gravity", nargs=3, type=_finite_float, metavar=("GX", "GY", "GZ"),
                   help="gravity for --model statics (m/s^2, base frame), e.g. 0 0 -9.81")
    c.add_argument("--tip-force", nargs=3, type=_finite_float, metavar=("FX", "FY", "FZ"),
                   help="tip force for --model statics (N, base frame)")
    c.add_argument("--holdout", type=_finite_float, default=0.0, help="share of samples held out of the fit (0 to 0.9)")
    c.add_argument("--loss", choices=["linear", "huber", "soft_l1"], default="soft_l1", help="how errors count (default: soft_l1)")
    c.add_argument("--loss-scale", type=_positive_float, default=1.0, metavar="MM",
                   help="error beyond which the robust losses stop counting it squared (mm, default 1)")
    c.add_argument("--max-rms", type=_positive_float, default=5.0, metavar="MM",
                   help="a fit whose RMS tip error (mm) stays above this is poor: not converged, nothing written (default 5)")
    c.add_argument("--out", metavar="FILE", help="write the calibrated robot (TOML, .toml) here, only if the fit converged")
    c.add_argument("--plot", metavar="FILE",
                   help="write a picture: errors per sample before and after, as arrows, and the parameters (.png, .pdf, .svg, .jpg)")
    robot_option(c)
    c.set_defaults(run=_calibrate)

    ctl = sub.add_parser("control", help="closed-loop tip control on a simulated robot: reach a point or track a path")
    tasks = ctl.add_subparsers(dest="task", required=True, parser_class=_Parser)
    reach = tasks.add_parser("reach", help="drive the tip to X Y Z (mm)")
    for axis in "xyz":
        reach.add_argument(axis, type=_finite_float, help=f"target {axis} (mm)")
    track = tasks.add_parser("track", help="follow a line or a circle, one point per control period")
    track_shapes = track.add_subparsers(dest="shape", required=True, parser_class=_Parser)
    tline = track_shapes.add_parser("line", help="from START to END (mm)")
    tline.add_argument("--start", nargs=3, type=_finite_float, default=[201.0, 139.0, 104.0], metavar=("X", "Y", "Z"),
                       help="first point (mm; default: the paper's Fig. 8 A)")
    tline.add_argument("--end", nargs=3, type=_finite_float, default=[228.0, -68.0, 104.0], metavar=("X", "Y", "Z"),
                       help="last point (mm; default: the paper's Fig. 8 B)")
    tcircle = track_shapes.add_parser("circle", help="about CENTER with RADIUS (mm)")
    tcircle.add_argument("--center", nargs=3, type=_finite_float, required=True, metavar=("X", "Y", "Z"), help="centre (mm)")
    tcircle.add_argument("--radius", type=_positive_float, required=True, metavar="MM", help="radius (mm)")
    tcircle.add_argument("--normal", nargs=3, type=_finite_float, default=[0.0, 0.0, 1.0], metavar=("X", "Y", "Z"),
                         help="normal of the circle's plane (default: +z)")
    for sp in (tline, tcircle):
        sp.add_argument("--n", type=_positive_int, default=100, help="points, one per control period (default: %(default)s)")
    for sp in (reach, tline, tcircle):
        sp.add_argument("--sim", action="store_true",
                        help="drive a simulated robot (required: the command line has no tip sensor): the model with "
                             "pulleys 4 %% larger and servo zeros off by up to 3 deg, on the demo's assumed spring under gravity, "
                             "through the board's bytes")
        sp.add_argument("--truth", metavar="FILE", help="the simulated robot's description instead (.toml or .json, with a backbone)")
        sp.add_argument("--noise", type=_nonnegative_float, default=0.1, metavar="MM",
                        help="sensor noise, sigma per coordinate (mm, default %(default)s)")
        sp.add_argument("--latency", type=_nonnegative_int, default=0, metavar="CYCLES",
                        help="sensor latency in control periods, compensated by the controller (0 to 8, default 0)")
        sp.add_argument("--deadband", type=_nonnegative_float, default=0.0, metavar="DEG", help="servo deadband (deg)")
        sp.add_argument("--backlash", type=_nonnegative_float, default=0.0, metavar="DEG", help="servo backlash (deg)")
        sp.add_argument("--protocol", choices=["maestro", "ssc32"], default="maestro", help="simulated board (default: maestro)")
        sp.add_argument("--seed", type=_nonnegative_int, default=0, help="seed of the sensor noise (default 0)")
        sp.add_argument("--model", choices=["cc", "statics"], default="cc",
                        help="controller's model: cc (default) or statics (the load-aware rod under gravity; the demo's "
                             "assumed spring unless --robot has a backbone)")
        sp.add_argument("--jacobian", choices=["model", "broyden"], default="broyden",
                        help="the model's Jacobian, or broyden (default: estimated online from measured moves)")
        sp.add_argument("--gain", type=_positive_float, default=0.5, help="share of the error corrected per cycle (0 to 1, default 0.5)")
        sp.add_argument("--integral", type=_nonnegative_float, default=0.0, metavar="SHARE",
                        help="integral action: share of the summed errors added each cycle (0 to 0.5, default 0)")
        sp.add_argument("--period", type=_positive_float, default=0.02, metavar="S", help="control period (s, default 0.02)")
        sp.add_argument("--cycles", type=_positive_int, default=30,
                        help="reach: most corrections; track: most corrections approaching the first point (default 30)")
        sp.add_argument("--tolerance", type=_nonnegative_float, default=0.5, metavar="MM",
                        help="reach: done when the measured error is this small (mm, default 0.5)")
        sp.add_argument("--track-tolerance", type=_nonnegative_float, default=5.0, metavar="MM",
                        help="track: tracked when every point is read within this of it (mm, default 5); else off-path, exit 1")
        sp.add_argument("--growth", type=_positive_float, default=None, metavar="MM",
                        help="safe stop when the error stays this far above its best (mm; default 1 for reach, 10 for track)")
        sp.add_argument("--csv", metavar="FILE", help="write every cycle: time, target, measured tip, error, servo angles, state")
        sp.add_argument("--plot", metavar="FILE", help="write a picture: error per cycle (and the path) (.png, .pdf, .svg, .jpg)")
        sp.add_argument("--json", action="store_true", help="print one JSON object (null for non-finite numbers)")
        robot_option(sp)
        sp.set_defaults(run=_control)

    t = sub.add_parser("trajectory", help="solve a line or a circle, warm-started point to point")
    shapes = t.add_subparsers(dest="shape", required=True, parser_class=_Parser)
    line = shapes.add_parser("line", help="from START to END (mm)")
    line.add_argument("--start", nargs=3, type=_finite_float, required=True, metavar=("X", "Y", "Z"),
                      help="first point (mm)")
    line.add_argument("--end", nargs=3, type=_finite_float, required=True, metavar=("X", "Y", "Z"),
                      help="last point (mm)")
    circle = shapes.add_parser("circle", help="about CENTER with RADIUS (mm)")
    circle.add_argument("--center", nargs=3, type=_finite_float, required=True, metavar=("X", "Y", "Z"),
                        help="centre (mm)")
    circle.add_argument("--radius", type=_positive_float, required=True, metavar="MM", help="radius (mm)")
    circle.add_argument("--normal", nargs=3, type=_finite_float, default=[0.0, 0.0, 1.0], metavar=("X", "Y", "Z"),
                        help="normal of the circle's plane (any length; default: +z)")
    for sp in (line, circle):
        sp.add_argument("--n", type=_positive_int, default=100, help="number of points (default: %(default)s)")
        sp.add_argument("--dt", type=_finite_float, default=0.2, help="seconds between points (default: %(default)s)")
        sp.add_argument("--solver", choices=["robust", "paper"], default="robust", help="IK solver (default: robust)")
        sp.add_argument("--csv", metavar="FILE", help="write every point: t_s, target (mm), status, q (rad), servo angles "
                        "(deg); - for stdout (the summary then goes to stderr)")
        sp.add_argument("--plot", metavar="FILE", help="write a picture of the path and the robot (.png, .pdf, .svg, .jpg)")
        sp.add_argument("--json", action="store_true", help="print one JSON object (null for non-finite numbers)")
        robot_option(sp)
        sp.set_defaults(run=_trajectory)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``contikin`` console script."""
    args = _parser().parse_args(argv)
    if getattr(args, "dt", 1.0) <= 0:
        print("contikin: error: --dt must be > 0 (s)", file=sys.stderr)
        return 2
    if getattr(args, "n", 1) > 10_000_000:
        print(f"contikin: error: --n must be at most 10000000 points per run, got {args.n}", file=sys.stderr)
        return 2
    try:
        return int(args.run(args))
    except _Fail as e:
        print(f"contikin: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader went away (`contikin ... | head`): stop quietly, as Unix tools do, with
        # stdout pointed at nothing so the interpreter's final flush cannot fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())

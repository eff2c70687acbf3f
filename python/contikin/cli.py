"""The ``contikin`` command: the paper's demo, one IK solve, or a whole trajectory.

Bad input exits with status 2 and one line on stderr; an unreachable target or a trajectory
with failed points exits with status 1 after reporting them. No traceback for a typo.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any, Literal, NoReturn, Sequence, cast

import numpy as np

import contikin
from contikin._contikin import Robot, TrajectoryResult

#: Points per call when a progress bar is shown.
_CHUNK = 20_000


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, not usage plus a message."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


class _Fail(Exception):
    """An error to report in one line."""


def _robot(args: argparse.Namespace) -> Robot:
    if args.robot is None:
        return Robot.paper()
    path = Path(args.robot)
    try:
        text = path.read_text()
    except OSError as e:
        raise _Fail(f"cannot read robot file {path}: {e.strerror}") from None
    try:
        if path.suffix.lower() == ".json":
            return Robot.from_json(text)
        return Robot.from_toml(text)
    except ValueError as e:
        raise _Fail(f"robot file {path}: {e}") from None


def _fmt(values: Sequence[float] | np.ndarray, digits: int = 4) -> str:
    return "(" + ", ".join(f"{v:.{digits}f}" for v in values) + ")"


def _solve_trajectory(robot: Robot, points: np.ndarray, name: str) -> TrajectoryResult | list[TrajectoryResult]:
    """Solves in chunks with a progress bar when stderr is a terminal, in one call otherwise."""
    solver = cast(Literal["robust", "paper"], name)
    if len(points) <= _CHUNK or not sys.stderr.isatty():
        return robot.solve_trajectory(points, solver=solver)
    try:
        from tqdm import tqdm  # type: ignore[import-untyped]
    except ImportError:
        return robot.solve_trajectory(points, solver=solver)
    parts: list[TrajectoryResult] = []
    q0 = None
    with tqdm(total=len(points), unit="pt", desc="solving", file=sys.stderr) as bar:
        for start in range(0, len(points), _CHUNK):
            part = robot.solve_trajectory(points[start : start + _CHUNK], q0=q0, solver=solver)
            parts.append(part)
            q0 = part.q[-1]
            bar.update(len(part))
    return parts


def _columns(result: TrajectoryResult | list[TrajectoryResult]) -> dict[str, np.ndarray]:
    parts = result if isinstance(result, list) else [result]
    return {
        "q": np.vstack([p.q for p in parts]),
        "converged": np.concatenate([p.converged for p in parts]),
        "iterations": np.concatenate([p.iterations for p in parts]),
        "residual": np.concatenate([p.residual for p in parts]),
        "servo_angles": np.vstack([p.servo_angles for p in parts]),
        "status": np.array([s for p in parts for s in p.status]),
    }


def _demo(args: argparse.Namespace) -> int:
    robot = _robot(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"contikin {contikin.__version__}: {robot!r}")
    print("\nInverse kinematics of the paper's target (100, -100, 230) mm:")
    target = np.array([100.0, -100.0, 230.0])
    r = robot.ik(target)
    print(f"  {r.status}, residual {r.residual:.2e} mm, {r.iterations} iterations")
    print(f"  q = {_fmt(r.q)} rad")
    print(f"  servo angles = {_fmt(robot.servo_angles(r.q, check=False), 1)} deg")

    line = contikin.line([201.0, 139.0, 104.0], [228.0, -68.0, 104.0], 6)
    tl = robot.solve_trajectory(line)
    print("\nFig. 8 line A(201, 139, 104) -> B(228, -68, 104) mm, t = 0, 0.2, ..., 1 s:")
    print(f"  {'t (s)':>5}  {'target (mm)':>24}  {'residual (mm)':>13}  {'q (rad)':>34}  servo angles (deg)")
    for k in range(len(line)):
        print(
            f"  {0.2 * k:5.1f}  {_fmt(line[k], 1):>24}  {tl.residual[k]:13.2e}  "
            f"{_fmt(tl.q[k]):>34}  {_fmt(tl.servo_angles[k], 1)}"
        )
    print(f"  largest servo step {tl.max_servo_step:.1f} deg in 0.2 s = {tl.max_servo_step / 0.2:.0f} deg/s")

    circle = contikin.circle([0.0, 0.0, 250.0], 140.0, 400)
    tc = robot.solve_trajectory(circle)
    ok = int(tc.converged.sum())
    print(f"\nCircle r = 140 mm about (0, 0, 250) mm: {ok} of {len(tc)} points converged, "
          f"largest joint step {tc.max_joint_step:.4f} rad, largest residual {tc.residual.max():.1e} mm")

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
    ax.scatter(*target, color="tab:red", s=30, label="target")
    ax.set_title("Paper's target (100, -100, 230) mm")
    written.append(plot.save(ax, out / "paper_target.png"))
    ax = plot.trajectory(robot, tl, line, instants=6)
    ax.set_title("Fig. 8 line, t = 0 ... 1 s")
    written.append(plot.save(ax, out / "line_trajectory.png"))
    ax2 = plot.servo_angles(tl, 0.2)
    ax2.set_title("Servo angles along the Fig. 8 line")
    written.append(plot.save(ax2, out / "line_servo_angles.png"))
    ax = plot.trajectory(robot, tc, circle, instants=6)
    ax.set_title("Circle r = 140 mm at z = 250 mm")
    written.append(plot.save(ax, out / "circle_trajectory.png"))
    plt.close("all")
    print("\nWrote " + ", ".join(str(p) for p in written))
    return 0


def _target(args: argparse.Namespace) -> np.ndarray:
    """The X Y Z arguments (mm), checked finite."""
    target = np.array([args.x, args.y, args.z], dtype=float)
    if not np.all(np.isfinite(target)):
        raise _Fail(f"target {_fmt(target, 3)} must be finite numbers (mm)")
    return target


def _ik(args: argparse.Namespace) -> int:
    robot, target = _robot(args), _target(args)
    r = robot.ik(target, solver=cast(Literal["robust", "paper"], args.solver))
    servo = robot.servo_angles(r.q, check=False)
    if args.json:
        print(json.dumps({
            "target_mm": target.tolist(), "status": r.status, "converged": r.converged,
            "residual_mm": r.residual, "iterations": r.iterations, "restarts": r.restarts,
            "q_rad": r.q.tolist(), "servo_angles_deg": servo.tolist(),
        }))
    else:
        print(f"target   {_fmt(target, 3)} mm")
        print(f"status   {r.status} ({r.iterations} iterations, {r.restarts} restarts)")
        print(f"residual {r.residual:.3e} mm")
        print(f"q        {_fmt(r.q)} rad (phi1, theta1, phi2, theta2, ...)")
        print(f"servo    {_fmt(servo, 2)} deg")
    if not r.converged:
        print(f"contikin: target {_fmt(target, 3)} mm not reached ({r.status}): best residual {r.residual:.3g} mm",
              file=sys.stderr)
        return 1
    return 0


def _trajectory(args: argparse.Namespace) -> int:
    robot = _robot(args)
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
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.writer(f)
            dof, nt = robot.dof, robot.n_tendons
            w.writerow(["t_s", "x_mm", "y_mm", "z_mm", "status", "residual_mm"]
                       + [f"q{i}_rad" for i in range(dof)] + [f"servo{i + 1}_deg" for i in range(nt)])
            for k in range(len(points)):
                w.writerow([f"{k * args.dt:.6g}", *points[k], cols["status"][k], cols["residual"][k],
                            *cols["q"][k], *cols["servo_angles"][k]])
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from contikin import plot

        every = max(1, len(points) // 2000)
        plot.save(plot.trajectory(robot, cols["q"][::every], points[::every]), args.plot)
    servo_step = float(np.abs(np.diff(cols["servo_angles"], axis=0)).max()) if len(points) > 1 else 0.0
    summary: dict[str, Any] = {
        "points": len(points), "converged": n_ok, "max_residual_mm": float(cols["residual"].max()),
        "max_servo_speed_deg_per_s": servo_step / args.dt, "dt_s": args.dt,
        "failed_points": np.flatnonzero(~cols["converged"]).tolist(),
    }
    if args.json:
        summary["q_rad"] = cols["q"].tolist()
        summary["servo_angles_deg"] = cols["servo_angles"].tolist()
        print(json.dumps(summary))
    else:
        print(f"{n_ok} of {len(points)} points converged, largest residual {summary['max_residual_mm']:.2e} mm, "
              f"largest servo speed {summary['max_servo_speed_deg_per_s']:.1f} deg/s at dt = {args.dt} s")
    if n_ok < len(points):
        print(f"contikin: {len(points) - n_ok} points not reached: {summary['failed_points'][:10]}", file=sys.stderr)
        return 1
    return 0


def _send(args: argparse.Namespace) -> int:
    robot, target = _robot(args), _target(args)
    r = robot.ik(target)
    if not r.converged:
        print(f"contikin: target {_fmt(target, 3)} mm not reached ({r.status}): best residual {r.residual:.3g} mm; nothing sent",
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
        board.set_angles(angles)
        reported = board.angles()
    except (OSError, ValueError) as e:
        raise _Fail(str(e)) from None
    where = args.port or f"a simulated {args.protocol} board"
    print(f"sent {_fmt(angles, 2)} deg to {where}")
    print(f"board reports {_fmt(reported, 2)} deg")
    return 0


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="contikin", description="Kinematics of tendon-driven continuum robots (mm, rad, deg).")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def robot_option(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--robot", metavar="FILE", help="robot description (.toml or .json); default: the paper's robot")

    d = sub.add_parser("demo", help="reproduce the paper on its robot: tables and PNG pictures")
    d.add_argument("--out", default="contikin-demo", metavar="DIR", help="folder for the PNGs (default: %(default)s)")
    robot_option(d)
    d.set_defaults(run=_demo)

    i = sub.add_parser("ik", help="solve one target X Y Z (mm)")
    for axis in "xyz":
        i.add_argument(axis, type=float, help=f"target {axis} (mm)")
    i.add_argument("--solver", choices=["robust", "paper"], default="robust")
    i.add_argument("--json", action="store_true", help="print one JSON object")
    robot_option(i)
    i.set_defaults(run=_ik)

    s = sub.add_parser("send", help="solve X Y Z (mm) and send the servo angles to a board")
    for axis in "xyz":
        s.add_argument(axis, type=float, help=f"target {axis} (mm)")
    s.add_argument("--port", help="serial port of the board; default: a simulated board")
    s.add_argument("--protocol", choices=["maestro", "ssc32"], default="maestro")
    s.add_argument("--baud", type=int, default=115200)
    s.add_argument("--calibration", metavar="FILE", help="servo calibration (TOML, as servo-link reads)")
    robot_option(s)
    s.set_defaults(run=_send)

    t = sub.add_parser("trajectory", help="solve a line or a circle, warm-started point to point")
    shapes = t.add_subparsers(dest="shape", required=True, parser_class=_Parser)
    line = shapes.add_parser("line", help="from START to END (mm)")
    line.add_argument("--start", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"))
    line.add_argument("--end", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"))
    circle = shapes.add_parser("circle", help="about CENTER with RADIUS (mm)")
    circle.add_argument("--center", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"))
    circle.add_argument("--radius", type=float, required=True, metavar="MM")
    circle.add_argument("--normal", nargs=3, type=float, default=[0.0, 0.0, 1.0], metavar=("X", "Y", "Z"))
    for sp in (line, circle):
        sp.add_argument("--n", type=int, default=100, help="number of points (default: %(default)s)")
        sp.add_argument("--dt", type=float, default=0.2, help="seconds between points (default: %(default)s)")
        sp.add_argument("--solver", choices=["robust", "paper"], default="robust")
        sp.add_argument("--csv", metavar="FILE", help="write every point: target, status, q, servo angles")
        sp.add_argument("--plot", metavar="FILE", help="write a PNG of the path and the robot")
        sp.add_argument("--json", action="store_true", help="print one JSON object")
        robot_option(sp)
        sp.set_defaults(run=_trajectory)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``contikin`` console script."""
    args = _parser().parse_args(argv)
    if getattr(args, "dt", 1.0) <= 0:
        print("contikin: error: --dt must be > 0 (s)", file=sys.stderr)
        return 2
    if getattr(args, "n", 1) < 1:
        print("contikin: error: --n must be at least 1", file=sys.stderr)
        return 2
    try:
        return int(args.run(args))
    except _Fail as e:
        print(f"contikin: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

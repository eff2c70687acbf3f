"""A live 3-D view of a robot in the browser, on viser (``pip install "contikin[view]"``).

``contikin.view(robot)`` (or ``contikin view [--robot FILE]``) serves a page on localhost: the
backbone, disks and tendons with a base frame and a ground grid; a slider per servo (deg,
within its range) and per configuration angle (rad); a draggable target solved by the
constant-curvature IK and, when the robot has a backbone, by the inverse statics under the
loads set in the page; the CC shape (dashed) and the loaded one (solid) together with the tip
miss between them; each tendon's tension (colour and numbers), slack ones marked; the servo
angles and every solve's status in the side panel; a trajectory player for the CSVs
``contikin trajectory --csv`` writes; robot files loaded and saved; a screenshot button.

It only reads and shows: nothing is sent to a board (``Export commands`` writes the CSV that
``servo-link play`` takes). Errors are shown in the page. Lengths are drawn in
metres (the viewer's unit): 1 mm is 0.001.
"""

from __future__ import annotations

import csv
import io
import math
import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from contikin._contikin import InverseStaticsResult, Robot, StaticsResult
from contikin.workspace_map import has_backbone

__all__ = ["Viewer", "view", "EXTRA"]

#: What ``pip install`` needs for the view.
EXTRA = 'pip install "contikin[view]"'

_M_PER_MM = 1e-3
_SEGMENT_COLOURS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (148, 103, 189)]
_POINTS_PER_SEGMENT = 24
_DISKS_PER_SEGMENT = 5


def _need_viser() -> Any:
    try:
        import viser
    except ImportError as e:
        raise ImportError(f"the 3-D view runs on viser: {EXTRA} (missing: {e.name})") from None
    return viser


def _segments_of(points_mm: NDArray[np.float64], dashed: bool) -> NDArray[np.float64]:
    """Consecutive points as line segments (n - 1, 2, 3) in metres; every other one when
    dashed, each cut in half again so the dashes read as dashes."""
    p = np.asarray(points_mm, dtype=float) * _M_PER_MM
    if not dashed:
        return np.stack([p[:-1], p[1:]], axis=1)
    mid = (p[:-1] + p[1:]) / 2
    return np.stack([p[:-1], mid], axis=1)


def _tension_colour(tension_n: float, most_n: float) -> tuple[int, int, int]:
    """Grey for a slack tendon, then blue (low) to red (the largest tension shown)."""
    if not tension_n > 0.0:
        return (150, 150, 150)
    share = min(1.0, tension_n / most_n) if most_n > 0 else 0.0
    return (int(40 + 215 * share), 60, int(220 - 180 * share))


class Viewer:
    """The page's state and scene (see the module). Methods drive it as the page does, for
    scripts and tests: :meth:`set_servo_angles`, :meth:`set_configuration`,
    :meth:`set_target`, :meth:`set_loads`, :meth:`load_trajectory`, :meth:`show_row`."""

    def __init__(self, robot: Robot, *, host: str = "127.0.0.1", port: int = 8080, verbose: bool = False) -> None:
        viser = _need_viser()
        self._lock = threading.RLock()
        self.server = viser.ViserServer(host=host, port=port, verbose=verbose)
        self.host, self.port = host, self.server.get_port()
        self.loads: dict[str, list[float]] = {}
        self.status: dict[str, str] = {}
        self.error: str | None = None
        self.update_ms: float = math.nan
        self.trajectory: NDArray[np.float64] | None = None
        self.row = 0
        self.inverse: InverseStaticsResult | None = None
        self.statics: StaticsResult | None = None
        self._quiet = False
        self._build_static_gui()
        self._set_robot(robot)

    # -- the robot -----------------------------------------------------------------------

    @property
    def url(self) -> str:
        """The page's address."""
        return f"http://{'localhost' if self.host in ('127.0.0.1', 'localhost') else self.host}:{self.port}"

    def _set_robot(self, robot: Robot) -> None:
        with self._lock:
            self.robot = robot
            self.has_backbone = has_backbone(robot)
            self.q = np.zeros(robot.dof)
            ranges = [(t["actuator"]["min_deg"], t["actuator"]["max_deg"]) for s in robot.segments for t in s["tendons"]]
            self._ranges = np.array(ranges, dtype=float)
            self._build_robot_gui()
            self.inverse = None
            self._apply(self.q, robot.servo_angles(self.q, check=False))

    def _build_static_gui(self) -> None:
        s = self.server
        s.initial_camera.position = (0.42, 0.3, 0.3)
        s.initial_camera.look_at = (0.05, -0.03, 0.14)
        s.initial_camera.up = (0.0, 0.0, 1.0)
        s.scene.add_grid("/ground", width=0.8, height=0.8, cell_size=0.02, section_size=0.1, plane="xy")
        s.scene.add_frame("/base", axes_length=0.05, axes_radius=0.002)
        self._status_md = s.gui.add_markdown("")
        with s.gui.add_folder("Target (mm)"):
            self._target_in = s.gui.add_vector3("target_mm", (100.0, -100.0, 230.0), step=1.0)
            solve = s.gui.add_button("Solve for the target")
            solve.on_click(lambda _: self._guarded(lambda: self.set_target(np.asarray(self._target_in.value))))
        with s.gui.add_folder("Loads (statics)", expand_by_default=False):
            self._gravity_in = s.gui.add_vector3("gravity_mps2", (0.0, 0.0, 0.0), step=0.1)
            self._force_in = s.gui.add_vector3("tip_force_n", (0.0, 0.0, 0.0), step=0.01)
            apply = s.gui.add_button("Apply loads")
            apply.on_click(lambda _: self._guarded(lambda: self.set_loads(gravity_mps2=self._gravity_in.value,
                                                                          tip_force_n=self._force_in.value)))
        with s.gui.add_folder("Trajectory", expand_by_default=False):
            upload = s.gui.add_upload_button("Load CSV (contikin trajectory --csv)", mime_type="text/csv")
            upload.on_upload(lambda e: self._guarded(lambda: self.load_trajectory(e.target.value.content.decode())))
            self._row_in = s.gui.add_slider("row", 0, 1, 1, 0, disabled=True)
            self._row_in.on_update(lambda _: None if self._quiet else self._guarded(
                lambda: self.show_row(int(self._row_in.value))))
            self._play_in = s.gui.add_checkbox("play (50 rows/s)", False, disabled=True)
            self._play_in.on_update(lambda _: self._start_playing())
            export = s.gui.add_button("Export commands (CSV for servo-link play)")
            export.on_click(lambda e: self._guarded(lambda: self._download(e.client, "commands.csv",
                                                                           self.commands_csv().encode())))
        with s.gui.add_folder("Robot file", expand_by_default=False):
            load = s.gui.add_upload_button("Load robot file (.toml)")
            load.on_upload(lambda e: self._guarded(lambda: self._set_robot(Robot.from_toml(
                e.target.value.content.decode()))))
            save = s.gui.add_button("Save robot file")
            save.on_click(lambda e: self._guarded(lambda: self._download(e.client, "robot.toml",
                                                                         self.robot.to_toml().encode())))
        shot = s.gui.add_button("Screenshot (PNG)")
        shot.on_click(lambda e: self._guarded(lambda: self._screenshot(e.client)))
        self._target = s.scene.add_transform_controls("/target", scale=0.06, disable_rotations=True,
                                                     position=tuple(np.array([100.0, -100.0, 230.0]) * _M_PER_MM))
        self._target.on_update(lambda _: self._guarded(lambda: self.set_target(
            np.asarray(self._target.position) / _M_PER_MM, from_drag=True)))
        self._robot_folder: Any = None

    def _build_robot_gui(self) -> None:
        s = self.server
        if self._robot_folder is not None:
            self._robot_folder.remove()
        self._robot_folder = s.gui.add_folder("Servos (deg) and configuration (rad)", order=0.5)
        with self._robot_folder:
            self._servo_in = []
            angles = self.robot.servo_angles(self.q, check=False)
            for k, (lo, hi) in enumerate(self._ranges):
                slider = s.gui.add_slider(f"servo {k + 1}", float(lo), float(hi), 0.1, float(np.clip(angles[k], lo, hi)))
                slider.on_update(lambda _: self._from_servo_sliders())
                self._servo_in.append(slider)
            self._q_in = []
            for i, limit in enumerate(self.robot.bend_limits_rad):
                phi = s.gui.add_slider(f"phi {i + 1}", 0.0, 2 * math.pi, 0.001, 0.0)
                theta = s.gui.add_slider(f"theta {i + 1}", 0.0, float(limit), 0.001, 0.0)
                phi.on_update(lambda _: self._from_q_sliders())
                theta.on_update(lambda _: self._from_q_sliders())
                self._q_in += [phi, theta]

    # -- what the page does ----------------------------------------------------------------

    def _guarded(self, f: Any) -> None:
        """Runs a page action; any error is shown in the page (the robot as it was), not
        raised into viser's thread as a traceback."""
        try:
            f()
        except (ValueError, TypeError, UnicodeDecodeError) as e:
            self.error = str(e)
            self._show_status()
        except Exception as e:  # a bug: still said in the page, with its kind
            self.error = f"{type(e).__name__}: {e}"
            self._show_status()

    def _from_servo_sliders(self) -> None:
        if self._quiet:
            return
        self._guarded(lambda: self.set_servo_angles([h.value for h in self._servo_in]))

    def _from_q_sliders(self) -> None:
        if self._quiet:
            return
        self._guarded(lambda: self.set_configuration([h.value for h in self._q_in]))

    def set_servo_angles(self, angles_deg: Sequence[float] | NDArray[np.float64]) -> None:
        """Shows the robot at these servo angles (deg, one per tendon): the CC configuration
        they give (and the loaded shape holding them)."""
        angles = np.asarray(angles_deg, dtype=float)
        q = self.robot.config_from_servo_angles(angles)
        self._apply(q, angles)

    def set_configuration(self, q: Sequence[float] | NDArray[np.float64]) -> None:
        """Shows the robot at configuration q (rad, (phi, theta) per segment)."""
        q = np.asarray(q, dtype=float)
        self._apply(q, self.robot.servo_angles(q, check=False))

    def set_target(self, target_mm: Sequence[float] | NDArray[np.float64], from_drag: bool = False) -> None:
        """Solves for the target (mm): the CC IK from the current configuration and, with a
        backbone, the inverse statics under the loads; an unreachable target is reported in
        the page and leaves the robot where it was."""
        target = np.asarray(target_mm, dtype=float)
        with self._lock:
            started = time.perf_counter()
            self.error = None
            try:
                ik = self.robot.ik(target, q0=self.q)
            except ValueError as e:
                self.error = f"target {np.round(target, 1).tolist()} mm: {e}"
                self._show_status()
                return
            self.status["ik"] = f"{ik.status} (residual {ik.residual_mm:.2g} mm, {ik.iterations} iterations)"
            self.target_mm = target
            if not from_drag:
                self._target.position = tuple(target * _M_PER_MM)
            self._target_in.value = tuple(float(v) for v in target)
            if not ik.converged:
                self.error = f"target {np.round(target, 1).tolist()} mm: the CC IK did not converge ({ik.status})"
                self._show_status()
                return
            self.inverse = None
            if self.has_backbone:
                try:
                    inverse = self.robot.inverse_statics(target, loads=self.loads or None)  # type: ignore[arg-type]
                except ValueError as e:
                    self.status["inverse statics"] = f"failed: {e}"
                else:
                    self.status["inverse statics"] = (
                        f"{inverse.status} (residual {float(inverse.residual_mm):.2g} mm, "
                        f"servo angles {np.round(inverse.servo_angles_deg, 1).tolist()} deg)")
                    self.inverse = inverse
            self._apply(ik.q, self.robot.servo_angles(ik.q, check=False), started=started)

    def set_loads(self, gravity_mps2: Sequence[float] = (0.0, 0.0, 0.0),
                  tip_force_n: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        """The loads of the statics (m/s^2, N; base frame); redraws the loaded shape."""
        loads = {"gravity_mps2": [float(v) for v in gravity_mps2], "tip_force_n": [float(v) for v in tip_force_n]}
        for name, v in loads.items():
            if not all(math.isfinite(x) for x in v):
                raise ValueError(f"{name} must be finite, got {v}")
        self.loads = {k: v for k, v in loads.items() if any(v)}
        self._apply(self.q, self.robot.servo_angles(self.q, check=False))

    def load_trajectory(self, text: str) -> int:
        """A CSV as ``contikin trajectory --csv`` writes: its configurations (``q0_rad`` ...
        ``q{dof-1}_rad``) or, in a table of servo angles only (``servo1_deg`` ...), the
        configurations those give. Returns its rows and shows the first."""
        reader = csv.DictReader(io.StringIO(text.removeprefix("\ufeff")))
        columns = reader.fieldnames or []
        q_names = [f"q{i}_rad" for i in range(self.robot.dof)]
        servo_names = [f"servo{k + 1}_deg" for k in range(self.robot.n_tendons)]
        if all(n in columns for n in q_names):
            names, by_servo = q_names, False
        elif all(n in columns for n in servo_names):
            names, by_servo = servo_names, True
        else:
            raise ValueError(f"trajectory CSV: expected the columns {', '.join(q_names)} or {', '.join(servo_names)} "
                             f"for this robot (as contikin trajectory ... --csv FILE writes), got {', '.join(columns)}")
        try:
            rows = [[float(r[n]) for n in names] for r in reader]
        except (TypeError, ValueError):
            raise ValueError("trajectory CSV: a row has a missing or non-numeric value") from None
        if not rows:
            raise ValueError("trajectory CSV: no rows")
        values = np.array(rows)
        if not np.isfinite(values).all():
            raise ValueError("trajectory CSV: a value is not finite")
        q = np.atleast_2d(self.robot.config_from_servo_angles(values)) if by_servo else values
        self.trajectory = q
        self._row_in.max = max(1, len(q) - 1)
        self._row_in.disabled = False
        self._play_in.disabled = False
        self.show_row(0)
        return len(q)

    def show_row(self, row: int) -> None:
        """Shows row ``row`` of the loaded trajectory."""
        if self.trajectory is None:
            raise ValueError("no trajectory loaded")
        row = int(np.clip(row, 0, len(self.trajectory) - 1))
        self.row = row
        self.status["trajectory"] = f"row {row} of {len(self.trajectory) - 1}"
        self._quiet = True
        try:
            self._row_in.value = row
        finally:
            self._quiet = False
        self.set_configuration(self.trajectory[row])

    def _start_playing(self) -> None:
        if not self._play_in.value or self.trajectory is None:
            return

        def play() -> None:
            assert self.trajectory is not None
            last = len(self.trajectory) - 1
            # From the shown row, or from the start when it is at the end.
            row = 0 if self.row >= last else self.row
            while self._play_in.value and row < last:
                row += 1
                self._guarded(lambda: self.show_row(row))
                time.sleep(0.02)
            self._play_in.value = False

        threading.Thread(target=play, daemon=True).start()

    def commands_csv(self) -> str:
        """The servo angles (deg) of the loaded trajectory, or of the robot as shown, as the
        CSV ``servo-link play`` and :class:`contikin.TrajectoryTable` readers take (a ``t_s``
        column at 50 rows/s, then ``servo1_deg`` ...)."""
        q = self.trajectory if self.trajectory is not None else self.q[None, :]
        angles = np.atleast_2d(self.robot.servo_angles(q, check=False))
        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        w.writerow(["t_s"] + [f"servo{k + 1}_deg" for k in range(angles.shape[1])])
        for i, row in enumerate(angles):
            w.writerow([f"{0.02 * i:.3f}"] + [f"{v:.4f}" for v in row])
        return out.getvalue()

    def _download(self, client: Any, name: str, content: bytes) -> None:
        if client is not None:
            client.send_file_download(name, content, save_immediately=True)

    def _screenshot(self, client: Any) -> None:
        if client is None:
            return
        image = client.get_render(height=720, width=960, transport_format="png")
        from PIL import Image

        buffer = io.BytesIO()
        Image.fromarray(image).save(buffer, format="PNG")
        client.send_file_download("contikin_view.png", buffer.getvalue(), save_immediately=True)

    # -- drawing ---------------------------------------------------------------------------

    def _apply(self, q: NDArray[np.float64], angles: NDArray[np.float64], started: float | None = None) -> None:
        with self._lock:
            started = time.perf_counter() if started is None else started
            self.q = np.asarray(q, dtype=float)
            self.servo_angles_deg = np.asarray(angles, dtype=float)
            self.in_range = (self.servo_angles_deg >= self._ranges[:, 0]) & (self.servo_angles_deg <= self._ranges[:, 1])
            self.statics = None
            if self.has_backbone:
                try:
                    self.statics = self.robot.statics(servo_angles_deg=np.clip(angles, self._ranges[:, 0],
                                                                               self._ranges[:, 1]),
                                                      loads=self.loads or None)  # type: ignore[arg-type]
                    self.status["statics"] = f"{self.statics.status}, {self.statics.stability}"
                except ValueError as e:
                    self.status["statics"] = f"failed: {e}"
            self._redraw()
            self._sync_sliders()
            self.update_ms = 1e3 * (time.perf_counter() - started)
            self._show_status()

    def _sync_sliders(self) -> None:
        self._quiet = True
        try:
            for h, a, (lo, hi) in zip(self._servo_in, self.servo_angles_deg, self._ranges):
                h.value = float(np.clip(a, lo, hi))
            for h, v in zip(self._q_in, self.q):
                h.value = float(np.clip(v % (2 * math.pi) if h.label.startswith("phi") else v, h.min, h.max))
        finally:
            self._quiet = False

    @property
    def drawn_tip_mm(self) -> NDArray[np.float64]:
        """Where the page draws the CC tip (mm)."""
        return np.asarray(self._tip.position, dtype=float) / _M_PER_MM

    @property
    def drawn_loaded_tip_mm(self) -> NDArray[np.float64] | None:
        """Where the page draws the loaded tip (mm), when the robot has a backbone."""
        return None if self.statics is None else np.asarray(self._loaded_tip.position, dtype=float) / _M_PER_MM

    def _redraw(self) -> None:
        s, robot, q = self.server, self.robot, self.q
        n = robot.n_segments
        cc = robot.backbone(q, points_per_segment=_POINTS_PER_SEGMENT)
        loaded = self.statics is not None
        for i in range(n):
            part = cc[i * _POINTS_PER_SEGMENT:(i + 1) * _POINTS_PER_SEGMENT + 1]
            s.scene.add_line_segments(f"/cc/segment{i}", _segments_of(part, dashed=loaded), _SEGMENT_COLOURS[i % 4],
                                      thickness=0.004 if not loaded else 0.002)
        tip = robot.position(q)
        self._tip = s.scene.add_icosphere("/cc/tip", radius=0.005, color=(30, 30, 30), position=tuple(tip * _M_PER_MM))
        # Disks and tendons along the CC shape.
        frames = robot.disk_frames(q, _DISKS_PER_SEGMENT)
        circle = np.linspace(0.0, 2 * math.pi, 25)
        rings = []
        for j, frame in enumerate(frames):
            index = min(max(j - 1, 0) // _DISKS_PER_SEGMENT, n - 1)
            r = 1.15 * robot.segments[index]["tendon_radius_mm"]
            ring = np.stack([r * np.cos(circle), r * np.sin(circle), 0 * circle, 1 + 0 * circle])
            points = (frame @ ring)[:3].T
            rings.append(np.stack([points[:-1], points[1:]], axis=1))
        s.scene.add_line_segments("/cc/disks", np.concatenate(rings) * _M_PER_MM, (110, 110, 110), thickness=0.0015)
        tensions = None if self.statics is None else np.asarray(self.statics.tensions_n)
        most = float(np.max(tensions)) if tensions is not None and len(tensions) else 0.0
        k = 0
        for i, segment in enumerate(robot.segments):
            d = segment["tendon_radius_mm"]
            last = (i + 1) * _DISKS_PER_SEGMENT + 1
            for tendon in segment["tendons"]:
                psi = tendon["hole_angle_rad"]
                hole = np.array([d * math.cos(psi), d * math.sin(psi), 0.0, 1.0])
                path = np.array([f @ hole for f in frames[:last]])[:, :3]
                colour = _SEGMENT_COLOURS[i % 4] if tensions is None else _tension_colour(tensions[k], most)
                s.scene.add_line_segments(f"/tendons/t{k}", _segments_of(path, dashed=False), colour, thickness=0.0015)
                k += 1
        if self.statics is not None:
            backbone = np.asarray(self.statics.backbone_mm)
            s.scene.add_line_segments("/loaded/backbone", _segments_of(backbone, dashed=False), (200, 30, 30),
                                      thickness=0.005)
            loaded_tip = np.asarray(self.statics.tip_mm)
            self._loaded_tip = s.scene.add_icosphere("/loaded/tip", radius=0.006, color=(200, 30, 30),
                                                     position=tuple(loaded_tip * _M_PER_MM))
            self.miss_mm = float(np.linalg.norm(loaded_tip - tip))
            s.scene.add_label("/loaded/miss", f"miss {self.miss_mm:.1f} mm", position=tuple(loaded_tip * _M_PER_MM))
        else:
            self.miss_mm = math.nan
            for name in ("/loaded/backbone", "/loaded/tip", "/loaded/miss"):
                s.scene.remove_by_name(name)

    def _show_status(self) -> None:
        lines = [f"**{self.robot!r}**", ""]
        if self.error:
            lines += [f"**Error:** {self.error}", ""]
        angles = ", ".join(f"{a:.1f}" + ("" if ok else " (out of range)")
                           for a, ok in zip(self.servo_angles_deg, self.in_range))
        lines.append(f"servo angles (deg): {angles}")
        lines.append(f"CC tip (mm): {np.round(self.robot.position(self.q), 1).tolist()}")
        if self.statics is not None:
            tensions = np.asarray(self.statics.tensions_n)
            shown = ", ".join("slack" if t <= 0 else f"{t:.2f}" for t in tensions)
            lines.append(f"tensions (N): {shown}")
            lines.append(f"loaded tip (mm): {np.round(self.statics.tip_mm, 1).tolist()}, "
                         f"{self.miss_mm:.1f} mm from the CC tip")
        elif not self.has_backbone:
            lines.append("no backbone stiffness: CC shape only (give the robot file a [backbone] for the statics)")
        for name, text in self.status.items():
            lines.append(f"{name}: {text}")
        lines.append(f"last update {self.update_ms:.1f} ms")
        self._status_md.content = "  \n".join(lines)

    def close(self) -> None:
        """Stops the server."""
        self.server.stop()


def view(robot: Robot | None = None, *, host: str = "127.0.0.1", port: int = 8080, block: bool = True) -> Viewer:
    """Serves the live view of ``robot`` (default: the paper's) at http://localhost:PORT (see
    the module); with ``block``, until Ctrl-C. Binds to localhost unless ``host`` says
    otherwise."""
    viewer = Viewer(robot if robot is not None else Robot.paper(), host=host, port=port)
    print(f"contikin view: open {viewer.url} (Ctrl-C stops)")
    if block:
        try:
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            viewer.close()
    return viewer

"""The contikin command: demo pictures, JSON output, CSV, and one-line errors."""

import csv
import json
import subprocess
import sys

import pytest


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "contikin.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_demo_prints_the_tables_and_writes_pngs(tmp_path):
    r = run("demo", "--out", str(tmp_path / "pics"))
    assert r.returncode == 0, r.stderr
    assert "converged" in r.stdout and "Fig. 8 line" in r.stdout
    pngs = sorted(p.name for p in (tmp_path / "pics").glob("*.png"))
    assert pngs == ["calibration.png", "circle_trajectory.png", "closed_loop.png", "line_servo_angles.png",
                    "line_trajectory.png", "paper_dynamics.png", "paper_statics.png", "paper_target.png",
                    "pareto.png", "workspace.png"]
    assert "under its own weight" in r.stdout and "mm from the target" in r.stdout
    # The calibration recovers the simulated pulley radius and finds both bad readings.
    line = next(l for l in r.stdout.splitlines() if l.strip().startswith("pulley radius"))
    assert abs(float(line.split()[2]) - 26.0) < 0.05, line
    assert "outliers found: [40, 200]" in r.stdout
    # The closed loop reaches the paper's target on the simulated robot, and tracks Fig. 8
    # far better than open loop.
    reach = next(l for l in r.stdout.splitlines() if l.strip().startswith("reach (100, -100, 230) mm"))
    assert "reached within" in reach
    fig8 = next(l for l in r.stdout.splitlines() if l.strip().startswith("track the Fig. 8 line"))
    assert int(fig8.split("(")[-1].split("x")[0]) >= 5, fig8
    # In time, the same commands come to rest where the statics put the robot.
    moving = next(l for l in r.stdout.splitlines() if l.startswith("In time (Cosserat dynamics"))
    assert float(moving.split("(")[-1].split(" mm from the statics")[0]) < 0.01, moving
    # The CC workspace's volume has converged (coverage), and the sweep ran on Dask.
    mapped = next(l for l in r.stdout.splitlines() if l.startswith("Workspace: "))
    assert float(mapped.split("(coverage ")[1].split(")")[0]) > 0.95, mapped
    assert "designs on the tension-sag Pareto front" in r.stdout
    for p in (tmp_path / "pics").glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000


def test_demo_on_a_robot_of_ones_own_uses_its_backbone_and_scales_the_targets(tmp_path):
    import contikin

    path = tmp_path / "tdcr.toml"
    path.write_text(contikin.Robot.tdcr_modeling().to_toml())
    r = run("demo", "--robot", str(path), "--out", str(tmp_path / "pics"))
    assert r.returncode == 0, r.stderr
    # Its 200 mm reach against the paper's 310 mm: the paper's targets times 200/310.
    assert "scaled by 0.645 to this robot's 200 mm reach, target (64.5, -64.5, 148.4) mm" in r.stdout
    assert "on its own backbone, with 0, 0 g per segment" in r.stdout and "assumed spring" not in r.stdout
    assert "reach (65, -65, 148) mm" in r.stdout


def test_ik_json_parses_and_is_right():
    r = run("ik", "100", "-100", "230", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["status"] == "converged" and out["residual_mm"] < 1e-6
    assert len(out["q_rad"]) == 4 and len(out["servo_angles_deg"]) == 6


def test_trajectory_csv_and_plot(tmp_path):
    csv_path, png = tmp_path / "line.csv", tmp_path / "line.png"
    r = run("trajectory", "line", "--start", "201", "139", "104", "--end", "228", "-68", "104", "--n", "6",
            "--csv", str(csv_path), "--plot", str(png), "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["converged"] == 6 and summary["failed_points"] == []
    with csv_path.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and rows[5]["t_s"] == "1" and rows[0]["status"] == "converged"
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("ik", "1", "2"), "the following arguments are required"),
        (("ik", "a", "b", "c"), "argument x: expected a number, got 'a'"),
        (("ik", "0", "0", "300", "--solver", "magic"), "invalid choice: 'magic'"),
        (("ik", "0", "0", "300", "--robot", "/nonexistent/robot.toml"), "cannot read robot file"),
        (("ik", "nan", "0", "300"), "must be finite"),
        (("ik", "1e300", "0", "0"), "target (1e+300, 0.000, 0.000) mm: coordinates must be within ±1e+09 mm"),
        (("control", "reach", "1", "2", "3", "--sim", "--csv", "-"), "--csv -: give a file name"),
        (("trajectory", "circle", "--center", "0", "0", "250", "--radius", "-3"), "argument --radius: must be finite and > 0, got -3"),
        (("trajectory", "line", "--start", "0", "0", "0", "--end", "1", "1", "1", "--n", "0"), "argument --n: must be at least 1, got 0"),
        (("frobnicate",), "invalid choice: 'frobnicate'"),
    ],
)
def test_bad_input_is_one_line_without_traceback(args, needle):
    r = run(*args)
    assert r.returncode == 2
    assert needle in r.stderr
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_csv_to_stdout_and_a_closed_pipe_end_quietly():
    line = ("trajectory", "line", "--start", "201", "139", "104", "--end", "228", "-68", "104", "--n", "50")
    r = run(*line, "--csv", "-")
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(r.stdout.splitlines()))
    assert len(rows) == 50 and rows[0]["status"] == "converged"
    assert "50 of 50 points converged" in r.stderr
    # The reader goes away after one line (`| head -1`): no traceback, the exit code of SIGPIPE.
    with subprocess.Popen([sys.executable, "-m", "contikin.cli", *line[:-1], "20000", "--csv", "-"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as p:
        assert p.stdout is not None and p.stderr is not None
        p.stdout.readline()
        p.stdout.close()
        err = p.stderr.read()
        code = p.wait(timeout=300)
    assert code == 141 and "Traceback" not in err, err


def test_gravity_on_a_massless_robot_says_it_changes_nothing():
    r = run("statics", "--tensions", "1", "0", "0", "0", "0", "0", "--gravity", "0", "0", "-9.81")
    assert r.returncode == 0 and "--gravity changes nothing: the robot has no mass" in r.stderr, r.stderr
    r = run("statics", "--tensions", "1", "0", "0", "0", "0", "0")
    assert r.returncode == 0 and "warning" not in r.stderr


def test_bad_robot_file_is_one_line(tmp_path):
    bad = tmp_path / "robot.toml"
    bad.write_text("segments = 'no'\n")
    r = run("ik", "0", "0", "300", "--robot", str(bad))
    assert r.returncode == 2 and "Traceback" not in r.stderr and "robot file" in r.stderr


def test_unreachable_target_is_reported_with_its_residual():
    r = run("ik", "0", "0", "400")
    assert r.returncode == 1
    assert "unreachable" in r.stderr and "best residual 90" in r.stderr


def test_send_to_a_simulated_board():
    r = run("send", "100", "-100", "230", "--protocol", "ssc32")
    assert r.returncode == 0, r.stderr
    assert "sent (" in r.stdout and "board reports (" in r.stdout
    bad = run("send", "0", "0", "400")
    assert bad.returncode == 1 and "nothing sent" in bad.stderr


def test_trajectory_warns_when_a_servo_cannot_keep_up():
    line = ("trajectory", "line", "--start", "201", "139", "104", "--end", "228", "-68", "104", "--n", "6")
    r = run(*line, "--dt", "0.2")
    assert r.returncode == 0 and "warning" not in r.stderr, r.stderr
    # Ten times faster: the fastest servo needs more than the MG996R's 353 deg/s.
    r = run(*line, "--dt", "0.02")
    assert r.returncode == 0, r.stderr
    assert "warning: at dt = 0.02 s servo" in r.stderr and "above its actuator's 353 deg/s" in r.stderr


def test_statics_command_matches_the_python_api():
    r = run("statics", "--tensions", "4", "0", "0", "0", "2", "0", "--tip-force", "0", "0.1", "0", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    import contikin
    import numpy as np

    same = contikin.Robot.tdcr_modeling().statics(tensions_n=[4, 0, 0, 0, 2, 0], loads={"tip_force_n": [0, 0.1, 0]})
    assert out["converged"] and np.allclose(out["tip_mm"], same.tip_mm, atol=1e-9)
    assert out["stability"] == "stable" and out["conjugate_at_mm"] is None


def test_statics_command_refuses_an_unstable_column_with_exit_1():
    # 1 N down on the reference robot's straight rod: six times its Euler load (0.16 N).
    r = run("statics", "--tensions", "0", "0", "0", "0", "0", "0", "--tip-force", "0", "0", "-1")
    assert r.returncode == 1
    assert "stability      unstable: the first point conjugate to the base is" in r.stdout
    assert "did not converge (unstable" in r.stderr


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("statics",), "give exactly one of --tensions (N), --displacements (mm) and --servo-angles (deg)"),
        (("statics", "--tensions", "1", "2"), "--tensions: expected 6 values (one per tendon), got 2"),
        (("statics", "--tensions", "-1", "0", "0", "0", "0", "0"), "a tendon can only pull"),
        (("statics", "--servo-angles", "200", "90", "90", "90", "90", "90"), "servo angle 200 deg is outside"),
        (("statics", "--tensions", "1", "1", "1", "1", "1", "1", "--robot", "/dev/null"), "robot TOML: line 1: missing field `segments`"),
    ],
)
def test_bad_statics_input_is_one_line(args, needle):
    r = run(*args)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert needle in r.stderr, r.stderr


def test_simulate_a_servo_step_matches_the_python_api_and_writes_its_csv_and_picture(tmp_path):
    import contikin
    import numpy as np

    r = run("simulate", "--servo-angles", "120", "75", "75", "90", "90", "90", "--duration", "0.4",
            "--gravity", "0", "0", "-9.81", "--json", "--csv", str(tmp_path / "step.csv"), "--plot", str(tmp_path / "step.png"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["failed_steps"] == 0 and out["converged_steps"] == 401
    # The same run from Python: the servos turn at their speed from t = 0.05 s.
    paper = contikin.Robot.paper()
    robot = contikin.Robot(paper.segments, paper.convention, "pass-through", backbone=contikin.assumed_paper_spring(),
                           damping=contikin.assumed_paper_damping())
    change = np.array([30.0, -15.0, -15.0, 0.0, 0.0, 0.0])
    speed = 60.0 / 0.17

    def angles(t):
        return 90.0 + np.clip(change, -speed * max(t - 0.05, 0.0), speed * max(t - 0.05, 0.0))

    same = robot.simulate(0.4, 1e-3, servo_angles_deg=angles, loads={"gravity_mps2": [0.0, 0.0, -9.81]})
    assert np.allclose(out["tip_final_mm"], same.tip_mm[-1], atol=1e-9)
    # It moves past its final place and back (ringing), and settles within the run.
    assert out["overshoot_mm"] > 1.0 and 0.0 < out["settling_time_s"] < 0.35
    with open(tmp_path / "step.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 401 and rows[0]["t_s"] == "0" and float(rows[-1]["t_s"]) == 0.4
    assert abs(float(rows[-1]["y_mm"]) - same.tip_mm[-1, 1]) < 1e-6
    assert (tmp_path / "step.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_simulate_says_when_steps_fail_and_exits_1():
    # A 5 mm step of inextensible tendons in one millisecond: an impulse the steps cannot follow.
    r = run("simulate", "--displacements", "5", "-2", "-2", "0", "0", "0", "--duration", "0.1")
    assert r.returncode == 1
    assert "steps did not converge (first at t = 0.051 s" in r.stderr and "lengthen --dt" in r.stderr


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("simulate",), "give exactly one of --tensions (N), --displacements (mm) and --servo-angles (deg)"),
        (("simulate", "--tensions", "1", "2"), "--tensions: expected 6 values (one per tendon), got 2"),
        (("simulate", "--tensions", "1", "0", "0", "0", "0", "0", "--from", "1"), "--from: expected 6 values"),
        (("simulate", "--tensions", "1", "0", "0", "0", "0", "0", "--dt", "0.3"), "whole number of steps"),
        (("simulate", "--tensions", "1", "0", "0", "0", "0", "0", "--alpha", "-0.5"), "alpha must be finite and within [-0.3, 0]"),
        (("simulate", "--tensions", "1", "0", "0", "0", "0", "0", "--at", "2"), "--at: the change must start within the run"),
        (("simulate", "--tensions", "1", "0", "0", "0", "0", "0", "--dt", "x"), "--dt: expected"),
    ],
)
def test_bad_simulate_input_is_one_line(args, needle):
    r = run(*args)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert needle in r.stderr, r.stderr


def test_control_reach_and_track_on_a_simulated_robot(tmp_path):
    r = run("control", "reach", "33.6", "116.3", "277.4", "--sim", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["status"] == "reached" and out["closed_loop_error_mm"] <= 0.5 < 2.0 < out["open_loop_error_mm"]
    assert out["true_final_error_mm"] < 0.5 and len(out["tip_errors_mm"]) == out["cycles"]
    assert "cycle    0:" in r.stderr  # progress
    csv_path, png = tmp_path / "track.csv", tmp_path / "track.png"
    # The line's last quarter needs servo 3 past its range: about 5 mm off at the end.
    r = run("control", "track", "line", "--sim")
    assert r.returncode == 1 and "off-path after" in r.stdout and "beyond the track tolerance" in r.stdout, r.stdout
    r = run("control", "track", "line", "--sim", "--track-tolerance", "6", "--csv", str(csv_path), "--plot", str(png))
    assert r.returncode == 0, r.stderr
    assert "tracked after" in r.stdout and "x smaller" in r.stdout
    with csv_path.open() as f:
        rows = list(csv.DictReader(f))
    assert sum(1 for row in rows if row["point"] != "") == 100
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_control_errors_are_one_line():
    for args, message in (
        (["control", "reach", "1", "2", "3"], "--sim is required"),
        (["control", "rech", "1", "2", "3", "--sim"], "invalid choice"),
        (["control", "reach", "1", "2", "x", "--sim"], "expected a number"),
        (["control", "reach", "1", "2", "3", "--sim", "--gain", "2"], "gain"),
        (["control", "reach", "1", "2", "3", "--sim", "--truth", "missing.toml"], "--truth: cannot read"),
    ):
        r = run(*args)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert message in r.stderr and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    # A target the model cannot reach: nothing moves, exit 1 with the reason.
    r = run("control", "reach", "400", "0", "0", "--sim")
    assert r.returncode == 1 and "outside-workspace" in r.stdout and "nothing was sent" in r.stdout

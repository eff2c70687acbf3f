"""The hardening rules, one test per case seen, named after the rule it guards.

Each failed before the fix it guards: a wrong angle sent, a panic, a NaN handed back, a
traceback, or a message that named the wrong thing.
"""

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import contikin


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "contikin.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def one_line_error(r, needle, code=2):
    assert r.returncode == code, r.stderr
    assert "Traceback" not in r.stderr and "panicked" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert needle in r.stderr, r.stderr


# Rule 1: nothing is sent unless all of it is right.


def test_rule1_play_refuses_unconverged_points_unless_asked(robot):
    t = robot.solve_trajectory([[201, 139, 104], [0, 0, 400], [228, -68, 104]])
    assert not t.all_converged
    board = contikin.Board.simulated("maestro")
    before = board.positions().copy()
    with pytest.raises(ValueError, match=r"1 of 3 points did not converge \(points 1\); nothing was sent"):
        board.play(t, dt_s=0.001)
    np.testing.assert_array_equal(board.positions(), before)
    assert board.play(t, dt_s=0.001, allow_unconverged=True) == 3


def test_rule1_play_checks_every_row_before_the_first():
    board = contikin.Board.simulated("ssc32")
    before = board.positions().copy()
    rows = np.full((3, 6), 80.0)
    rows[2, 2] = 190.0
    with pytest.raises(ValueError, match=r"row 2: channel 2: 190 deg is outside the calibrated range \[0, 180\] deg"):
        board.play(rows, dt_s=0.001)
    np.testing.assert_array_equal(board.positions(), before)


def test_rule1_trajectory_with_servo_angles_out_of_range_writes_nothing(tmp_path):
    robot = contikin.Robot.paper()
    text = robot.to_toml().replace('coupling = "uncoupled"', 'coupling = "pass-through"')
    assert "pass-through" in text
    path = tmp_path / "robot.toml"
    path.write_text(text)
    out = tmp_path / "line.csv"
    # The Fig. 8 line converges everywhere, but with pass-through coupling segment 2's tendons
    # also pay for segment 1's bend: servo angles reach -23 deg and 190 deg.
    r = run("trajectory", "line", "--start", "201", "139", "104", "--end", "228", "-68", "104", "--n", "20",
            "--robot", str(path), "--csv", str(out))
    one_line_error(r, "need servo angles outside their range", code=1)
    assert "nothing written" in r.stderr
    assert not out.exists() or out.stat().st_size == 0


# Rule 2: a typo in a file is an error, not a default.


def test_rule2_unknown_robot_keys_name_the_nearest_known_one():
    text = contikin.Robot.paper().to_toml().replace("convention =", "conventoin =")
    with pytest.raises(ValueError, match="did you mean `convention`"):
        contikin.Robot.from_toml(text)
    js = json.loads(contikin.Robot.paper().to_json())
    js["segments"][0]["lenght_mm"] = js["segments"][0].pop("length_mm")
    with pytest.raises(ValueError, match="did you mean `length_mm`"):
        contikin.Robot.from_json(json.dumps(js))


def test_rule2_unknown_calibration_keys_are_refused(tmp_path):
    cal = tmp_path / "cal.toml"
    cal.write_text("[[channels]]\nchannel = 0\nrevresed = true\n")
    with pytest.raises(ValueError, match="did you mean `reversed`"):
        contikin.Board.simulated("maestro", calibration=str(cal))


# Rule 3: no input aborts, panics or hangs the process.


def test_rule3_absurd_sizes_are_value_errors(robot):
    q = [0.1, 0.2, 0.3, 0.4]
    with pytest.raises(ValueError, match="points_per_segment: must be at most"):
        robot.backbone(q, points_per_segment=10**9)
    with pytest.raises(ValueError, match="disks_per_segment: must be at most"):
        robot.disk_frames(q, disks_per_segment=10**9)
    with pytest.raises(ValueError, match="n: must be at most 10000000"):
        contikin.line([0, 0, 0], [1, 1, 1], 10**9)
    r = run("trajectory", "line", "--start", "0", "0", "300", "--end", "1", "1", "300", "--n", "100000000")
    one_line_error(r, "--n must be at most 10000000")


def test_rule3_absurd_play_times_are_value_errors_not_panics():
    board = contikin.Board.simulated("maestro")
    for dt in (1e300, 1e20, -1.0, float("nan"), 0.0):
        with pytest.raises(ValueError, match="dt"):
            board.play(np.full((2, 6), 90.0), dt_s=dt)


PAPER_FILES = (
    (contikin.Robot.paper().to_toml(), contikin.Robot.from_toml),
    (contikin.Robot.paper().to_json(), contikin.Robot.from_json),
)


def parses_or_refuses(text, parse):
    """A robot file parses to a robot that round-trips and has finite kinematics, or is a
    one-line ValueError: nothing else escapes."""
    try:
        robot = parse(text)
    except ValueError as e:
        assert str(e) and "panicked" not in str(e)
        return
    again = contikin.Robot.from_toml(robot.to_toml())
    assert again.to_toml() == robot.to_toml()
    q = np.tile([0.3, 0.2], robot.n_segments)
    assert np.all(np.isfinite(robot.position(q)))
    assert np.all(np.isfinite(robot.servo_angles(q, check=False)))


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=300))
def test_rule3_robot_parsers_take_any_text(text):
    for _, parse in PAPER_FILES:
        parses_or_refuses(text, parse)


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_rule3_robot_parsers_take_any_edit_of_a_valid_file(data):
    numbers = st.sampled_from(["0", "-0", "1e308", "-1e308", "1e-320", "nan", "inf", "3.5", "-7", "1e9", "2e9", "[]", '"x"'])
    for base, parse in PAPER_FILES:
        start = data.draw(st.integers(0, len(base)))
        end = data.draw(st.integers(start, min(len(base), start + 12)))
        insert = data.draw(st.one_of(numbers, st.text(max_size=8)))
        parses_or_refuses(base[:start] + insert + base[end:], parse)


def test_rule3_thread_counts_are_checked_and_bounded(robot):
    for bad in (0, -1):
        with pytest.raises(ValueError, match=r"threads: must be at least 1 \(or None for all cores\)"):
            robot.solve_batch([[0, 0, 300]], threads=bad)
    many = robot.solve_batch([[0, 0, 300]] * 4, threads=10_000)  # clamped to the cores
    assert many.all_converged


def test_rule3_board_io_releases_the_gil():
    import threading

    board = contikin.Board.simulated("maestro")
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)

    worker = threading.Thread(target=count)
    worker.start()
    board.play(np.full((10, 6), 90.0), dt_s=0.02)  # 0.18 s of waiting inside Rust
    stop.set()
    worker.join()
    assert len(ticks) > 100


# Rule 4: a finite input gives a finite answer or a clear error.


def test_rule4_tolerances_outside_the_band_are_refused(robot):
    for tol in (1e-300, 1e300):
        with pytest.raises(ValueError, match=r"tolerance_mm: must be within \[3.1e-08, 3.1\] mm"):
            robot.ik([100, -100, 230], tolerance_mm=tol)


def test_rule4_huge_circle_normals_and_polyline_coordinates(robot):
    c = contikin.circle([0, 0, 250], 140, 8, normal=[1e308, 1e308, 0])
    assert np.all(np.isfinite(c))
    np.testing.assert_allclose(np.linalg.norm(c - [0, 0, 250], axis=1), 140)
    with pytest.raises(ValueError, match="coordinates must lie within"):
        contikin.polyline([[0, 0, 0], [1e308, 0, 0]], 5)


def test_rule4_huge_bend_angles_are_refused_naming_the_value(robot):
    # Was NaN: theta^2 overflowed.
    with pytest.raises(ValueError, match=r"q: configuration: value 1 is 1e\+200 rad, beyond .*1e\+06 rad"):
        robot.position([0, 1e200, 0, 0])
    # Up to the bound, every forward map is finite.
    q = [1e6, -1e6, 3.0, 1e6]
    for f in (robot.position, robot.pose, robot.jacobian, robot.tendon_displacements):
        assert np.all(np.isfinite(f(q)))
    assert np.all(np.isfinite(robot.backbone(q)))


def test_rule4_tendon_and_servo_inputs_that_no_bend_produces_are_refused(robot):
    # Was theta = inf.
    with pytest.raises(ValueError, match=r"displacements_mm: configuration fitted to tendon displacements: value \d is .* rad, beyond"):
        robot.config_from_tendons(np.ones(6) * 1e300)
    # Was theta = 1.3e7 rad: a servo at -1e9 deg.
    with pytest.raises(ValueError, match=r"angles_deg: tendon 5: servo angle -1e\+09 deg is outside \[0, 180\] deg"):
        robot.config_from_servo_angles([90] * 5 + [-1e9])
    # In range, the map still inverts eq. (8).
    q = robot.config_from_servo_angles(robot.servo_angles([1.0, 0.4, 2.0, 0.9]))
    np.testing.assert_allclose(robot.servo_angles(q), robot.servo_angles([1.0, 0.4, 2.0, 0.9]), atol=1e-9)


# Rule 6: the command line never shows a traceback and never lies.


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (("--csv", "/nonexistent/dir/x.csv"), "folder /nonexistent/dir does not exist"),
        (("--csv", "/tmp"), "is a directory"),
        (("--csv", "/dev/full"), "--csv /dev/full"),
        (("--plot", "out.xyz"), "unknown file type '.xyz'"),
    ],
)
def test_rule6_unwritable_outputs_are_reported_before_solving(tmp_path, extra, needle):
    r = run("trajectory", "line", "--start", "201", "139", "104", "--end", "228", "-68", "104", "--n", "6", *extra,
            cwd=tmp_path)
    one_line_error(r, needle)


def test_rule6_demo_out_and_robot_files_are_checked(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    one_line_error(run("demo", "--out", str(f)), "cannot make the folder")
    bad = tmp_path / "robot.toml"
    bad.write_bytes(b"\xff\xfe\x00garbage")
    one_line_error(run("ik", "0", "0", "300", "--robot", str(bad)), "not UTF-8 text")
    one_line_error(run("send", "0", "0", "300", "--baud", "-1"), "argument --baud: must be at least 1")


def test_rule6_version_and_paper_runaway():
    r = run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"contikin {contikin.__version__}"
    r = run("ik", "100", "-100", "230", "--solver", "paper", "--json")
    out = json.loads(r.stdout)  # valid JSON, whatever the solver did
    assert r.returncode == 1 and not out["converged"]
    assert out["servo_angles_deg"] is None
    assert "--q0" in r.stderr
    r = run("ik", "100", "-100", "230", "--solver", "paper", "--q0", "5.8", "0.3", "5.8", "1.4")
    assert r.returncode == 0, r.stderr


# Rule 7: messages name the argument, the unit and the limit.


@pytest.mark.parametrize("bad", [["1", "2", "3"], [True, False, True], [1 + 2j, 0, 0], "xyz"])
def test_rule7_non_real_coordinates_are_refused_naming_the_argument(robot, bad):
    with pytest.raises(TypeError, match="(?s)expected real numbers, got .*'target_mm'"):
        robot.ik(bad)
    with pytest.raises(TypeError, match="ik\\(\\) missing required argument 'target_mm'"):
        robot.ik(None)


def test_rule7_messages_name_the_argument(robot):
    with pytest.raises(ValueError, match=r"target_mm: expected 3 coordinates \(mm\) of shape \(3,\), got shape \(1, 3\)"):
        robot.ik([[1, 2, 3]])
    with pytest.raises(ValueError, match="max_iterations: must be at least 1, got -1"):
        robot.ik([0, 0, 300], max_iterations=-1)
    with pytest.raises(ValueError, match=r"q: expected shape \(4,\)"):
        robot.backbone([1, 2])
    with pytest.raises(ValueError, match="a robot has 1 to 4 segments, got 0"):
        contikin.Robot.from_json('{"segments": []}')
    six = json.loads(contikin.Robot.paper().to_json())
    six["segments"] *= 3
    with pytest.raises(ValueError, match="robot JSON: a robot has 1 to 4 segments, got 6"):
        contikin.Robot.from_json(json.dumps(six))
    with pytest.raises(ValueError, match="segments: a robot has 1 to 4 segments, got 6"):
        contikin.Robot(contikin.Robot.paper().segments * 3)
    with pytest.raises(ValueError, match=r"channels: must be at most 32, got 300"):
        contikin.Board.simulated("maestro", channels=300)
    with pytest.raises(ValueError, match=r"got 1e\+300"):
        robot.ik([0, 0, 300], tolerance_mm=1e300)


def test_board_repr_says_what_it_is():
    assert repr(contikin.Board.simulated("ssc32", channels=3)) == 'Board.simulated("ssc32", channels=3)'


def test_batches_have_their_own_result_without_path_steps(robot):
    points = robot.position([[5.8336, 0.3105, 5.7595, 1.4306], [0, 0, 0, 0], [2.0, 0.8, 1.0, 0.5]])
    batch = robot.solve_batch(points, threads=1)
    assert type(batch) is contikin.BatchResult and not hasattr(batch, "max_joint_step_rad")
    assert repr(batch) == "BatchResult(3 of 3 points converged)"
    path = robot.solve_trajectory(points)
    assert isinstance(path, contikin.BatchResult) and path.max_joint_step_rad > 0.1
    np.testing.assert_allclose(robot.position(batch.q), points, atol=1e-6)


def test_demo_pictures_explain_themselves(robot):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from contikin import plot

    circle = contikin.circle([0, 0, 250], 140, 400)
    ax = plot.trajectory(robot, robot.solve_trajectory(circle), circle, instants=6)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"segment 1", "segment 2", "tip path", "targets (every 10th)"} <= set(legend)
    # Six poses over one lap: the last is not the first again.
    assert [t.get_text().strip() for t in ax.texts] == [f"point {k}" for k in (0, 66, 133, 200, 266, 332)]
    # Nothing on the edge of the box: the circle is inside the x limits with a margin.
    lo, hi = ax.get_xlim()
    assert lo < -140 - 5 and hi > 140 + 5
    line = contikin.line([201.0, 139.0, 104.0], [228.0, -68.0, 104.0], 6)
    tl = robot.solve_trajectory(line)
    ax = plot.trajectory(robot, tl, line, instants=6, dt_s=0.2)
    assert [t.get_text().strip() for t in ax.texts] == [f"t = {0.2 * k:g} s" for k in range(6)]
    ax = plot.servo_angles(tl, 0.2, model=robot)
    labels = [l.get_label() for l in ax.get_lines()]
    assert "segment 2, tendon 3 (330°)" in labels and "servo range" in labels
    # axhline: x in axes coordinates, 0 to 1.
    limits = sorted(l.get_ydata()[0] for l in ax.get_lines() if list(l.get_xdata()) == [0, 1])
    assert limits == [0.0, 180.0]
    plt.close("all")


def test_rule7_messages_say_the_rule_and_the_value():
    tdcr = contikin.Robot.tdcr_modeling()
    paper = contikin.Robot.paper().segments
    spring = contikin.assumed_paper_spring()
    with pytest.raises(ValueError, match=r"robot-wide \[backbone\]: shear_stiffness_n must be finite and > 0, got 0$"):
        contikin.Robot(paper, backbone=dict(spring, shear_stiffness_n=0))
    with pytest.raises(ValueError, match=r"robot-wide \[backbone\]: youngs_modulus_mpa and radius_mm must be finite"):
        contikin.Robot(paper, backbone={"youngs_modulus_mpa": -1, "poisson_ratio": 0.3, "radius_mm": 0.5})
    heavy = [dict(s) for s in paper]
    heavy[0]["mass_g"] = -1
    with pytest.raises(ValueError, match=r"segment 0: mass_g must be within \[0, 1e\+09\], got -1$"):
        contikin.Robot(heavy, backbone=spring)
    past = tdcr.segments
    past[0]["point_masses"] = [{"at_mm": 100 + 1e-9, "mass_g": 1.0}]
    with pytest.raises(ValueError, match=r"point_masses at_mm must be within \[0, 100\], got 100.000000001$"):
        contikin.Robot(past, backbone=tdcr.backbone_description)
    past[0]["point_masses"] = [{"at_mm": 10.0 * i, "mass_g": 1.0} for i in range(9)]
    with pytest.raises(ValueError, match="invalid length 9, expected a list of at most 8"):
        contikin.Robot(past, backbone=tdcr.backbone_description)
    board = contikin.Board.simulated()
    with pytest.raises(ValueError, match=r"channel 0: 180.0000001 deg is outside the calibrated range \[0, 180\] deg"):
        board.set_angles([180.0000001] + [90.0] * 5)


def test_rule7_booleans_are_not_numbers():
    with pytest.raises(TypeError, match="got booleans"):
        contikin.Robot.tdcr_modeling().statics(tensions_n=[True, 0, 0, 0, 0, 0])
    segments = contikin.Robot.paper().segments
    segments[1]["length_mm"] = True
    with pytest.raises(TypeError, match=r"segments\[1\].length_mm: expected a number, got True"):
        contikin.Robot(segments)
    with pytest.raises(TypeError, match=r"backbone.radius_mm: expected a number, got False"):
        contikin.Robot(contikin.Robot.paper().segments, backbone={"youngs_modulus_mpa": 6e4, "poisson_ratio": 0.3, "radius_mm": False})


def test_rule7_one_fit_group_may_be_a_string():
    robot = contikin.Robot.paper()
    q = np.array([[1.0 + 0.3 * k, 0.4, 2.0 - 0.2 * k, 0.9] for k in range(10)])
    one = contikin.calibrate(robot, robot.servo_angles(q), robot.position(q), fit="servo_offset_deg")
    listed = contikin.calibrate(robot, robot.servo_angles(q), robot.position(q), fit=["servo_offset_deg"])
    assert list(one.values) == ["servo_offset_deg"] and one.converged
    np.testing.assert_array_equal(one.values["servo_offset_deg"], listed.values["servo_offset_deg"])
    with pytest.raises(TypeError, match="fit: expected a list of parameter group names"):
        contikin.calibrate(robot, robot.servo_angles(q), robot.position(q), fit=3)


def test_rule7_the_simulated_boards_acceleration_limit_is_checked_by_the_core():
    truth = contikin.Robot(contikin.Robot.paper().segments, backbone=contikin.assumed_paper_spring())
    for bad in (0.0, float("nan"), -5.0):
        # The Maestro reads 0 as no limit: refused, not lifted.
        with pytest.raises(ValueError, match=r"acceleration_deg_per_s2 must be finite and > 0 \(deg/s\^2\)"):
            contikin.SimulatedRobot(truth, acceleration_deg_per_s2=bad)

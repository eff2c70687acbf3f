"""Shapes, dtypes, memory layouts, batch = loop of singles, parallel = sequential, and
hypothesis round trips."""

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

import contikin
from conftest import Q_PAPER, random_configs

PER_CONFIG = {
    "position": lambda r: (3,),
    "pose": lambda r: (4, 4),
    "jacobian": lambda r: (3, r.dof),
    "tendon_displacements": lambda r: (r.n_tendons,),
    "servo_angles": lambda r: (r.n_tendons,),
}


def test_properties(robot):
    assert (robot.n_segments, robot.dof, robot.n_tendons) == (2, 4, 6)
    assert (robot.convention, robot.coupling) == ("paper", "uncoupled")
    assert robot.reach_mm == 310.0
    assert robot.segments[1]["length_mm"] == 155.0
    assert "Robot(n_segments=2" in repr(robot)


@pytest.mark.parametrize("method", sorted(PER_CONFIG))
def test_single_and_batch_shapes_and_batch_equals_loop(robot, method):
    f = getattr(robot, method)
    q = random_configs(7, seed=4, theta_max=0.8)
    one = f(q[0])
    assert one.dtype == np.float64 and one.shape == PER_CONFIG[method](robot)
    batch = f(q)
    assert batch.shape == (7, *PER_CONFIG[method](robot))
    assert_array_equal(batch, np.array([f(x) for x in q]))


@pytest.mark.parametrize("method", sorted(PER_CONFIG))
def test_fortran_strided_and_list_inputs_give_the_same_results(robot, method):
    f = getattr(robot, method)
    q = random_configs(9, seed=5, theta_max=0.8)
    expected = f(q)
    assert_array_equal(f(np.asfortranarray(q)), expected)
    wide = np.zeros((9, 8))
    wide[:, ::2] = q
    assert_array_equal(f(wide[:, ::2]), expected)  # strided columns
    assert_array_equal(f(q[::-1])[::-1], expected)  # negative stride
    assert_array_equal(f(q.tolist()), expected)
    assert_array_equal(f(q.astype(np.float32)), f(q.astype(np.float32).astype(np.float64)))


def test_fortran_points_for_the_solvers(robot):
    pts = contikin.circle([0, 0, 250], 140, 50)
    a = robot.solve_batch(pts, threads=1)
    b = robot.solve_batch(np.asfortranarray(pts), threads=1)
    assert_array_equal(a.q, b.q)


def test_disk_frames_and_backbone(robot):
    frames = robot.disk_frames(Q_PAPER, 5)
    assert frames.shape == (11, 4, 4)
    assert_allclose(frames[-1][:3, 3], robot.position(Q_PAPER), atol=1e-9)
    for f in frames:
        assert_allclose(f[:3, :3] @ f[:3, :3].T, np.eye(3), atol=1e-12)
    pts = robot.backbone(Q_PAPER, points_per_segment=5)
    assert_allclose(pts, frames[:, :3, 3], atol=1e-12)


def test_ik_result(robot):
    r = robot.ik([100, -100, 230])
    assert r.converged and r.status == "converged" and r.residual_mm < 1e-6
    assert r.q.shape == (4,) and r.q.dtype == np.float64
    assert_allclose(robot.position(r.q), [100, -100, 230], atol=1e-6)
    assert "converged" in repr(r)
    far = robot.ik([0, 0, 400])
    assert not far.converged and far.status == "unreachable"
    assert abs(far.residual_mm - 90.0) < 1e-6
    p = robot.ik([100, -100, 230], q0=Q_PAPER, solver="paper")
    assert p.converged and p.iterations <= 5


def test_trajectory_result(robot):
    pts = contikin.line([201, 139, 104], [228, -68, 104], 200)
    t = robot.solve_trajectory(pts)
    assert len(t) == 200 and t.all_converged
    assert t.q.shape == (200, 4) and t.servo_angles_deg.shape == (200, 6)
    assert t.converged.dtype == np.bool_ and t.iterations.dtype == np.int64
    assert_allclose(robot.position(t.q), pts, atol=1e-6)
    assert_allclose(t.servo_angles_deg, robot.servo_angles(t.q), atol=1e-12)
    assert t.max_servo_step_deg == pytest.approx(np.abs(np.diff(t.servo_angles_deg, axis=0)).max())
    assert 0 < t.max_joint_step_rad < 0.05


def test_batch_is_the_loop_of_singles_and_thread_count_free(robot):
    q = random_configs(300, seed=6)
    pts = robot.position(q)
    one = robot.solve_batch(pts, threads=1)
    two = robot.solve_batch(pts, threads=2)
    every = robot.solve_batch(pts)
    assert_array_equal(one.q, two.q)
    assert_array_equal(one.q, every.q)
    singles = np.array([robot.ik(p).q for p in pts])
    assert_array_equal(one.q, singles)
    assert one.all_converged


def test_generators():
    line = contikin.line([0, 0, 0], [10, 0, 0], 11)
    assert line.shape == (11, 3) and line[5, 0] == 5.0
    c = contikin.circle([0, 0, 250], 140, 8, normal=[0, 0, 1])
    assert_allclose(np.linalg.norm(c[:, :2], axis=1), 140)
    p = contikin.polyline([[0, 0, 0], [30, 0, 0], [30, 10, 0]], 5)
    assert_allclose(p[3], [30, 0, 0])


def test_keyword_robots_use_the_file_schema_and_round_trip():
    # Per-tendon actuators (a reversed servo with its own range) load from a file ...
    # (Files are written short: the paper's tendons share one actuator, so its file gives the
    # hole angles and one [actuator]; `segments` always lists every tendon.)
    short_form = json.loads(contikin.Robot.paper().to_json())
    assert "hole_angles_rad" in short_form["segments"][0] and "actuator" in short_form
    js = {"segments": contikin.Robot.paper().segments, "convention": "paper"}
    js["segments"][1]["tendons"][2]["actuator"].update(direction="reversed", min_deg=10.0, pulley_radius_mm=20.0)
    from_file = contikin.Robot.from_json(json.dumps(js))
    # ... and the keyword form rebuilds the same robot from what `segments` returns.
    segs = from_file.segments
    assert segs[1]["tendons"][2]["actuator"] == {"pulley_radius_mm": 20.0, "neutral_deg": 90.0, "direction": "reversed",
                                                 "min_deg": 10.0, "max_deg": 180.0, "speed_deg_per_s": 60 / 0.17}
    rebuilt = contikin.Robot(segs, from_file.convention, from_file.coupling)
    assert rebuilt.to_json() == from_file.to_json()
    q = [1.0, 0.4, 2.0, 0.9]
    paper = contikin.Robot.paper().servo_angles(q)
    # The reversed servo turns the other way about neutral, by the pulley ratio.
    assert_allclose(rebuilt.servo_angles(q)[5], 90 - (paper[5] - 90) * 25.5 / 20.0)
    # The shorthand takes arrays and expands to the same schema.
    short = contikin.Robot([{"length_mm": 155.0, "tendon_radius_mm": 22.0, "bend_limit_rad": np.pi / 2,
                             "hole_angles_rad": np.radians([90, 210, 330]), "mass_g": 37.6}] * 2)
    assert short.to_json() == contikin.Robot.paper().to_json()


def test_custom_robot_and_files():
    seg = {"length_mm": 100.0, "tendon_radius_mm": 10.0, "hole_angles_rad": [0.0, 1.5, 3.0, 4.5], "bend_limit_rad": 2.0}
    r = contikin.Robot([seg, seg, seg], convention="torsion-free", coupling="pass-through", pulley_radius_mm=12.0)
    assert (r.n_segments, r.dof, r.n_tendons) == (3, 6, 12)
    assert contikin.Robot.from_toml(r.to_toml()).to_json() == r.to_json()
    assert contikin.Robot.from_json(r.to_json()).to_toml() == r.to_toml()
    res = r.ik(r.position([0.5, 1.0, 2.0, 0.7, 4.0, 1.2]))
    assert res.converged


bends = st.tuples(st.floats(0, 2 * np.pi), st.floats(0, np.pi / 2))


@given(st.lists(bends, min_size=2, max_size=2), st.sampled_from(["uncoupled", "pass-through"]))
def test_tendon_and_servo_maps_round_trip(b, coupling):
    robot = contikin.Robot.paper() if coupling == "uncoupled" else contikin.Robot.from_toml(
        contikin.Robot.paper().to_toml().replace('coupling = "uncoupled"', 'coupling = "pass-through"'))
    q = np.array([v for pair in b for v in pair])
    back = robot.config_from_tendons(robot.tendon_displacements(q))
    assert_allclose(robot.position(back), robot.position(q), atol=1e-9)
    angles = robot.servo_angles(q, check=False)
    if np.all((angles >= 0) & (angles <= 180)):
        back = robot.config_from_servo_angles(angles)
        assert_allclose(robot.position(back), robot.position(q), atol=1e-9)
    else:  # pass-through coupling can ask for angles no servo turns to
        with pytest.raises(ValueError, match="servo angle .* deg is outside"):
            robot.config_from_servo_angles(angles)


@given(st.lists(bends, min_size=2, max_size=2))
def test_ik_round_trip(b):
    robot = contikin.Robot.paper()
    target = robot.position(np.array([v for pair in b for v in pair]))
    r = robot.ik(target)
    assert r.converged
    assert np.linalg.norm(robot.position(r.q) - target) < 1e-6
    assert np.all(r.q[1::2] <= np.pi / 2 + 1e-12) and np.all(r.q[1::2] >= 0)


def test_old_unit_less_names_still_work_with_a_deprecation_warning(robot):
    target = [100.0, -100.0, 230.0]
    with pytest.warns(DeprecationWarning, match="'tol' is deprecated, use 'tolerance_mm'"):
        old = robot.ik(target, tol=1e-3)
    new = robot.ik(target, tolerance_mm=1e-3)
    assert_array_equal(old.q, new.q)
    assert_array_equal(robot.ik(target, None, "robust", 1e-3).q, new.q)  # positional as before
    with pytest.warns(DeprecationWarning, match="'residual' is deprecated, use 'residual_mm'"):
        assert old.residual == old.residual_mm
    with pytest.raises(TypeError, match="give 'tolerance_mm' or its old name 'tol', not both"):
        robot.ik(target, tolerance_mm=1e-3, tol=1e-4)
    for solve in (robot.solve_trajectory, robot.solve_batch):
        with pytest.warns(DeprecationWarning, match="'tol'"):
            r = solve([target], tol=1e-3)
        with pytest.warns(DeprecationWarning, match="'residual'"):
            assert_array_equal(r.residual, r.residual_mm)
    with pytest.warns(DeprecationWarning, match="'radius' is deprecated, use 'radius_mm'"):
        assert_array_equal(contikin.circle([0, 0, 250], n=8, radius=140), contikin.circle([0, 0, 250], 140, 8))
    with pytest.raises(TypeError, match="missing required argument 'radius_mm'"):
        contikin.circle([0, 0, 250], n=8)
    board = contikin.Board.simulated("maestro")
    with pytest.warns(DeprecationWarning, match="'dt' is deprecated, use 'dt_s'"):
        assert board.play(np.full((2, 6), 90.0), dt=0.001) == 2
    with pytest.raises(TypeError, match="missing required argument 'dt_s'"):
        board.play(np.full((2, 6), 90.0))


def test_board_checks_that_a_robot_fits_its_calibration(robot, tmp_path):
    contikin.Board.simulated("maestro").check_robot(robot)  # 0-180 deg both sides
    with pytest.raises(ValueError, match="robot: 6 tendons, but the board maps 3 channels"):
        contikin.Board.simulated("maestro", channels=3).check_robot(robot)
    cal = tmp_path / "cal.toml"
    cal.write_text("".join(f"[[channels]]\nchannel = {k}\n" + ("min_deg = 20.0\n" if k == 4 else "") for k in range(6)))
    with pytest.raises(ValueError, match=r"tendon 4's servo range \[0, 180\] deg is outside channel 4's calibrated range \[20, 180\] deg"):
        contikin.Board.simulated("maestro", calibration=str(cal)).check_robot(robot)


def test_solve_trajectory_reports_progress_without_changing_the_answer(robot):
    circle = contikin.circle([0, 0, 250], 140, 3000)
    calls = []
    with_bar = robot.solve_trajectory(circle, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1024, 3000), (2048, 3000), (3000, 3000)]
    assert_array_equal(with_bar.q, robot.solve_trajectory(circle).q)

    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        robot.solve_trajectory(circle, progress=stop)

"""Every error path: wrong shapes, dtypes, NaN/inf, invalid robots, bad options."""

import numpy as np
import pytest

import contikin

SEG = {"length_mm": 155.0, "tendon_radius_mm": 22.0, "hole_angles_rad": [1.5708, 3.6652, 5.7596], "bend_limit_rad": 1.5708}


@pytest.mark.parametrize("method", ["position", "pose", "jacobian", "tendon_displacements", "servo_angles"])
@pytest.mark.parametrize("bad", [[1.0, 2.0, 3.0], np.zeros((2, 5)), np.zeros((2, 2, 4)), 5.0])
def test_wrong_shapes_name_the_argument(robot, method, bad):
    with pytest.raises(ValueError, match=r"q: expected shape \(4,\) or \(N, 4\)"):
        getattr(robot, method)(bad)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_values_are_refused(robot, value):
    q = np.zeros((3, 4))
    q[2, 1] = value
    with pytest.raises(ValueError, match=r"q: value at \[2, 1\] is not finite"):
        robot.position(q)
    with pytest.raises(ValueError, match=r"target_mm: value at \[0\] is not finite"):
        robot.ik([value, 0, 200])
    with pytest.raises(ValueError, match=r"targets_mm: value at \[0, 2\] is not finite"):
        robot.solve_batch([[0, 0, value]])


def test_unconvertible_dtypes_name_the_argument(robot):
    with pytest.raises((TypeError, ValueError), match="'q'"):
        robot.position(["a", "b", "c", "d"])
    with pytest.raises((TypeError, ValueError), match="target"):
        robot.ik("xyz")
    with pytest.raises(TypeError):
        robot.position({"q": 1})


def test_target_and_point_shapes(robot):
    with pytest.raises(ValueError, match="target_mm: expected 3 coordinates"):
        robot.ik([1.0, 2.0])
    with pytest.raises(ValueError, match=r"points_mm: expected shape \(3,\) or \(N, 3\)"):
        robot.solve_trajectory(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"q0: expected shape \(4,\)"):
        robot.ik([0, 0, 300], q0=[0.0, 0.0])


def test_bad_options(robot):
    with pytest.raises(ValueError, match="solver: expected 'robust' or 'paper'"):
        robot.ik([0, 0, 300], solver="newton")
    with pytest.raises(ValueError, match=r"tolerance_mm: must be within \[3.1e-08, 3.1\] mm for this robot"):
        robot.ik([0, 0, 300], tolerance_mm=0)
    with pytest.raises(ValueError, match="max_iterations: must be at least 1"):
        robot.solve_trajectory([[0, 0, 300]], max_iterations=0)
    with pytest.raises(ValueError, match="threads: must be at least 1"):
        robot.solve_batch([[0, 0, 300]], threads=0)
    with pytest.raises(ValueError, match="points_per_segment"):
        robot.backbone([0, 0, 0, 0], points_per_segment=0)
    with pytest.raises(ValueError, match="n: must be at least 1"):
        contikin.line([0, 0, 0], [1, 1, 1], 0)
    with pytest.raises(ValueError, match=r"circle radius_mm: must be > 0 and at most 1e9 mm, got -1"):
        contikin.circle([0, 0, 0], -1.0, 5)
    with pytest.raises(ValueError, match="circle normal: must have a length of at least 1e-12"):
        contikin.circle([0, 0, 0], 1.0, 5, normal=[0, 0, 0])


def test_servo_angles_out_of_range_are_reported(robot):
    small = contikin.Robot([SEG, SEG], pulley_radius_mm=5.0)
    q = [1.5708, 1.5, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"tendon 0: servo angle .* outside \[0, 180\] deg"):
        small.servo_angles(q)
    assert small.servo_angles(q, check=False)[0] > 180.0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"length_mm": -1.0}, "robot: segment 1: length_mm must be finite, within \\[1e-06, 1e\\+09\\]"),
        ({"tendon_radius_mm": 0.0}, "tendon_radius_mm must be finite, within"),
        ({"bend_limit_rad": 4.0}, "bend_limit_rad must be in \\(0, pi\\]"),
        ({"hole_angles_rad": [0.0, 1.0]}, "segment 1: 2 tendons given, allowed 3..=8"),
        ({"hole_angles_rad": [0.0, 0.3, 0.6]}, "do not span every bending direction"),
        ({"hole_angles_rad": [0.0, float("nan"), 3.0]}, "hole_angle_rad must be finite"),
        ({"lenght_mm": 1.0}, "segments\\[1\\]: unknown field `lenght_mm`.*did you mean `length_mm`"),
        ({"tendons": []}, "segments\\[1\\]: give either 'hole_angles_rad' .* or 'tendons', not both"),
    ],
)
def test_invalid_robots_name_the_field(change, message):
    seg = {**SEG, **change}
    with pytest.raises(ValueError, match=message):
        contikin.Robot([SEG, seg])


def test_invalid_robot_options():
    with pytest.raises(ValueError, match="segments: a robot has 1 to 4 segments, got 0"):
        contikin.Robot([])
    with pytest.raises(ValueError, match="convention: expected 'paper' or 'torsion-free'"):
        contikin.Robot([SEG], convention="twisty")
    with pytest.raises(ValueError, match="coupling: expected 'uncoupled' or 'pass-through'"):
        contikin.Robot([SEG], coupling="both")
    with pytest.raises(ValueError, match="servo range"):
        contikin.Robot([SEG], servo_range_deg=(100.0, 180.0))
    with pytest.raises(ValueError, match="segments\\[0\\]: missing field `bend_limit_rad`"):
        contikin.Robot([{k: v for k, v in SEG.items() if k != "bend_limit_rad"}])
    with pytest.raises(TypeError, match="segments\\[0\\]: expected a dict"):
        contikin.Robot([[1, 2, 3]])
    with pytest.raises(ValueError, match="robot TOML"):
        contikin.Robot.from_toml("segments = 3")
    with pytest.raises(ValueError, match="robot JSON"):
        contikin.Robot.from_json("{")

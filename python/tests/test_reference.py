"""contikin against the independent numpy reference and the paper's printed numbers."""

import numpy as np
from numpy.testing import assert_allclose

import reference
from conftest import Q_PAPER, random_configs


def test_golden_tip_and_servo_angles(robot):
    assert_allclose(robot.position(Q_PAPER), [99.9818, -99.9985, 230.0131], atol=1e-4)
    assert robot.servo_angles(Q_PAPER).round().tolist() == [83, 81, 105, 32, 85, 154]
    assert_allclose(robot.servo_angles(Q_PAPER), [83.33, 81.36, 105.31, 31.54, 84.78, 153.69], atol=0.006)


def test_positions_and_poses_match_the_chained_eq2(robot):
    q = random_configs(200, seed=1)
    ref = np.array([reference.pose(x) for x in q])
    assert_allclose(robot.pose(q), ref, atol=1e-9)
    assert_allclose(robot.position(q), ref[:, :3, 3], atol=1e-9)


def test_tendons_and_servos_match_eqs_6_to_8(robot):
    q = random_configs(200, seed=2)
    assert_allclose(robot.tendon_displacements(q), [reference.tendon_displacements(x) for x in q], atol=1e-10)
    assert_allclose(robot.servo_angles(q, check=False), [reference.servo_angles(x) for x in q], atol=1e-9)


def test_jacobian_matches_finite_differences_of_the_reference(robot):
    h = 1e-6
    for q in random_configs(30, seed=3):
        j = robot.jacobian(q)
        for k in range(4):
            dq = np.zeros(4)
            dq[k] = h
            fd = (reference.pose(q + dq)[:3, 3] - reference.pose(q - dq)[:3, 3]) / (2 * h)
            assert_allclose(j[:, k], fd, atol=1e-5 * (1 + np.abs(fd).max()))


def test_straight_robot(robot):
    assert_allclose(robot.position([0, 0, 0, 0]), [0, 0, 310], atol=1e-12)
    assert_allclose(robot.servo_angles([1.0, 0.0, 2.0, 0.0]), [90.0] * 6)
    assert robot.backbone([0, 0, 0, 0], points_per_segment=4).shape == (9, 3)

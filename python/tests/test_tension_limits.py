"""Rule 1, the tendons' rated loads (max_tension_n): flagged in results, warned about by the
statics, refused by Board.play / set_angles and `contikin send` before anything is sent."""

import subprocess
import sys

import numpy as np
import pytest

import contikin


def rated(robot: contikin.Robot, max_n: float) -> contikin.Robot:
    segments = robot.segments
    for s in segments:
        for t in s["tendons"]:
            t["max_tension_n"] = max_n
    return contikin.Robot(segments, robot.convention, robot.coupling, backbone=robot.backbone_description)


def spring_robot() -> contikin.Robot:
    paper = contikin.Robot.paper()
    return contikin.Robot(paper.segments, paper.convention, paper.coupling, backbone=contikin.assumed_paper_spring())


def test_rule1_statics_flag_and_warn_about_tendons_over_their_rating():
    robot = rated(contikin.Robot.tdcr_modeling(), 4.0)
    tensions = np.array([[1.0, 1.0, 1.0, 1.0, 1.0, 1.0], [5.0, 4.0, 0.0, 3.0, 0.0, 4.5], [0.0, 0.0, 0.0, 0.0, 0.0, 6.0]])
    with pytest.warns(UserWarning, match=r"tendon 0 carries 5 N, above its max_tension_n 4 N \(row 1; 2 rows in all\)") as w:
        r = robot.statics(tensions_n=tensions)
    assert len(w) == 1
    np.testing.assert_array_equal(r.over_limit, tensions > 4.0)
    # The same solve without ratings: same tips, nothing flagged, no warning.
    free = contikin.Robot.tdcr_modeling().statics(tensions_n=tensions)
    assert not free.over_limit.any()
    np.testing.assert_array_equal(free.tip_mm, r.tip_mm)


def test_rule1_a_rating_needs_a_backbone():
    shorthand = [{"length_mm": 100.0, "tendon_radius_mm": 8.0, "bend_limit_rad": 3.0, "hole_angles_rad": [0.0, 2.1, 4.2]}]
    with pytest.raises(ValueError, match="max_tension_n is given, but there is no backbone"):
        contikin.Robot(shorthand, max_tension_n=5.0)
    backbone = {"youngs_modulus_mpa": 60e3, "poisson_ratio": 0.3, "radius_mm": 0.5}
    robot = contikin.Robot(shorthand, max_tension_n=5.0, backbone=backbone)
    assert all(t["max_tension_n"] == 5.0 for t in robot.segments[0]["tendons"])
    # Through the robot file and back.
    again = contikin.Robot.from_toml(robot.to_toml())
    assert again.segments == robot.segments
    with pytest.raises(ValueError, match="max_tension_n"):
        contikin.Robot(shorthand, max_tension_n=-1.0, backbone=backbone)


def test_rule1_play_refuses_a_result_over_the_rating_and_sends_nothing():
    robot = spring_robot()
    targets = np.array([[100.0, -100.0, 230.0], [60.0, 40.0, 280.0]])
    solved = robot.inverse_statics(targets)
    assert solved.all_converged
    highest = solved.tensions_n.max(axis=1)
    # Rated between the two targets' largest tensions: one row over.
    limit = float(highest.mean())
    limited = rated(robot, limit)
    with pytest.warns(UserWarning, match="inverse_statics: tendon"):
        over = limited.inverse_statics(targets)
    np.testing.assert_array_equal(over.over_limit, over.tensions_n > limit)
    board = contikin.Board.simulated(channels=6)
    before = board.positions()
    with pytest.raises(ValueError, match="over its max_tension_n.*nothing was sent"):
        board.play(over, dt_s=0.01)
    np.testing.assert_array_equal(board.positions(), before)
    # Played as plain rows with the robot: its statics find the same tension, by row.
    with pytest.raises(ValueError, match=rf"row {int(np.argmax(highest))}: tendon \d: tension .* above its max_tension_n"):
        board.play(over.servo_angles_deg, dt_s=0.01, robot=limited)
    np.testing.assert_array_equal(board.positions(), before)
    # Within the rating, a single InverseStaticsResult plays its servo angles.
    ok = int(np.argmin(highest))
    single = limited.inverse_statics(targets[ok])
    assert board.play(single, dt_s=0.01, robot=limited) == 1
    np.testing.assert_allclose(board.angles(), single.servo_angles_deg, atol=0.2)


def test_rule1_set_angles_checks_the_tensions_the_statics_give():
    robot = spring_robot()
    angles = robot.servo_angles(robot.ik([100.0, -100.0, 230.0]).q)
    needed = float(robot.statics(servo_angles_deg=angles).tensions_n.max())
    board = contikin.Board.simulated(channels=6)
    before = board.positions()
    with pytest.raises(ValueError, match=r"angles: tendon \d: tension .* N is above its max_tension_n .*nothing was sent"):
        board.set_angles(angles, robot=rated(robot, 0.5 * needed))
    np.testing.assert_array_equal(board.positions(), before)
    board.set_angles(angles, robot=rated(robot, 1.5 * needed))
    np.testing.assert_allclose(board.angles(), angles, atol=0.2)


def test_rule1_contikin_send_refuses_a_target_over_the_rating(tmp_path):
    robot = spring_robot()
    angles = robot.servo_angles(robot.ik([100.0, -100.0, 230.0]).q)
    needed = float(robot.statics(servo_angles_deg=angles).tensions_n.max())
    for factor, code in [(0.5, 2), (1.5, 0)]:
        path = tmp_path / f"rated{factor}.toml"
        path.write_text(rated(robot, factor * needed).to_toml())
        r = subprocess.run([sys.executable, "-m", "contikin.cli", "send", "100", "-100", "230", "--robot", str(path)],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == code, r.stderr
        if code:
            assert "above its max_tension_n" in r.stderr and "nothing was sent" in r.stderr
            assert "Traceback" not in r.stderr and "sent (" not in r.stdout

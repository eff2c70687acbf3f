"""contikin.Board on simulated boards: angles in, positions out, range safety, streaming."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import contikin

PAPER_ANGLES = [83.33, 81.36, 105.31, 31.54, 84.78, 153.69]


@pytest.mark.parametrize("protocol", ["maestro", "ssc32"])
def test_angles_round_trip_through_a_simulated_board(protocol):
    board = contikin.Board.simulated(protocol)
    board.set_angles(PAPER_ANGLES)
    pulses = board.positions()
    # MG996R nominal: 1000 us + angle/180 * 1000 us; the SSC-32 reports tens of us.
    expected = 1000 + np.array(PAPER_ANGLES) / 180 * 1000
    assert_allclose(pulses, expected, atol=0.125 if protocol == "maestro" else 10)
    assert_allclose(board.angles(), PAPER_ANGLES, atol=0.05 if protocol == "maestro" else 1.8)
    assert board.errors() == []
    # Home is every channel at its neutral pulse (1500 us, 90 deg on these calibrations).
    board.go_home()
    assert_allclose(board.positions(), [1500.0] * 6, atol=0.125 if protocol == "maestro" else 10)
    assert_allclose(board.angles(), [90.0] * 6, atol=0.05 if protocol == "maestro" else 1.8)


def test_out_of_range_angles_are_refused_before_sending():
    board = contikin.Board.simulated("maestro")
    board.set_angles([90.0] * 6)
    with pytest.raises(ValueError, match=r"channel 2: 200 deg is outside the calibrated range \[0, 180\] deg"):
        board.set_angles([90, 90, 200, 90, 90, 90])
    assert_allclose(board.positions(), [1500.0] * 6)  # nothing moved
    with pytest.raises(ValueError, match=r"expected 6 angles \(one per mapped channel\), got 2"):
        board.set_angles([90, 90])


def test_play_a_solved_trajectory():
    robot = contikin.Robot.paper()
    t = robot.solve_trajectory(contikin.line([201, 139, 104], [228, -68, 104], 6))
    board = contikin.Board.simulated("maestro")
    assert board.play(t, dt_s=0.01, wait=True) == 6
    assert_allclose(board.angles(), t.servo_angles_deg[-1], atol=0.05)
    with pytest.raises(ValueError, match="dt: must be finite and > 0"):
        board.play(t, dt_s=0)


def test_open_reports_a_missing_port_in_one_line():
    with pytest.raises(OSError, match="No such file or directory"):
        contikin.Board.open("/nonexistent/tty", "maestro")
    with pytest.raises(ValueError, match=r"protocol: unknown protocol 'dynamixel' \(expected maestro or ssc32\)"):
        contikin.Board.simulated("dynamixel")

"""Closed-loop tip control from Python: contikin.TipController driving a contikin.SimulatedRobot
(the board's bytes, servo ramps, the load-aware statics of a robot the controller's model does
not know, a noisy sensor) or a contikin.Board with the caller's sensor."""

import csv
import time

import numpy as np
import pytest

import contikin

# The truth sags under its weight: SimulatedRobot has no loads unless given.
_GRAVITY = {"gravity_mps2": [0.0, 0.0, -9.81]}

SPRING = {"bending_stiffness_nmm2": 5e4, "torsional_stiffness_nmm2": 4e4,
          "axial_stiffness_n": 2e4, "shear_stiffness_n": 1e4}
OFFSETS_DEG = [2.0, -3.0, 1.0, -1.5, 2.5, -1.0]
FIG8_A, FIG8_B = np.array([201.0, 139.0, 104.0]), np.array([228.0, -68.0, 104.0])


def _truth() -> contikin.Robot:
    """The paper's robot on the demo's spring, pulleys 4 % larger, servo zeros off."""
    segments = contikin.Robot.paper().segments
    k = 0
    for s in segments:
        for t in s["tendons"]:
            t["actuator"]["pulley_radius_mm"] *= 1.04
            t["actuator"]["neutral_deg"] -= OFFSETS_DEG[k]
            k += 1
    return contikin.Robot(segments, backbone=SPRING)


def test_the_assumed_spring_and_actuator_errors_are_the_cores():
    # The documented numbers, and the truth above built by the core's own rule.
    assert contikin.assumed_paper_spring() == SPRING
    built = contikin.Robot(contikin.Robot.paper().segments, backbone=SPRING).with_actuator_errors(1.04, OFFSETS_DEG)
    assert built.to_toml() == _truth().to_toml()
    first_two = contikin.Robot.paper().with_actuator_errors(1.0, OFFSETS_DEG[:2]).segments
    neutrals = [t["actuator"]["neutral_deg"] for seg in first_two for t in seg["tendons"]]
    assert neutrals == [88.0, 93.0, 90.0, 90.0, 90.0, 90.0]  # servos past the list left alone


def _target() -> np.ndarray:
    return contikin.Robot.paper().position([1.0, 0.6, 2.0, 0.5])


def test_reach_through_the_simulated_board_gets_within_half_a_millimetre():
    sim = contikin.SimulatedRobot(_truth(), _GRAVITY, sensor_noise_mm=0.1, deadband_deg=0.1, backlash_deg=0.1, seed=4)
    controller = contikin.TipController(contikin.Robot.paper(), jacobian="broyden")
    seen = []
    run = controller.reach(sim, _target(), cycles=30, tolerance_mm=0.3,
                           progress=lambda k, e, state: seen.append((k, e, state)))
    assert run.status == "reached" and run.converged, run
    assert run.open_loop_error_mm > 2.0  # the model misses by millimetres open loop
    assert len(run) <= 31 and len(seen) == len(run)
    assert run.true_errors_mm[-1] < 0.5
    assert np.linalg.norm(sim.true_tip_mm - _target()) < 0.5
    # The log: shapes, the errors are the measured distances, the commands in range.
    n = len(run)
    assert run.measured_mm.shape == (n, 3) and run.servo_angles_deg.shape == (n, 6)
    assert np.allclose(run.tip_errors_mm, np.linalg.norm(run.targets_mm - run.measured_mm, axis=1))
    assert np.all((run.servo_angles_deg >= 0.0) & (run.servo_angles_deg <= 180.0))
    # Reached is confirmed: the command held for 3 readings of the tip at rest.
    assert run.states[-1] == "reached" and run.states[-3] == run.states[-2] == "confirming"
    assert set(run.states[:-1]) <= {"moved", "confirming"}
    assert np.array_equal(run.servo_angles_deg[-1], run.servo_angles_deg[-3])
    # The board was told the last command, through the MG996R calibration (0.25 us steps).
    expected_us = 1000.0 + run.servo_angles_deg[-1] / 180.0 * 1000.0
    assert np.allclose(sim.target_pulses_us(), expected_us, atol=0.125)


def test_the_run_log_is_written_as_csv(tmp_path):
    sim = contikin.SimulatedRobot(_truth(), _GRAVITY, seed=1)
    run = contikin.TipController(contikin.Robot.paper(), jacobian="broyden").reach(sim, _target())
    path = tmp_path / "run.csv"
    run.write_csv(path)
    with path.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(run)
    assert list(rows[0])[:9] == ["cycle", "point", "time_s", "target_x_mm", "target_y_mm", "target_z_mm",
                                 "measured_x_mm", "measured_y_mm", "measured_z_mm"]
    assert float(rows[-1]["error_mm"]) == pytest.approx(run.final_error_mm)
    assert float(rows[2]["servo4_deg"]) == pytest.approx(run.servo_angles_deg[2, 3])


def test_tracking_the_fig8_line_is_five_times_better_than_open_loop():
    """100 points one 20 ms period apart. Near B the true robot needs servo 3 past 180 deg:
    the error rises to a few mm there (servo-link's closed_loop test checks that it does so
    only where a servo is at its limit), which the growth margin of 10 mm and a track tolerance
    of 6 mm let pass. Open loop is off the path by far more, and says so."""
    points = contikin.line(FIG8_A, FIG8_B, 100)
    rms = {}
    for feedback in (False, True):
        sim = contikin.SimulatedRobot(_truth(), _GRAVITY, seed=2)
        controller = contikin.TipController(contikin.Robot.paper(), jacobian="broyden", growth_mm=10.0)
        run = controller.track(sim, points, feedback=feedback, track_tolerance_mm=6.0)
        assert run.status == ("tracked" if feedback else "off-path"), run
        assert run.converged == feedback
        on_path = run.points >= 0
        assert np.array_equal(run.points[on_path], np.arange(100))
        rms[feedback] = run.rms_error_mm
        assert rms[feedback] == pytest.approx(np.sqrt(np.mean(run.tip_errors_mm[on_path] ** 2)))
    assert rms[False] > 20.0
    assert rms[True] * 5.0 < rms[False], rms


def test_a_silent_sensor_stops_the_robot_in_the_cycle_it_goes_quiet():
    sim = contikin.SimulatedRobot(_truth(), _GRAVITY, seed=3)
    controller = contikin.TipController(contikin.Robot.paper(), jacobian="broyden")
    pulses = []

    def quiet_after_three(k: int, error: float | None, state: str) -> None:
        pulses.append(sim.target_pulses_us())
        if k == 3:
            sim.set_sensor_answering(False)

    run = controller.reach(sim, _target(), tolerance_mm=0.0, progress=quiet_after_three)
    assert run.status == "sensor-dropout" and not run.converged
    assert len(run) == 5 and not run.has_reading[-1] and np.isnan(run.tip_errors_mm[-1])
    # Nothing was sent after the reading went missing: the board holds the last command.
    assert np.array_equal(sim.target_pulses_us(), pulses[-1])


def test_a_board_with_the_callers_sensor_is_driven_on_a_fixed_schedule():
    model = contikin.Robot.paper()
    board = contikin.Board.simulated("maestro")
    # A perfect tracker of a robot that is the model itself, read from the board's own
    # reported angles (the real path: pulses out, positions back).
    calls = []

    def sensor():
        calls.append(1)
        return model.position(model.config_from_servo_angles(board.angles()))

    target = model.position([1.0, 0.6, 2.0, 0.5])
    start = model.servo_angles([1.0, 0.62, 2.0, 0.52])
    controller = contikin.TipController(model, period_s=0.002)
    run = controller.reach(board, target, start_deg=start, sensor=sensor, tolerance_mm=0.05, cycles=40)
    assert run.status == "reached", run
    assert run.true_errors_mm is None and len(calls) == len(run)
    # A fixed schedule: reading k comes no earlier than its tick, (k + 1) periods in.
    assert np.all(run.time_s >= 0.002 * np.arange(1, len(run) + 1))
    # A sensor that raises: the exception reaches the caller, the robot holds.
    controller = contikin.TipController(model, period_s=0.002)

    def broken():
        raise RuntimeError("tracker unplugged")

    elsewhere = model.position([1.2, 0.7, 2.1, 0.6])
    with pytest.raises(RuntimeError, match="tracker unplugged"):
        controller.reach(board, elsewhere, sensor=broken)
    # Only the open-loop start went out before the first reading failed.
    open_loop = model.servo_angles(model.ik(elsewhere).q)
    assert np.allclose(board.angles(), open_loop, atol=0.05)
    with pytest.raises(ValueError, match="sensor: a Board needs a tip sensor"):
        controller.reach(board, target)
    # Timestamped readings, on time.monotonic(): fresh ones are used, a second-old one is a
    # sensor timeout that stops the robot in the first cycle.
    def timed(age_s: float):
        return lambda: (time.monotonic() - age_s, sensor())

    run = contikin.TipController(model, period_s=0.002).reach(board, target, sensor=timed(0.0), tolerance_mm=0.05)
    assert run.status == "reached", run
    run = contikin.TipController(model, period_s=0.002).reach(board, target, sensor=timed(1.0))
    assert run.status == "sensor-timeout" and len(run) == 1


def test_the_load_aware_model_starts_closer_and_converges():
    model = contikin.Robot(contikin.Robot.paper().segments, backbone=SPRING)
    gravity = {"gravity_mps2": [0.0, 0.0, -9.81]}
    runs = {}
    for name, kwargs in (("cc", {}), ("statics", {"loads": gravity})):
        sim = contikin.SimulatedRobot(_truth(), _GRAVITY, seed=5)
        controller = contikin.TipController(model, model=name, **kwargs)
        runs[name] = controller.reach(sim, _target(), tolerance_mm=0.3)
    assert runs["statics"].status == "reached"
    assert runs["statics"].open_loop_error_mm < 0.5 * runs["cc"].open_loop_error_mm


def test_faults_and_bad_input_are_clear():
    paper = contikin.Robot.paper()
    with pytest.raises(ValueError, match="backbone"):
        contikin.SimulatedRobot(paper)
    with pytest.raises(ValueError, match="protocol"):
        contikin.SimulatedRobot(_truth(), _GRAVITY, protocol="maestr0")
    with pytest.raises(ValueError, match="dropout_probability"):
        contikin.SimulatedRobot(_truth(), _GRAVITY, dropout_probability=1.5)
    with pytest.raises(ValueError, match="latency_s"):
        contikin.SimulatedRobot(_truth(), _GRAVITY, latency_s=-0.1)
    # A latency in seconds: the reading taken at 20 ms arrives 50 ms later, at the 80 ms wait.
    late = contikin.SimulatedRobot(_truth(), _GRAVITY, latency_s=0.05)
    for _ in range(3):
        late.wait(0.02)
    assert late.measure() is None
    late.wait(0.02)
    time_s, tip = late.measure()
    assert time_s == pytest.approx(0.02) and tip.shape == (3,)
    with pytest.raises(ValueError, match="gain"):
        contikin.TipController(paper, gain=1.5)
    with pytest.raises(ValueError, match="jacobian"):
        contikin.TipController(paper, jacobian="bfgs")
    with pytest.raises(ValueError, match="loads"):
        contikin.TipController(paper, loads={"gravity_mps2": [0, 0, -9.81]})
    with pytest.raises(ValueError, match="backbone"):
        contikin.TipController(paper, model="statics")
    controller = contikin.TipController(paper)
    sim = contikin.SimulatedRobot(_truth(), _GRAVITY)
    with pytest.raises(ValueError, match="target_mm"):
        controller.reach(sim, [np.nan, 0.0, 100.0])
    with pytest.raises(TypeError, match="SimulatedRobot or a contikin.Board"):
        controller.reach("robot", _target())
    # One angle out of its channel's range: refused, and no byte reaches the board.
    with pytest.raises(ValueError, match="outside"):
        sim.command([90.0] * 5 + [190.0])
    assert np.allclose(sim.target_pulses_us(), 1500.0)
    # A plan whose last row leaves a servo's range is refused whole, before the first command.
    points = contikin.line(FIG8_A, FIG8_B, 5)
    plan = np.tile(contikin.Robot.paper().servo_angles(contikin.Robot.paper().ik(FIG8_A).q), (5, 1))
    plan[-1, 2] = 181.0
    with pytest.raises(ValueError, match="tendon 2"):
        controller.track(sim, points, planned_deg=plan)
    assert np.allclose(sim.target_pulses_us(), 1500.0)
    # A model whose servo ranges the board cannot send (a range to 200 deg on the MG996R's
    # 0-180 deg channels) is refused before the run, not when a command first passes 180 deg.
    wide_segments = paper.segments
    for s in wide_segments:
        for t in s["tendons"]:
            t["actuator"]["max_deg"] = 200.0
    wide = contikin.TipController(contikin.Robot(wide_segments, paper.convention, paper.coupling))
    board = contikin.Board.simulated(channels=6)
    for driven, extra in ((sim, {}), (board, {"sensor": lambda: None})):
        with pytest.raises(ValueError, match=r"tendon 0's servo range \[0, 200\] deg is outside channel 0's calibrated range \[0, 180\] deg"):
            wide.reach(driven, _target(), **extra)
    assert np.allclose(sim.target_pulses_us(), 1500.0) and np.allclose(board.positions(), 1500.0)
    # Out of the model's reach: nothing is sent, the run says why.
    run = controller.reach(sim, [400.0, 0.0, 0.0])
    assert run.status == "outside-workspace" and len(run) == 0 and "nothing was sent" in run.message
    assert "out of the model's reach: its best answer's tip is" in run.message
    # Reached by the model only past a servo's range (servos limited to 60-120 deg): said so,
    # not "0 mm from it".
    narrow = paper.segments
    for s in narrow:
        for t in s["tendons"]:
            t["actuator"]["min_deg"], t["actuator"]["max_deg"] = 60.0, 120.0
    blocked = contikin.TipController(contikin.Robot(narrow, paper.convention, paper.coupling))
    q = [0.0, 1.4, 0.0, 1.4]
    run = blocked.reach(sim, paper.position(q))
    assert run.status == "outside-workspace" and len(run) == 0
    needed = paper.servo_angles(q, check=False)[1]  # eq. (8): 30.07 deg
    assert f"only with a servo past its range (tendon 1: servo angle {needed:.6g} deg is outside [60, 120] deg)" in run.message
    assert np.allclose(sim.target_pulses_us(), 1500.0)
    # The port vanishes mid-run: the run ends "failed" and says why.
    sim.inject_fault("closed")
    run = controller.reach(sim, _target())
    assert run.status == "failed" and "closed" in run.message
    with pytest.raises(ValueError, match="fault"):
        sim.inject_fault("gremlins")

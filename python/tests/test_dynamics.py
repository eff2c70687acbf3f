"""Robot.simulate: the dynamics from Python against the reference trajectory of Till, Aloi &
Rucker's public tendon-robot example (their C++ built and run here), against the statics a
damped rod settles on, and its inputs: arrays, callables, servo angles, errors by name."""

from pathlib import Path

import numpy as np
import pytest

import contikin

FIXTURE = Path(__file__).parents[2] / "crates/contikin/tests/data/till_tendon_robot_dynamics.csv"
GRAVITY_X = {"gravity_mps2": [-9.81, 0.0, 0.0]}


def _till_pulled_mm(t: float) -> list[float]:
    """Till's ramp (16.19 mm in from 3.652 to 3.967 s, out from 17.63 to 17.94 s); the two
    holes his robot lacks let out."""
    depth, t1, t2, t3, t4 = 16.19, 3.652, 3.967, 17.63, 17.94
    if t1 < t <= t2:
        pulled = depth * (t - t1) / (t2 - t1)
    elif t2 < t <= t3:
        pulled = depth
    elif t3 < t <= t4:
        pulled = depth * (t4 - t) / (t4 - t3)
    else:
        pulled = 0.0
    return [pulled, -200.0, -200.0]


def test_tills_tendon_robot_follows_his_trajectory_from_python():
    reference = np.loadtxt(FIXTURE, delimiter=",", comments="#", skiprows=4)
    assert reference.shape == (500, 7)
    robot = contikin.Robot.till_tendon_robot()
    # His step i solves with the command of t = i dt: sample i + 1 here is his row i.
    commands = np.array([_till_pulled_mm(0.0)] + [_till_pulled_mm(t) for t in reference[:, 0]])
    result = robot.simulate(25.0, 0.05, tendon_displacements_mm=commands, loads=GRAVITY_X)
    assert result.all_converged and len(result) == 501
    miss = np.linalg.norm(result.tip_mm[1:] - reference[:, 1:4], axis=1)
    assert miss.max() < 0.01 * 714.4, miss.max()
    # The middle point too (his point 100 of 200: half the length, 357 mm).
    assert result.tip_mm[:, 0].min() < -250.0 and result.tip_mm[:, 0].max() > 310.0
    assert np.all(result.tensions_n >= 0.0) and np.all(result.tensions_n[:, 1:] == 0.0)
    np.testing.assert_allclose(result.time_s, np.arange(501) * 0.05)


def test_a_callable_command_is_the_array_of_its_samples():
    robot = contikin.Robot.till_tendon_robot()
    by_callable = robot.simulate(5.0, 0.05, tendon_displacements_mm=_till_pulled_mm, loads=GRAVITY_X)
    samples = np.array([_till_pulled_mm(t) for t in np.arange(101) * 0.05])
    by_array = robot.simulate(5.0, 0.05, tendon_displacements_mm=samples, loads=GRAVITY_X)
    np.testing.assert_array_equal(by_callable.tip_mm, by_array.tip_mm)
    # A load given as a callable is sampled the same way.
    by_load_callable = robot.simulate(5.0, 0.05, tendon_displacements_mm=samples,
                                      loads={"gravity_mps2": lambda t: [-9.81, 0.0, 0.0]})
    np.testing.assert_array_equal(by_load_callable.tip_mm, by_array.tip_mm)


def _damped_paper_robot() -> contikin.Robot:
    return contikin.Robot(contikin.Robot.paper().segments, coupling="pass-through",
                          backbone=contikin.assumed_paper_spring(),
                          damping={"bending_torsion_nmm2s": 2000.0, "drag_kg_per_m2": 1e-3})


def test_servo_angles_drive_the_tendons_through_the_pulleys_and_the_rod_settles_on_the_statics():
    robot = _damped_paper_robot()
    q = np.array([0.5, 0.3, 0.3, 1.0])
    angles = robot.servo_angles(q)
    neutral = robot.servo_angles(np.zeros(4))
    ramp = lambda t: neutral + (angles - neutral) * min(t / 0.2, 1.0)  # noqa: E731
    gravity = {"gravity_mps2": [0.0, 0.0, -9.81]}
    by_servo = robot.simulate(1.0, 5e-3, servo_angles_deg=ramp, loads=gravity, steps_per_segment=6)
    shortenings = lambda t: robot.tendon_displacements(q) * min(t / 0.2, 1.0)  # noqa: E731
    by_tendon = robot.simulate(1.0, 5e-3, tendon_displacements_mm=shortenings, loads=gravity, steps_per_segment=6)
    assert by_servo.all_converged
    np.testing.assert_allclose(by_servo.tip_mm, by_tendon.tip_mm, atol=1e-9)
    # At rest after the ramp (damped): the statics' answer for the same commands.
    statics = robot.statics(servo_angles_deg=angles, loads=gravity)
    assert np.linalg.norm(by_servo.tip_mm[-1] - statics.tip_mm) < 1e-3
    assert np.linalg.norm(by_servo.tip_velocity_mm_per_s[-1]) < 1.0
    # It moved: the tip left the straight robot's and overshot nothing absurd.
    assert np.linalg.norm(by_servo.tip_mm[-1] - by_servo.tip_mm[0]) > 50.0
    assert by_servo.backbone_mm.shape == (201, 13, 3)
    np.testing.assert_allclose(by_servo.backbone_mm[:, -1], by_servo.tip_mm)


def test_progress_is_reported_and_an_exception_in_it_stops_the_run():
    robot = contikin.Robot.till_tendon_robot()
    seen = []
    robot.simulate(12.5, 0.05, tensions_n=[1.0, 0.0, 0.0], progress=lambda done, total: seen.append((done, total)))
    assert seen == [(100, 250), (200, 250), (250, 250)]

    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        robot.simulate(12.5, 0.05, tensions_n=[1.0, 0.0, 0.0], progress=stop)


def test_bad_input_is_refused_by_name():
    robot = contikin.Robot.till_tendon_robot()
    with pytest.raises(ValueError, match="whole number of steps"):
        robot.simulate(1.0, 0.3, tensions_n=[0.0, 0.0, 0.0])
    # 900 001 samples of 13 backbone points: over the 10 million points a call returns, said
    # before anything is sampled or solved.
    with pytest.raises(ValueError, match="at most 769230 samples per call with 13 backbone points"):
        robot.simulate(900.0, 1e-3, tensions_n=lambda t: 1 / 0)
    with pytest.raises(ValueError, match=r"tensions_n: expected \(3,\), \(11, 3\)"):
        robot.simulate(1.0, 0.1, tensions_n=[0.0, 0.0])
    with pytest.raises(ValueError, match="returned at t = 0 s"):
        robot.simulate(1.0, 0.1, tensions_n=lambda t: [0.0])
    with pytest.raises(ValueError, match="the callable failed at t = 0 s"):
        robot.simulate(1.0, 0.1, tensions_n=lambda t: 1 / 0)
    with pytest.raises(ValueError, match="unknown field `gravity`"):
        robot.simulate(1.0, 0.1, tensions_n=[0.0] * 3, loads={"gravity": [0.0, 0.0, 1.0]})
    with pytest.raises(ValueError, match="alpha"):
        robot.simulate(1.0, 0.1, tensions_n=[0.0] * 3, alpha=-0.5)
    with pytest.raises(ValueError, match="dt_s"):
        robot.simulate(1.0, 0.0, tensions_n=[0.0] * 3)
    with pytest.raises(ValueError, match="tensions"):
        robot.simulate(1.0, 0.1, tensions_n=[-1.0, 0.0, 0.0])
    with pytest.raises(TypeError, match="exactly one of"):
        robot.simulate(1.0, 0.1)
    with pytest.raises(TypeError, match="booleans"):
        robot.simulate(1.0, 0.1, tensions_n=[True, False, False])
    with pytest.raises(ValueError, match="backbone"):
        contikin.Robot.paper().simulate(1.0, 0.1, tensions_n=[0.0] * 6)
    with pytest.raises(ValueError, match="unknown field `bending_torsion`, expected one of `bending_torsion_nmm2s`"):
        contikin.Robot(contikin.Robot.paper().segments, damping={"bending_torsion": 1.0})
    with pytest.raises(ValueError, match="drag_kg_per_m2"):
        contikin.Robot(contikin.Robot.paper().segments, damping={"drag_kg_per_m2": -1.0})


def test_damping_is_part_of_the_robot_file():
    robot = _damped_paper_robot()
    text = robot.to_toml()
    assert "[damping]" in text and "bending_torsion_nmm2s = 2000.0" in text
    assert contikin.Robot.from_toml(text).damping == robot.damping
    assert contikin.Robot.paper().damping is None
    with pytest.raises(ValueError, match="unknown field"):
        contikin.Robot.from_toml(text.replace("drag_kg_per_m2", "drag"))


def _moving_truth() -> contikin.Robot:
    """The paper's robot on the assumed spring and damping, tendons that stretch (EA 1e4 N),
    pulleys 4 % larger and servo zeros off: the closed loop's truth, now able to move."""
    paper = contikin.Robot.paper()
    built = paper.with_actuator_errors(1.04, [2.0, -3.0, 1.0, -1.5, 2.5, -1.0])
    segments = built.segments
    for s in segments:
        for t in s["tendons"]:
            t["stiffness_n"] = 1e4
    return contikin.Robot(segments, paper.convention, paper.coupling, backbone=contikin.assumed_paper_spring(),
                          damping=contikin.assumed_paper_damping())


def test_the_moving_simulated_robot_rings_and_reach_waits_for_rest():
    target = [100.0, -100.0, 230.0]
    gravity = {"gravity_mps2": [0.0, 0.0, -9.81]}
    still = contikin.SimulatedRobot(_moving_truth(), gravity, seed=1)
    moving = contikin.SimulatedRobot(_moving_truth(), gravity, seed=1, dynamics=True)
    assert "dynamics=True" in repr(moving)
    angles = [120.0, 75.0, 75.0, 100.0, 90.0, 80.0]
    for robot in (still, moving):
        robot.command(angles)
        robot.wait(0.02)
    # 20 ms after the command the moving robot is still on its way; the still one is there.
    assert np.linalg.norm(moving.true_tip_mm - still.true_tip_mm) > 10.0
    for robot in (still, moving):
        robot.wait(1.0)
    assert np.linalg.norm(moving.true_tip_mm - still.true_tip_mm) < 1e-3
    controller = contikin.TipController(contikin.Robot.paper(), jacobian="broyden")
    plant = contikin.SimulatedRobot(_moving_truth(), gravity, seed=1, dynamics=True)
    run = controller.reach(plant, target, tolerance_mm=0.3, rest_mm=0.3)
    assert run.status == "reached"
    assert np.linalg.norm(plant.true_tip_mm - target) < 0.5
    with pytest.raises(ValueError, match="whole number of milliseconds"):
        contikin.SimulatedRobot(_moving_truth(), gravity, dynamics=True, dt_s=1.5e-3)
    with pytest.raises(ValueError, match="rest_mm"):
        controller.reach(contikin.SimulatedRobot(_moving_truth(), gravity, dynamics=True), target, rest_mm=-1.0)

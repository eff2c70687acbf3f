"""Robot.statics: the load-aware Cosserat statics from Python, against the published C++
reference's numbers, the Rust answers row by row, and its own inputs' round trips."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import contikin

REFERENCE = Path(__file__).resolve().parents[2] / "crates/contikin/tests/data/tdcr_reference.csv"


def reference_cases():
    rows = [line.split(",") for line in REFERENCE.read_text().splitlines() if not line.startswith(("#", "tau1"))]
    return np.array(rows, dtype=float)


def test_tips_agree_with_the_published_reference():
    robot = contikin.Robot.tdcr_modeling()
    cases = reference_cases()
    loads = {"tip_force_n": cases[:, 6:9]}
    r = robot.statics(tensions_n=cases[:, :6], loads=loads, turn_loads=False)
    assert np.all(r.converged) and r.tip_mm.shape == (40, 3)
    tight = (cases[:, 9] == 1) & (cases[:, 10] < 1e-12)
    assert tight.sum() >= 20
    # Measured: the model as published within 2.3 um of every case the reference solved
    # tightly; with the tendons' turns loading the middle disk (the default), up to 1.7 mm off
    # where a tip force twists the rod.
    assert np.abs(r.tip_mm[tight] - cases[tight, 11:14]).max() < 5e-3
    balanced = robot.statics(tensions_n=cases[:, :6], loads=loads)
    assert np.all(balanced.converged)
    assert 0.1 < np.abs(balanced.tip_mm[tight] - cases[tight, 11:14]).max() < 3.0


def test_a_batch_is_the_rows_solved_one_by_one():
    robot = contikin.Robot.tdcr_modeling()
    tensions = np.array([[1.0, 0, 0, 0, 0.5, 0], [0, 2.0, 0, 1.0, 0, 0], [0, 0, 3.0, 0, 0, 0.2]])
    force = np.array([[0.05, 0, 0], [0, -0.1, 0], [0, 0, 0]])
    batch = robot.statics(tensions_n=tensions, loads={"tip_force_n": force})
    assert batch.backbone_mm.shape == (3, 2 * 12 + 1, 3) and batch.tip_rotation.shape == (3, 3, 3)
    for k in range(3):
        one = robot.statics(tensions_n=tensions[k], loads={"tip_force_n": force[k]})
        assert one.converged is True and isinstance(one.status, str)
        assert_allclose(one.tip_mm, batch.tip_mm[k], rtol=0, atol=1e-12)
        assert_allclose(one.backbone_mm[-1], one.tip_mm, atol=1e-12)
        rot = one.tip_rotation
        assert_allclose(rot @ rot.T, np.eye(3), atol=1e-9)


def test_displacements_and_servo_angles_reproduce_the_tensions():
    robot = contikin.Robot.tdcr_modeling()
    tensions = np.array([2.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    by_tension = robot.statics(tensions_n=tensions)
    commands = np.where(tensions > 0, by_tension.tendon_displacements_mm, by_tension.tendon_displacements_mm - 0.5)
    by_displacement = robot.statics(tendon_displacements_mm=commands)
    assert_allclose(by_displacement.tensions_n, tensions, atol=1e-6)
    assert_allclose(by_displacement.tip_mm, by_tension.tip_mm, atol=1e-6)
    # Servo angles are eq. (8) away from the displacements: 90 deg + d / 25.5 mm.
    angles = 90.0 + np.degrees(commands / 25.5)
    by_servo = robot.statics(servo_angles_deg=angles)
    assert_allclose(by_servo.tip_mm, by_displacement.tip_mm, atol=1e-9)


def test_gravity_sags_the_papers_robot_by_its_table_1_mass():
    spring = {"bending_stiffness_nmm2": 5e4, "torsional_stiffness_nmm2": 4e4, "axial_stiffness_n": 2e3, "shear_stiffness_n": 1e3}
    robot = contikin.Robot(contikin.Robot.paper().segments, backbone=spring)
    assert robot.backbone_description == spring
    level = robot.statics(tensions_n=np.zeros(6))
    assert_allclose(level.tip_mm, [0, 0, 310], atol=1e-9)
    # Lying along x with gravity across: 2 x 37.6 g sag it by about w L^4 / (8 EI) + the
    # outer segment's weight as a point load at its middle... a few cm.
    sideways = robot.statics(tensions_n=np.zeros(6), loads={"gravity_mps2": [-9.81, 0, 0]})
    assert sideways.converged
    q = 2 * 37.6e-3 * 9.81 / 310  # N/mm
    euler_bernoulli = q * 310**4 / (8 * 5e4)
    assert 0.8 * euler_bernoulli < -sideways.tip_mm[0] < 1.2 * euler_bernoulli


def test_bad_statics_calls_name_the_argument():
    robot = contikin.Robot.tdcr_modeling()
    with pytest.raises(TypeError, match="exactly one of tensions_n, tendon_displacements_mm and servo_angles_deg"):
        robot.statics()
    with pytest.raises(TypeError, match="exactly one of"):
        robot.statics(tensions_n=np.zeros(6), servo_angles_deg=np.full(6, 90.0))
    with pytest.raises(ValueError, match=r"tensions_n: expected shape \(6,\) or \(N, 6\), got \(5,\)"):
        robot.statics(tensions_n=np.zeros(5))
    with pytest.raises(ValueError, match="a tendon can only pull"):
        robot.statics(tensions_n=[-1.0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r'loads\["tip_force_n"\]: expected shape \(3,\) or \(2, 3\)'):
        robot.statics(tensions_n=np.zeros((2, 6)), loads={"tip_force_n": np.zeros((3, 3))})
    with pytest.raises(ValueError, match="servo_angles_deg: tendon 0: servo angle 200 deg is outside"):
        robot.statics(servo_angles_deg=[200.0, 90, 90, 90, 90, 90])
    with pytest.raises(ValueError, match="robot: segment 0: backbone: no backbone stiffness"):
        contikin.Robot.paper().statics(tensions_n=np.zeros(6))
    with pytest.raises(ValueError, match="backbone: unknown field `poisson_ration`.*did you mean `poisson_ratio`"):
        contikin.Robot(contikin.Robot.paper().segments, backbone={"youngs_modulus_mpa": 1.0, "poisson_ration": 0.3, "radius_mm": 1.0})


def test_inverse_statics_puts_the_loaded_tip_on_the_target():
    spring = contikin.assumed_paper_spring()
    robot = contikin.Robot(contikin.Robot.paper().segments, coupling="pass-through", backbone=spring)
    target = np.array([100.0, -100.0, 230.0])
    r = robot.inverse_statics(target, loads={"gravity_mps2": [0, 0, -9.81]})
    assert r.converged and r.residual_mm < 1e-3 and r.cc_miss_mm > 1.0
    # A fresh forward solve of the commands found lands on the target ...
    again = robot.statics(tendon_displacements_mm=r.tendon_displacements_mm, loads={"gravity_mps2": [0, 0, -9.81]})
    assert np.linalg.norm(again.tip_mm - target) < 2e-3
    # ... and the servo angles are eq. (8) of those commands.
    assert_allclose(r.servo_angles_deg, 90 + np.degrees(r.tendon_displacements_mm / 25.5), atol=1e-9)
    assert r.servo_angles_in_range
    # Every tendon holds the pretension, and in each segment one holds about it (the least
    # total tension for the segment's bend, up to the rule's smoothing of 0.014 N at most).
    assert r.tensions_n.min() >= 0.1 - 1e-12
    assert (r.tensions_n.reshape(2, 3).min(axis=1) - 0.1 < 0.014).all()
    assert r.cc_q.shape == (4,)
    with pytest.raises(ValueError, match="target_mm: target is .* mm from the nearest point the robot can reach"):
        robot.inverse_statics([0, 0, 400])
    with pytest.raises(ValueError, match=r"min_tension_n: must be within \[0, 1000\]"):
        robot.inverse_statics(target, min_tension_n=-1.0)


def test_inverse_statics_batches_and_paths_under_load():
    spring = contikin.assumed_paper_spring()
    robot = contikin.Robot(contikin.Robot.paper().segments, coupling="pass-through", backbone=spring)
    # Targets the robot reaches: tips of configurations along a line in configuration space.
    s = np.linspace(0.0, 1.0, 12)[:, None]
    q = np.array([0.5, 0.6, 2.0, 0.7]) + s * np.array([0.3, 0.0, 0.2, -0.1])
    targets = robot.position(q)
    gravity = [0.0, 0.0, -9.81]
    batch = robot.inverse_statics(targets, loads={"gravity_mps2": gravity})
    assert batch.tip_mm.shape == (12, 3) and batch.tensions_n.shape == (12, 6)
    assert batch.converged.all() and (batch.residual_mm < 1e-3).all()
    assert batch.cc_miss_mm.shape == (12,) and (batch.cc_miss_mm > 0.1).all()
    # The same targets as a path: each point from the one before, fewer iterations, the same
    # tips; the CC miss is not solved along a path.
    calls = []
    path = robot.solve_trajectory(targets, model="statics", loads={"gravity_mps2": gravity}, progress=lambda d, t: calls.append((d, t)))
    assert isinstance(path, contikin.InverseStaticsResult)
    assert path.converged.all() and path.cc_miss_mm is None
    assert_allclose(path.tip_mm, targets, atol=1e-3)
    assert path.iterations[1:].sum() < batch.iterations[1:].sum()
    assert calls == [(12, 12)]
    # Each row is the answer a single call gives.
    one = robot.inverse_statics(targets[3], loads={"gravity_mps2": gravity})
    assert_allclose(one.tip_mm, batch.tip_mm[3], atol=1e-12)
    assert_allclose(one.tensions_n, batch.tensions_n[3], atol=1e-12)
    with pytest.raises(ValueError, match="model: expected 'cc' or 'statics', got 'static'"):
        robot.solve_trajectory(targets, model="static")
    with pytest.raises(ValueError, match="q0: applies to model=\"cc\""):
        robot.solve_trajectory(targets, q0=[0.1, 0.1, 0.1, 0.1], model="statics")
    with pytest.raises(ValueError, match='loads: apply to model="statics"'):
        robot.solve_trajectory(targets, loads={"gravity_mps2": gravity})


def test_a_compliant_tendon_is_pulled_in_further_by_its_stretch():
    stiff = contikin.Robot.tdcr_modeling()
    segments = stiff.segments
    segments[0]["tendons"][0]["stiffness_n"] = 400.0  # N: EA of a soft tendon
    soft = contikin.Robot(segments, stiff.convention, stiff.coupling, backbone=stiff.backbone_description)
    assert soft.segments[0]["tendons"][0]["stiffness_n"] == 400.0
    assert "stiffness_n" not in soft.segments[0]["tendons"][1]
    a = stiff.statics(tensions_n=[4.0, 0, 0, 0, 0, 0])
    b = soft.statics(tensions_n=[4.0, 0, 0, 0, 0, 0])
    assert_allclose(a.tip_mm, b.tip_mm, atol=1e-12)          # the same shape ...
    path = 100.0 - a.tendon_displacements_mm[0]
    assert b.tendon_displacements_mm[0] - a.tendon_displacements_mm[0] == pytest.approx(path * 4.0 / 404.0, rel=1e-9)
    with pytest.raises(ValueError, match="stiffness_n"):
        segments[0]["tendons"][0]["stiffness_n"] = 0.0
        contikin.Robot(segments)


def test_a_tip_tool_weighs_as_a_tip_force():
    robot = contikin.Robot.tdcr_modeling()
    segments = robot.segments
    segments[1]["end_mass_g"] = 2.0  # a 2 g tool at the tip
    tooled = contikin.Robot(segments, robot.convention, robot.coupling, backbone=robot.backbone_description)
    assert tooled.segments[1]["end_mass_g"] == 2.0 and "end_mass_g" not in tooled.segments[0]
    a = tooled.statics(tensions_n=[2.0, 0, 0, 0, 0, 0], loads={"gravity_mps2": [0, 0, -9.81]})
    b = robot.statics(tensions_n=[2.0, 0, 0, 0, 0, 0], loads={"tip_force_n": [0, 0, -2e-3 * 9.81]})
    assert_allclose(a.tip_mm, b.tip_mm, atol=1e-9)
    assert "end_mass_g = 2.0" in tooled.to_toml()


def test_a_point_mass_along_a_segment_weighs_where_it_sits():
    robot = contikin.Robot.tdcr_modeling()
    segments = robot.segments
    segments[0]["point_masses"] = [{"at_mm": 100.0, "mass_g": 2.0}]  # at the first segment's end
    disked = contikin.Robot(segments, robot.convention, robot.coupling, backbone=robot.backbone_description)
    assert disked.segments[0]["point_masses"] == [{"at_mm": 100.0, "mass_g": 2.0}]
    assert "point_masses" not in disked.segments[1] and "at_mm = 100.0" in disked.to_toml()
    # 0.1 g there on the straight rod, gravity sideways: the cantilever's point load at
    # a = 100 of L = 200 mm, delta = F a^2 (3L - a) / (6 EI) + F a / GA at the tip.
    assert robot.backbone_description == {"youngs_modulus_mpa": 60e3, "poisson_ratio": 0.3, "radius_mm": 0.5}
    segments[0]["point_masses"] = [{"at_mm": 100.0, "mass_g": 0.1}]
    light = contikin.Robot(segments, robot.convention, robot.coupling, backbone=robot.backbone_description)
    ei = 60e3 * np.pi * 0.5**4 / 4
    ga = 60e3 / (2 * 1.3) * np.pi * 0.5**2
    f, a, length = 1e-4 * 9.81, 100.0, 200.0
    tip = light.statics(tensions_n=np.zeros(6), loads={"gravity_mps2": [-9.81, 0.0, 0.0]}).tip_mm
    assert_allclose(-tip[0], f * a * a * (3 * length - a) / (6 * ei) + f * a / ga, rtol=1e-4)
    segments = robot.segments
    segments[0]["point_masses"] = [{"at_mm": 150.0, "mass_g": 2.0}]
    with pytest.raises(ValueError, match="point_masses at_mm"):
        contikin.Robot(segments, robot.convention, robot.coupling, backbone=robot.backbone_description)


def test_rule1_a_nan_is_never_converged():
    """A 100 mm pull on the tdcr robot's first tendon, and a 10 N tip force under displacement
    control, gave NaN tips with converged=True and residual 0; `contikin statics` said
    "converged" and exited 0."""
    robot = contikin.Robot.tdcr_modeling()
    for kwargs in ({"tendon_displacements_mm": [100.0, 0, 0, 0, 0, 0]},
                   {"tendon_displacements_mm": [0.0] * 6, "loads": {"tip_force_n": [10.0, 0, 0]}}):
        r = robot.statics(**kwargs)
        finite = np.all(np.isfinite(r.tip_mm)) and np.isfinite(r.residual_n)
        assert finite or (r.status == "non-finite" and not r.converged), (kwargs, r)
        assert not r.converged or finite
    run = subprocess.run([sys.executable, "-m", "contikin.cli", "statics", "--displacements", "100", "0", "0", "0", "0", "0"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 1 and "did not converge (non-finite" in run.stderr, (run.stdout, run.stderr)
    assert "Traceback" not in run.stderr


def test_every_statics_answer_says_whether_it_is_stable():
    """Euler's load of a cantilever, 0.16 N for the reference robot's 200 mm NiTi rod
    (pi^2 EI / (4 L^2)): below it the straight column is stable, above it the answer is no
    answer ("unstable", with its first conjugate point); the elastica's branch against a side
    load is never handed back."""
    robot = contikin.Robot.tdcr_modeling()
    backbone = robot.backbone_description
    assert backbone is not None
    ei = backbone["youngs_modulus_mpa"] * np.pi * backbone["radius_mm"] ** 4 / 4  # E I, N mm^2
    euler = np.pi**2 * ei / (4 * 200.0**2)
    below = robot.statics(tensions_n=np.zeros(6), loads={"tip_force_n": [0, 0, -0.9 * euler]})
    above = robot.statics(tensions_n=np.zeros(6), loads={"tip_force_n": [0, 0, -1.1 * euler]})
    assert below.converged and below.stability == "stable" and np.isnan(below.conjugate_at_mm)
    assert not above.converged and above.status == "unstable" and above.stability == "unstable"
    assert 0 < above.conjugate_at_mm <= 200.0
    side = robot.statics(tensions_n=np.zeros((2, 6)), loads={"tip_force_n": [[0.5, 0, 0], [0.8, 0, 0]]})
    assert list(side.stability) == ["stable"] * 2 or side.status[1] == "unstable"
    assert side.converged[0] and side.tip_mm[0, 0] > 150.0
    held = robot.statics(tendon_displacements_mm=np.zeros(6), loads={"tip_force_n": [0.5, 0, 0]})
    assert held.converged and held.stability == "stable"


def test_inverse_statics_options_are_refused_by_the_core_with_their_range():
    robot = contikin.Robot.tdcr_modeling()
    with pytest.raises(ValueError, match=r"tolerance_mm: must be within \[2e-08, 2\], got 1e\+09"):
        robot.inverse_statics([40.0, 30.0, 170.0], tolerance_mm=1e9)
    with pytest.raises(ValueError, match=r"min_tension_n: must be within \[0, 1000\], got -1"):
        robot.solve_trajectory([[40.0, 30.0, 170.0]], model="statics", min_tension_n=-1.0)


def test_batches_longer_than_a_chunk_are_the_same_rows():
    """Rows are solved 4096 at a time and packed as they come (memory per row: its answer's
    numbers, not the solver's state); the rows on either side of a chunk's end are the rows
    solved alone."""
    robot = contikin.Robot.tdcr_modeling()
    rng = np.random.default_rng(2)
    tensions = np.zeros((5000, 6))
    picks = [0, 4095, 4096, 4999]
    tensions[picks] = rng.uniform(0.0, 3.0, (4, 6))
    batch = robot.statics(tensions_n=tensions)
    assert batch.all_converged and batch.backbone_mm.shape == (5000, 25, 3)
    for k in picks:
        one = robot.statics(tensions_n=tensions[k])
        np.testing.assert_array_equal(batch.tip_mm[k], one.tip_mm)
        np.testing.assert_array_equal(batch.backbone_mm[k], one.backbone_mm)
        np.testing.assert_array_equal(batch.tensions_n[k], one.tensions_n)


def test_a_long_batch_stops_on_ctrl_c():
    """Ctrl-C between chunks stops a batch (the chunk loop runs on the main thread, where
    Python delivers signals)."""
    code = ("import sys, numpy as np, contikin\n"
            "robot = contikin.Robot.tdcr_modeling()\n"
            "print('started', file=sys.stderr, flush=True)\n"
            "robot.statics(tensions_n=np.zeros((400000, 6)))\n"
            "print('finished', file=sys.stderr, flush=True)\n")
    with subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True) as p:
        assert p.stderr is not None
        assert p.stderr.readline().strip() == "started"
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        # The whole batch takes about 85 s on this machine; stopped, it ends within a chunk
        # (about 0.4 s). A run that has to finish first would overrun this wait.
        p.wait(timeout=30)
        rest = p.stderr.read()
    assert "KeyboardInterrupt" in rest and "finished" not in rest, rest

"""Tendon friction from Python: the capstan law's closed form, the history that `previous=` and
`hysteresis` carry, the loop a back-and-forth path traces, and clear errors."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

import contikin

# A 100 mm NiTi rod (E = 60 GPa, r = 0.5 mm): EI = E * pi r^4 / 4 (N mm^2).
E_MPA, ROD_MM = 60e3, 0.5
EI = E_MPA * math.pi * ROD_MM**4 / 4


def one_segment(mu):
    robot = contikin.Robot(
        segments=[{"length_mm": 100.0, "tendon_radius_mm": 8.0, "bend_limit_rad": math.pi,
                   "hole_angles_rad": [math.pi / 2, 7 * math.pi / 6, 11 * math.pi / 6]}],
        convention="torsion-free",
        backbone={"youngs_modulus_mpa": E_MPA, "poisson_ratio": 0.3, "radius_mm": ROD_MM},
    )
    return robot.with_friction(mu)


@pytest.mark.parametrize("mu", [0.1, 0.4])
def test_a_pulled_tendon_follows_the_capstan_law(mu):
    tension = 2.0
    r = one_segment(mu).statics(tensions_n=[tension, 0.0, 0.0])
    assert r.converged
    # psi(L) = ln(1 + mu tau r L / EI) / mu, and the tension where it is tied tau e^(-mu psi).
    wrap = math.log(1 + mu * tension * 8.0 * 100.0 / EI) / mu
    assert abs(r.wrap_angles_rad[0] - wrap) < 2e-4
    assert_allclose(r.distal_tensions_n[0], tension * math.exp(-mu * r.wrap_angles_rad[0]), rtol=1e-9)
    angle = math.atan2(r.tip_rotation[1, 2], r.tip_rotation[2, 2])
    assert abs(angle - wrap) < 2e-4
    plain = one_segment(0.0).statics(tensions_n=[tension, 0.0, 0.0])
    assert plain.wrap_angles_rad is None
    assert_allclose(plain.distal_tensions_n, plain.tensions_n)


def cycle_mm():
    """Tendon 0 of the tdcr-modeling robot pulled in to 4 mm and let back out, the other two of
    its segment let out by half that and 0.3 mm more (slack)."""
    d = np.concatenate([np.linspace(0.0, 4.0, 9), np.linspace(3.5, 0.0, 8)])
    commands = np.zeros((len(d), 6))
    commands[:, 0] = d
    commands[:, 1:3] = -(d[:, None] / 2 + 0.3)
    return commands


def test_hysteresis_is_statics_row_by_row_from_the_previous_row():
    robot = contikin.Robot.tdcr_modeling().with_friction(0.2)
    commands = cycle_mm()
    path = robot.hysteresis(tendon_displacements_mm=commands)
    assert np.all(path.converged) and path.tip_mm.shape == (len(commands), 3)
    last = None
    for i, row in enumerate(commands):
        one = robot.statics(tendon_displacements_mm=row, previous=last)
        assert_allclose(one.tip_mm, path.tip_mm[i], atol=1e-6)
        assert_allclose(one.tensions_n, path.tensions_n[i], atol=1e-6)
        last = one


def test_a_displacement_cycle_traces_a_loop_that_friction_opens():
    commands = cycle_mm()
    widths = []
    for mu in [0.0, 0.1, 0.3]:
        path = contikin.Robot.tdcr_modeling().with_friction(mu).hysteresis(tendon_displacements_mm=commands)
        assert np.all(path.converged)
        up, down = path.tensions_n[1:8, 0], path.tensions_n[15:8:-1, 0]
        assert_allclose(commands[1:8, 0], commands[15:8:-1, 0])
        # The servo must pull harder on the way in than it holds on the way out.
        widths.append(float(np.max(up - down)))
    assert abs(widths[0]) < 1e-6, widths
    assert 0 < widths[1] < widths[2], widths


def test_previous_rows_and_robots_must_match():
    robot = contikin.Robot.tdcr_modeling().with_friction(0.2)
    two = robot.statics(tensions_n=[[1.0, 0, 0, 0, 0, 0], [2.0, 0, 0, 0, 0, 0]])
    with pytest.raises(ValueError, match="previous"):
        robot.statics(tensions_n=[[1.0, 0, 0, 0, 0, 0]] * 3, previous=two)
    per_row = robot.statics(tensions_n=[[0.5, 0, 0, 0, 0, 0], [1.5, 0, 0, 0, 0, 0]], previous=two)
    first = robot.statics(tensions_n=[0.5, 0, 0, 0, 0, 0], previous=robot.statics(tensions_n=[1.0, 0, 0, 0, 0, 0]))
    assert_allclose(per_row.tip_mm[0], first.tip_mm, atol=1e-9)
    with pytest.raises(ValueError, match="previous"):
        one_segment(0.2).statics(tensions_n=[1.0, 0, 0], previous=first)
    with pytest.raises(ValueError, match="previous"):
        robot.hysteresis(tensions_n=[[1.0, 0, 0, 0, 0, 0]], previous=two)
    assert "reversal" in repr(first.friction_history)


def test_friction_coefficients_are_checked_and_kept_in_robot_files():
    robot = contikin.Robot.tdcr_modeling()
    with pytest.raises(ValueError, match="friction_coefficient"):
        robot.with_friction(2.5)
    with pytest.raises(ValueError, match="friction_coefficient"):
        robot.with_friction(-0.1)
    with pytest.raises(ValueError, match="6 values"):
        robot.with_friction([0.1, 0.2])
    with pytest.raises(TypeError, match="friction_coefficient"):
        robot.with_friction(True)
    mixed = robot.with_friction([0.1, 0.2, 0.3, 0.0, 0.0, 0.05])
    text = mixed.to_toml()
    assert "friction_coefficient = 0.2" in text
    again = contikin.Robot.from_toml(text)
    row = [1.0, 0, 2.0, 0, 0.5, 0]
    assert_allclose(again.statics(tensions_n=row).tip_mm, mixed.statics(tensions_n=row).tip_mm, atol=1e-12)
    with pytest.raises(ValueError, match="friction"):
        mixed.simulate(0.1, 0.05, tensions_n=np.zeros((3, 6)))


def test_the_hysteresis_picture_draws_both_branches(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from contikin import plot

    commands = cycle_mm()
    path = contikin.Robot.tdcr_modeling().with_friction(0.3).hysteresis(tendon_displacements_mm=commands)
    fig = plot.hysteresis(path, commands, label="tendon 0 pulled in (mm)")
    ax = fig.axes[0]
    labels = [line.get_label() for line in ax.get_lines()]
    assert "loading (command rising)" in labels and "unloading (command falling)" in labels
    plot.save(ax, tmp_path / "loop.png")
    assert (tmp_path / "loop.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="command"):
        plot.hysteresis(path, commands[:3])


def test_inverse_statics_from_the_previous_state_lands_on_target_after_an_overshoot():
    """Compensation: a target approached from rest and after an overshoot (tendon 0 pulled to
    3 N first). The commands inverse_statics(previous=) gives depend on the way of approach,
    and held from their start on the friction model they put the tip on the target; the
    commands that assume a pull from rest, sent after the overshoot, miss by millimetres."""
    robot = contikin.Robot.tdcr_modeling().with_friction(0.3)
    pre = [0.1] * 5
    target = robot.statics(tensions_n=[2.0, *pre]).tip_mm
    beyond = robot.statics(tensions_n=[3.0, *pre])
    from_rest = robot.inverse_statics(target, min_tension_n=0.1)
    after = robot.inverse_statics(target, min_tension_n=0.1, previous=beyond)
    assert from_rest.converged and after.converged
    assert np.abs(after.tensions_n - from_rest.tensions_n).max() > 0.1
    held = robot.statics(tensions_n=after.tensions_n, previous=beyond)
    assert np.linalg.norm(held.tip_mm - target) < 2e-3
    naive = robot.statics(tensions_n=from_rest.tensions_n, previous=beyond)
    miss = float(np.linalg.norm(naive.tip_mm - target))
    assert miss > 2.0, miss
    # An InverseStaticsResult carries its history on, like a StaticsResult. (From there the
    # same target has other answers: with friction a band of tensions holds one shape.)
    again = robot.inverse_statics(target, min_tension_n=0.1, previous=after)
    assert again.converged
    assert np.linalg.norm(robot.statics(tensions_n=again.tensions_n, previous=after).tip_mm - target) < 2e-3


def test_a_statics_trajectory_with_friction_lands_where_its_tensions_take_the_robot():
    """Along a path with friction, each point's answer starts from the one before: replaying
    the answers' tensions in order (hysteresis, from rest) puts the tip on every point the
    trajectory calls converged. 18 out-and-back lines of 11 points (mu 0.1 to 0.3, tendon 1
    from 1 N to 2, 2.5 or 3 N and back, tendon 3 at 0.1 or 0.8 N): at least 120 of the 198
    points converge (132 to 143 measured, as the reversals' placement moves in its last
    digits; 95 before the stick map in the pulls and the exact placement of reversals)."""
    converged_points = 0
    for mu in [0.1, 0.2, 0.3]:
        robot = contikin.Robot.tdcr_modeling().with_friction(mu)
        for far in [2.0, 2.5, 3.0]:
            for third in [0.1, 0.8]:
                pre = [0.1, 0.1, third, 0.1, 0.1]
                a = robot.statics(tensions_n=[1.0, *pre]).tip_mm
                b = robot.statics(tensions_n=[far, *pre]).tip_mm
                out = [a + (b - a) * s for s in np.linspace(0, 1, 6)]
                points = np.vstack(out + [b + (a - b) * s for s in np.linspace(0.2, 1, 5)])
                path = robot.solve_trajectory(points, model="statics", min_tension_n=0.1)
                converged = np.asarray(path.converged)
                converged_points += int(converged.sum())
                replay = robot.hysteresis(tensions_n=path.tensions_n)
                assert np.all(replay.converged)
                miss = np.linalg.norm(replay.tip_mm - points, axis=1)
                assert np.all(miss[converged] < 2e-3), (mu, far, third, miss)
    assert converged_points >= 120, converged_points


def _back_and_forth_deg(robot, rows):
    """Servo angles (rows, 6) that bend both segments back and forth, each at its own pace."""
    t = np.arange(float(rows))
    q = np.stack([np.full_like(t, 0.6), 0.6 + 0.5 * np.sin(2 * np.pi * t / 16),
                  np.full_like(t, 2.2), 0.6 + 0.5 * np.sin(2 * np.pi * t / 12 + 1)], axis=1)
    return robot.servo_angles(q)


def test_calibration_recovers_the_friction_coefficient_from_back_and_forth_motion():
    truth = contikin.Robot.tdcr_modeling().with_friction(0.2)
    nominal = contikin.Robot.tdcr_modeling()
    angles = _back_and_forth_deg(truth, 24)
    path = truth.hysteresis(servo_angles_deg=angles)
    assert np.all(path.converged)
    rng = np.random.default_rng(5)
    tips = path.tip_mm + rng.normal(0.0, 0.1, path.tip_mm.shape)
    fit = contikin.calibrate(nominal, angles, tips, fit=["friction_coefficient"], model="statics", holdout=0.25)
    mu, std = float(fit.values["friction_coefficient"]), float(fit.std["friction_coefficient"])
    assert fit.converged and fit.warnings == [], (fit.status, fit.warnings)
    assert abs(mu - 0.2) <= 3 * std and std < 0.02, (mu, std)
    assert fit.rms_mm < 0.25 < fit.rms_mm_before, (fit.rms_mm, fit.rms_mm_before)
    assert all(t["friction_coefficient"] == pytest.approx(mu) for s in fit.robot.segments for t in s["tendons"])
    # The calibrated robot driven along the same path lands on the noiseless tips, where the
    # frictionless one misses by millimetres.
    again = fit.robot.hysteresis(servo_angles_deg=angles).tip_mm
    before = nominal.hysteresis(servo_angles_deg=angles).tip_mm
    assert np.max(np.linalg.norm(again - path.tip_mm, axis=1)) < 0.1
    assert np.max(np.linalg.norm(before - path.tip_mm, axis=1)) > 1.5


def test_a_friction_fit_without_a_reversal_warns_and_needs_the_statics():
    truth = contikin.Robot.tdcr_modeling().with_friction(0.2)
    q = np.array([[0.6, 0.1 + 0.1 * k, 2.2, 0.3] for k in range(8)])
    angles = truth.servo_angles(q)
    tips = truth.hysteresis(servo_angles_deg=angles).tip_mm
    fit = contikin.calibrate(contikin.Robot.tdcr_modeling(), angles, tips, fit=["friction_coefficient"],
                             model="statics", max_iterations=2)
    assert any("no servo reverses" in w for w in fit.warnings), fit.warnings
    with pytest.raises(ValueError, match="friction_coefficient"):
        contikin.calibrate(contikin.Robot.tdcr_modeling(), angles, tips, fit=["friction_coefficient"])


def test_the_friction_coefficient_is_identified_on_the_simulated_robot_through_its_servo_bytes():
    """The simulated robot (the true robot's friction history kept from one period to the
    next, its servos ramping, pulses quantised by the board) driven back and forth, its
    sensor read with 0.1 mm of noise: calibrate finds mu = 0.2 within 3 reported deviations."""
    truth = contikin.Robot.tdcr_modeling().with_friction(0.2)
    angles = _back_and_forth_deg(truth, 24)
    sim = contikin.SimulatedRobot(truth, sensor_noise_mm=0.1, seed=3)
    tips = []
    for row in angles:
        sim.command(row)
        for _ in range(5):
            sim.wait(0.02)
        tips.append(sim.measure()[1])
    fit = contikin.calibrate(contikin.Robot.tdcr_modeling(), angles, np.array(tips),
                             fit=["friction_coefficient"], model="statics", holdout=0.25)
    mu, std = float(fit.values["friction_coefficient"]), float(fit.std["friction_coefficient"])
    assert fit.converged and fit.warnings == [], (fit.status, fit.warnings)
    assert abs(mu - 0.2) <= 3 * std and std < 0.02, (mu, std)
    assert fit.holdout_rms_mm < 0.25, fit.holdout_rms_mm


def test_the_simulated_robot_rubs_with_the_true_robots_friction_unless_told_not_to():
    """friction=False is the frictionless true robot exactly (same commands, same seed);
    with friction, a servo angle reached after an overshoot leaves the tip elsewhere than the
    frictionless robot does; the moving plant refuses friction by name unless it is off."""
    truth = contikin.Robot.tdcr_modeling().with_friction(0.3)
    angles = _back_and_forth_deg(truth, 12)

    def drive(robot, **options):
        sim = contikin.SimulatedRobot(robot, sensor_noise_mm=0.1, seed=4, **options)
        tips = []
        for row in angles:
            sim.command(row)
            sim.wait(0.2)
            tips.append(sim.true_tip_mm)
        return np.array(tips)

    free = drive(contikin.Robot.tdcr_modeling())
    assert_allclose(drive(truth, friction=False), free, atol=1e-12)
    rubbing = drive(truth)
    assert np.max(np.linalg.norm(rubbing - free, axis=1)) > 0.01
    with pytest.raises(ValueError, match="friction"):
        contikin.SimulatedRobot(truth, dynamics=True)
    contikin.SimulatedRobot(truth, dynamics=True, friction=False)

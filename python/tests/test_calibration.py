"""contikin.calibrate and `contikin calibrate`: synthetic data from a robot whose parameters are
known, measured with noise, through a tracker pose, with a few gross outliers."""

import subprocess
import sys

import numpy as np
import pytest

import contikin

OFFSETS_DEG = np.array([2.0, -3.0, 1.0, -1.5, 2.5, -1.0])  # zero sum per segment (see below)
PULLEY_MM = 25.5 * 1.04
LENGTHS_MM = np.array([157.0, 153.5])


def _truth() -> contikin.Robot:
    """The paper's robot with 4 % larger pulleys, servo offsets, and lengths off by mm."""
    segments = contikin.Robot.paper().segments
    k = 0
    for s, length in zip(segments, LENGTHS_MM):
        s["length_mm"] = float(length)
        for t in s["tendons"]:
            t["actuator"]["pulley_radius_mm"] = PULLEY_MM
            t["actuator"]["neutral_deg"] = 90.0 - OFFSETS_DEG[k]
            k += 1
    return contikin.Robot(segments)


def _data(count: int, sigma: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    truth = _truth()
    angles = 60.0 + 60.0 * rng.random((count, 6))
    tips = truth.position(truth.config_from_servo_angles(angles))
    rotation_vector = np.array([0.02, -0.03, 0.05])
    shift = np.array([5.0, -3.0, 10.0])
    theta = np.linalg.norm(rotation_vector)
    k = rotation_vector / theta
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    rotation = np.eye(3) + np.sin(theta) * kx + (1 - np.cos(theta)) * kx @ kx
    measured = tips @ rotation.T + shift + rng.normal(0.0, sigma, tips.shape)
    return angles, measured, rotation, shift


def test_a_perturbed_robot_is_recovered_and_its_outliers_flagged():
    sigma = 0.1
    angles, tips, rotation, shift = _data(500, sigma, seed=3)
    gross = [17, 123, 250, 333, 480]
    tips[gross] += [20.0, -20.0, 10.0]
    tips[40, 1] = np.nan  # a missing measurement: skipped and counted
    fit = contikin.calibrate(contikin.Robot.paper(), angles, tips,
                             fit=["servo_offset_deg", "pulley_radius_mm", "length_mm", "base_pose"],
                             holdout=0.2, loss="soft_l1", loss_scale_mm=0.3)
    for name, truth in (("servo_offset_deg", OFFSETS_DEG), ("pulley_radius_mm", PULLEY_MM), ("length_mm", LENGTHS_MM)):
        assert np.all(np.abs(fit.values[name] - truth) <= 3 * fit.std[name]), (name, fit.values[name], fit.std[name])
    np.testing.assert_allclose(fit.base_pose[:3, :3], rotation, atol=3e-3)
    np.testing.assert_allclose(fit.base_pose[:3, 3], shift, atol=0.5)
    # The pose's 6 parameters, shaped as their sigmas: the rotation vector (Rodrigues) and the
    # translation of base_pose.
    pose = fit.values["base_pose"]
    assert pose.shape == fit.std["base_pose"].shape == fit.nominal["base_pose"].shape == (6,)
    w, angle = pose[:3], np.linalg.norm(pose[:3])
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / angle
    np.testing.assert_allclose(np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k, fit.base_pose[:3, :3], atol=1e-12)
    np.testing.assert_allclose(pose[3:], fit.base_pose[:3, 3], atol=1e-12)
    noise_rms = sigma * np.sqrt(3)
    assert abs(fit.holdout_rms_mm - noise_rms) < 0.2 * noise_rms
    assert fit.rms_mm_before > 5.0
    assert sorted(fit.outliers.tolist()) == gross
    assert fit.skipped == 1 and np.isnan(fit.residuals_mm[40]).all()
    # A segment's three offsets together move its tendons alike: the model cannot see that
    # common part, and says so.
    assert any(w.startswith("servo_offset_deg[0], servo_offset_deg[1], servo_offset_deg[2] move") for w in fit.warnings)
    assert fit.robot.segments[0]["tendons"][0]["actuator"]["pulley_radius_mm"] == pytest.approx(PULLEY_MM, abs=0.05)


def test_a_pulley_whose_servo_never_moved_is_not_given_a_value():
    angles, tips, _, _ = _data(60, 0.0, seed=5)
    angles[:, 2] = 90.0
    truth = _truth()
    tips = truth.position(truth.config_from_servo_angles(angles))
    fit = contikin.calibrate(contikin.Robot.paper(), angles, tips, fit=["pulley_radius_mm/tendon"])
    assert np.isinf(fit.std["pulley_radius_mm/tendon"][2])
    assert fit.values["pulley_radius_mm/tendon"][2] == 25.5
    assert any(w.startswith("pulley_radius_mm/tendon[2] has no effect") for w in fit.warnings)


def test_bad_calibration_input_is_a_clear_error():
    robot = contikin.Robot.paper()
    angles, tips, _, _ = _data(20, 0.0, seed=1)
    with pytest.raises(ValueError, match="fit: calibration parameter group: expected .*'servo_offset_deg'.* got 'servo_ofset_deg'"):
        contikin.calibrate(robot, angles, tips, fit=["servo_ofset_deg"])
    with pytest.raises(ValueError, match="calibrating 12 parameters needs at least 6 distinct samples"):
        contikin.calibrate(robot, angles[:3], tips[:3], fit=["servo_offset_deg", "base_pose"])
    with pytest.raises(ValueError, match="tips_mm: 19 rows for 20 rows of servo angles"):
        contikin.calibrate(robot, angles, tips[:19])
    with pytest.raises(ValueError, match="servo_angles_deg: expected shape \\(M, 6\\)"):
        contikin.calibrate(robot, angles[:, :5], tips)
    with pytest.raises(ValueError, match="model: expected 'cc' or 'statics', got 'static'"):
        contikin.calibrate(robot, angles, tips, model="static")
    with pytest.raises(ValueError, match='bending_stiffness.* is a parameter of a model with a backbone'):
        contikin.calibrate(robot, angles, tips, fit=["bending_stiffness"])
    with pytest.raises(ValueError, match="segment 0: backbone: .*bending_stiffness_nmm2"):
        contikin.calibrate(robot, angles, tips, fit=["bending_stiffness"], model="statics")
    with pytest.raises(ValueError, match='loads: unknown field `gravity`, expected one of .*`gravity_mps2`'):
        contikin.calibrate(robot, angles, tips, model="statics", loads={"gravity": [0, 0, -9.81]})
    with pytest.raises(ValueError, match="loss: loss: expected 'linear', 'huber' or 'soft_l1', got 'cauchy'"):
        contikin.calibrate(robot, angles, tips, loss="cauchy")


def test_the_command_line_reads_a_tracker_csv_and_writes_the_calibrated_robot(tmp_path):
    angles, tips, _, _ = _data(200, 0.05, seed=9)
    data = tmp_path / "samples.csv"
    header = [f"servo{i + 1}_deg" for i in range(6)] + ["x_mm", "y_mm", "z_mm", "note"]
    rows = [",".join(header)] + [",".join(f"{v:.6f}" for v in np.concatenate([a, t])) + ",ok" for a, t in zip(angles, tips)]
    rows[5] = rows[5].replace(rows[5].split(",")[7], "")  # an empty cell: that row is skipped
    data.write_text("\n".join(rows) + "\n")
    out = tmp_path / "calibrated.toml"
    run = subprocess.run([sys.executable, "-m", "contikin.cli", "calibrate", str(data), "--fit", "servo_offset_deg",
                          "pulley_radius_mm", "length_mm", "base_pose", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "1 skipped" in run.stdout and "pulley_radius_mm " in run.stdout and "base_pose[5]" in run.stdout
    calibrated = contikin.Robot.from_toml(out.read_text())
    assert calibrated.segments[0]["tendons"][0]["actuator"]["pulley_radius_mm"] == pytest.approx(PULLEY_MM, abs=0.05)
    bad = subprocess.run([sys.executable, "-m", "contikin.cli", "calibrate", str(data), "--fit", "lengths"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "invalid choice: 'lengths'" in bad.stderr and "Traceback" not in bad.stderr
    data.write_text("servo1_deg,x_mm\n1,2\n")
    missing = subprocess.run([sys.executable, "-m", "contikin.cli", "calibrate", str(data)], capture_output=True, text=True,
                             timeout=300)
    assert missing.returncode == 2 and "missing column(s) servo2_deg" in missing.stderr


def test_the_calibration_picture_shows_errors_before_and_after_and_the_parameters(tmp_path):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    from contikin import plot

    angles, tips, _, _ = _data(300, 0.1, seed=4)
    tips[[10, 200]] += 15.0
    fit = contikin.calibrate(contikin.Robot.paper(), angles, tips,
                             fit=["servo_offset_deg", "pulley_radius_mm", "length_mm", "base_pose"], holdout=0.1)
    assert fit.rms_mm < 0.2
    figure = plot.calibration(fit, tips)
    errors, arrows, table = figure.axes
    labels = [t.get_text() for t in errors.get_legend().get_texts()]
    assert labels[0].startswith("nominal (RMS") and labels[1].startswith("calibrated (RMS")
    assert "held out" in labels[2] and labels[3] == "outliers"
    assert errors.get_ylabel() == "tip error (mm)"
    cells = table.tables[0].get_celld()
    assert cells[(0, 0)].get_text().get_text() == "parameter"
    assert cells[(7, 0)].get_text().get_text() == "pulley_radius_mm"
    assert float(cells[(7, 2)].get_text().get_text()) == pytest.approx(fit.values["pulley_radius_mm"], rel=1e-4)
    path = tmp_path / "calibration.png"
    figure.savefig(path)
    assert path.stat().st_size > 10_000


def test_the_load_aware_model_recovers_the_spring_stiffness_under_gravity():
    spring = contikin.assumed_paper_spring()
    nominal = contikin.Robot(contikin.Robot.paper().segments, backbone=spring)
    segments = nominal.segments
    segments[0]["backbone"] = dict(spring, bending_stiffness_nmm2=6e4)
    segments[1]["backbone"] = dict(spring, bending_stiffness_nmm2=4.5e4)
    truth = contikin.Robot(segments, backbone=spring)
    rng = np.random.default_rng(8)
    angles = 75 + 30 * rng.random((60, 6))
    gravity = [0.0, 0.0, -9.81]
    tips = truth.statics(servo_angles_deg=angles, loads={"gravity_mps2": gravity}).tip_mm + rng.normal(0, 0.05, (60, 3))
    fit = contikin.calibrate(nominal, angles, tips, fit=["bending_stiffness"], model="statics",
                             loads={"gravity_mps2": gravity})
    assert np.all(np.abs(fit.values["bending_stiffness"] - [6e4, 4.5e4]) <= 3 * fit.std["bending_stiffness"])
    assert fit.rms_mm < 0.1 < fit.rms_mm_before
    assert fit.robot.segments[0]["backbone"]["bending_stiffness_nmm2"] == pytest.approx(fit.values["bending_stiffness"][0])


def test_progress_is_reported_and_an_error_in_it_stops_the_fit():
    angles, tips, _, _ = _data(50, 0.05, seed=12)
    seen = []
    fit = contikin.calibrate(contikin.Robot.paper(), angles, tips, fit=["pulley_radius_mm"],
                             progress=lambda i, rms: seen.append((i, rms)))
    assert [i for i, _ in seen] == list(range(len(seen))) and len(seen) >= fit.iterations
    assert seen[0][1] == pytest.approx(fit.rms_mm_before)

    def stop(i: int, rms: float) -> None:
        if i == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        contikin.calibrate(contikin.Robot.paper(), angles, tips, fit=["pulley_radius_mm"], progress=stop)


def _write_samples(path, angles, tips, bom=False):
    header = [f"servo{i + 1}_deg" for i in range(6)] + ["x_mm", "y_mm", "z_mm"]
    rows = [",".join(header)] + [",".join(f"{v:.6f}" for v in np.concatenate([a, t])) for a, t in zip(angles, tips)]
    path.write_text(("\ufeff" if bom else "") + "\n".join(rows) + "\n", encoding="utf-8")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "contikin.cli", "calibrate", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


def test_rule2_a_fit_in_the_wrong_unit_is_not_converged_and_writes_no_robot_file(tmp_path):
    angles, tips, _, _ = _data(60, 0.1, seed=4)
    fit = contikin.calibrate(contikin.Robot.paper(), angles, tips / 1000.0)
    assert fit.status == "poor-fit" and not fit.converged
    assert any("metres, not mm" in w for w in fit.warnings), fit.warnings
    data, out, picture = tmp_path / "metres.csv", tmp_path / "calibrated.toml", tmp_path / "calibration.png"
    _write_samples(data, angles, tips / 1000.0)
    run = _cli(data, "--out", out)
    assert run.returncode == 1 and "did not converge (poor-fit)" in run.stderr and "Traceback" not in run.stderr
    assert not out.exists() and not picture.exists()
    # A fit that fails before the end leaves no empty file behind either.
    failed = _cli(data, "--fit", "servo_offset_deg", "base_pose", "--holdout", "0.9", "--out", out)
    assert failed.returncode != 0 and not out.exists(), failed.stderr


def test_rule2_the_tracker_file_is_read_strictly(tmp_path):
    angles, tips, _, _ = _data(40, 0.05, seed=5)
    data = tmp_path / "samples.csv"
    _write_samples(data, angles, tips, bom=True)
    run = _cli(data, "--fit", "pulley_radius_mm", "base_pose")
    assert run.returncode == 0, run.stderr  # a byte-order mark is not part of the header
    text = data.read_text(encoding="utf-8-sig").splitlines()
    data.write_text("\n".join([text[0] + ",x_mm"] + [r + ",1" for r in text[1:]]) + "\n")
    assert "x_mm given twice" in _cli(data).stderr
    data.write_text("\n".join([text[0] + ",servo7_deg"] + [r + ",90" for r in text[1:]]) + "\n")
    assert "servo7_deg beyond the robot's 6 servos" in _cli(data).stderr
    data.write_text("\n".join(text[:3] + [text[3].rsplit(",", 1)[0]] + text[4:]) + "\n")
    assert "line 4 has 8 cells, the header 9" in _cli(data).stderr
    assert "unknown file type '.json'" in _cli(data, "--out", tmp_path / "x.json").stderr


def test_the_readmes_calibration_command_runs_on_the_shipped_samples(tmp_path):
    """examples/calibration_samples.csv: pulleys 26.52 mm, lengths 157 and 153.5 mm, 0.1 mm noise."""
    from pathlib import Path

    samples = Path(__file__).resolve().parents[2] / "examples/calibration_samples.csv"
    out = tmp_path / "calibrated.toml"
    run = _cli(samples, "--fit", "servo_offset_deg", "pulley_radius_mm", "length_mm", "base_pose",
               "--holdout", "0.2", "--out", out)
    assert run.returncode == 0, run.stderr
    assert "status: converged" in run.stdout
    robot = contikin.Robot.from_toml(out.read_text())
    assert robot.segments[0]["tendons"][0]["actuator"]["pulley_radius_mm"] == pytest.approx(26.52, abs=0.05)
    assert [s["length_mm"] for s in robot.segments] == pytest.approx([157.0, 153.5], abs=0.5)

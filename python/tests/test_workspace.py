"""Workspace maps (contikin.workspace) against closed forms and independent solves."""

import math

import numpy as np
import pytest

import contikin
from contikin.workspace_map import summarize, unit_samples, voxel_indices, voxels


def one_segment(length_mm: float = 100.0, bend_limit_rad: float = 2.0, **kw) -> contikin.Robot:
    holes = [math.pi / 2, math.pi / 2 + 2 * math.pi / 3, math.pi / 2 + 4 * math.pi / 3]
    return contikin.Robot([{"length_mm": length_mm, "tendon_radius_mm": 8.0, "bend_limit_rad": bend_limit_rad,
                            "hole_angles_rad": holes}], **kw)


def test_one_segment_cc_tips_lie_on_the_arcs_closed_form_surface():
    # A constant-curvature arc of length L bent by theta ends at distance L sin(a)/a from the
    # base, at the polar angle a = theta/2 from the axis: a surface of revolution over
    # a in [0, theta_max / 2], independent of the robot's forward kinematics code.
    robot = one_segment(100.0, 2.0)
    ws = contikin.workspace(robot, 20_000, seed=3)
    tip = ws.tip_mm
    distance = np.linalg.norm(tip, axis=1)
    polar = np.arccos(np.clip(tip[:, 2] / distance, -1.0, 1.0))
    expected = np.where(polar > 1e-9, 100.0 * np.sin(polar) / np.where(polar > 1e-9, polar, 1.0), 100.0)
    assert np.abs(distance - expected).max() < 1e-9
    assert polar.max() <= 1.0 + 1e-12
    # The samples cover the whole surface: its rim and every azimuth.
    assert polar.max() > 0.995
    azimuth = np.arctan2(tip[:, 1], tip[:, 0])
    counts = np.histogram(azimuth[polar > 0.1], bins=12, range=(-math.pi, math.pi))[0]
    assert counts.min() > 0.6 * counts.mean()
    assert ws.reached.all() and ws.summary()["reachable_share"] == 1.0


def test_the_reachable_volume_counts_each_occupied_voxel_once():
    # Tips jittered inside the cells of a 10 x 10 x 10 block of 5 mm voxels, 4 per cell:
    # exactly 1000 voxels, each seen 4 times (coverage 1).
    rng = np.random.default_rng(0)
    cells = np.stack(np.meshgrid(*[np.arange(-5, 5)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    tips = (np.repeat(cells, 4, axis=0) + rng.uniform(0.01, 0.99, (4000, 3))) * 5.0
    keys, counts = voxels(tips, 5.0)
    assert len(keys) == 1000 and (counts == 4).all()
    assert np.array_equal(voxel_indices(keys), cells)
    part = {"in_range": np.ones(4000, bool), "converged": np.ones(4000, bool), "over_limit": np.zeros(4000, bool),
            "voxels": keys, "voxel_counts": counts}
    out = summarize([part], 5.0, ["reachable_volume_mm3", "voxel_coverage", "reachable_share"])
    assert out == {"reachable_volume_mm3": 1000 * 125.0, "voxel_coverage": 1.0, "reachable_share": 1.0}


@pytest.mark.parametrize("draws", [300, 1000, 3000])
def test_voxel_coverage_estimates_the_probability_already_seen(draws):
    # Tips spread uniformly over K voxels: the probability of the voxels seen so far is
    # (voxels seen) / K, which the Good-Turing estimate must track.
    k = 1000
    rng = np.random.default_rng(draws)
    cells = rng.integers(0, k, draws)
    tips = np.stack([cells % 10, (cells // 10) % 10, cells // 100], axis=1) * 4.0 + 2.0
    keys, counts = voxels(tips, 4.0)
    part = {"in_range": np.ones(draws, bool), "converged": np.ones(draws, bool), "over_limit": np.zeros(draws, bool),
            "voxels": keys, "voxel_counts": counts}
    estimate = summarize([part], 4.0, ["voxel_coverage"])["voxel_coverage"]
    assert abs(estimate - len(keys) / k) < 0.04, (estimate, len(keys) / k)


def test_more_samples_raise_the_volume_until_the_coverage_nears_one():
    robot = contikin.Robot.paper()
    few, many = (contikin.workspace(robot, n, seed=2) for n in (2_000, 200_000))
    assert few.voxel_coverage < 0.5 < 0.95 < many.voxel_coverage
    assert few.reachable_volume_mm3 < many.reachable_volume_mm3


def test_statics_metrics_match_independent_solves_and_finite_differences():
    robot = contikin.Robot.tdcr_modeling()
    loads = {"tip_force_n": [0.05, 0.0, -0.1]}
    ws = contikin.workspace(robot, 24, "statics", loads, seed=5)
    assert ws.reached.all()
    h = 1e-3
    for i in range(0, 24, 6):
        angles = ws.servo_angles_deg[i]
        alone = robot.statics(servo_angles_deg=angles, loads=loads)
        assert alone.converged
        np.testing.assert_allclose(ws.tip_mm[i], alone.tip_mm, atol=1e-9)
        assert ws.max_tension_n[i] == pytest.approx(alone.tensions_n.max(), abs=1e-9)
        assert ws.slack[i] == bool((alone.tensions_n <= 0).any())
        cc = robot.position(ws.q[i])
        assert ws.sag_mm[i] == pytest.approx(np.linalg.norm(alone.tip_mm - cc), abs=1e-9)
        columns = []
        for k in range(3):
            pushed = [dict(loads, tip_force_n=np.add(loads["tip_force_n"], s * h * np.eye(3)[k])) for s in (1, -1)]
            up, down = (robot.statics(servo_angles_deg=angles, loads=p).tip_mm for p in pushed)
            columns.append((up - down) / (2 * h))
        largest = np.linalg.svd(np.stack(columns, axis=1), compute_uv=False)[0]
        assert ws.tip_compliance_mm_per_n[i] == pytest.approx(largest, rel=1e-3)


def test_samples_past_a_tendons_rated_load_are_counted_not_reached_and_not_warned_about():
    segments = contikin.Robot.tdcr_modeling().segments
    for s in segments:
        for t in s["tendons"]:
            t["max_tension_n"] = 6.0
    robot = contikin.Robot(segments, "torsion-free", "pass-through",
                           backbone=contikin.Robot.tdcr_modeling().backbone_description)
    ws = contikin.workspace(robot, 200, "statics", seed=2)  # pytest turns a warning into an error
    with pytest.warns(UserWarning, match="above its max_tension_n"):
        alone = robot.statics(servo_angles_deg=ws.servo_angles_deg)
    expected = np.asarray(alone.over_limit).any(axis=1)
    assert 0 < expected.sum() < 200
    assert np.array_equal(ws.over_limit, expected)
    assert np.array_equal(ws.reached, ~expected)
    s = ws.summary()
    assert s["over_limit_share"] == pytest.approx(expected.mean())
    assert s["reachable_share"] == pytest.approx(1 - expected.mean())
    assert s["max_tension_n"] <= 6.0


def test_a_sample_is_the_same_whatever_the_count_and_the_chunking():
    robot = contikin.Robot.paper()
    a = contikin.workspace(robot, 9000, seed=11, chunk_samples=700)
    b = contikin.workspace(robot, 5000, seed=11, chunk_samples=5000)
    assert np.array_equal(a.q[:5000], b.q)
    assert np.array_equal(a.tip_mm[:5000], b.tip_mm)
    assert np.array_equal(unit_samples(11, 4090, 4100, 4), unit_samples(11, 0, 9000, 4)[4090:4100])
    assert not np.array_equal(contikin.workspace(robot, 100, seed=12).q, a.q[:100])


def test_samples_past_a_servos_range_are_marked_and_left_out():
    robot = one_segment(100.0, 2.0, servo_range_deg=(70.0, 110.0))
    ws = contikin.workspace(robot, 4000, seed=1)
    angles = robot.servo_angles(ws.q, check=False)
    inside = ((angles >= 70.0) & (angles <= 110.0)).all(axis=1)
    assert 0.05 < inside.mean() < 0.95
    assert np.array_equal(ws.in_range, inside)
    assert ws.summary()["reachable_share"] == pytest.approx(inside.mean())
    assert len(ws.slice(float(np.median(ws.tip_mm[inside, 2])))) > 0
    assert (np.abs(ws.slice(80.0, 4.0)[:, 2] - 80.0) <= 2.0).all()


@pytest.mark.parametrize("kwargs, error, needle", [
    ({"samples": 0}, ValueError, "samples must be in"),
    ({"samples": True}, TypeError, "samples must be an int"),
    ({"samples": 10.0}, TypeError, "samples must be an int"),
    ({"model": "fem"}, ValueError, "model must be"),
    ({"seed": -1}, ValueError, "seed"),
    ({"voxel_mm": 0.0}, ValueError, "voxel_mm"),
    ({"voxel_mm": float("nan")}, ValueError, "voxel_mm"),
    ({"voxel_mm": 1e-6}, ValueError, "too small for tips"),
    ({"model": "statics"}, ValueError, "backbone stiffness"),
    ({"loads": {"gravity_mps2": [0, 0, -9.81]}}, ValueError, "need model='statics'"),
])
def test_bad_input_is_refused_with_its_reason(kwargs, error, needle):
    with pytest.raises(error, match=needle):
        contikin.workspace(contikin.Robot.paper(), **{"samples": 10, **kwargs})


@pytest.mark.parametrize("loads, needle", [
    ({"gravity": [0, 0, -9.81]}, "unknown load 'gravity'"),
    ({"tip_force_n": [0, 0]}, "3 finite numbers"),
    ({"tip_force_n": [0, 0, float("inf")]}, "3 finite numbers"),
])
def test_bad_loads_are_named(loads, needle):
    with pytest.raises(ValueError, match=needle):
        contikin.workspace(contikin.Robot.tdcr_modeling(), 10, "statics", loads)


def test_the_map_draws_and_says_its_volume(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from contikin import plot

    ws = contikin.workspace(contikin.Robot.tdcr_modeling(), 300, "statics", {"tip_force_n": [0, 0, -0.1]})
    figure = plot.workspace(ws, color="max_tension_n")
    assert "coverage" in figure.axes[0].get_title()
    figure.savefig(tmp_path / "w.png")
    assert (tmp_path / "w.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="color must be"):
        plot.workspace(ws, color="height")
    with pytest.raises(ValueError, match="needs model='statics'"):
        plot.workspace(contikin.workspace(contikin.Robot.paper(), 100), color="sag_mm")


def run_cli(*args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "contikin.cli", *args], capture_output=True, text=True, timeout=300)


def test_the_command_line_maps_summarises_and_draws(tmp_path):
    import json

    r = run_cli("workspace", "--samples", "100000", "--json", "--plot", str(tmp_path / "w.png"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.splitlines()[0])
    expected = contikin.workspace(contikin.Robot.paper(), 100_000).summary()
    assert {k: out[k] for k in expected} == expected
    assert (tmp_path / "w.png").stat().st_size > 10_000
    r = run_cli("workspace", "--samples", "300", "--model", "statics", "--gravity", "0", "0", "-9.81",
                "--color", "sag_mm")
    assert r.returncode == 0, r.stderr
    assert "assumed spring" in r.stdout and "max_sag_mm" in r.stdout
    assert "voxel coverage" in r.stderr  # 300 samples: the volume is a lower bound, and it says so


@pytest.mark.parametrize("args, needle", [
    (["--samples", "0"], "at least 1"),
    (["--samples", "ten"], "--samples"),
    (["--gravity", "0", "0", "-9.81"], "need --model statics"),
    (["--color", "sag_mm"], "needs --model statics"),
    (["--voxel-mm", "0"], "--voxel-mm"),
    (["--plot", "w.txt"], "unknown file type"),
    (["--robot", "missing.toml"], "cannot read robot file"),
])
def test_the_command_line_refuses_bad_input_in_one_line(args, needle):
    r = run_cli("workspace", *args)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_a_solve_that_fails_gives_no_compliance_and_no_reached_sample():
    # Row 1 cannot be solved (100 mm pulled in against a 1e6 N tip force): not converged, its
    # compliance NaN, never a number beside a failed answer; row 0 is the doc's example.
    robot = contikin.Robot.tdcr_modeling()
    s = robot.statics(tendon_displacements_mm=[[1.0, -0.2, -0.3, 0.5, 0.1, -0.2], [100.0, 0, 0, 0, 0, 0]],
                      loads={"tip_force_n": [[0.0, 0.0, 0.0], [1e6, 0.0, 0.0]]}, tip_compliance=True)
    assert list(s.converged) == [True, False]
    assert np.isfinite(s.tip_compliance_mm_per_n[0]).all() and np.isnan(s.tip_compliance_mm_per_n[1]).all()
    with pytest.raises(ValueError, match="tip_compliance"):
        robot.statics(tensions_n=[1.0] * 6, tip_compliance=True)

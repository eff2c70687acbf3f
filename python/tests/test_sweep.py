"""Design sweeps (contikin.sweep) on Dask: design variables, metrics against each design's own
workspace map, bitwise reproducibility across schedulers and chunkings, a lost worker, Zarr
resume, the Pareto front and the command line."""

import json
import math
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import contikin
from contikin.design_sweep import check, design_robot, pareto_front

pytest.importorskip("dask")
pytest.importorskip("distributed")
pytest.importorskip("zarr")
xr = pytest.importorskip("xarray")

TDCR = contikin.Robot.tdcr_modeling()
VARY = {"segments[0].length_mm": [80.0, 120.0], "backbone.radius_mm": [0.45, 0.5, 0.55]}
STATICS = dict(samples_per_design=200, model="statics", loads={"tip_force_n": [0.05, 0.0, -0.1]}, seed=4,
               progress=False)


def test_design_paths_set_the_numbers_they_name():
    r = design_robot(TDCR, {"segments[*].length_mm": 90.0, "backbone.radius_mm": 0.6,
                            "segments[1].tendons[2].actuator.pulley_radius_mm": 20.0, "segments[0].end_mass_g": 3.0})
    segments = r.segments
    assert [s["length_mm"] for s in segments] == [90.0, 90.0]
    assert r.backbone_description["radius_mm"] == 0.6
    pulleys = [t["actuator"]["pulley_radius_mm"] for s in segments for t in s["tendons"]]
    assert pulleys == [25.5] * 5 + [20.0]
    assert segments[0]["end_mass_g"] == 3.0
    # The robot-wide actuator: every tendon's.
    paper = design_robot(contikin.Robot.paper(), {"actuator.pulley_radius_mm": 30.0})
    assert {t["actuator"]["pulley_radius_mm"] for s in paper.segments for t in s["tendons"]} == {30.0}
    # A field with digits in its name, on a robot with measured stiffnesses.
    spring = design_robot(contikin.Robot(contikin.Robot.paper().segments, backbone=contikin.assumed_paper_spring()),
                          {"backbone.bending_stiffness_nmm2": 1e5})
    assert spring.backbone_description["bending_stiffness_nmm2"] == 1e5
    # The base robot is left as it was.
    assert [s["length_mm"] for s in TDCR.segments] == [100.0, 100.0]


@pytest.mark.parametrize("vary, needle", [
    ({"segments[0].lenght_mm": [100.0]}, "lenght_mm"),
    ({"segments[5].length_mm": [100.0]}, r"segments\[5\] does not exist"),
    ({"segments.length_mm": [100.0]}, "say which entry"),
    ({"segments[0].length_mm": []}, "non-empty list"),
    ({"segments[0].length_mm": [100.0, 100.0]}, "repeated"),
    ({"segments[0].length_mm": [100.0, float("nan")]}, "finite"),
    ({"segments[0].length_mm": [100.0, -5.0]}, r"segments\[0\].length_mm = -5"),
    ({"convention": [1.0]}, "not a number"),
    ({"segments[0]-length": [1.0]}, "cannot read"),
])
def test_bad_variables_are_refused_before_anything_runs_naming_them(vary, needle):
    with pytest.raises(ValueError, match=needle):
        contikin.sweep(TDCR, vary, samples_per_design=10, progress=False)


@pytest.mark.parametrize("kwargs, needle", [
    ({"metrics": ["volume"]}, "unknown metric 'volume'"),
    ({"metrics": ["max_tension_n"]}, "needs model='statics'"),
    ({"design": "random"}, "design must be"),
    ({"design": "lhs"}, "designs= an int"),
    ({"designs": 4}, "Latin hypercube"),
    ({"scheduler": "gpu"}, "scheduler must be"),
    ({"loads": {"tip_force_n": [1, 0, 0]}}, "need model='statics'"),
])
def test_bad_settings_are_refused(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        contikin.sweep(TDCR, VARY, **{"samples_per_design": 10, "progress": False, **kwargs})


def test_a_statics_sweep_of_a_robot_without_a_backbone_is_refused():
    with pytest.raises(ValueError, match="backbone stiffness"):
        check(contikin.Robot.paper(), {"segments[0].length_mm": [100.0]}, model="statics")


def test_each_designs_metrics_are_its_own_workspace_maps():
    ds = contikin.sweep(TDCR, VARY, chunk_samples=64, **STATICS)
    assert ds["max_tension_n"].dims == ("segments[0].length_mm", "backbone.radius_mm")
    assert set(ds.data_vars) == set(contikin.workspace_map.METRICS)
    for length in VARY["segments[0].length_mm"]:
        for radius in VARY["backbone.radius_mm"]:
            # The design built by hand, not by the sweep's paths.
            segments = TDCR.segments
            segments[0]["length_mm"] = length
            backbone = dict(TDCR.backbone_description, radius_mm=radius)
            robot = contikin.Robot(segments, "torsion-free", "pass-through", backbone=backbone)
            ws = contikin.workspace(robot, 200, "statics", STATICS["loads"], seed=4)
            expected = ws.summary()
            got = ds.sel({"segments[0].length_mm": length, "backbone.radius_mm": radius})
            for metric, value in expected.items():
                assert float(got[metric]) == value or (math.isnan(value) and math.isnan(float(got[metric]))), metric
    # Stiffer backbones sag less under the same load.
    sag = ds["max_sag_mm"].values
    assert (np.diff(sag, axis=1) < 0).all()


def test_a_cluster_a_thread_pool_and_other_chunks_give_bitwise_the_same_numbers():
    from distributed import Client, LocalCluster

    serial = contikin.sweep(TDCR, VARY, chunk_samples=200, scheduler="synchronous", **STATICS)
    threads = contikin.sweep(TDCR, VARY, chunk_samples=50, **STATICS)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, env={"RAYON_NUM_THREADS": "1"},
                      dashboard_address=None) as cluster, Client(cluster) as client:
        cluster_run = contikin.sweep(TDCR, VARY, chunk_samples=77, client=client, **STATICS)
        # Another sweep on the same cluster, the same designs and chunks but another seed: its
        # own numbers, not the last sweep's kept by the scheduler.
        reseeded = contikin.sweep(TDCR, VARY, chunk_samples=77, client=client, **dict(STATICS, seed=5))
    for other in (threads, cluster_run):
        for m in serial.data_vars:
            assert np.array_equal(serial[m].values, other[m].values, equal_nan=True), m
    alone = contikin.sweep(TDCR, VARY, scheduler="synchronous", **dict(STATICS, seed=5))
    assert not np.array_equal(alone["max_sag_mm"].values, serial["max_sag_mm"].values)
    for m in serial.data_vars:
        assert np.array_equal(alone[m].values, reseeded[m].values, equal_nan=True), m


def test_a_worker_killed_mid_sweep_does_not_change_the_results():
    from distributed import Client, LocalCluster

    vary = {"segments[0].length_mm": [80.0, 90.0, 100.0, 110.0, 120.0, 130.0]}
    settings = dict(STATICS, samples_per_design=300)
    serial = contikin.sweep(TDCR, vary, scheduler="synchronous", **settings)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, env={"RAYON_NUM_THREADS": "1"},
                      dashboard_address=None) as cluster, Client(cluster) as client:
        out: dict = {}
        run = threading.Thread(target=lambda: out.update(ds=contikin.sweep(TDCR, vary, chunk_samples=50,
                                                                           client=client, **settings)))
        run.start()
        # Kill one worker process once it holds work.
        deadline = time.time() + 60
        victim = None
        while victim is None and time.time() < deadline:
            busy = client.processing()
            victim = next((w for w, tasks in busy.items() if tasks), None)
            time.sleep(0.05)
        assert victim is not None
        pid = client.run(lambda: __import__("os").getpid(), workers=[victim])[victim]
        __import__("os").kill(pid, signal.SIGKILL)
        run.join(timeout=240)
        assert not run.is_alive()
    for m in serial.data_vars:
        assert np.array_equal(serial[m].values, out["ds"][m].values, equal_nan=True), m


def test_resume_computes_only_the_designs_not_yet_written(tmp_path, capsys):
    import zarr

    store = str(tmp_path / "s.zarr")
    full = contikin.sweep(TDCR, VARY, out=store, **STATICS)
    # An interrupted run: two designs never written.
    group = zarr.open_group(store, mode="r+")
    for d in (1, 4):
        group["done"][d] = False
        group["max_tension_n"][d] = np.nan
    resumed = contikin.sweep(TDCR, VARY, out=store, resume=True, **dict(STATICS, progress=True))
    assert "4 of 6 designs already written, 2 to go" in capsys.readouterr().out
    for m in full.data_vars:
        assert np.array_equal(full[m].values, resumed[m].values, equal_nan=True), m
    assert np.asarray(zarr.open_group(store, mode="r")["done"][:]).all()
    with pytest.raises(FileExistsError, match="resume"):
        contikin.sweep(TDCR, VARY, out=store, **STATICS)
    with pytest.raises(ValueError, match="another sweep"):
        contikin.sweep(TDCR, VARY, out=store, resume=True, **dict(STATICS, seed=5))


def test_a_latin_hypercube_puts_one_design_in_each_stratum():
    ds = contikin.sweep(contikin.Robot.paper(), {"segments[0].length_mm": [100.0, 200.0],
                                                 "actuator.pulley_radius_mm": [20.0, 30.0]},
                        design="lhs", designs=8, samples_per_design=100, progress=False)
    assert ds["reachable_volume_mm3"].dims == ("design",)
    for name, (lo, hi) in (("segments[0].length_mm", (100, 200)), ("actuator.pulley_radius_mm", (20, 30))):
        strata = np.floor((ds[name].values - lo) / (hi - lo) * 8).astype(int)
        assert sorted(strata) == list(range(8))


def test_the_pareto_front_matches_a_sort_and_sweep():
    rng = np.random.default_rng(0)
    volume, tension = rng.uniform(0, 1, 200), rng.uniform(0, 1, 200)
    tension[7] = np.nan
    ds = xr.Dataset({"v": (("design",), volume), "t": (("design",), tension)})
    front = pareto_front(ds, maximize=["v"], minimize=["t"])
    # Independent: walk the designs by volume, largest first; a design is on the front when
    # its tension is below every larger-volume design's.
    expected = np.zeros(200, bool)
    best = np.inf
    for k in np.argsort(-volume):
        if np.isnan(tension[k]):
            continue
        if tension[k] < best:
            expected[k], best = True, tension[k]
    assert np.array_equal(front, expected)
    with pytest.raises(ValueError, match="not a metric"):
        pareto_front(ds, maximize=["volume"])


def test_a_one_segment_robots_cc_volume_grows_with_its_length():
    base = contikin.Robot([{"length_mm": 100.0, "tendon_radius_mm": 8.0, "bend_limit_rad": 2.0,
                            "hole_angles_rad": [1.5708, 3.6652, 5.7596]}])
    ds = contikin.sweep(base, {"segments[0].length_mm": [60.0, 100.0, 140.0]}, samples_per_design=40_000,
                        voxel_mm=4.0, progress=False)
    volume = ds["reachable_volume_mm3"].values
    # A surface scales as L^2: its voxel count at a fixed voxel as well, once covered.
    assert ds["voxel_coverage"].values.min() > 0.95
    np.testing.assert_allclose(volume / volume[1], (np.array([60.0, 100.0, 140.0]) / 100.0) ** 2, rtol=0.06)


def run_cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "contikin.cli", *args], capture_output=True, text=True, timeout=300,
                          **kw)


DESIGN = """robot = "tdcr-modeling"
[sweep]
model = "statics"
samples_per_design = {samples}
seed = 4
[vary]
"segments[0].length_mm" = [80.0, 100.0, 120.0]
"backbone.radius_mm" = [0.45, 0.5, 0.55]
[loads]
tip_force_n = [0.05, 0.0, -0.1]
"""


def test_the_command_line_runs_a_design_file_and_refuses_a_bad_one(tmp_path):
    good = tmp_path / "design.toml"
    good.write_text(DESIGN.format(samples=100))
    r = run_cli("sweep", str(good), "--json", "--plot", str(tmp_path / "p.png"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.splitlines()[0])
    assert out["designs"] == 9 and len(out["results"]) == 9
    assert (tmp_path / "p.png").stat().st_size > 10_000
    for text, needle in [
        (DESIGN.format(samples=100).replace("length_mm\"", "lenght_mm\""), "lenght_mm"),
        (DESIGN.format(samples=100).replace("[80.0, 100.0, 120.0]", "[]"), "non-empty list"),
        (DESIGN.format(samples=100).replace("[80.0, 100.0, 120.0]", "[80.0, -1.0]"), "length_mm = -1"),
        (DESIGN.format(samples=100).replace("seed = 4", "sead = 4"), "unknown key"),
        (DESIGN.format(samples=100).replace('"tdcr-modeling"', '"nope.toml"'), "cannot read robot file"),
        ("robot = [", "design file"),
    ]:
        bad = tmp_path / "bad.toml"
        bad.write_text(text)
        r = run_cli("sweep", str(bad), "--out", str(tmp_path / "never.zarr"))
        assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr, (needle, r.stderr)
        assert not (tmp_path / "never.zarr").exists()


def test_resume_after_interrupting_the_command_line_redoes_only_what_is_missing(tmp_path):
    import zarr

    design = tmp_path / "design.toml"
    design.write_text(DESIGN.format(samples=600))
    store = tmp_path / "s.zarr"
    with subprocess.Popen([sys.executable, "-m", "contikin.cli", "sweep", str(design), "--out", str(store)],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as p:
        deadline = time.time() + 120
        while time.time() < deadline:
            try:
                written = int(np.asarray(zarr.open_group(str(store), mode="r")["done"][:]).sum())
            except Exception:
                written = 0
            if written >= 1:
                break
            time.sleep(0.05)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
    assert p.returncode != 0, err
    done = np.asarray(zarr.open_group(str(store), mode="r")["done"][:])
    assert 1 <= done.sum() < 9, done
    r = run_cli("sweep", str(design), "--out", str(store), "--resume", "--json")
    assert r.returncode == 0, r.stderr
    assert f"{int(done.sum())} of 9 designs already written, {9 - int(done.sum())} to go" in r.stdout
    resumed = json.loads(r.stdout.splitlines()[-1])["results"]
    fresh = json.loads(run_cli("sweep", str(design), "--json").stdout)["results"]
    assert resumed == fresh


def test_without_the_extra_the_sweep_says_which_it_needs(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask", None)
    with pytest.raises(ImportError, match=r'pip install "contikin\[dask\]"'):
        contikin.sweep(TDCR, VARY)

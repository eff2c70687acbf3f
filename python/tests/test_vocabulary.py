"""One Python vocabulary: every point argument ends in its unit, `max_iterations` everywhere,
result fields named with their units, per-point statuses as arrays, the same field names
whichever model solved a path, and the stubs' dtypes those of the binary. Old names keep
working for one release with a DeprecationWarning."""

import ast
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

import contikin

# The truth sags under its weight: SimulatedRobot has no loads unless given.
_GRAVITY = {"gravity_mps2": [0.0, 0.0, -9.81]}

STUBS = Path(contikin.__file__).with_name("_contikin.pyi")
SPRING = contikin.assumed_paper_spring()
LINE = ([201.0, 139.0, 104.0], [228.0, -68.0, 104.0])


def _loaded_robot() -> contikin.Robot:
    return contikin.Robot(contikin.Robot.paper().segments, coupling="pass-through", backbone=SPRING)


def _reachable_path(robot: contikin.Robot, n: int = 4) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)[:, None]
    return robot.position(np.array([0.5, 0.6, 2.0, 0.7]) + s * np.array([0.3, 0.0, 0.2, -0.1]))


def _same(a, b):
    if isinstance(a, contikin.IkResult):
        assert_array_equal(a.q, b.q)
    else:
        assert_array_equal(np.asarray(a), np.asarray(b))


def _calls():
    robot = contikin.Robot.paper()
    target, path = [100.0, -100.0, 230.0], contikin.line(*LINE, 5)
    # (call with the new names, call with the old ones, the old names)
    return [
        (lambda: robot.ik(target_mm=target, max_iterations=50), lambda: robot.ik(target=target, max_iter=50), ["target", "max_iter"]),
        (lambda: robot.solve_trajectory(points_mm=path, max_iterations=50).q,
         lambda: robot.solve_trajectory(points=path, max_iter=50).q, ["points", "max_iter"]),
        (lambda: robot.solve_batch(targets_mm=path, max_iterations=50).q,
         lambda: robot.solve_batch(points=path, max_iter=50).q, ["points", "max_iter"]),
        (lambda: contikin.line(start_mm=LINE[0], end_mm=LINE[1], n=3), lambda: contikin.line(a=LINE[0], b=LINE[1], n=3), ["a", "b"]),
        (lambda: contikin.circle(center_mm=[0, 0, 250], radius_mm=50, n=4),
         lambda: contikin.circle(center=[0, 0, 250], radius_mm=50, n=4), ["center"]),
        (lambda: contikin.polyline(points_mm=path, n=3), lambda: contikin.polyline(points=path, n=3), ["points"]),
        (lambda: robot.config_from_tendons(displacements_mm=robot.tendon_displacements([1.0, 0.4, 2.0, 0.9])),
         lambda: robot.config_from_tendons(displacements=robot.tendon_displacements([1.0, 0.4, 2.0, 0.9])), ["displacements"]),
        (lambda: robot.config_from_servo_angles(angles_deg=robot.servo_angles([1.0, 0.4, 2.0, 0.9])),
         lambda: robot.config_from_servo_angles(angles=robot.servo_angles([1.0, 0.4, 2.0, 0.9])), ["angles"]),
    ]


@pytest.mark.parametrize("new, old, names", _calls())
def test_renamed_arguments_give_the_same_answer_and_the_old_names_warn(new, old, names):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        answer = new()  # the new names never warn
    with pytest.warns(DeprecationWarning) as caught:
        before = old()
    said = " ".join(str(w.message) for w in caught)
    for name in names:
        assert f"'{name}' is deprecated" in said
    _same(answer, before)


def test_an_argument_and_its_old_name_together_are_refused():
    robot = contikin.Robot.paper()
    with pytest.raises(TypeError, match="give 'target_mm' or its old name 'target', not both"):
        robot.ik([0, 0, 300], target=[0, 0, 300])
    with pytest.raises(TypeError, match="give 'max_iterations' or its old name 'max_iter', not both"):
        robot.ik([0, 0, 300], max_iterations=5, max_iter=5)
    with pytest.raises(TypeError, match=r"solve_batch\(\) missing required argument 'targets_mm'"):
        robot.solve_batch()


def test_renamed_result_fields_warn_and_match_the_new_ones():
    t = contikin.Robot.paper().solve_trajectory(contikin.line(*LINE, 20))
    for old, new in [("servo_angles", "servo_angles_deg"), ("max_joint_step", "max_joint_step_rad"),
                     ("max_servo_step", "max_servo_step_deg"), ("residual", "residual_mm")]:
        with pytest.warns(DeprecationWarning, match=f"'{old}' is deprecated, use '{new}'"):
            value = getattr(t, old)
        assert_array_equal(value, getattr(t, new))


def test_a_batch_status_is_an_array_compared_point_by_point():
    robot = contikin.Robot.paper()
    batch = robot.solve_batch([[100.0, -100.0, 230.0], [0.0, 0.0, 400.0]])
    assert isinstance(batch.status, np.ndarray) and batch.status.dtype.kind == "U"
    assert_array_equal(batch.status == "converged", [True, False])
    assert_array_equal(batch.status == "converged", batch.converged)
    assert batch.converged.dtype == np.bool_ and batch.iterations.dtype == np.int64
    statics = contikin.Robot.tdcr_modeling().statics(tensions_n=np.array([[1.0, 0, 0, 0, 0.5, 0], [0, 2.0, 0, 1.0, 0, 0]]))
    assert statics.status.dtype.kind == "U" and statics.iterations.dtype == np.int64
    assert_array_equal(statics.status == "converged", statics.converged)
    assert statics.all_converged is bool(statics.converged.all())
    single = contikin.Robot.tdcr_modeling().statics(tensions_n=[1.0, 0, 0, 0, 0.5, 0])
    assert single.status == "converged" and type(single.iterations) is int


def test_a_path_has_the_same_field_names_whichever_model_solved_it():
    robot = _loaded_robot()
    path = _reachable_path(robot)
    cc = robot.solve_trajectory(path)
    statics = robot.solve_trajectory(path, model="statics")
    shared = ["converged", "status", "iterations", "residual_mm", "servo_angles_deg", "servo_angles_in_range",
              "max_servo_step_deg", "all_converged"]
    for name in shared:
        a, b = getattr(cc, name), getattr(statics, name)
        assert type(a) is type(b), name
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape, name
    assert_array_equal(cc.status, "converged")
    assert_array_equal(statics.status, "converged")
    # The statics path's largest servo step is that of its own servo angles.
    expected = np.abs(np.diff(statics.servo_angles_deg, axis=0)).max()
    assert statics.max_servo_step_deg == pytest.approx(expected, rel=1e-12)
    assert robot.inverse_statics(path).max_servo_step_deg is None  # independent targets
    # In range: every servo angle within its actuator's range, point by point.
    low, high = 0.0, 180.0
    inside = ((cc.servo_angles_deg >= low) & (cc.servo_angles_deg <= high)).all(axis=1)
    assert_array_equal(cc.servo_angles_in_range, inside)


def test_servo_angles_in_range_flags_the_points_outside():
    segments = contikin.Robot.paper().segments
    for segment in segments:
        for tendon in segment["tendons"]:
            tendon["actuator"]["pulley_radius_mm"] = 5.0  # five times the paper's servo turns
    small_pulleys = contikin.Robot(segments)
    batch = small_pulleys.solve_batch([[100.0, -100.0, 230.0], [0.0, 0.0, 309.9]])
    assert batch.all_converged
    angles = batch.servo_angles_deg
    assert_array_equal(batch.servo_angles_in_range, ((angles >= 0) & (angles <= 180)).all(axis=1))
    assert list(batch.servo_angles_in_range) == [False, True]


def test_step_returns_a_result_object_and_unpacking_it_warns():
    robot = contikin.Robot.paper()
    controller = contikin.TipController(robot, period_s=0.02)
    start = robot.servo_angles(robot.ik([100.0, -100.0, 230.0]).q)
    step = controller.step([101.0, -100.0, 230.0], [100.0, -100.0, 230.0], start)
    assert isinstance(step, contikin.ControlStep) and step.moved and step.state == "moved"
    assert step.servo_angles_deg.shape == (6,) and np.abs(step.servo_angles_deg - start).max() > 0
    held = controller.step([101.0, -100.0, 230.0], None, start)
    assert not held.moved and held.servo_angles_deg is None and held.state == "sensor-dropout"
    with pytest.warns(DeprecationWarning, match="unpacking step"):
        angles, state = held
    assert angles is None and state == "sensor-dropout"


# The stubs' dtypes are the binary's: every property annotated NDArray[np.<type>] in the stubs
# is read from a real result and its dtype compared.


def _stub_dtypes() -> dict[str, dict[str, set[str]]]:
    tree = ast.parse(STUBS.read_text())
    out: dict[str, dict[str, set[str]]] = {}
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        for fn in (n for n in cls.body if isinstance(n, ast.FunctionDef) and n.returns is not None):
            if not any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list):
                continue
            types = {
                node.slice.attr
                for node in ast.walk(fn.returns)
                if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and node.value.id == "NDArray"
                and isinstance(node.slice, ast.Attribute)
            }
            if types:
                out.setdefault(cls.name, {})[fn.name] = types
    return out


def _results() -> dict[str, object]:
    robot, loaded = contikin.Robot.paper(), _loaded_robot()
    path = _reachable_path(loaded)
    sim = contikin.SimulatedRobot(loaded, _GRAVITY, seed=1)
    run = contikin.TipController(robot, jacobian="broyden").reach(sim, [100.0, -100.0, 230.0], cycles=5)
    controller = contikin.TipController(robot)
    start = robot.servo_angles(robot.ik([100.0, -100.0, 230.0]).q)
    q = np.array([[1.0, 0.4, 2.0, 0.9], [0.5, 0.6, 2.0, 0.7], [2.0, 0.3, 1.0, 0.5], [3.0, 0.8, 4.0, 0.2]] * 3)
    fit = contikin.calibrate(robot, robot.servo_angles(q), robot.position(q))
    return {
        "IkResult": robot.ik([100.0, -100.0, 230.0]),
        "BatchResult": robot.solve_batch(contikin.line(*LINE, 4)),
        "TrajectoryResult": robot.solve_trajectory(contikin.line(*LINE, 4)),
        "StaticsResult": loaded.statics(tendon_displacements_mm=loaded.tendon_displacements(q[:2])),
        "InverseStaticsResult": loaded.solve_trajectory(path, model="statics"),
        "CalibrationResult": fit,
        "ControlRun": run,
        "SimulatedRobot": sim,
        "ControlStep": controller.step([101.0, -100.0, 230.0], [100.0, -100.0, 230.0], start),
        "DynamicsResult": contikin.Robot.till_tendon_robot().simulate(0.2, 0.05, tensions_n=[1.0, 0.0, 0.0]),
    }


def test_the_stubs_dtypes_are_the_binarys():
    stubs, results = _stub_dtypes(), _results()
    assert {"BatchResult", "StaticsResult", "InverseStaticsResult", "ControlRun"} <= stubs.keys()
    checked = 0
    for cls, props in stubs.items():
        bases = [cls] + [b.__name__ for b in getattr(contikin, cls).__mro__[1:]]
        result = next((results[b] for b in bases if b in results), None)
        inherited = {p: t for b in bases for p, t in stubs.get(b, {}).items()}
        assert result is not None, f"no result of {cls} to check its stub against"
        for prop, types in inherited.items():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                value = getattr(result, prop)
            if isinstance(value, dict):
                value = next(iter(value.values()))
            if not isinstance(value, np.ndarray):
                continue  # the scalar arm of a `float | NDArray` union
            assert value.dtype.type.__name__ in {getattr(np, t).__name__ for t in types}, (cls, prop, value.dtype, types)
            checked += 1
    assert checked >= 30


def test_every_function_takes_its_loads_as_one_dict_and_the_old_keywords_warn():
    robot = _loaded_robot()
    gravity = [0.0, 0.0, -9.81]
    force = np.array([[0.0, 0.05, 0.0], [0.02, 0.0, -0.05]])
    angles = np.array([[80.0, 95.0, 90.0, 90.0, 100.0, 85.0], [90.0] * 6])
    loads = {"gravity_mps2": gravity, "tip_force_n": force}
    new = robot.statics(servo_angles_deg=angles, loads=loads)
    with pytest.warns(DeprecationWarning, match=r"(gravity_mps2|tip_force_n)= is deprecated, use loads="):
        old = robot.statics(servo_angles_deg=angles, gravity_mps2=gravity, tip_force_n=force)
    assert_array_equal(new.tip_mm, old.tip_mm)
    # Each row under its own force: the second row alone gives the same tip.
    one = robot.statics(servo_angles_deg=angles[1], loads={"gravity_mps2": gravity, "tip_force_n": force[1]})
    assert_array_equal(one.tip_mm, new.tip_mm[1])
    # The same dict drives the inverse statics and the statics path; its answer holds under it.
    target = np.array([100.0, -100.0, 230.0])
    inverse = robot.inverse_statics(target, {"gravity_mps2": gravity})
    check = robot.statics(tendon_displacements_mm=inverse.tendon_displacements_mm, loads={"gravity_mps2": gravity})
    assert np.linalg.norm(check.tip_mm - target) < 2e-3
    path = robot.solve_trajectory(_reachable_path(robot), model="statics", loads={"gravity_mps2": gravity})
    assert path.all_converged
    # A load both ways, a key that names none, a non-dict and a shape that fits no row.
    with pytest.raises(TypeError, match="not both"):
        robot.statics(servo_angles_deg=angles, loads={"gravity_mps2": gravity}, gravity_mps2=gravity)
    with pytest.raises(ValueError, match=r"loads: unknown field `gravity_mps`.*did you mean `gravity_mps2`\?"):
        robot.statics(servo_angles_deg=angles, loads={"gravity_mps": gravity})
    with pytest.raises(TypeError, match="loads: expected a dict"):
        robot.statics(servo_angles_deg=angles, loads=gravity)
    with pytest.raises(ValueError, match=r'loads\["tip_force_n"\]: expected shape \(3,\) or \(2, 3\)'):
        robot.statics(servo_angles_deg=angles, loads={"tip_force_n": np.zeros((3, 3))})
    with pytest.raises(ValueError, match=r'loads\["tip_force_n"\]: expected real numbers, got booleans'):
        robot.statics(servo_angles_deg=angles, loads={"tip_force_n": [True, False, True]})
    # One set of loads where a function takes one: a batch of forces is refused, named.
    with pytest.raises(ValueError, match=r'loads\["tip_force_n"\]: expected shape \(3,\)'):
        contikin.TipController(robot, model="statics", loads={"tip_force_n": force})
    with pytest.raises(ValueError, match='loads: apply to model="statics"'):
        contikin.TipController(robot, loads={"gravity_mps2": gravity})


def test_the_simulated_robot_has_no_gravity_unless_given_like_every_other_function():
    robot = _loaded_robot()
    neutral = np.full(6, 90.0)
    for loads in (None, {"gravity_mps2": [-9.81, 0.0, 0.0]}):
        sim = contikin.SimulatedRobot(robot, loads, sensor_noise_mm=0.0)
        sim.command(neutral)
        sim.wait(1.0)
        expected = robot.statics(servo_angles_deg=neutral, loads=loads).tip_mm
        np.testing.assert_allclose(sim.true_tip_mm, expected, atol=1e-6)
    with pytest.warns(DeprecationWarning, match="gravity_mps2= is deprecated"):
        old = contikin.SimulatedRobot(robot, gravity_mps2=[-9.81, 0.0, 0.0], sensor_noise_mm=0.0)
    old.command(neutral)
    old.wait(1.0)
    np.testing.assert_allclose(old.true_tip_mm, expected, atol=1e-6)
    assert np.linalg.norm(expected - [0.0, 0.0, 310.0]) > 1.0  # the sideways weight shows

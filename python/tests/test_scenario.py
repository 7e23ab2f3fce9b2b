"""spacearm.Scenario (docs/scenarios.md): loading, errors with key and line, evaluate's shapes
and determinism, pickling (with the model, no file read), and the serial reference through
the public optimize_release."""

from __future__ import annotations

import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import spacearm

REPO = Path(__file__).resolve().parents[2]
TINY = Path(__file__).resolve().parent / "data" / "tiny_map.toml"
SAT7 = REPO / "examples" / "models" / "sat7.urdf"


@pytest.fixture(scope="module")
def tiny():
    return spacearm.Scenario.from_file(TINY)


@pytest.fixture(scope="module")
def tiny_map(tiny):
    return tiny.evaluate(0, tiny.n_points)


def text(extra_sampling: str = "", replace: tuple[str, str] = ("", "")) -> str:
    t = f"""[robot]
urdf = "{SAT7.as_posix()}"
frame = "hand"

[payload]
mass = 100.0
com = [0.0, 0.0, 0.25]
inertia = [4.0, 4.0, 4.0, 0.0, 0.0, 0.0]

[task]
kind = "release"
direction = [1.0, 0.0, 0.0]
accel = 0.1

[sampling]
x = {{ start = 4.2, stop = 4.8, count = 2 }}
y = 0.0
z = 1.4
{extra_sampling}
[solver]
starts = 2
"""
    return t.replace(*replace) if replace[0] else t


def line_of(t: str, needle: str) -> int:
    return next(i + 1 for i, line in enumerate(t.splitlines()) if needle in line)


def test_loading_the_tiny_map(tiny):
    assert tiny.path == str(TINY)
    assert tiny.kind == "release" and tiny.frame == "hand"
    assert list(tiny.dims.items()) == [("mass", 2), ("x", 3), ("y", 1), ("z", 2), ("orientation", 1)]
    assert tiny.n_points == 12
    c = tiny.coords
    np.testing.assert_array_equal(c["mass"], [10.0, 100.0])
    np.testing.assert_array_equal(c["x"], [4.2, 4.5, 4.8])
    assert c["orientation"].shape == (1, 4)
    assert isinstance(tiny.robot, spacearm.Robot) and tiny.robot.nq == 7
    np.testing.assert_array_equal(tiny.torque_limits, np.full(7, 100.0))
    names = [o[0] for o in tiny.outputs]
    assert names[0] == "status" and "q" in names and "sum_abs_tau" in names
    assert all(isinstance(o[1], tuple) for o in tiny.outputs)
    assert tiny.status_legend == {0: "optimal", 1: "max_iterations", 2: "stalled", 3: "infeasible", 4: "failed"}


def test_to_toml_round_trips(tiny):
    again = spacearm.Scenario.from_toml(tiny.to_toml(), base_dir="/")
    assert again == tiny
    assert again.to_toml() == tiny.to_toml()
    assert again.path is None


@pytest.mark.parametrize(
    "replace, key, needle",
    [
        (("[solver]", "[solver]\nstrats = 3"), "solver.strats", "strats"),  # unknown key
        (("accel = 0.1", 'accel = "fast"'), "task.accel", "accel"),  # wrong type
        (("x = { start = 4.2, stop = 4.8, count = 2 }", "x = { start = 4.2, stop = 4.8, count = 0 }"), "sampling.x.count", "count = 0"),
        (("mass = 100.0", "mass = -5.0"), "payload.mass", "mass = -5.0"),
        (('frame = "hand"', 'frame = "paw"'), "robot.frame", "paw"),
        (("sat7.urdf", "sat9.urdf"), "robot.urdf", "sat9"),
        (("direction = [1.0, 0.0, 0.0]", "direction = [0.0, 0.0, 0.0]"), "task.direction", "direction"),
    ],
)
def test_errors_name_the_key_and_the_line(replace, key, needle):
    t = text(replace=replace)
    with pytest.raises(spacearm.ScenarioError) as e:
        spacearm.Scenario.from_toml(t)
    assert isinstance(e.value, ValueError)
    assert e.value.key == key
    assert e.value.line == line_of(t, needle)
    assert str(e.value).startswith(f"<string>:{e.value.line}: {key}: ")


def test_a_missing_scenario_file_is_a_scenario_error(tmp_path):
    with pytest.raises(spacearm.ScenarioError, match="cannot read"):
        spacearm.Scenario.from_file(tmp_path / "nope.toml")


def test_evaluate_shapes_and_dtypes(tiny, tiny_map):
    n = tiny.n_points
    for name, shape, units, _ in tiny.outputs:
        assert tiny_map[name].shape == (n, *shape), name
    assert tiny_map["status"].dtype == np.int8
    assert tiny_map["within_limits"].dtype == np.bool_
    assert tiny_map["q"].dtype == np.float64
    ok = tiny_map["status"] <= 2
    assert ok.sum() >= n // 2
    assert np.all(np.isfinite(tiny_map["sum_abs_tau"][ok]))
    assert np.all(tiny_map["hand_position_error"][ok] <= 1e-5)  # solver.tolerance 1e-6, as the optimizer accepts it
    with pytest.raises(ValueError):
        tiny.evaluate(5, n + 1)
    with pytest.raises(ValueError):
        tiny.evaluate(4, 2)


def test_chunks_concatenate_to_the_whole(tiny, tiny_map):
    parts = [tiny.evaluate(a, b) for a, b in [(0, 5), (5, 6), (6, tiny.n_points)]]
    for name in tiny_map:
        joined = np.concatenate([p[name] for p in parts])
        np.testing.assert_array_equal(joined, tiny_map[name], err_msg=name)


def test_evaluate_point_is_the_row(tiny, tiny_map):
    p = tiny.evaluate_point(7)
    for name, value in p.items():
        np.testing.assert_array_equal(value, tiny_map[name][7], err_msg=name)


def test_matches_the_public_optimizer(tiny, tiny_map):
    masses = tiny.coords["mass"]
    for i in (0, 7, 11):
        im = np.unravel_index(i, tuple(tiny.dims.values()))[0]
        m = masses[im]
        payload = spacearm.Payload(m, com=[0.0, 0.0, 0.25], inertia=np.diag(np.full(3, 4.166666666666667 * (m / 100.0))))
        position, rotation = tiny.point_pose(i)
        r = spacearm.optimize_release(
            tiny.robot, "hand", payload, [0.1, 0, 0, 0, 0, 0], cost="sum_abs", torque_limits=tiny.torque_limits,
            starts=4, seed=1, max_iterations=150, grasp_position=position, grasp_orientation=rotation, tolerance=1e-6,
        )
        if r.status == "Infeasible":
            assert tiny_map["status"][i] == 3
            continue
        np.testing.assert_array_equal(r.q, tiny_map["q"][i])
        np.testing.assert_array_equal(r.tau, tiny_map["tau"][i])
        # The IME length at that posture, from the Robot.
        e = tiny.robot.ime(r.q, "hand", payload, torque_limits=tiny.torque_limits)
        assert abs(e.length_along([1, 0, 0, 0, 0, 0]) - tiny_map["ime_length"][i]) <= 1e-12 * tiny_map["ime_length"][i]


def test_an_unreachable_point_is_nan_with_a_status():
    sc = spacearm.Scenario.from_toml(text(replace=("x = { start = 4.2, stop = 4.8, count = 2 }", "x = 30.0")))
    out = sc.evaluate(0, sc.n_points)
    assert np.all(np.isin(out["status"], [3, 4]))
    assert np.all(np.isnan(out["q"])) and np.all(np.isnan(out["tau"]))
    assert not out["within_limits"].any()


def test_robot_pickles_from_its_model():
    robot = spacearm.Robot.from_urdf(str(SAT7), base="floating")
    robot.gravity = [0.0, 0.0, -1.0]
    robot.set_base_pose([1.0, 2.0, 3.0], [0.0, 0.0, np.sin(0.2), np.cos(0.2)])
    again = pickle.loads(pickle.dumps(robot))
    q = np.linspace(-0.5, 0.5, 7)
    np.testing.assert_array_equal(again.mass_matrix(q), robot.mass_matrix(q))
    np.testing.assert_array_equal(again.gravity, robot.gravity)
    np.testing.assert_array_equal(again.effort_limits, robot.effort_limits)
    for a, b in zip(again.base_pose, robot.base_pose):
        np.testing.assert_array_equal(a, b)
    assert again.frame_names == robot.frame_names
    ea = again.ime(q, "hand", spacearm.Payload(100.0, inertia=[1.0, 1.0, 1.0]))
    eb = robot.ime(q, "hand", spacearm.Payload(100.0, inertia=[1.0, 1.0, 1.0]))
    np.testing.assert_array_equal(ea.radii, eb.radii)


def test_scenario_pickles_with_its_model(tiny, tiny_map):
    again = pickle.loads(pickle.dumps(tiny))
    assert again == tiny
    out = again.evaluate(3, 5)
    for name in out:
        np.testing.assert_array_equal(out[name], tiny_map[name][3:5], err_msg=name)


def test_unpickling_in_a_fresh_interpreter_reads_no_file(tmp_path, tiny_map):
    # The scenario and its URDF copied, loaded, pickled; then the URDF is removed and a fresh
    # interpreter unpickles both and evaluates.
    urdf = tmp_path / "sat7.urdf"
    shutil.copy(SAT7, urdf)
    t = TINY.read_text().replace("../../../examples/models/sat7.urdf", "sat7.urdf")
    (tmp_path / "tiny.toml").write_text(t)
    sc = spacearm.Scenario.from_file(tmp_path / "tiny.toml")
    robot = spacearm.Robot.from_urdf(str(urdf), base="floating")
    blob = tmp_path / "blob.pkl"
    blob.write_bytes(pickle.dumps((sc, robot)))
    urdf.rename(tmp_path / "gone.urdf")
    code = (
        "import pickle, sys, numpy as np\n"
        "sc, robot = pickle.loads(open(sys.argv[1], 'rb').read())\n"
        "out = sc.evaluate(3, 5)\n"
        "np.save(sys.argv[2], out['q'])\n"
        "np.save(sys.argv[3], robot.mass_matrix(np.full(7, 0.3)))\n"
    )
    env = dict(os.environ)
    subprocess.run([sys.executable, "-c", code, str(blob), str(tmp_path / "q.npy"), str(tmp_path / "m.npy")], check=True, env=env, cwd=tmp_path)
    np.testing.assert_array_equal(np.load(tmp_path / "q.npy"), tiny_map["q"][3:5])
    ref = spacearm.Robot.from_urdf(str(SAT7), base="floating").mass_matrix(np.full(7, 0.3))
    np.testing.assert_array_equal(np.load(tmp_path / "m.npy"), ref)

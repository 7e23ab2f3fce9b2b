"""Bad input never crashes the interpreter: it raises ValueError (naming the argument and the
expected shape), spacearm.ModelError (a model that cannot be built) or, for a wrong Python type
of a name argument, TypeError."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import spacearm
from conftest import BROKEN, SAT7

BROKEN_URDFS = sorted(BROKEN.glob("*.urdf"))


def test_the_broken_corpus_is_there():
    assert len(BROKEN_URDFS) == 40


@pytest.mark.parametrize("path", BROKEN_URDFS, ids=lambda p: p.stem)
@pytest.mark.parametrize("base", ["fixed", "floating"])
def test_broken_urdf_is_a_model_error(path, base):
    with pytest.raises(spacearm.ModelError) as info:
        spacearm.Robot.from_urdf(path, base=base)
    assert str(info.value)  # the Rust message, naming the element
    with pytest.raises(spacearm.ModelError):
        spacearm.Robot.from_urdf_string(path.read_text(), base=base)


def test_model_error_messages_name_the_element():
    with pytest.raises(spacearm.ModelError, match="negative"):
        spacearm.Robot.from_urdf(BROKEN / "negative_mass.urdf")
    with pytest.raises(spacearm.ModelError, match="could not read"):
        spacearm.Robot.from_urdf(BROKEN / "does_not_exist.urdf")
    assert issubclass(spacearm.ModelError, Exception) and not issubclass(spacearm.ModelError, ValueError)
    assert issubclass(spacearm.SingularError, ValueError)


@pytest.mark.parametrize(
    "xml",
    ["", "<robot/>", "not xml at all", "<robot name='x'><link name='a'/><joint/></robot>", "<" * 10000, "<robot>" + "<link>" * 200 + "</robot>", "\x00\x01"],
)
def test_garbage_urdf_strings(xml):
    with pytest.raises(spacearm.ModelError):
        spacearm.Robot.from_urdf_string(xml)


def test_bad_base_and_builtin_names():
    with pytest.raises(ValueError, match="base"):
        spacearm.Robot.from_urdf(SAT7, base="flying")
    with pytest.raises(ValueError, match="name"):
        spacearm.Robot.builtin("r2d2")
    with pytest.raises(ValueError, match="base"):
        spacearm.Robot.builtin("jumping_leg", base="floating")


@pytest.fixture(scope="module", params=["fixed", "floating"])
def sat(request):
    return spacearm.Robot.from_urdf(SAT7, base=request.param)


BAD_VECTORS = [
    ("short", [0.0] * 3, "shape"),
    ("long", [0.0] * 30, "shape"),
    ("2-D", np.zeros((7, 1)), "shape"),
    ("scalar", 0.5, "shape"),
    ("nan", [0.0, math.nan, 0, 0, 0, 0, 0], "not finite"),
    ("inf", [0.0, 0, 0, 0, 0, 0, -math.inf], "not finite"),
    ("string", "abcdefg", "float"),
    ("strings", ["a"] * 7, "float"),
    ("object", np.array([None] * 7, dtype=object), "float"),
    ("complex", np.ones(7, dtype=complex), "float"),
    ("bool", np.ones(7, dtype=bool), "float"),
    ("ragged", [[0.0], [0.0, 1.0]], "float"),
    ("dict", {"a": 1}, "float"),
    ("none-list", [None] * 7, "float"),
]


@pytest.mark.parametrize("what,bad,match", BAD_VECTORS, ids=[b[0] for b in BAD_VECTORS])
def test_bad_q_everywhere(sat, what, bad, match):
    p = spacearm.Payload(10.0)
    calls = [
        lambda: sat.mass_matrix(bad),
        lambda: sat.jacobian(bad, "hand"),
        lambda: sat.center_of_mass(bad),
        lambda: sat.frame_placement(bad, "hand"),
        lambda: sat.gravity_torques(bad),
        lambda: sat.rnea(bad, np.zeros(sat.nv), np.zeros(sat.nv)),
        lambda: sat.aba(bad, np.zeros(sat.nv), np.zeros(sat.nv)),
        lambda: sat.ime(bad, "hand", p, axes=["vx", "vy", "vz"]),
        lambda: sat.dme(bad, "hand"),
        lambda: sat.mfe(bad, "hand"),
    ]
    if sat.base == "floating":
        calls.append(lambda: sat.free_flying(bad, "hand"))
    for call in calls:
        with pytest.raises(ValueError, match=match) as info:
            call()
        assert str(info.value).startswith("q:"), str(info.value)
        if match == "shape":
            assert f"({sat.nq},)" in str(info.value)


def test_wrong_velocity_shapes_name_the_argument(sat):
    q = sat.neutral()
    nv = sat.nv
    with pytest.raises(ValueError, match=rf"^v: expected shape \({nv},\)"):
        sat.rnea(q, np.zeros(nv - 1), np.zeros(nv))
    with pytest.raises(ValueError, match=r"^a: .*not finite"):
        sat.rnea(q, np.zeros(nv), np.full(nv, np.nan))
    with pytest.raises(ValueError, match=r"^tau:"):
        sat.aba(q, np.zeros(nv), np.zeros(nv + 2))


def test_unknown_frame_and_axes(sat):
    q = sat.neutral()
    with pytest.raises(ValueError, match="frame: unknown frame 'paw'"):
        sat.jacobian(q, "paw")
    with pytest.raises(ValueError, match="frame"):
        sat.ime(q, "paw", 1.0)
    with pytest.raises(TypeError):
        sat.jacobian(q, 3)
    with pytest.raises(ValueError, match="axes"):
        sat.dme(q, "hand", axes=["vx", "vq"])
    with pytest.raises(ValueError, match="axes"):
        sat.dme(q, "hand", axes=["vx", "vx"])
    with pytest.raises(ValueError, match="axes"):
        sat.dme(q, "hand", axes=[])
    with pytest.raises(ValueError, match="axes"):
        sat.dme(q, "hand", axes=5)
    with pytest.raises(ValueError, match="variant"):
        sat.dme(q, "hand", variant="best")


def test_bad_torque_limits(sat):
    q = sat.neutral()
    for bad in ([1.0] * 3, [-1.0] * 7, [0.0] * 7, [np.nan] * 7, -5.0, "x"):
        with pytest.raises(ValueError, match="torque_limits"):
            sat.dme(q, "hand", torque_limits=bad, axes=["vx"])


@pytest.mark.parametrize("base", ["fixed", "floating"])
@pytest.mark.parametrize("tiny", [1e-10, 1e-12])
def test_a_tiny_torque_limit_is_refused_by_every_set(base, tiny):
    """One rule (issue 13 item 7): a limit below 1e-6 times the largest is a ValueError naming
    torque_limits[1] and its joint, for the IME, the DME and the MFE alike (before: +inf radii
    of a bounded IME, a SingularError of the DME)."""
    robot = spacearm.Robot.from_urdf(SAT7, base=base)
    q = np.linspace(0.3, 1.5, robot.nq)
    limits = np.full(robot.nq, 100.0)
    limits[1] = tiny
    calls = [
        lambda: robot.ime(q, "hand", spacearm.Payload(50.0, inertia=[5.0, 5.0, 5.0]), torque_limits=limits),
        lambda: robot.dme(q, "hand", torque_limits=limits),
        lambda: robot.mfe(q, "hand", torque_limits=limits),
        lambda: robot.dme(q, "hand", torque_limits=limits, axes=["vx", "vy", "vz"], variant="torque_optimal"),
    ]
    for call in calls:
        with pytest.raises(ValueError, match=r"torque_limits\[1\] \(joint 'joint2'\) is .*below 1e-6 times"):
            call()
    limits[1] = 1e-4  # at the threshold: accepted
    assert np.all(np.isfinite(robot.ime(q, "hand", 50.0, torque_limits=limits, axes=["vx", "vy", "vz"]).radii))


def test_bad_payloads():
    for kwargs, match in [
        (dict(mass=-1.0), "mass"),
        (dict(mass=0.0), "mass"),
        (dict(mass=math.nan), "mass"),
        (dict(mass="heavy"), "mass"),
        (dict(mass=1.0, com=[0, 0]), "com"),
        (dict(mass=1.0, com=[0, 0, math.inf]), "com"),
        (dict(mass=1.0, inertia=[[1, 0, 0], [0, 1, 0]]), "inertia"),
        (dict(mass=1.0, inertia=[1.0, 1.0, 5.0]), "triangle"),
        (dict(mass=1.0, inertia=[-1.0, 1.0, 1.0]), "inertia"),
        (dict(mass=1.0, inertia=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "symmetric"),
    ]:
        with pytest.raises(ValueError, match=match):
            spacearm.Payload(**kwargs)
    p = spacearm.Payload(1.0)
    for bad in (np.eye(3) * 2, np.diag([1.0, 1.0, -1.0]), np.eye(2), np.full((3, 3), np.nan)):
        with pytest.raises(ValueError, match="rotation"):
            p.spatial_inertia(bad)


def test_bad_payload_arguments(sat):
    q = sat.neutral()
    for bad in (-1.0, 0.0, "x", None, [1.0, 2.0]):
        with pytest.raises((ValueError, TypeError), match="payload"):
            sat.ime(q, "hand", bad, axes=["vx"])


def test_not_positive_definite_is_mapped_by_the_matrix_it_names(sat):
    """The capability error `NotPositiveDefinite` is mapped by the argument it names, not by its
    message: the payload's inertia (the caller's input) is a plain ValueError naming `payload`
    with the way out; a computed mass matrix is a SingularError."""
    q = np.full(sat.nq, 0.3)
    for call in (lambda: sat.ime(q, "hand", 10.0), lambda: sat.ime_batch(np.tile(q, (2, 1)), "hand", 10.0)):
        with pytest.raises(ValueError, match=r"payload: .*point mass has no rotational inertia.*axes=") as info:
            call()
        assert not isinstance(info.value, spacearm.SingularError)
    # link7 a rod along joint7's axis (izz = 0): joint 7 moves no inertia, H* (M) is singular.
    xml = SAT7.read_text()
    i = xml.index('<link name="link7">')
    j = xml.index("</link>", i)
    xml = xml[:i] + re.sub(r'izz="[^"]*"', 'izz="0.0"', xml[i:j]) + xml[j:]
    rod = spacearm.Robot.from_urdf_string(xml, base=sat.base)
    with pytest.raises(spacearm.SingularError, match="mass_matrix"):
        rod.ime(q, "hand", spacearm.Payload(10.0, inertia=[1.0, 1.0, 1.0]))
    with pytest.raises(spacearm.SingularError, match="mass_matrix"):
        rod.dme(q, "hand")


def test_bad_free_flying_payload_matrices():
    r = spacearm.Robot.builtin("sat7")
    ff = r.free_flying(np.full(7, 0.3), "hand")
    for bad, match in [(np.eye(5), "W"), (np.full((6, 6), np.nan), "W"), (-np.eye(6), "W"), (np.zeros((6, 6)), "W"), ("w", "W")]:
        with pytest.raises(ValueError, match=match):
            ff.effective_payload(bad)


def test_bad_gravity_and_base_pose(sat):
    with pytest.raises(ValueError, match="gravity"):
        sat.gravity = [0, 0]
    with pytest.raises(ValueError, match="gravity"):
        sat.gravity = [0, 0, np.nan]
    with pytest.raises(ValueError, match="quaternion"):
        sat.set_base_pose([0, 0, 0], [0, 0, 0, 2])
    with pytest.raises(ValueError, match="position"):
        sat.set_base_pose([0, 0], [0, 0, 0, 1])
    assert sat.base_pose[1].tolist() == [0, 0, 0, 1]


def test_bad_batches(sat):
    for bad, match in [(np.zeros(7), "shape"), (np.zeros((4, 6)), "shape"), (np.full((3, 7), np.nan), "not finite"), ("x", "float")]:
        with pytest.raises(ValueError, match=match):
            sat.mass_matrix_batch(bad)
        with pytest.raises(ValueError, match="^qs:"):
            sat.dme_batch(bad, "hand")
    with pytest.raises(ValueError, match="direction"):
        sat.dme_batch(np.zeros((2, 7)), "hand", axes=["vx", "vz"], direction=[0, 0])
    with pytest.raises(ValueError, match="direction"):
        sat.dme_batch(np.zeros((2, 7)), "hand", axes=["vx", "vz"], direction=[1, 0, 0])
    with pytest.raises(ValueError, match="on_error"):
        sat.dme_batch(np.zeros((2, 7)), "hand", on_error="ignore")


def test_singular_posture_is_a_singular_error():
    # The 7-DOF arm stretched straight up: J loses rank for a 6-D task.
    r = spacearm.Robot.builtin("arm_7dof")
    r.gravity = [0, 0, 0]
    with pytest.raises(spacearm.SingularError):
        r.dme(np.zeros(7), "hand")


def test_ellipsoid_query_errors():
    r = spacearm.Robot.builtin("jumping_leg")
    e = r.ime(np.radians([45, 90]), "hip", 1.0, axes=["vx", "vz"])
    with pytest.raises(ValueError, match=r"d: expected shape \(2,\)"):
        e.length_along([1, 0, 0])
    with pytest.raises(ValueError, match="zero"):
        e.length_along([0, 0])
    with pytest.raises(ValueError, match="axes"):
        e.section(["vy"])


def test_random_garbage_does_not_crash():
    """A seeded fuzz over every method with values drawn from a pool of awkward inputs: each
    call returns or raises a Python exception; none brings the interpreter down."""
    rng = np.random.default_rng(0)
    pool = [
        None, 0, -1, 1e308, -1e308, math.nan, math.inf, "", "hand", "vx", [], [[]], (), {},
        np.zeros(0), np.zeros(7), np.ones(13), np.zeros((7, 7)), np.zeros((0, 7)), np.zeros((2, 7)),
        np.full(7, 1e300), np.full(7, -1e300), np.full((2, 7), 1e200), np.arange(7, dtype=np.int64),
        np.ones(7, dtype=np.float32), np.zeros((6, 6)), np.eye(6), spacearm.Payload(1.0), object(), b"\x00",
        np.zeros(7)[::2], np.zeros((7, 2))[:, 0], ["vx", "wz"], [1e-300] * 7,
    ]
    robots = [spacearm.Robot.builtin("sat7"), spacearm.Robot.builtin("arm_7dof"), spacearm.Robot.builtin("jumping_leg")]
    methods = [
        ("mass_matrix", 1), ("rnea", 3), ("aba", 3), ("jacobian", 2), ("center_of_mass", 1), ("frame_placement", 2),
        ("free_flying", 2), ("ime", 3), ("dme", 2), ("mfe", 2), ("ime_batch", 3), ("dme_batch", 2), ("free_flying_batch", 2),
        ("mass_matrix_batch", 1), ("jacobian_batch", 2), ("nonlinear_effects", 2), ("gravity_torques", 1),
    ]
    for _ in range(3000):
        r = robots[rng.integers(len(robots))]
        name, nargs = methods[rng.integers(len(methods))]
        args = [pool[rng.integers(len(pool))] for _ in range(nargs)]
        try:
            getattr(r, name)(*args)
        except (ValueError, TypeError, spacearm.ModelError):
            pass

"""The exact capability polytopes (docs/theory.md §7) from Python: against pycapacity's force and
acceleration polytopes on Panda, UR5 and Kinova (example-robot-data), against scipy LPs of the
defining inequalities, against the ellipsoid of the same call (inside, and √N times it around),
the batch forms against loops of single calls, and the plot."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.optimize import linprog

import spacearm
from conftest import SAT7, robot_path

pyc = pytest.importorskip("pycapacity.robot")

# End-effector frames of the example-robot-data arms (the last link of the arm chain).
ARMS = {"panda": "panda_link8", "ur5": "ee_link", "kinova": "j2s6s200_end_effector"}


def arm(name: str):
    xml = re.sub(r"<mimic\b[^>]*/>", "", robot_path(name).read_text())
    robot = spacearm.Robot.from_urdf_string(xml, base="fixed")
    robot.gravity = [0.0, 0.0, 0.0]
    return robot


def limits_and_q(robot, rng):
    lo, hi = np.asarray(robot.lower_limits), np.asarray(robot.upper_limits)
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    tau = rng.uniform(5.0, 80.0, size=robot.nq)
    return tau, rng.uniform(lo, hi)


def support(vertices: np.ndarray, d: np.ndarray) -> float:
    return float(np.max(vertices @ d))


def assert_same_set(ours: np.ndarray, theirs: np.ndarray, rng, what: str):
    """Support functions in 100 random directions, and every one of our vertices among theirs."""
    scale = np.max(np.linalg.norm(theirs, axis=1))
    for _ in range(100):
        d = rng.normal(size=ours.shape[1])
        d /= np.linalg.norm(d)
        assert abs(support(ours, d) - support(theirs, d)) <= 1e-7 * scale, what
    for v in ours:
        assert np.min(np.linalg.norm(theirs - v, axis=1)) <= 1e-7 * scale, f"{what}: vertex {v} not among pycapacity's"


@pytest.mark.parametrize("name", sorted(ARMS))
def test_force_polytope_matches_pycapacity(name):
    robot, frame = arm(name), ARMS[name]
    rng = np.random.default_rng(11)
    for _ in range(3):
        tau, q = limits_and_q(robot, rng)
        ours = robot.mfe_polytope(q, frame, torque_limits=tau, axes=["vx", "vy", "vz"])
        j = robot.jacobian(q, frame)[:3]
        theirs = pyc.force_polytope(j, tau, -tau)
        assert_same_set(np.asarray(ours.vertices), np.asarray(theirs.vertices).T, rng, f"{name} force polytope")
        assert ours.faces is not None and ours.volume > 0


@pytest.mark.parametrize("name", sorted(ARMS))
def test_acceleration_polytope_matches_pycapacity(name):
    robot, frame = arm(name), ARMS[name]
    rng = np.random.default_rng(12)
    for _ in range(3):
        tau, q = limits_and_q(robot, rng)
        ours = robot.dme_polytope(q, frame, torque_limits=tau, axes=["vx", "vy", "vz"])
        j = robot.jacobian(q, frame)[:3]
        theirs = pyc.acceleration_polytope(j, robot.mass_matrix(q), tau, -tau)
        assert_same_set(np.asarray(ours.vertices), np.asarray(theirs.vertices).T, rng, f"{name} acceleration polytope")


def test_box_section_support_against_scipy_lp():
    """The static force polytope with gravity, {F : |JᵀF + G| <= τ}, by linprog in random directions."""
    robot = arm("panda")
    robot.gravity = [0.0, 0.0, -9.81]
    rng = np.random.default_rng(13)
    frame = ARMS["panda"]
    for _ in range(3):
        tau, q = limits_and_q(robot, rng)
        tau = tau + 40.0  # enough to hold the arm
        p = robot.mfe_polytope(q, frame, torque_limits=tau, axes=["vx", "vy", "vz", "wx", "wy", "wz"])
        jt = robot.jacobian(q, frame).T
        g = robot.gravity_torques(q)
        a_ub = np.vstack([jt, -jt])
        b_ub = np.concatenate([tau - g, tau + g])
        for _ in range(20):
            d = rng.normal(size=6)
            d /= np.linalg.norm(d)
            lp = linprog(-d, A_ub=a_ub, b_ub=b_ub, bounds=[(None, None)] * 6, method="highs")
            assert lp.status == 0
            assert abs(p.support(d) - (-lp.fun)) <= 1e-7 * (1 + abs(lp.fun))


def test_free_flying_zonotope_support_is_the_sum_of_generators():
    """sat7's 6-D free-flying IME zonotope: h(d) = Σ|dᵀgᵢ| τᵢ with gᵢ = columns of
    ((W·S)⁻¹ + Λ*⁻¹)⁻¹ J* H*⁻¹, computed here from the free-flying terms."""
    robot = spacearm.Robot.from_urdf(SAT7, base="floating")
    rng = np.random.default_rng(14)
    payload = spacearm.Payload(50.0, com=[0.0, 0.0, 0.2], inertia=np.diag([1.0, 0.8, 0.6]))
    tau = np.full(robot.nq, 20.0)
    for _ in range(3):
        q = rng.uniform(-2.5, 2.5, size=robot.nq)
        p = robot.ime_polytope(q, "hand", payload, torque_limits=tau)
        ff = robot.free_flying(q, "hand")
        js, h = np.asarray(ff.J_star), np.asarray(ff.H_star)
        ws = np.asarray(ff.effective_payload(payload))
        hinv = np.linalg.inv(h)
        g = np.linalg.solve(np.linalg.inv(ws) + js @ hinv @ js.T, js @ hinv) * tau
        assert p.dim == 6 and np.asarray(p.vertices).shape[0] > 7
        for _ in range(30):
            d = rng.normal(size=6)
            d /= np.linalg.norm(d)
            assert abs(p.support(d) - np.sum(np.abs(d @ g))) <= 1e-8 * np.sum(np.abs(d @ g))


@pytest.mark.parametrize("variant", ["paper", "torque_optimal"])
def test_the_ellipsoid_is_inside_and_the_polytope_within_root_n(variant):
    robot = spacearm.Robot.from_urdf(SAT7, base="floating")
    rng = np.random.default_rng(15)
    for _ in range(3):
        q = rng.uniform(-2.5, 2.5, size=robot.nq)
        p = robot.ime_polytope(q, "hand", 30.0, torque_limits=10.0, axes=["vx", "vy", "vz"], variant=variant)
        e = p.ellipsoid
        assert e is not None and p.variant == variant and p.kind == "ime"
        for _ in range(30):
            d = rng.normal(size=3)
            assert e.length_along(d) <= p.length_along(d) * (1 + 1e-9) + 1e-12
            assert p.length_along(d) <= np.sqrt(robot.nq) * e.length_along(d) * (1 + 1e-9)
        # The same object the ellipsoid call returns.
        direct = robot.ime(q, "hand", 30.0, torque_limits=10.0, axes=["vx", "vy", "vz"], variant=variant)
        np.testing.assert_allclose(direct.radii, e.radii, rtol=1e-12)


def test_properties_and_errors():
    robot = spacearm.Robot.from_urdf(SAT7, base="floating")
    q = np.linspace(-1.0, 1.0, robot.nq)
    p = robot.ime_polytope(q, "hand", 30.0, torque_limits=10.0, axes=["vx", "vz"])
    a, b = p.halfspaces
    v = np.asarray(p.vertices)
    assert a.shape[1] == 2 and np.all(v @ a.T <= b + 1e-9 * np.max(np.abs(b)))
    assert p.boundary is not None and p.faces is None and p.volume > 0
    assert p.contains(p.center) and not p.contains(p.center + 10 * np.max(np.abs(v)))
    c, r = p.chebyshev_center()
    assert r > 0 and p.contains(c)
    assert "Polytope(kind='ime'" in repr(p) and p.units == ["N", "N"]
    with pytest.raises(ValueError, match="d"):
        p.length_along([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="variant"):
        robot.ime_polytope(q, "hand", 30.0, variant="exact")
    with pytest.raises(ValueError, match="torque_limits"):
        robot.ime_polytope(q, "hand", 30.0, torque_limits=[1.0, 0.0, 1, 1, 1, 1, 1])


def test_batches_equal_single_calls():
    robot = spacearm.Robot.from_urdf(SAT7, base="floating")
    rng = np.random.default_rng(16)
    qs = rng.uniform(-2.5, 2.5, size=(12, robot.nq))
    d = np.array([1.0, 0.0, 0.5])
    out = robot.ime_polytope_batch(qs, "hand", 30.0, torque_limits=10.0, axes=["vx", "vy", "vz"], direction=d)
    for i, q in enumerate(qs):
        p = robot.ime_polytope(q, "hand", 30.0, torque_limits=10.0, axes=["vx", "vy", "vz"])
        assert out["volume"][i] == p.volume and out["length"][i] == p.length_along(d)
        assert out["vertex_count"][i] == np.asarray(p.vertices).shape[0]
    assert out["valid"].all()
    bad = qs.copy()
    bad[3, 0] = np.nan
    with pytest.raises(ValueError):
        robot.dme_polytope_batch(bad, "hand", torque_limits=10.0)


def test_plot_draws_polygon_section_and_faces():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spacearm import plot

    robot = spacearm.Robot.from_urdf(SAT7, base="floating")
    q = np.linspace(-1.0, 1.0, robot.nq)
    cube = spacearm.Payload(30.0, com=[0.0, 0.0, 0.2], inertia=np.diag([0.5, 0.5, 0.5]))
    p6 = robot.ime_polytope(q, "hand", cube, torque_limits=10.0)
    fig, ax = plt.subplots()
    artists = plot.polytope(ax, p6, dims=["vx", "vz"])
    assert len(artists) >= 3  # fill, outline, the ellipsoid's section
    poly = artists[0].get_xy()
    a, b = p6.halfspaces
    for x in poly[:-1]:
        full = np.zeros(6)
        full[[0, 2]] = x
        assert np.all(a @ full <= b + 1e-6 * np.max(np.abs(b)))
    p3 = robot.ime_polytope(q, "hand", 30.0, torque_limits=10.0, axes=["vx", "vy", "vz"])
    fig3 = plt.figure()
    ax3 = fig3.add_subplot(projection="3d")
    assert plot.polytope(ax3, p3)
    with pytest.raises(ValueError, match="3-D"):
        plot.polytope(ax3, p6, dims=["vx", "vy", "vz"])
    plt.close("all")

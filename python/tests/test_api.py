"""The Python surface (docs/python.md): names, shapes, dtypes, defaults, and the built-in models."""

from __future__ import annotations

import numpy as np
import pytest

import spacearm
from conftest import SAT7, TWO_ARM


def test_module_exports():
    for name in ("Robot", "Payload", "Ellipsoid", "FreeFlying", "EllipsoidBatch", "FreeFlyingBatch", "ModelError", "SingularError", "AXES"):
        assert hasattr(spacearm, name), name
    assert spacearm.AXES == ("vx", "vy", "vz", "wx", "wy", "wz")
    assert isinstance(spacearm.__version__, str)
    assert spacearm.Robot.__doc__ and spacearm.Robot.ime.__doc__ and "N·m" in spacearm.Robot.ime.__doc__


def test_robot_properties_fixed_and_floating():
    fixed = spacearm.Robot.from_urdf(TWO_ARM, base="fixed")
    floating = spacearm.Robot.from_urdf(str(TWO_ARM), base="floating")
    assert (fixed.nq, fixed.nv, floating.nq, floating.nv) == (6, 6, 6, 12)
    assert fixed.base == "fixed" and floating.base == "floating" and fixed.base_link == "base"
    assert fixed.joint_names == ["left_j1", "left_j2", "left_j3", "right_j1", "right_j2", "right_j3"]
    assert len(fixed.frame_names) == 12 and "left_tool" in fixed.frame_names
    assert fixed.total_mass == pytest.approx(1114.0, rel=1e-12)
    np.testing.assert_array_equal(fixed.gravity, [0, 0, -9.81])
    np.testing.assert_array_equal(floating.gravity, [0, 0, 0])
    np.testing.assert_array_equal(fixed.effort_limits, np.full(6, 100.0))
    np.testing.assert_array_equal(fixed.lower_limits, np.full(6, -np.pi))
    n = fixed.neutral()
    assert n.dtype == np.float64 and n.shape == (6,)
    assert repr(floating) == "Robot(name='two_arm', base='floating', nq=6, nv=12)"


def test_output_shapes_and_dtypes():
    r = spacearm.Robot.from_urdf(SAT7, base="floating")
    q = np.full(r.nq, 0.2)
    v = np.zeros(r.nv)
    for out, shape in [
        (r.mass_matrix(q), (13, 13)),
        (r.rnea(q, v, v), (13,)),
        (r.aba(q, v, v), (13,)),
        (r.jacobian(q, "hand"), (6, 13)),
        (r.frame_placement(q, "hand"), (4, 4)),
        (r.center_of_mass(q), (3,)),
        (r.gravity_torques(q), (13,)),
        (r.nonlinear_effects(q, v), (13,)),
    ]:
        assert out.shape == shape and out.dtype == np.float64 and out.flags.c_contiguous
    ff = r.free_flying(q, "hand")
    assert ff.J_star.shape == (6, 7) and ff.H_star.shape == (7, 7)
    for m in (ff.R_h, ff.K, ff.M_c, ff.effective_payload(spacearm.Payload(10.0)), ff.lambda_star()):
        assert m.shape == (6, 6)
    assert ff.com.shape == (3,) and ff.total_mass == pytest.approx(1070.0) and ff.frame == "hand"
    np.testing.assert_allclose(ff.H_star, ff.H_star.T, rtol=0, atol=0)
    assert np.all(np.linalg.eigvalsh(ff.H_star) > 0)


def test_inputs_accept_lists_ints_and_views():
    r = spacearm.Robot.builtin("arm_7dof")
    q = np.array([0.1, -0.4, 0.7, 1.1, -0.3, 0.5, 0.2])
    m = r.mass_matrix(q)
    np.testing.assert_array_equal(r.mass_matrix(q.tolist()), m)
    np.testing.assert_array_equal(r.mass_matrix(tuple(q)), m)
    np.testing.assert_array_equal(r.mass_matrix(q.astype(np.float32).astype(np.float64)), r.mass_matrix(q.astype(np.float32)))
    np.testing.assert_array_equal(r.mass_matrix(np.zeros(7, dtype=int)), r.mass_matrix(np.zeros(7)))
    strided = np.zeros(14)
    strided[::2] = q
    np.testing.assert_array_equal(r.mass_matrix(strided[::2]), m)


def test_free_flying_formulas_hold():
    r = spacearm.Robot.builtin("sat7")
    q = np.array([0.3, -0.8, 0.2, 1.1, -0.4, 0.6, 0.1])
    ff = r.free_flying(q, "hand")
    r_gh = ff.hand_point - ff.com
    skew = np.array([[0, -r_gh[2], r_gh[1]], [r_gh[2], 0, -r_gh[0]], [-r_gh[1], r_gh[0], 0]])
    np.testing.assert_allclose(ff.R_h[:3, 3:], -skew, atol=1e-15)
    rinv = np.linalg.inv(ff.R_h)
    np.testing.assert_allclose(ff.K, rinv.T @ ff.M_c @ rinv, rtol=1e-12, atol=1e-9)
    w = spacearm.Payload(100.0, inertia=[5, 5, 5]).spatial_inertia()
    ws = ff.effective_payload(w)
    np.testing.assert_allclose(ws, np.linalg.inv(np.linalg.inv(w) + np.linalg.inv(ff.K)), rtol=1e-9)
    # W·S is never larger than W or K (Loewner order).
    assert np.linalg.eigvalsh(w - ws).min() > -1e-9 and np.linalg.eigvalsh(ff.K - ws).min() > -1e-9
    np.testing.assert_allclose(r.center_of_mass(q), ff.com, rtol=1e-14)


def test_payload():
    p = spacearm.Payload(2.0)
    assert p.mass == 2.0 and p.com.tolist() == [0, 0, 0] and np.all(p.inertia == 0)
    w = p.spatial_inertia()
    np.testing.assert_array_equal(w, np.diag([2.0, 2, 2, 0, 0, 0]))
    p2 = spacearm.Payload(2.0, com=(0.0, 0.0, 0.5), inertia=np.diag([1.0, 1.0, 1.5]))
    # spatial_inertia(R): world-aligned at the hand point, c = R c_h, I_c = R I_h Rᵀ
    # (docs/theory.md §4.3), against W built by hand: c = (0, -0.5, 0), I_c = diag(1, 1.5, 1).
    rot = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
    cx = np.array([[0.0, 0, -0.5], [0, 0, 0], [0.5, 0, 0]])  # (0, -0.5, 0)×
    w_world = np.zeros((6, 6))
    w_world[:3, :3] = 2.0 * np.eye(3)
    w_world[:3, 3:] = -2.0 * cx
    w_world[3:, :3] = 2.0 * cx
    w_world[3:, 3:] = np.diag([1.0, 1.5, 1.0]) - 2.0 * cx @ cx
    np.testing.assert_allclose(p2.spatial_inertia(rot), w_world, rtol=0, atol=1e-15)
    # Without a rotation, hand axes: c_h = (0, 0, 0.5), I_h = diag(1, 1, 1.5).
    ch = np.array([[0.0, -0.5, 0], [0.5, 0, 0], [0, 0, 0]])
    w_hand = np.block([[2.0 * np.eye(3), -2.0 * ch], [2.0 * ch, np.diag([1.0, 1.0, 1.5]) - 2.0 * ch @ ch]])
    np.testing.assert_allclose(p2.spatial_inertia(), w_hand, rtol=0, atol=1e-15)
    np.testing.assert_allclose(p2.spatial_inertia(np.eye(3)), w_hand, rtol=0, atol=1e-15)
    # The payload itself keeps its hand-frame description.
    assert p2.com.tolist() == [0, 0, 0.5]
    assert not hasattr(p2, "in_world")
    assert spacearm.Payload(1.0, inertia=[1, 2, 2]).inertia.tolist() == [[1, 0, 0], [0, 2, 0], [0, 0, 2]]
    assert "Payload(mass=2" in repr(p2)


def test_ellipsoid_queries():
    r = spacearm.Robot.builtin("jumping_leg")
    r.gravity = [0, 0, 0]
    e = r.ime(np.radians([45, 90]), "hip", 1.0, axes=["vz", "vx"])  # any order: canonical result
    assert e.task_axes == ["vx", "vz"] and e.kind == "ime" and e.units == ["N", "N"] and e.dim == 2
    assert e.center.shape == (2,) and e.radii.shape == (2,) and e.axes.shape == (2, 2)
    assert not e.empty and e.bounded and e.index > 0 and e.residual_sq == 0.0
    np.testing.assert_allclose(e.axes.T @ e.axes, np.eye(2), atol=1e-14)
    assert e.radii[0] >= e.radii[1]
    for k in range(2):
        assert e.length_along(e.axes[:, k]) == pytest.approx(e.radii[k], rel=1e-12)
        assert e.contains(0.999 * e.radii[k] * e.axes[:, k]) and not e.contains(1.001 * e.radii[k] * e.axes[:, k])
    assert e.reach_along([0, 1]) == pytest.approx(e.length_along([0, 1]))  # centred at zero
    assert e.volume() == pytest.approx(np.pi * e.radii.prod())
    np.testing.assert_allclose(e.shape(), np.linalg.inv(e.axes @ np.diag(e.radii**2) @ e.axes.T), rtol=1e-12)
    s = e.section(["vz"])
    assert s.task_axes == ["vz"] and s.radii[0] == pytest.approx(e.length_along([0, 1]), rel=1e-12)
    assert "Ellipsoid(kind='ime'" in repr(e)
    d = r.dme(np.radians([45, 90]), "hip", axes=["vx", "vz"])
    assert d.kind == "dme" and d.units == ["m/s²", "m/s²"]


def test_empty_ime_with_gravity_is_reported():
    """A redundant arm whose joints cannot even hold it against gravity: empty, not NaN (the
    bias outside range(L⁻¹Jᵀ) cannot be cancelled by any wrench)."""
    r = spacearm.Robot.builtin("arm_7dof")
    q = np.array([0.1, 0.5, 0.2, 0.8, 0.1, 0.3, 0.2])
    e = r.ime(q, "hand", 1.0, torque_limits=100.0, axes=["vz"])
    assert e.empty and np.all(e.radii == 0) and e.residual_sq >= 1 and e.reach_along([1]) is None
    assert e.length_along([1]) == 0.0 and not e.contains([0.0])
    assert not r.ime(q, "hand", 1.0, torque_limits=5000.0, axes=["vz"]).empty


def test_gravity_and_base_pose_round_trip():
    r = spacearm.Robot.builtin("sat7")
    r.gravity = (0, 0, -1.62)
    np.testing.assert_array_equal(r.gravity, [0, 0, -1.62])
    r.set_base_pose([1, 2, 3])
    p, quat = r.base_pose
    assert p.tolist() == [1, 2, 3] and quat.tolist() == [0, 0, 0, 1]
    np.testing.assert_allclose(r.frame_placement(np.zeros(7), "satellite")[:3, 3], [1, 2, 3])


def test_builtin_matches_urdf():
    a = spacearm.Robot.builtin("sat7")
    b = spacearm.Robot.from_urdf(SAT7, base="floating")
    q = np.random.default_rng(0).uniform(-2, 2, 7)
    np.testing.assert_allclose(a.mass_matrix(q), b.mass_matrix(q), rtol=1e-12, atol=1e-12)
    assert spacearm.Robot.builtin("arm_7dof", base="floating").nv == 13
    leg = spacearm.Robot.builtin("jumping_leg")
    assert leg.frame_names == ["foot", "shank", "thigh", "hip"]


def test_to_urdf_round_trip():
    r = spacearm.Robot.from_urdf(TWO_ARM, base="floating")
    again = spacearm.Robot.from_urdf_string(r.to_urdf(), base="floating")
    q = np.linspace(-1, 1, r.nq)
    np.testing.assert_allclose(again.mass_matrix(q), r.mass_matrix(q), rtol=1e-12, atol=1e-12)


def test_threads_share_a_robot():
    """Single calls from several threads on one Robot stay correct (its Data is locked)."""
    import concurrent.futures

    r = spacearm.Robot.builtin("sat7")
    qs = np.random.default_rng(1).uniform(-2, 2, size=(400, 7))
    expected = [r.mass_matrix(q) for q in qs]
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        got = list(pool.map(r.mass_matrix, qs))
    for a, b in zip(got, expected):
        np.testing.assert_array_equal(a, b)

"""The free-flying IME / DME / MFE go through the allocation-free workspace kernel (cached per
robot and task). Its numbers equal the formulas of docs/theory.md §4.5 evaluated in numpy on the robot's own
J*, H*, K (`robot.free_flying`), for rigid and point-mass payloads on 6-D and 3-D tasks, and the
cache never leaks one task's limits, axes or frame into another call."""

from __future__ import annotations

import numpy as np
import pytest

import spacearm
from conftest import SAT7, payload_in_hand
from test_ime import effective_on_axes, np_ellipsoid, np_torque_map, spatial_inertia, torque_optimal

AX3 = ["vx", "vy", "vz"]


@pytest.fixture(scope="module")
def sat():
    return spacearm.Robot.from_urdf(SAT7, base="floating")


def reference(r, q, frame, w, axes, limits, variant, kind="ime"):
    """radii, axes, index of the set from numpy on r.free_flying(q, frame); `w` the payload's
    spatial inertia about the hand point in world axes (6, 6)."""
    ff = r.free_flying(q, frame)
    idx = list(range(6)) if axes is None else [spacearm.AXES.index(a) for a in axes]
    js, hs, k = ff.J_star[idx], ff.H_star, ff.K
    if kind == "dme":
        lam = np.linalg.inv(js @ np.linalg.solve(hs, js.T))
        q_mat = js.T @ lam
        a = q_mat / limits[:, None]
    else:
        if kind == "ime":
            mp = effective_on_axes(w - w @ np.linalg.solve(k + w, w), idx)
        else:
            mp = effective_on_axes(k, idx)
        a, q_mat, _ = np_torque_map(js, hs, mp, limits)
    if variant == "torque_optimal":
        a, _ = torque_optimal(a, np.zeros(r.nq), js, hs, limits)
    _, radii, ax, _ = np_ellipsoid(a)
    return radii, ax, np.prod(np.linalg.svd(q_mat, compute_uv=False))


def close(x, y, tol=1e-9):
    np.testing.assert_allclose(x, y, rtol=tol, atol=tol * np.max(np.abs(y)))


@pytest.mark.parametrize("axes", [None, AX3, ["wx", "wy", "wz"], ["vx", "wz"]])
@pytest.mark.parametrize("variant", ["paper", "torque_optimal"])
def test_fast_ime_equals_numpy_on_the_robots_own_terms(sat, axes, variant):
    rng = np.random.default_rng(5)
    # World axes at each posture (the Payload is its hand-frame description there).
    com_w, inertia_w = np.array([0.1, -0.2, 0.25]), np.diag([9.0, 10.0, 11.0])
    w = spatial_inertia(100.0, com_w, inertia_w)
    limits = sat.effort_limits
    for _ in range(4):
        q = rng.uniform(-2.5, 2.5, sat.nq)
        rigid = payload_in_hand(sat, q, "hand", 100.0, com_w, inertia_w)
        for kind in ("ime", "mfe", "dme"):
            e = getattr(sat, kind)(q, "hand", rigid, axes=axes, variant=variant) if kind == "ime" else getattr(sat, kind)(q, "hand", axes=axes, variant=variant)
            radii, ax, index = reference(sat, q, "hand", w, axes, limits, variant, kind)
            close(e.radii, radii)
            close(e.axes, ax, 1e-7)
            close(e.index, index)
            assert not e.empty and e.residual_sq == 0.0 and np.all(e.center == 0.0)


def test_point_mass_payload_on_force_axes_and_moment_axes(sat):
    rng = np.random.default_rng(6)
    point = spacearm.Payload(50.0)
    for _ in range(3):
        q = rng.uniform(-2.5, 2.5, sat.nq)
        e = sat.ime(q, "hand", point, axes=AX3)
        radii, ax, index = reference(sat, q, "hand", point.spatial_inertia(), AX3, sat.effort_limits, "paper")
        close(e.radii, radii)
        close(e.index, index)
        # A bare mass means a point mass too.
        np.testing.assert_array_equal(sat.ime(q, "hand", 50.0, axes=AX3).radii, e.radii)
        with pytest.raises(ValueError, match="payload"):
            sat.ime(q, "hand", point)  # no rotational inertia on the moment axes


def test_cached_workspace_follows_the_task(sat):
    """Alternating axes, limits, frames and kinds on one robot give a fresh robot's answers."""
    rng = np.random.default_rng(7)
    p = spacearm.Payload(80.0, com=[0.0, 0.0, 0.2], inertia=[5.0, 5.0, 5.0])
    calls = [
        ("ime", dict(payload=p)),
        ("ime", dict(payload=p, axes=AX3)),
        ("ime", dict(payload=p, torque_limits=30.0)),
        ("mfe", dict(axes=AX3, torque_limits=np.linspace(20.0, 80.0, sat.nq))),
        ("dme", dict(axes=["vx", "vz"])),
        ("ime", dict(payload=spacearm.Payload(5.0, inertia=[0.1, 0.1, 0.1]), axes=AX3)),
    ]
    frames = [f for f in sat.frame_names if f in ("hand", "link7", "l7")] or ["hand"]
    for _ in range(3):
        q = rng.uniform(-2.5, 2.5, sat.nq)
        for frame in frames:
            for kind, kw in calls:
                fresh = spacearm.Robot.from_urdf(SAT7, base="floating")
                e = getattr(sat, kind)(q, frame, **kw)
                f = getattr(fresh, kind)(q, frame, **kw)
                np.testing.assert_array_equal(e.radii, f.radii)
                np.testing.assert_array_equal(e.axes, f.axes)
                assert e.index == f.index


def test_errors_are_typed_and_leave_the_robot_usable(sat):
    q = np.zeros(sat.nq)
    with pytest.raises(ValueError):
        sat.ime(np.full(sat.nq, np.nan), "hand", 10.0, axes=AX3)
    with pytest.raises(ValueError):
        sat.ime(q, "hand", 10.0, axes=AX3, torque_limits=-1.0)
    with pytest.raises(ValueError):
        sat.ime(q, "no_such_frame", 10.0)
    e = sat.ime(q + 0.3, "hand", 10.0, axes=AX3)
    assert np.all(np.isfinite(e.radii))
    with pytest.raises(ValueError):
        sat.ime_batch(np.vstack([q + 0.3, np.full(sat.nq, np.nan)]), "hand", 10.0, axes=AX3)
    b = sat.ime_batch(np.vstack([q + 0.3, q - 0.3]), "hand", 10.0, axes=AX3)
    assert b.valid.all()
    np.testing.assert_array_equal(b.radii[0], e.radii)


def test_q_in_any_form_gives_the_same_set(sat):
    """The fast input path (1-D float64 arrays, lists and tuples of floats) and the general one
    (numpy.asarray: ints, float32, strided views, numpy scalars) read q alike."""
    q = np.random.default_rng(7).uniform(-1.0, 1.0, sat.nq)
    ref = sat.ime(q, "hand", 30.0, axes=AX3)
    wide = np.zeros((sat.nq, 2))
    wide[:, 0] = q
    for form in [q.copy(), list(q), tuple(q), wide[:, 0], [np.float64(x) for x in q], np.array(q, order="F")[::-1][::-1]]:
        e = sat.ime(form, "hand", 30.0, axes=AX3)
        np.testing.assert_array_equal(e.radii, ref.radii)
        np.testing.assert_array_equal(e.axes, ref.axes)
        assert e.index == ref.index
    qi = [0, 1, 0, -1, 0, 1, 0]
    np.testing.assert_array_equal(sat.ime(qi, "hand", 30.0, axes=AX3).radii, sat.ime(np.array(qi, dtype=float), "hand", 30.0, axes=AX3).radii)
    # Errors are those of the general path, whatever the form.
    bad = list(q)
    bad[3] = float("nan")
    for form in [bad, tuple(bad), np.array(bad)]:
        with pytest.raises(ValueError, match=r"q.*entry \[3\] is not finite"):
            sat.ime(form, "hand", 30.0)
    for form in [list(q[:-1]), q[:-1], [True] * sat.nq, ["0.1"] * sat.nq]:
        with pytest.raises(ValueError, match="q"):
            sat.ime(form, "hand", 30.0)


def test_ellipsoid_attributes_keep_their_types(sat):
    e = sat.ime(np.full(sat.nq, 0.3), "hand", spacearm.Payload(30.0, inertia=[1.0, 1.0, 1.0]), axes=["vx", "wz"])
    assert e.task_axes == ["vx", "wz"] and e.units == ["N", "N·m"] and e.dim == 2
    assert e.radii.shape == (2,) and e.axes.shape == (2, 2) and e.center.shape == (2,)
    assert e.radii.dtype == np.float64 and e.axes.flags["C_CONTIGUOUS"]
    assert repr(e).startswith("Ellipsoid(kind='ime', task_axes=[vx, wz], radii=[")
    s = e.section(["wz"])
    assert s.task_axes == ["wz"] and s.radii.shape == (1,)
    with pytest.raises(ValueError, match="not one of this set's task axes"):
        e.section(["vy"])

"""Batch calls equal loops of single calls bit for bit, release the GIL, and take 100 000
postures in one call."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import spacearm
from conftest import SAT7, TWO_ARM

AX3 = ["vx", "vy", "vz"]


@pytest.fixture(scope="module")
def sat():
    return spacearm.Robot.from_urdf(SAT7, base="floating")


@pytest.fixture(scope="module")
def qs(sat):
    return np.random.default_rng(3).uniform(-2.5, 2.5, size=(300, sat.nq))


def test_ime_batch_equals_single_calls(sat, qs):
    payload = spacearm.Payload(100.0, com=[0.2, 0, 0], inertia=[5, 6, 7])
    d = np.array([1.0, 0.5, 0.0])
    for axes in (None, AX3, ["vx", "wz"]):
        dd = d if axes == AX3 else None
        b = sat.ime_batch(qs, "hand", payload, axes=axes, direction=dd)
        assert b.radii.shape == (len(qs), 6 if axes is None else len(axes))
        assert b.valid.all() and len(b) == len(qs)
        for i, q in enumerate(qs):
            e = sat.ime(q, "hand", payload, axes=axes)
            np.testing.assert_array_equal(b.center[i], e.center)
            np.testing.assert_array_equal(b.radii[i], e.radii)
            np.testing.assert_array_equal(b.axes[i], e.axes)
            assert b.index[i] == e.index and b.empty[i] == e.empty and b.residual_sq[i] == e.residual_sq
            if dd is not None:
                assert b.length[i] == e.length_along(dd)
        assert b.task_axes == e.task_axes and b.kind == "ime"


@pytest.mark.parametrize("variant", ["paper", "torque_optimal"])
def test_dme_mfe_batches_equal_single_calls(sat, qs, variant):
    for kind in ("dme", "mfe"):
        b = getattr(sat, f"{kind}_batch")(qs, "hand", axes=AX3, variant=variant, direction=[0, 0, 1])
        for i, q in enumerate(qs):
            e = getattr(sat, kind)(q, "hand", axes=AX3, variant=variant)
            np.testing.assert_array_equal(b.radii[i], e.radii)
            np.testing.assert_array_equal(b.axes[i], e.axes)
            assert b.length[i] == e.length_along([0, 0, 1])


def test_fixed_base_batches_with_gravity():
    r = spacearm.Robot.builtin("arm_7dof")
    qs = np.random.default_rng(4).uniform(-2, 2, size=(100, 7))
    b = r.ime_batch(qs, "hand", 10.0, axes=AX3, on_error="nan")
    for i, q in enumerate(qs):
        if b.valid[i]:
            np.testing.assert_array_equal(b.radii[i], r.ime(q, "hand", 10.0, axes=AX3).radii)
    assert b.valid.mean() > 0.9


def test_free_flying_batch_equals_single_calls(sat, qs):
    b = sat.free_flying_batch(qs, "hand")
    assert b.J_star.shape == (len(qs), 6, 7) and b.H_star.shape == (len(qs), 7, 7) and b.K.shape == (len(qs), 6, 6)
    for i, q in enumerate(qs):
        ff = sat.free_flying(q, "hand")
        for key in ("J_star", "H_star", "R_h", "K", "M_c", "com", "hand_point"):
            np.testing.assert_array_equal(getattr(b, key)[i], getattr(ff, key))
        assert b.total_mass[i] == ff.total_mass


def test_dynamics_batches_equal_single_calls():
    r = spacearm.Robot.from_urdf(TWO_ARM, base="floating")
    qs = np.random.default_rng(5).uniform(-3, 3, size=(200, r.nq))
    m = r.mass_matrix_batch(qs)
    j = r.jacobian_batch(qs, "left_tool")
    c = r.center_of_mass_batch(qs)
    assert m.shape == (200, r.nv, r.nv) and j.shape == (200, 6, r.nv) and c.shape == (200, 3)
    for i, q in enumerate(qs):
        np.testing.assert_array_equal(m[i], r.mass_matrix(q))
        np.testing.assert_array_equal(j[i], r.jacobian(q, "left_tool"))
        np.testing.assert_array_equal(c[i], r.center_of_mass(q))


def test_base_pose_and_gravity_carry_into_batches():
    r = spacearm.Robot.builtin("sat7")
    q = np.random.default_rng(6).uniform(-1, 1, size=(20, 7))
    quat = np.array([0.1, 0.2, 0.3, 0.9])
    r.set_base_pose([1, 2, 3], quat / np.linalg.norm(quat))
    j = r.jacobian_batch(q, "hand")
    for i in range(len(q)):
        np.testing.assert_array_equal(j[i], r.jacobian(q[i], "hand"))
    a = spacearm.Robot.builtin("arm_7dof")
    a.gravity = [0, 0, -1.62]  # the Moon
    b = a.dme_batch(q, "hand", axes=AX3, on_error="nan")
    for i in range(len(q)):
        if b.valid[i]:
            np.testing.assert_array_equal(b.center[i], a.dme(q[i], "hand", axes=AX3).center)


def test_on_error(sat):
    qs = np.zeros((5, 7))
    qs[2] = [0.3, -0.8, 0.2, 1.1, -0.4, 0.6, 0.1]
    with pytest.raises(spacearm.SingularError, match=r"posture qs\[0\]"):
        sat.ime_batch(qs, "hand", 100.0, axes=AX3)
    b = sat.ime_batch(qs, "hand", 100.0, axes=AX3, on_error="nan", direction=[1, 0, 0])
    assert b.valid.tolist() == [False, False, True, False, False]
    assert np.isnan(b.radii[0]).all() and np.isnan(b.length[0]) and np.isfinite(b.radii[2]).all()
    qs2 = np.tile(qs[2], (5, 1))
    qs2[3] = 0.0
    with pytest.raises(spacearm.SingularError, match=r"posture qs\[3\]"):
        sat.ime_batch(qs2, "hand", 100.0, axes=AX3)


def test_empty_batch(sat):
    b = sat.ime_batch(np.zeros((0, 7)), "hand", 100.0, axes=AX3)
    assert b.radii.shape == (0, 3) and b.axes.shape == (0, 3, 3) and len(b) == 0
    assert sat.mass_matrix_batch(np.zeros((0, 7))).shape == (0, 13, 13)
    assert sat.free_flying_batch(np.zeros((0, 7)), "hand").J_star.shape == (0, 6, 7)


def test_non_contiguous_and_integer_input(sat, qs):
    view = np.asfortranarray(qs)[::3]
    b = sat.free_flying_batch(view, "hand")
    np.testing.assert_array_equal(b.J_star, sat.free_flying_batch(np.ascontiguousarray(view), "hand").J_star)
    ints = np.zeros((4, 7), dtype=np.int32)
    np.testing.assert_array_equal(sat.mass_matrix_batch(ints)[0], sat.mass_matrix(np.zeros(7)))


def test_batch_releases_the_gil(sat):
    """A Python thread keeps running while a long batch call computes."""
    qs = np.random.default_rng(7).uniform(-2, 2, size=(20000, 7))
    ticks = []
    done = threading.Event()

    def ticker():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    try:
        t0 = time.perf_counter()
        sat.free_flying_batch(qs, "hand")
        t1 = time.perf_counter()
    finally:
        done.set()
        th.join()
    during = [t for t in ticks if t0 < t < t1]
    assert t1 - t0 > 0.02
    assert len(during) >= 3, f"the ticker ran {len(during)} times during a {t1 - t0:.3f} s batch"


def test_sweep_of_100000_postures_is_one_call(sat):
    qs = np.random.default_rng(8).uniform(-2.5, 2.5, size=(100_000, 7))
    b = sat.ime_batch(qs, "hand", spacearm.Payload(100.0), axes=AX3, direction=[1, 0, 0], on_error="nan")
    assert b.length.shape == (100_000,)
    assert b.valid.mean() > 0.99
    i = int(np.nanargmax(b.length))
    assert b.length[i] == sat.ime(qs[i], "hand", spacearm.Payload(100.0), axes=AX3).length_along([1, 0, 0])


@pytest.mark.skipif(not hasattr(__import__("signal"), "SIGINT") or __import__("sys").platform == "win32", reason="POSIX signals")
def test_ctrl_c_interrupts_a_long_batch():
    import signal
    import subprocess
    import sys

    code = (
        "import numpy as np, signal, spacearm, sys\n"
        # Inherited from a background job, SIGINT may be ignored: Python's handler, explicitly.
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "r = spacearm.Robot.builtin('sat7')\n"
        "qs = np.random.default_rng(0).uniform(-2, 2, (3_000_000, 7))\n"
        "print('ready', flush=True)\n"
        # In a loop, so that no machine is fast enough to finish before the signal (one batch of
        # 3M postures: ~4.6 s on 2 cores; the gaps between calls are microseconds).
        "try:\n"
        "    while True:\n"
        "        r.ime_batch(qs, 'hand', 100.0, axes=['vx', 'vy', 'vz'], on_error='nan')\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True); sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 3 and "interrupted" in out
    assert time.perf_counter() - t0 < 10  # one group of 65536 postures, not the whole batch

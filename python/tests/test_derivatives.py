"""Issue 14 item 4: ``Robot.free_flying_derivatives`` — the exact ``∂J*/∂q_k``, ``∂H*/∂q_k``
against central differences of ``free_flying`` (docs/theory.md §4.3, "Derivatives of J* and H*")."""

from __future__ import annotations

import numpy as np
import pytest

import spacearm
from conftest import TWO_ARM

STEP = 1e-6


def central(robot, q, frame):
    n = robot.nq
    dj = np.empty((n, 6, n))
    dh = np.empty((n, n, n))
    for k in range(n):
        qp, qm = q.copy(), q.copy()
        qp[k] += STEP
        qm[k] -= STEP
        p, m = robot.free_flying(qp, frame), robot.free_flying(qm, frame)
        dj[k] = (p.J_star - m.J_star) / (2 * STEP)
        dh[k] = (p.H_star - m.H_star) / (2 * STEP)
    return dj, dh


@pytest.mark.parametrize("far", [False, True])
def test_sat7_matches_central_differences(far):
    robot = spacearm.Robot.builtin("sat7")
    rng = np.random.default_rng(14)
    if far:
        quat = rng.normal(size=4)
        robot.set_base_pose(rng.normal(size=3) / np.sqrt(3) * 7.0e6, quat / np.linalg.norm(quat))
    worst = 0.0
    for _ in range(10):
        q = rng.uniform(-3, 3, robot.nq)
        dj, dh = robot.free_flying_derivatives(q, "hand")
        n = robot.nq
        assert dj.shape == (n, 6, n) and dh.shape == (n, n, n)
        assert dj.dtype == np.float64 and dj.flags.c_contiguous and dh.flags.c_contiguous
        ff = robot.free_flying(q, "hand")
        cj, ch = central(robot, q, "hand")
        for k in range(n):
            assert np.array_equal(dh[k], dh[k].T)
            ej = np.linalg.norm(dj[k] - cj[k]) / np.linalg.norm(ff.J_star)
            eh = np.linalg.norm(dh[k] - ch[k]) / np.linalg.norm(ff.H_star)
            assert ej <= 1e-7 and eh <= 1e-7, (k, ej, eh)
            worst = max(worst, ej, eh)
    print(f"sat7 far={far}: worst relative error {worst:.2e}")


def test_branching_robot_and_inner_frame():
    robot = spacearm.Robot.from_urdf(TWO_ARM, base="floating")
    rng = np.random.default_rng(3)
    for frame in ("left_tool", robot.frame_names[1]):
        q = rng.uniform(-1, 1, robot.nq)
        dj, dh = robot.free_flying_derivatives(q, frame)
        cj, ch = central(robot, q, frame)
        ff = robot.free_flying(q, frame)
        assert np.linalg.norm(dj - cj) <= 1e-7 * np.linalg.norm(ff.J_star) * robot.nq
        assert np.linalg.norm(dh - ch) <= 1e-7 * np.linalg.norm(ff.H_star) * robot.nq


def test_errors():
    robot = spacearm.Robot.builtin("sat7")
    with pytest.raises(ValueError, match="^q:"):
        robot.free_flying_derivatives(np.zeros(3), "hand")
    with pytest.raises(ValueError, match="^q:"):
        robot.free_flying_derivatives(np.full(robot.nq, np.nan), "hand")
    with pytest.raises(ValueError, match="frame"):
        robot.free_flying_derivatives(np.zeros(robot.nq), "paw")
    fixed = spacearm.Robot.builtin("sat7", base="fixed")
    with pytest.raises(ValueError, match="needs a floating base"):
        fixed.free_flying_derivatives(np.zeros(fixed.nq), "hand")


def test_payload_derivatives_match_central_differences():
    robot = spacearm.Robot.builtin("sat7")
    rng = np.random.default_rng(5)
    payloads = [spacearm.Payload(100.0, [0.3, -0.2, 0.5], np.diag([8.0, 6.0, 5.0])), spacearm.Payload(40.0)]
    for payload in payloads:
        q = rng.uniform(-3, 3, robot.nq)
        dk, dws = robot.free_flying_payload_derivatives(q, "hand", payload)
        n = robot.nq
        assert dk.shape == (n, 6, 6) and dws.shape == (n, 6, 6)
        ff = robot.free_flying(q, "hand")
        ws = ff.effective_payload(payload)
        for k in range(n):
            qp, qm = q.copy(), q.copy()
            qp[k] += STEP
            qm[k] -= STEP
            p, m = robot.free_flying(qp, "hand"), robot.free_flying(qm, "hand")
            ck = (p.K - m.K) / (2 * STEP)
            cws = (p.effective_payload(payload) - m.effective_payload(payload)) / (2 * STEP)
            assert np.linalg.norm(dk[k] - ck) <= 1e-7 * np.linalg.norm(ff.K)
            assert np.linalg.norm(dws[k] - cws) <= 1e-7 * np.linalg.norm(ws)
    q = rng.uniform(-3, 3, robot.nq)
    a = robot.free_flying_payload_derivatives(q, "hand", 40.0)
    b = robot.free_flying_payload_derivatives(q, "hand", spacearm.Payload(40.0))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])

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


def _h_star_derivative_from_pinocchio(t, q):
    """``∂H*/∂q_k`` from Pinocchio alone: ``∂M/∂q_k`` column by column from its analytic RNEA
    derivatives (``∂(M a)/∂q`` at ``v = 0``, zero gravity, ``a`` a unit vector), then the product
    rule on ``H* = H_m − H_bmᵀ H_b⁻¹ H_bm`` in our coordinates."""
    pin, model, data = t.pin, t.model, t.data
    qp = t.pin_q(q)
    nv = model.nv
    zero = np.zeros(nv)
    dm = np.empty((nv, nv, nv))  # dm[k] = ∂M/∂q_k, Pinocchio's velocity order
    for j in range(nv):
        a = np.zeros(nv)
        a[j] = 1.0
        dtau_dq, _, _ = pin.computeRNEADerivatives(model, data, qp, zero, a)
        dm[:, :, j] = np.asarray(dtau_dq).T
    m = t.ours_m(pin.crba(model, data, qp))
    m = np.triu(m) + np.triu(m, 1).T
    hb, hbm = m[:6, :6], m[:6, 6:]
    x = np.linalg.solve(hb, hbm)
    out = []
    for i in range(t.robot.nq):
        d = t.ours_m(dm[t.vidx[6 + i]])
        dhb, dhbm, dhm = d[:6, :6], d[:6, 6:], d[6:, 6:]
        out.append(dhm - dhbm.T @ x - x.T @ dhbm + x.T @ dhb @ x)
    return np.array(out), m[6:, 6:] - hbm.T @ x


@pytest.mark.parametrize("name", ["sat7", "two_arm"])
def test_h_star_derivative_matches_pinocchios_rnea_derivatives(twins, agree, name):
    t = twins(name, "floating")
    robot = t.robot
    t.model.gravity.linear = np.zeros(3)
    rng = np.random.default_rng(27)
    frame = robot.frame_names[-1]
    for _ in range(5):
        q = t.random_q(rng)
        _, dh = robot.free_flying_derivatives(q, frame)
        ref, h_star = _h_star_derivative_from_pinocchio(t, q)
        np.testing.assert_allclose(robot.free_flying(q, frame).H_star, h_star, rtol=0, atol=1e-10 * np.linalg.norm(h_star))
        agree(name, "∂H*/∂q (free_flying_derivatives)", dh, ref, tol=1e-9)

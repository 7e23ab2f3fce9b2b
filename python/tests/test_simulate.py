"""robot.simulate: against an RK4 written here in numpy on Pinocchio's ABA, momentum
conservation, and the payload release."""

from __future__ import annotations

import numpy as np
import pytest

import spacearm
from conftest import SAT7, TWO_ARM

Q0 = np.array([0.3, -0.8, 0.2, 1.1, -0.4, 0.6, 0.1])


def quat_mul(a, b):
    """Hamilton product of [x, y, z, w] quaternions."""
    (ax, ay, az, aw), (bx, by, bz, bw) = a, b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def rotation(quat):
    x, y, z, w = quat
    return np.array(
        [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    )


def pinocchio_rk4(t, q0, tau, dt, steps):
    """The state (p, Q, q, V_b, qd) integrated by classical RK4 with Pinocchio's ABA, the
    quaternion renormalized after each step: the scheme the Rust simulator documents."""
    pin, model, data = t.pin, t.model, t.data
    n = t.robot.nq
    x = np.concatenate([[0, 0, 0, 0, 0, 0, 1.0], q0, np.zeros(6 + n)])

    def f(x):
        p, quat, q, nu = x[:3], x[3:7], x[7 : 7 + n], x[7 + n :]
        qp = t.pin_q(q, p, quat / np.linalg.norm(quat))
        a = t.ours_v(pin.aba(model, data, qp, t.pin_v(nu), t.pin_v(np.r_[np.zeros(6), tau])))
        v, w = nu[:3], nu[3:6]
        dp = rotation(quat) @ v
        dquat = 0.5 * quat_mul(quat, np.r_[w, 0.0])
        return np.concatenate([dp, dquat, nu[6:], a])

    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[3:7] /= np.linalg.norm(x[3:7])
    return x


def test_against_numpy_rk4_on_pinocchio(twins, agree):
    t = twins("sat7", "floating")
    t.model.gravity.linear = np.zeros(3)
    tau = np.array([5.0, -3.0, 2.0, 4.0, -1.0, 0.5, 0.2])
    dt, steps = 2e-3, 100
    x = pinocchio_rk4(t, Q0, tau, dt, steps)
    tr = t.robot.simulate(dt * steps, dt, q=Q0, torque=tau)
    n = t.robot.nq
    assert tr.time[-1] == pytest.approx(dt * steps) and len(tr) == steps + 1
    agree("sat7/flo", "simulate.base_position", tr.base_position[-1], x[:3])
    agree("sat7/flo", "simulate.base_orientation", tr.base_orientation[-1], x[3:7])
    agree("sat7/flo", "simulate.q", tr.q[-1], x[7 : 7 + n])
    agree("sat7/flo", "simulate.base_twist", tr.base_twist[-1], x[7 + n : 13 + n])
    agree("sat7/flo", "simulate.qd", tr.qd[-1], x[13 + n :])


@pytest.mark.parametrize("path,frame", [(SAT7, "hand"), (TWO_ARM, "left_tool")])
def test_momentum_is_conserved_through_the_release(path, frame):
    r = spacearm.Robot.from_urdf(path, base="floating")
    rng = np.random.default_rng(2)
    payload = spacearm.Payload(50.0, com=[0.2, 0.0, 0.1], inertia=[2.0, 3.0, 4.0])
    tr = r.simulate(2.0, 1e-3, q=rng.uniform(-1, 1, r.nq), qd=rng.normal(size=r.nq) * 0.1, torque=lambda t, q, qd: -5.0 * qd + np.sin(t), payload=payload, frame=frame, release_time=0.73, record_every=10)
    p, l_ = tr.linear_momentum, tr.angular_momentum
    scale = max(np.abs(p).max(), np.abs(l_).max(), 1.0)
    assert np.abs(p - p[0]).max() <= 1e-9 * scale and np.abs(l_ - l_[0]).max() <= 1e-9 * scale
    assert tr.attached[0] and not tr.attached[-1]
    released = ~tr.attached
    assert np.isnan(tr.payload_com[~released]).all() and np.isfinite(tr.payload_com[released]).all()
    # After the release the payload's CoM moves in a straight line at constant speed.
    times, com = tr.time[released], tr.payload_com[released]
    v = (com[-1] - com[0]) / (times[-1] - times[0])
    np.testing.assert_allclose(com, com[0] + np.outer(times - times[0], v), atol=1e-9)


def test_release_hands_over_the_hand_twist():
    """Right after the release the payload's twist is the hand's: J(q) ν at that instant."""
    r = spacearm.Robot.builtin("sat7")
    tau = np.full(7, 8.0)
    dt = 1e-3
    tr = r.simulate(0.2, dt, q=Q0, torque=tau, payload=spacearm.Payload(100.0), frame="hand", release_time=0.1)
    i = int(np.argmax(~tr.attached))
    assert tr.time[i] == pytest.approx(0.1)
    r.set_base_pose(tr.base_position[i], tr.base_orientation[i])
    try:
        hand_twist = r.jacobian(tr.q[i], "hand") @ np.r_[tr.base_twist[i], tr.qd[i]]
    finally:
        r.set_base_pose([0, 0, 0])
    np.testing.assert_allclose(tr.payload_twist[i], hand_twist, rtol=1e-9, atol=1e-12)


def test_torque_forms_agree():
    r = spacearm.Robot.builtin("sat7")
    tau = np.array([1.0, 2, 3, 4, 5, 6, 7])
    a = r.simulate(0.05, 1e-3, q=Q0, torque=tau)
    b = r.simulate(0.05, 1e-3, q=Q0, torque=np.tile(tau, (50, 1)))
    c = r.simulate(0.05, 1e-3, q=Q0, torque=lambda t, q, qd: tau)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.q, c.q)
    z = r.simulate(0.05, 1e-3, q=Q0)
    np.testing.assert_array_equal(z.q[-1], Q0)  # at rest with no torque: stays


def test_simulate_errors():
    r = spacearm.Robot.builtin("sat7")
    with pytest.raises(ValueError, match="floating"):
        spacearm.Robot.builtin("arm_7dof").simulate(0.1)
    with pytest.raises(ValueError, match="dt"):
        r.simulate(0.1, dt=0.0)
    with pytest.raises(ValueError, match="duration"):
        r.simulate(-1.0)
    with pytest.raises(ValueError, match="duration"):
        r.simulate(1e12, dt=1e-6)
    with pytest.raises(ValueError, match="torque"):
        r.simulate(0.1, torque=np.zeros(3))
    with pytest.raises(ValueError, match="torque"):
        r.simulate(0.01, torque=lambda t, q, qd: np.zeros(2))
    with pytest.raises(ValueError, match="torque"):
        r.simulate(0.01, torque=lambda t, q, qd: np.full(7, np.nan))
    with pytest.raises(ZeroDivisionError):
        r.simulate(0.01, torque=lambda t, q, qd: 1 / 0)
    with pytest.raises(ValueError, match="frame"):
        r.simulate(0.01, payload=10.0)
    with pytest.raises(ValueError, match="release_time"):
        r.simulate(0.01, release_time=0.1)
    with pytest.raises(ValueError, match="release_time"):
        r.simulate(0.01, payload=10.0, frame="hand", release_time=-1.0)
    with pytest.raises(ValueError, match="record_every"):
        r.simulate(0.01, record_every=0)
    with pytest.raises(ValueError, match="q"):
        r.simulate(0.01, q=[0.0])

"""Issue 13 item 1: the dynamics and the simulator in orbit coordinates. The sat7 base is put at
0, 1 km, 7,000 km (LEO radius) and 42,164 km (GEO) in random directions with random rotations;
every result must match the base-at-origin one (base-frame quantities directly, world-axes ones
rotated back, positions relative to the base) within 1e-12, and Pinocchio (`pin`, free-flyer
root joint) at the same base pose."""

from __future__ import annotations

import numpy as np
import pytest

import spacearm
from conftest import rel_err

RADII = [0.0, 1e3, 7.0e6, 4.2164e7]
Q0 = np.array([0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2])


def random_pose(rng, r):
    d = rng.normal(size=3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(0.1, 3.1)
    quat = np.r_[axis * np.sin(angle / 2), np.cos(angle / 2)] * rng.choice([-1.0, 1.0])
    return d / np.linalg.norm(d) * r, quat


def rotation(quat):
    x, y, z, w = quat
    return np.array(
        [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    )


def block2(r):
    x = np.zeros((6, 6))
    x[:3, :3] = r
    x[3:, 3:] = r
    return x


def snapshot(robot, q, v, a, tau, p, quat):
    """Our outputs at base pose (p, quat), world-axes ones rotated back, positions relative to p."""
    robot.set_base_pose(p, quat)
    rt = rotation(quat).T
    x = np.asarray(robot.frame_placement(q, "hand"))
    ff = robot.free_flying(q, "hand")
    return {
        "aba": robot.aba(q, v, tau),
        "rnea": robot.rnea(q, v, a),
        "mass_matrix": robot.mass_matrix(q),
        "jacobian": block2(rt) @ robot.jacobian(q, "hand"),
        "hand rotation": rt @ x[:3, :3],
        "hand position": rt @ (x[:3, 3] - p),
        "center_of_mass": rt @ (robot.center_of_mass(q) - p),
        "J*": block2(rt) @ ff.J_star,
        "H*": ff.H_star,
        "K": block2(rt) @ ff.K @ block2(rt).T,
    }


def position_atol(r):
    return 4 * np.finfo(float).eps * r


@pytest.mark.parametrize("r", RADII)
def test_dynamics_invariant_in_orbit_and_equal_to_pinocchio(twins, agree, r):
    t = twins("sat7", "floating")
    robot = t.robot
    pin = t.pin
    t.model.gravity.linear = np.zeros(3)
    rng = np.random.default_rng(int(r) % 1000 + 13)
    try:
        for _ in range(3):
            q = rng.uniform(-1.5, 1.5, robot.nq)
            v = rng.uniform(-0.5, 0.5, robot.nv)
            a = rng.uniform(-1, 1, robot.nv)
            tau = rng.uniform(-20, 20, robot.nv)
            p, quat = random_pose(rng, r)
            ref = snapshot(robot, q, v, a, tau, np.zeros(3), np.array([0, 0, 0, 1.0]))
            ours = snapshot(robot, q, v, a, tau, p, quat)
            for k in ref:
                tol = 1e-12 + (position_atol(r) / max(np.max(np.abs(ref[k])), 1e-300) if k in ("hand position", "center_of_mass") else 0.0)
                e = rel_err(ours[k], ref[k])
                assert e <= tol, f"{k} at |p_b| = {r:e} m: relative error {e:.2e} > {tol:.1e}"
            # Pinocchio at the same base pose.
            qp = t.pin_q(q, p, quat)
            pa = t.ours_v(pin.aba(t.model, t.data, qp, t.pin_v(v), t.pin_v(tau)))
            agree("sat7 orbit", f"aba |p_b| = {r:.0e}", ours["aba"], pa, tol=1e-9)
            pr = t.ours_v(pin.rnea(t.model, t.data, qp, t.pin_v(v), t.pin_v(a)))
            agree("sat7 orbit", f"rnea |p_b| = {r:.0e}", ours["rnea"], pr, tol=1e-9)
            pm = t.ours_m(pin.crba(t.model, t.data, qp))
            pm = np.triu(pm) + np.triu(pm, 1).T
            agree("sat7 orbit", f"mass matrix |p_b| = {r:.0e}", ours["mass_matrix"], pm, tol=1e-9)
    finally:
        robot.set_base_pose([0, 0, 0])


def test_simulation_in_orbit_matches_the_one_at_the_origin():
    robot = spacearm.Robot.builtin("sat7")
    twist = np.array([0.02, -0.01, 0.03, 0.01, 0.02, -0.015])

    def tau(t, q, qd):
        j = np.arange(7)
        return 8 * np.sin(0.9 * t + 0.7 * j) + 3 * np.cos(2.3 * t - 0.4 * j) - 2 * qd

    ref = robot.simulate(10.0, 1e-3, q=Q0, base_twist=twist, torque=tau, record_every=100)
    rng = np.random.default_rng(7000)
    for r in (7.0e6, 4.2164e7):
        p0, quat = random_pose(rng, r)
        robot.set_base_pose(p0, quat)
        try:
            tr = robot.simulate(10.0, 1e-3, q=Q0, base_twist=twist, torque=tau, record_every=100)
        finally:
            robot.set_base_pose([0, 0, 0])
        rt = rotation(quat).T
        assert len(tr) == len(ref)
        assert np.max(np.abs(tr.q - ref.q)) <= 1e-9
        assert np.max(np.abs(tr.qd - ref.qd)) <= 1e-9
        assert np.max(np.abs(tr.base_twist - ref.base_twist)) <= 1e-9
        rel = (tr.base_position - p0) @ rt.T
        assert np.max(np.abs(rel - ref.base_position)) <= 1e-9 + position_atol(r)
        for k in range(len(tr)):
            assert np.max(np.abs(rt @ rotation(tr.base_orientation[k]) - rotation(ref.base_orientation[k]))) <= 1e-9
        assert np.linalg.norm(tr.base_position[-1] - p0) > 0.1
        # The start is reported exactly as given.
        np.testing.assert_array_equal(tr.base_orientation[0], quat)
        np.testing.assert_array_equal(tr.base_position[0], p0)


def test_first_sample_is_the_quaternion_given():
    robot = spacearm.Robot.builtin("sat7")
    quat = np.array([0.1, -0.3, 0.5, -np.sqrt(1 - 0.01 - 0.09 - 0.25)])
    robot.set_base_pose([1.0, 2.0, 3.0], quat)
    tr = robot.simulate(0.01, 1e-3)
    np.testing.assert_array_equal(tr.base_orientation[0], quat)

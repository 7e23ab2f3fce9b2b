"""Every dynamics quantity against Pinocchio on real URDFs, fixed and floating base.

Robots: Panda, UR5, Kinova (continuous joints) and Baxter (two arms, a branched tree with 37
fixed joints) from example-robot-data, the project's sat7 satellite and the two-arm satellite
(links on fixed joints, massless frames). Relative agreement 1e-9 (measured: ~1e-15 for
everything but ABA, ~1e-12, whose conditioning follows M's)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import BASES, ROBOTS

TOL = 1e-9
N_POSTURES = 3


def label(t):
    return f"{t.name}/{t.base[:3]}"


def postures(t, seed):
    rng = np.random.default_rng(seed)
    return [t.random_q(rng) for _ in range(N_POSTURES)], rng


def full_mass_matrix(pin, model, data, qp):
    m = pin.crba(model, data, qp)
    return np.triu(m) + np.triu(m, 1).T


def pin_com_with_root(pin, model, data, qp):
    """CoM of every body, the root included. Pinocchio's centerOfMass leaves out the universe
    body, which holds the root link of a fixed-base model; spacearm counts it."""
    pin.forwardKinematics(model, data, qp)
    num = np.zeros(3)
    mass = 0.0
    for i, inertia in enumerate(model.inertias):
        num += inertia.mass * data.oMi[i].act(inertia.lever)
        mass += inertia.mass
    return num / mass, mass


@pytest.mark.parametrize("base", BASES)
@pytest.mark.parametrize("name", ROBOTS)
def test_dimensions_and_mass(twins, name, base, agree):
    t = twins(name, base)
    r = t.robot
    assert r.nv == t.model.nv
    assert r.nq == t.model.nv - (6 if base == "floating" else 0)
    _, mass = pin_com_with_root(t.pin, t.model, t.data, t.pin_q(r.neutral()))
    agree(label(t), "total_mass", r.total_mass, mass)
    link_names = {f.name for f in t.model.frames if f.type == t.pin.FrameType.BODY}
    assert set(r.frame_names) <= link_names | {"universe"}


@pytest.mark.parametrize("base", BASES)
@pytest.mark.parametrize("name", ROBOTS)
def test_mass_matrix_rnea_aba(twins, name, base, agree):
    t = twins(name, base)
    pin, model, data, r = t.pin, t.model, t.data, t.robot
    r.gravity = [0.0, 0.0, -9.81]
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    try:
        qs, rng = postures(t, 1)
        for q in qs:
            qp = t.pin_q(q)
            v = rng.normal(size=r.nv)
            a = rng.normal(size=r.nv)
            agree(label(t), "mass_matrix", r.mass_matrix(q), t.ours_m(full_mass_matrix(pin, model, data, qp)))
            tau = pin.rnea(model, data, qp, t.pin_v(v), t.pin_v(a))
            agree(label(t), "rnea", r.rnea(q, v, a), t.ours_v(tau))
            agree(label(t), "nonlinear_effects", r.nonlinear_effects(q, v), t.ours_v(pin.nonLinearEffects(model, data, qp, t.pin_v(v))))
            agree(label(t), "gravity_torques", r.gravity_torques(q), t.ours_v(pin.computeGeneralizedGravity(model, data, qp)))
            ddq = pin.aba(model, data, qp, t.pin_v(v), tau)
            agree(label(t), "aba", r.aba(q, v, t.ours_v(tau)), t.ours_v(ddq))
    finally:
        r.gravity = [0.0, 0.0, -9.81] if base == "fixed" else [0.0, 0.0, 0.0]


@pytest.mark.parametrize("name", ROBOTS)
def test_floating_default_gravity_is_zero(twins, name, agree):
    t = twins(name, "floating")
    pin, model, data, r = t.pin, t.model, t.data, t.robot
    np.testing.assert_array_equal(r.gravity, [0.0, 0.0, 0.0])
    model.gravity.linear = np.zeros(3)
    try:
        qs, rng = postures(t, 2)
        for q in qs:
            v = rng.normal(size=r.nv)
            a = rng.normal(size=r.nv)
            tau = pin.rnea(model, data, t.pin_q(q), t.pin_v(v), t.pin_v(a))
            agree(label(t), "rnea_orbit", r.rnea(q, v, a), t.ours_v(tau))
    finally:
        model.gravity.linear = np.array([0.0, 0.0, -9.81])


@pytest.mark.parametrize("base", BASES)
@pytest.mark.parametrize("name", ROBOTS)
def test_frame_jacobians_placements_com(twins, name, base, agree):
    t = twins(name, base)
    pin, model, data, r = t.pin, t.model, t.data, t.robot
    qs, _ = postures(t, 3)
    for q in qs:
        qp = t.pin_q(q)
        pin.computeJointJacobians(model, data, qp)
        pin.framesForwardKinematics(model, data, qp)
        for frame in r.frame_names:
            fid = model.getFrameId(frame, pin.BODY)
            j = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            agree(label(t), "jacobian", r.jacobian(q, frame), j[:, t.vidx])
            agree(label(t), "frame_placement", r.frame_placement(q, frame), data.oMf[fid].homogeneous)
        com, _ = pin_com_with_root(pin, model, data, qp)
        agree(label(t), "center_of_mass", r.center_of_mass(q), com)
        if base == "floating":
            agree(label(t), "center_of_mass", r.center_of_mass(q), pin.centerOfMass(model, data, qp))


def free_flying_reference(t, q, frame, position=(0, 0, 0), quaternion=(0, 0, 0, 1)):
    """J*, H*, M_c, CoM, K, R_h, hand point from Pinocchio's CRBA blocks, frame Jacobian and
    centroidal inertia (docs/theory.md §4.1–4.4)."""
    pin, model, data = t.pin, t.model, t.data
    qp = t.pin_q(q, position, quaternion)
    h = t.ours_m(full_mass_matrix(pin, model, data, qp))
    hb, hbm, hm = h[:6, :6], h[:6, 6:], h[6:, 6:]
    pin.computeJointJacobians(model, data, qp)
    pin.framesForwardKinematics(model, data, qp)
    fid = model.getFrameId(frame, pin.BODY)
    j = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, t.vidx]
    x = np.linalg.solve(hb, hbm)
    j_star = j[:, 6:] - j[:, :6] @ x
    h_star = hm - hbm.T @ x
    pin.ccrba(model, data, qp, np.zeros(model.nv))
    m_c = data.Ig.matrix()  # [[w I, 0], [0, I_g]] about the CoM, world axes
    com = data.com[0].copy()
    hand = data.oMf[fid].translation.copy()
    skew = lambda v: np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])  # noqa: E731
    r_h = np.eye(6)
    r_h[:3, 3:] = -skew(hand - com)
    r_h_inv = np.linalg.inv(r_h)
    k = r_h_inv.T @ m_c @ r_h_inv
    return dict(J_star=j_star, H_star=h_star, M_c=m_c, com=com, K=k, R_h=r_h, hand_point=hand, total_mass=data.mass[0])


@pytest.mark.parametrize("name", ROBOTS)
def test_free_flying_against_crba_blocks(twins, name, agree):
    t = twins(name, "floating")
    r = t.robot
    qs, _ = postures(t, 4)
    frames = [f for f in r.frame_names if f != r.base_link]
    for q in qs:
        for frame in frames:
            ref = free_flying_reference(t, q, frame)
            ff = r.free_flying(q, frame)
            for key, value in ref.items():
                agree(label(t), key, getattr(ff, key), value)


@pytest.mark.parametrize("name", ["panda", "baxter", "sat7", "two_arm"])
def test_floating_base_pose(twins, name, agree):
    """A base pose other than the identity: positions through the world, J* through R."""
    t = twins(name, "floating")
    pin, model, data, r = t.pin, t.model, t.data, t.robot
    rng = np.random.default_rng(5)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    pos = rng.normal(size=3)
    r.set_base_pose(pos, quat)
    try:
        for q in postures(t, 6)[0]:
            qp = t.pin_q(q, pos, quat)
            agree(label(t), "mass_matrix(pose)", r.mass_matrix(q), t.ours_m(full_mass_matrix(pin, model, data, qp)))
            pin.computeJointJacobians(model, data, qp)
            pin.framesForwardKinematics(model, data, qp)
            frame = r.frame_names[-1]
            fid = model.getFrameId(frame, pin.BODY)
            agree(label(t), "jacobian(pose)", r.jacobian(q, frame), pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, t.vidx])
            agree(label(t), "frame_placement(pose)", r.frame_placement(q, frame), data.oMf[fid].homogeneous)
            ref = free_flying_reference(t, q, frame, pos, quat)
            ff = r.free_flying(q, frame)
            for key in ("J_star", "H_star", "K", "com"):
                agree(label(t), f"{key}(pose)", getattr(ff, key), ref[key])
    finally:
        r.set_base_pose([0, 0, 0], [0, 0, 0, 1])

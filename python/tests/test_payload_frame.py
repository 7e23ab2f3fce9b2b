"""A payload is described in the frame that holds it (docs/theory.md §4.3): `com` from the hand
frame's origin and `inertia` about the CoM, both in hand axes. Every call that takes a payload
and a posture rotates it into world axes there (c = R c_h, I_c = R I_h Rᵀ, R the hand frame's
world rotation), so one hand-frame payload gives the same physics through the free-flying IME,
its batch, the simulator, the release optimizer and the FreeFlying methods.

The payload has an off-axis CoM and an anisotropic inertia with off-diagonal terms in hand axes,
and the postures turn the hand far from the world axes, so a call that skipped the rotation (read
the payload in world axes) gives different numbers; each test checks that too. World-aligned W
is built here in numpy from R (Pinocchio's forward kinematics where a twin is at hand) and the
hand-frame values, never through Payload.spatial_inertia(R)."""

from __future__ import annotations

import numpy as np
import pytest

import spacearm
from conftest import hand_rotation, payload_in_hand
from test_ime import check_ellipsoid, effective_on_axes, np_ellipsoid, np_torque_map, spatial_inertia, torque_optimal

MASS = 60.0
C_H = np.array([0.15, -0.1, 0.3])  # CoM offset from the hand frame's origin, hand axes, m


def _rotation(axis, angle):
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


# Principal moments 4, 6, 8 kg·m² about axes tilted away from the hand axes: a full 3×3 matrix.
_TILT = _rotation([1.0, 2.0, 3.0], 0.7)
I_H = _TILT @ np.diag([4.0, 6.0, 8.0]) @ _TILT.T
I_H = 0.5 * (I_H + I_H.T)

# sat7 postures whose hand rotations differ from the identity and from one another.
POSTURES = np.array(
    [
        [0.3, -0.8, 0.2, 1.1, -0.4, 0.6, 0.1],
        [0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0],
        [-1.0, 0.5, 1.2, -0.7, 0.9, -1.1, 0.4],
        [1.4, -0.3, -0.9, 0.8, 1.7, 0.2, -1.3],
    ]
)


def payload() -> spacearm.Payload:
    return spacearm.Payload(MASS, com=C_H, inertia=I_H)


def w_world(r):
    """W about the hand point, world-aligned, for the hand-frame payload at hand rotation r."""
    return spatial_inertia(MASS, r @ C_H, r @ I_H @ r.T)


def w_world_read():
    """W if the hand-frame numbers were (wrongly) read in world axes."""
    return spatial_inertia(MASS, C_H, I_H)


def effective(w, k):
    return w - w @ np.linalg.solve(k + w, w)  # W·S (Eq. 31)


@pytest.fixture(scope="module")
def sat7():
    return spacearm.Robot.builtin("sat7")


def pin_rotation(t, q, frame):
    """The hand frame's world rotation from Pinocchio's forward kinematics."""
    pin, model, data = t.pin, t.model, t.data
    pin.framesForwardKinematics(model, data, t.pin_q(q))
    return data.oMf[model.getFrameId(frame, pin.BODY)].rotation.copy()


def test_the_postures_turn_the_hand(sat7):
    rs = [hand_rotation(sat7, q, "hand") for q in POSTURES]
    for i, r in enumerate(rs):
        assert np.abs(r - np.eye(3)).max() > 0.5
        for s in rs[:i]:
            assert np.abs(r - s).max() > 0.5


# --- (e) FreeFlying: W·S, S, Q* of a hand-frame payload ----------------------------------------


def test_free_flying_rotates_the_payload_with_the_hand(twins, agree):
    from test_pinocchio import free_flying_reference

    t = twins("sat7", "floating")
    r = t.robot
    p = payload()
    for q in POSTURES:
        ref = free_flying_reference(t, q, "hand")
        rot = pin_rotation(t, q, "hand")
        ff = r.free_flying(q, "hand")
        agree("sat7/flo", "hand_rotation", ff.hand_rotation, rot, 1e-12)
        w, k = w_world(rot), ref["K"]
        agree("sat7/flo", "payload.spatial_inertia(R)", p.spatial_inertia(rot), w, 1e-14)
        ws = effective(w, k)
        agree("sat7/flo", "effective_payload[hand frame]", ff.effective_payload(p), ws)
        # A (6, 6) array is taken as already world-aligned: the same W gives the same W·S.
        agree("sat7/flo", "effective_payload[hand frame]", ff.effective_payload(w), ws)
        agree("sat7/flo", "s_matrix[hand frame]", ff.s_matrix(p), np.linalg.solve(k + w, k))
        js, hs = ref["J_star"], ref["H_star"]
        lam = np.linalg.inv(js @ np.linalg.solve(hs, js.T))
        q_star = js.T @ (np.eye(6) + lam @ (np.linalg.inv(w) + np.linalg.inv(k)))  # Eq. 35
        agree("sat7/flo", "q_star[hand frame]", ff.q_star(p), q_star)
        # Reading the hand-frame numbers in world axes is a different payload here.
        wrong = effective(w_world_read(), k)
        assert np.abs(wrong - ws).max() > 1e-2 * np.abs(ws).max()


# --- (a) the free-flying IME --------------------------------------------------------------------


@pytest.mark.parametrize("axes", [None, ["vx", "vy", "vz"], ["vx", "wz"]])
@pytest.mark.parametrize("variant", ["paper", "torque_optimal"])
def test_free_flying_ime_of_a_hand_frame_payload(twins, agree, axes, variant):
    from test_pinocchio import free_flying_reference

    t = twins("sat7", "floating")
    r = t.robot
    idx = list(range(6)) if axes is None else [spacearm.AXES.index(a) for a in axes]
    limits = r.effort_limits
    zero = np.zeros(r.nq)
    for q in POSTURES:
        ref = free_flying_reference(t, q, "hand")
        js, hs, k = ref["J_star"][idx], ref["H_star"], ref["K"]

        def numpy_ime(w):
            a, q_mat, _ = np_torque_map(js, hs, effective_on_axes(effective(w, k), idx), limits)
            c = zero
            if variant == "torque_optimal":
                a, c = torque_optimal(a, zero, js, hs, limits)
            return np_ellipsoid(a, c), np.prod(np.linalg.svd(q_mat, compute_uv=False))

        (center, radii, ax, r2), index = numpy_ime(w_world(pin_rotation(t, q, "hand")))
        e = r.ime(q, "hand", payload(), axes=axes, variant=variant)
        check_ellipsoid(agree, "sat7/flo", e, center, radii, ax, r2, tag=f"[hand frame,{variant},{len(idx)}-D]")
        assert e.index == pytest.approx(index, rel=1e-9)
        (_, radii_wrong, _, _), _ = numpy_ime(w_world_read())
        assert np.abs(radii_wrong - radii).max() > 1e-3 * radii.max()


# --- (b) ime_batch over postures with different hand rotations ----------------------------------


@pytest.mark.parametrize("axes", [None, ["vx", "vy", "vz"]])
def test_ime_batch_of_a_hand_frame_payload_turns_with_each_hand(sat7, axes):
    p = payload()
    m = 6 if axes is None else len(axes)
    d = np.linspace(1.0, 0.2, m)
    b = sat7.ime_batch(POSTURES, "hand", p, axes=axes, direction=d)
    assert b.valid.all()
    # A payload fixed in world axes (its world description that of the hand frame at the first
    # posture): the hand-frame payload equals it at the first posture only.
    r0 = hand_rotation(sat7, POSTURES[0], "hand")
    com_w, inertia_w = r0 @ C_H, r0 @ I_H @ r0.T
    for i, q in enumerate(POSTURES):
        e = sat7.ime(q, "hand", p, axes=axes)
        np.testing.assert_array_equal(b.radii[i], e.radii)
        np.testing.assert_array_equal(b.axes[i], e.axes)
        np.testing.assert_array_equal(b.center[i], e.center)
        assert b.index[i] == e.index and b.length[i] == e.length_along(d)
        fixed = sat7.ime(q, "hand", payload_in_hand(sat7, q, "hand", MASS, com_w, inertia_w), axes=axes)
        if i == 0:
            np.testing.assert_allclose(fixed.radii, e.radii, rtol=1e-9)
        else:
            assert np.abs(fixed.radii - e.radii).max() > 1e-3 * e.radii.max()
    # The batch of the world-fixed payload, posture by posture, is not the hand-frame batch.
    fixed_b = np.array([sat7.ime(q, "hand", payload_in_hand(sat7, q, "hand", MASS, com_w, inertia_w), axes=axes).radii for q in POSTURES])
    assert np.abs(fixed_b[1:] - b.radii[1:]).max() > 1e-3 * b.radii.max()


# --- (c) the simulator: the release acceleration ------------------------------------------------

VD = np.array([0.05, -0.02, 0.03, 0.02, 0.01, -0.03])  # commanded V̇_h, world, m/s² and rad/s²


def hand_twist(robot, tr, i):
    """J(q) ν at sample i of a trajectory (the robot's base pose set to the recorded one)."""
    robot.set_base_pose(tr.base_position[i], tr.base_orientation[i])
    try:
        return robot.jacobian(tr.q[i], "hand") @ np.r_[tr.base_twist[i], tr.qd[i]]
    finally:
        robot.set_base_pose([0.0, 0.0, 0.0])


def initial_hand_acceleration(robot, q, tau, dt=1e-4):
    """V̇_h at t = 0 from rest with the payload attached: V(2dt) and V(dt) by the simulator,
    Richardson-extrapolated, (4 V(dt) − V(2dt)) / (2 dt), error O(dt²)."""
    tr = robot.simulate(2 * dt, dt, q=q, torque=tau, payload=payload(), frame="hand")
    assert tr.attached.all() and len(tr) == 3
    return (4 * hand_twist(robot, tr, 1) - hand_twist(robot, tr, 2)) / (2 * dt)


@pytest.mark.parametrize("i", [0, 3])
def test_simulated_release_acceleration_is_the_commanded_one(sat7, i):
    q = POSTURES[i]
    ff = sat7.free_flying(q, "hand")
    w = w_world(hand_rotation(sat7, q, "hand"))
    np.testing.assert_allclose(ff.q_star(payload()), ff.q_star(w), rtol=0, atol=1e-12 * np.abs(ff.q_star(w)).max())
    tau = ff.q_star(payload()) @ (w @ VD)  # τ = Q* W V̇_h (Eq. 35)
    acc = initial_hand_acceleration(sat7, q, tau)
    np.testing.assert_allclose(acc, VD, rtol=0, atol=1e-7 * np.abs(VD).max())
    # The torques of the world-read payload do not give V̇_h to the welded hand-frame payload.
    w_wrong = w_world_read()
    acc_wrong = initial_hand_acceleration(sat7, q, ff.q_star(w_wrong) @ (w_wrong @ VD))
    assert np.abs(acc_wrong - VD).max() > 0.1 * np.abs(VD).max()


# --- (d) optimize_release -----------------------------------------------------------------------

PUSH = np.array([0.1, 0.0, 0.05, 0.0, 0.02, 0.0])
A = POSTURES[1]


def hand_acceleration(ff, w, tau):
    """The hand's acceleration at rest under τ with payload W: φ̈ = (H* + J*ᵀ (W·S) J*)⁻¹ τ
    (τ = H* φ̈ + J*ᵀ W V̇_h, V̇_h = S J* φ̈, Eqs. 30, 32), V̇_h = S J* φ̈."""
    js, hs, k = ff.J_star, ff.H_star, ff.K
    phi_dd = np.linalg.solve(hs + js.T @ effective(w, k) @ js, tau)
    return np.linalg.solve(k + w, k) @ js @ phi_dd


def test_release_optimizer_torques_move_the_hand_frame_payload(sat7):
    res = spacearm.optimize_release(sat7, "hand", payload(), PUSH, start=A, starts=4, seed=3)
    assert res.status in ("Optimal", "MaxIterations")
    assert res.cost == pytest.approx(np.abs(res.tau).sum(), rel=1e-9)
    ff = sat7.free_flying(res.q, "hand")
    rot = hand_rotation(sat7, res.q, "hand")
    assert np.abs(rot - np.eye(3)).max() > 0.5
    w = w_world(rot)
    scale = np.abs(res.tau).max()
    # The reported torques and accelerations: τ = H* φ̈ + J*ᵀ W V̇_h and S J* φ̈ = V̇_h.
    np.testing.assert_allclose(ff.H_star @ res.accel + ff.J_star.T @ (w @ PUSH), res.tau, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(ff.s_matrix(payload()) @ ff.J_star @ res.accel, PUSH, rtol=0, atol=1e-9)
    # From the torques alone, the hand accelerates by V̇_h ...
    np.testing.assert_allclose(hand_acceleration(ff, w, res.tau), PUSH, rtol=0, atol=1e-9)
    # ... as it does under Q* W V̇_h, re-derived from free_flying with the hand-frame payload,
    # which is one feasible answer at this posture: the optimum is no costlier.
    tau_q = ff.q_star(payload()) @ (w @ PUSH)
    np.testing.assert_allclose(hand_acceleration(ff, w, tau_q), PUSH, rtol=0, atol=1e-9)
    assert res.cost <= np.abs(tau_q).sum() * (1 + 1e-9)
    # Read in world axes, the payload would not be pushed by V̇_h under these torques.
    assert np.abs(hand_acceleration(ff, w_world_read(), res.tau) - PUSH).max() > 0.1 * np.abs(PUSH).max()


def test_capture_effective_mass_is_that_of_the_payload_turned_with_the_hand(sat7):
    """objective="effective_mass": the cost is dᵀ (W·S) d along the unit approach direction d
    with W the hand-frame target rotated by the hand at the returned posture."""
    pose = sat7.frame_placement(A, "hand")
    approach = np.array([-1.0, 0.5, 0.0])
    res = spacearm.optimize_capture(
        sat7, "hand", payload(), pose[:3, 3], approach=approach, grasp_orientation=pose[:3, :3],
        relative_velocity=0.05, stop_time=0.5, objective="effective_mass", start=A, starts=3,
    )
    assert res.status in ("Optimal", "MaxIterations")
    ff = sat7.free_flying(res.q, "hand")
    d = np.r_[approach / np.linalg.norm(approach), np.zeros(3)]
    ws = effective(w_world(hand_rotation(sat7, res.q, "hand")), ff.K)
    assert res.cost == pytest.approx(d @ ws @ d, rel=1e-9)
    assert d @ effective(w_world_read(), ff.K) @ d != pytest.approx(res.cost, rel=1e-3)


# --- the fixed-base IME (rotation moves into Rust with the capability front door) ---------------


def test_fixed_base_ime_of_a_hand_frame_payload():
    r = spacearm.Robot.builtin("arm_7dof")
    r.gravity = [0.0, 0.0, 0.0]
    q = np.array([0.4, -0.9, 0.3, 1.2, -0.5, 0.7, 0.2])
    rot = hand_rotation(r, q, "hand")
    assert np.abs(rot - np.eye(3)).max() > 0.5
    limits = r.effort_limits
    a, _, _ = np_torque_map(r.jacobian(q, "hand"), r.mass_matrix(q), w_world(rot), limits)
    _, radii, ax, _ = np_ellipsoid(a)
    e = r.ime(q, "hand", payload())
    np.testing.assert_allclose(e.radii, radii, rtol=1e-9)
    np.testing.assert_allclose(e.axes, ax, rtol=0, atol=1e-7)

"""The IME, DME and MFE through Python against an independent numpy evaluation of the formulas
(docs/theory.md §2, §4.5), with the dynamics terms from closed forms (the jumping leg) or from Pinocchio
(Panda with gravity, the sat7 satellite in orbit), and the paper's jumping-leg figures."""

from __future__ import annotations

import numpy as np
import pytest

import spacearm
from conftest import hand_rotation, payload_in_hand

LEG_Q = np.radians([45.0, 90.0])  # paper Fig. 3


# --- the formulas, in numpy -------------------------------------------------------------------


def sign_normalize(axes):
    axes = np.array(axes, dtype=float)
    for k in range(axes.shape[1]):
        if axes[np.argmax(np.abs(axes[:, k])), k] < 0:
            axes[:, k] *= -1
    return axes


def np_ellipsoid(a, c=None):
    """center, radii (descending), axes, r² of {F : |A F + c| <= 1} (docs/theory.md §2.1)."""
    n, m = a.shape
    c = np.zeros(n) if c is None else c
    center = -np.linalg.pinv(a) @ c
    r2 = float(np.sum((c + a @ center) ** 2))
    _, s, vt = np.linalg.svd(a, full_matrices=False)
    order = np.argsort(s)  # ascending sigma = descending radii
    radii = np.sqrt(1.0 - r2) / s[order]
    return center, radii, sign_normalize(vt.T[:, order]), r2


def np_torque_map(j, m, mp, limits):
    """A = L⁻¹Q, Q = Jᵀ(I + Λ M_p⁻¹) (Eq. 10), and Λ."""
    lam = np.linalg.inv(j @ np.linalg.solve(m, j.T))
    q = j.T @ (np.eye(j.shape[0]) + lam @ np.linalg.inv(mp))
    return q / limits[:, None], q, lam


def torque_optimal(a, c, j, m, limits):
    """docs/theory.md §2.3: (Yᵀ A, Yᵀ c), Y an orthonormal basis of range(L M⁻¹ Jᵀ)."""
    y, _ = np.linalg.qr(limits[:, None] * np.linalg.solve(m, j.T))
    return y.T @ a, y.T @ c


def effective_on_axes(ws, idx):
    """M_p on the task axes: the Schur complement of W·S with no wrench on the other axes."""
    rest = [i for i in range(6) if i not in idx]
    tt = ws[np.ix_(idx, idx)]
    if not rest:
        return tt
    tn = ws[np.ix_(idx, rest)]
    nn = ws[np.ix_(rest, rest)]
    lam, vec = np.linalg.eigh(nn)
    scale = np.max(np.abs(np.linalg.eigvalsh(ws)))
    keep = lam > 1e-12 * scale
    pinv = (vec[:, keep] / lam[keep]) @ vec[:, keep].T
    return tt - tn @ pinv @ tn.T


def spatial_inertia(mass, com, inertia):
    cx = np.array([[0, -com[2], com[1]], [com[2], 0, -com[0]], [-com[1], com[0], 0]])
    w = np.zeros((6, 6))
    w[:3, :3] = mass * np.eye(3)
    w[:3, 3:] = -mass * cx
    w[3:, :3] = mass * cx
    w[3:, 3:] = inertia - mass * cx @ cx
    return w


def check_ellipsoid(agree, label, e, center, radii, axes, r2=0.0, index=None, tol=1e-9, tag=""):
    agree(label, f"{e.kind}{tag}.radii", e.radii, radii, tol)
    agree(label, f"{e.kind}{tag}.axes", e.axes, axes, tol)
    agree(label, f"{e.kind}{tag}.center", e.center, center, tol)
    assert abs(e.residual_sq - r2) <= 1e-9 * max(1.0, r2)
    if index is not None:
        agree(label, f"{e.kind}{tag}.index", e.index, index, tol)


# --- the jumping leg (docs/theory.md §3): closed-form M and J ------------------------------------------


def leg_terms(phi1, phi2):
    """M and the [x, z] hip Jacobian of the 2R leg: 1 kg, 1 m uniform rods."""
    c2 = np.cos(phi2)
    m = np.array([[5.0 / 3.0 + c2, 1.0 / 3.0 + 0.5 * c2], [1.0 / 3.0 + 0.5 * c2, 1.0 / 3.0]])
    s1, s12, c1, c12 = np.sin(phi1), np.sin(phi1 + phi2), np.cos(phi1), np.cos(phi1 + phi2)
    j = np.array([[-s1 - s12, -s12], [c1 + c12, c12]])
    return m, j


@pytest.fixture
def leg():
    r = spacearm.Robot.builtin("jumping_leg")
    r.gravity = [0.0, 0.0, 0.0]  # the paper's figures: no gravity in b
    return r


def test_leg_dynamics_closed_form(leg, agree):
    m, j = leg_terms(*LEG_Q)
    agree("jumping_leg", "mass_matrix", leg.mass_matrix(LEG_Q), m)
    agree("jumping_leg", "jacobian[vx,vz]", leg.jacobian(LEG_Q, "hip")[[0, 2]], j)
    np.testing.assert_array_equal(leg.effort_limits, [10.0, 10.0])


def test_leg_fig3_ime_dme_mfe(leg, agree):
    m, j = leg_terms(*LEG_Q)
    limits = np.array([10.0, 10.0])
    axes = ["vx", "vz"]
    a, q, lam = np_torque_map(j, m, np.eye(2), limits)
    ime = leg.ime(LEG_Q, "hip", 1.0, axes=axes)
    c, r, ax, _ = np_ellipsoid(a)
    check_ellipsoid(agree, "jumping_leg", ime, c, r, ax, index=np.prod(np.linalg.svd(q, compute_uv=False)))
    # The same with a Payload object and the model's own torque limits.
    ime2 = leg.ime(LEG_Q, "hip", spacearm.Payload(1.0), torque_limits=limits, axes=axes)
    np.testing.assert_array_equal(ime.radii, ime2.radii)
    # Directional lengths: sqrt(1 - r²)/|A d|.
    for d in ([1.0, 0.0], [0.0, 1.0], [1.0, 1.0]):
        d = np.array(d) / np.linalg.norm(d)
        agree("jumping_leg", "ime.length_along", ime.length_along(d), 1.0 / np.linalg.norm(a @ d))
    dme = leg.dme(LEG_Q, "hip", axes=axes)
    a_d = (j.T @ lam) / limits[:, None]
    c, r, ax, _ = np_ellipsoid(a_d)
    check_ellipsoid(agree, "jumping_leg", dme, c, r, ax, index=np.prod(np.linalg.svd(j.T @ lam, compute_uv=False)))
    mfe = leg.mfe(LEG_Q, "hip", axes=axes)
    c, r, ax, _ = np_ellipsoid(j.T / limits[:, None])
    check_ellipsoid(agree, "jumping_leg", mfe, c, r, ax, index=abs(np.linalg.det(j)))
    # Fig. 3: the IME lies inside the MFE in every direction (ratio <= 0.84).
    t = np.linspace(0, 2 * np.pi, 721)
    ratio = [ime.length_along([np.cos(x), np.sin(x)]) / mfe.length_along([np.cos(x), np.sin(x)]) for x in t]
    assert max(ratio) < 0.85


def test_leg_fig4_fig5_sweep(leg, agree):
    """Fig. 4: foot under the hip (phi2 = pi - 2 phi1), IME along +z has one interior peak near
    0.95 rad; Fig. 5: the DME along +z decreases. One batch call each, against numpy."""
    phi1 = np.linspace(0.2, 1.4, 1201)
    qs = np.stack([phi1, np.pi - 2 * phi1], axis=1)
    up = np.array([0.0, 1.0])
    ime = leg.ime_batch(qs, "hip", 1.0, axes=["vx", "vz"], direction=up)
    dme = leg.dme_batch(qs, "hip", axes=["vx", "vz"], direction=up)
    ref_ime, ref_dme = [], []
    for p1, p2 in qs:
        m, j = leg_terms(p1, p2)
        a, _, lam = np_torque_map(j, m, np.eye(2), np.array([10.0, 10.0]))
        ref_ime.append(1.0 / np.linalg.norm(a @ up))
        ref_dme.append(1.0 / np.linalg.norm((j.T @ lam / 10.0) @ up))
    agree("jumping_leg", "ime_batch.length", ime.length, np.array(ref_ime))
    agree("jumping_leg", "dme_batch.length", dme.length, np.array(ref_dme))
    peak = int(np.argmax(ime.length))
    assert 0 < peak < len(phi1) - 1
    assert peak == int(np.argmax(ref_ime))
    assert abs(phi1[peak] - 0.95) < 0.01
    rising, falling = np.diff(ime.length[: peak + 1]), np.diff(ime.length[peak:])
    assert np.all(rising > 0) and np.all(falling < 0)
    assert np.all(np.diff(dme.length) < 0)


def test_leg_mass_limits(leg):
    """IME -> m * DME as the payload mass -> 0 and -> MFE as it -> inf (docs/theory.md §2.2)."""
    axes = ["vx", "vz"]
    dme = leg.dme(LEG_Q, "hip", axes=axes)
    mfe = leg.mfe(LEG_Q, "hip", axes=axes)
    light = leg.ime(LEG_Q, "hip", 1e-7, axes=axes)
    heavy = leg.ime(LEG_Q, "hip", 1e9, axes=axes)
    np.testing.assert_allclose(light.radii / 1e-7, dme.radii, rtol=1e-5)
    np.testing.assert_allclose(heavy.radii, mfe.radii, rtol=1e-6)


# --- a fixed-base arm with gravity: Panda, terms from Pinocchio -------------------------------


def test_panda_ime_with_gravity(twins, agree):
    t = twins("panda", "fixed")
    pin, model, data, r = t.pin, t.model, t.data, t.robot
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7, 0.01, 0.01])
    qp = t.pin_q(q)
    m = t.ours_m(pin.crba(model, data, qp))
    m = np.triu(m) + np.triu(m, 1).T
    g = t.ours_v(pin.computeGeneralizedGravity(model, data, qp))
    pin.computeJointJacobians(model, data, qp)
    pin.framesForwardKinematics(model, data, qp)
    frame = "panda_hand"
    j6 = pin.getFrameJacobian(model, data, model.getFrameId(frame, pin.BODY), pin.LOCAL_WORLD_ALIGNED)[:, t.vidx]
    j = j6[:3]
    limits = np.full(r.nq, 200.0)
    mass = 2.0
    a, q_mat, lam = np_torque_map(j, m, mass * np.eye(3), limits)
    a_grav = np.array([0.0, 0.0, -9.81])
    b = g + j.T @ lam @ a_grav  # C + G − JᵀΛ(J̇q̇ − a_grav) at rest
    c = b / limits
    for variant in ("paper", "torque_optimal"):
        e = r.ime(q, frame, mass, torque_limits=limits, axes=["vx", "vy", "vz"], variant=variant)
        aa, cc = (a, c) if variant == "paper" else torque_optimal(a, c, j, m, limits)
        ref = np_ellipsoid(aa, cc)
        check_ellipsoid(agree, "panda/fix", e, *ref, index=np.prod(np.linalg.svd(q_mat, compute_uv=False)), tag=f"[{variant},3-D]")
    dme = r.dme(q, frame, torque_limits=limits, axes=["vx", "vy", "vz"])
    check_ellipsoid(agree, "panda/fix", dme, *np_ellipsoid(j.T @ lam / limits[:, None], g / limits))
    mfe = r.mfe(q, frame, torque_limits=limits, axes=["vx", "vy", "vz"])
    check_ellipsoid(agree, "panda/fix", mfe, *np_ellipsoid(j.T / limits[:, None], g / limits))
    # Six axes with a rigid payload: M_p = W (its CoM off the hand point), W built from the
    # world-axes description at this posture; the Payload is that description in the hand frame.
    com_w, inertia_w = [0.0, 0.02, 0.08], [0.01, 0.012, 0.008]
    payload = payload_in_hand(r, q, frame, mass, com_w, inertia_w)
    w = spatial_inertia(mass, np.array(com_w), np.diag(inertia_w))
    np.testing.assert_allclose(payload.spatial_inertia(hand_rotation(r, q, frame)), w, rtol=0, atol=1e-14)
    a6, q6, lam6 = np_torque_map(j6, m, w, limits)
    b6 = g + j6.T @ lam6 @ np.r_[a_grav, 0, 0, 0]
    e6 = r.ime(q, frame, payload, torque_limits=limits)
    check_ellipsoid(agree, "panda/fix", e6, *np_ellipsoid(a6, b6 / limits), index=np.prod(np.linalg.svd(q6, compute_uv=False)), tag="[paper,6-D]")


def test_panda_ime_with_joint_velocities(twins, agree):
    """b = C + G − JᵀΛ(J̇q̇ − a_grav) with C from Pinocchio's nonLinearEffects and J̇q̇ its
    classical frame acceleration at zero joint acceleration (docs/theory.md §2)."""
    t = twins("panda", "fixed")
    pin, model, data, r = t.pin, t.model, t.data, t.robot
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7, 0.01, 0.01])
    qd = np.array([0.3, -0.2, 0.4, 0.1, -0.5, 0.2, 0.3, 0.0, 0.0])
    qp, vp = t.pin_q(q), t.pin_v(qd)
    m = t.ours_m(pin.crba(model, data, qp))
    m = np.triu(m) + np.triu(m, 1).T
    nle = t.ours_v(pin.nonLinearEffects(model, data, qp, vp))
    frame = "panda_hand"
    fid = model.getFrameId(frame, pin.BODY)
    pin.forwardKinematics(model, data, qp, vp, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    jdot_qdot = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector[:3]
    pin.computeJointJacobians(model, data, qp)
    j = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3][:, t.vidx]
    limits = np.full(r.nq, 300.0)
    a, q_mat, lam = np_torque_map(j, m, 2.0 * np.eye(3), limits)
    b = nle - j.T @ lam @ (jdot_qdot - np.array([0.0, 0.0, -9.81]))
    e = r.ime(q, frame, 2.0, torque_limits=limits, axes=["vx", "vy", "vz"], qd=qd)
    check_ellipsoid(agree, "panda/fix", e, *np_ellipsoid(a, b / limits), tag="[qd]")
    d = r.dme(q, frame, torque_limits=limits, axes=["vx", "vy", "vz"], qd=qd)
    check_ellipsoid(agree, "panda/fix", d, *np_ellipsoid(j.T @ lam / limits[:, None], (nle - j.T @ lam @ jdot_qdot) / limits), tag="[qd]")


def test_point_mass_on_moment_axes_is_a_value_error(twins):
    r = twins("panda", "fixed").robot
    with pytest.raises(ValueError, match="payload"):
        r.ime(r.neutral(), "panda_hand", 1.0, torque_limits=100.0)


# --- the free-flying IME (docs/theory.md §4.5): sat7 in orbit, terms from Pinocchio ---------------------


@pytest.mark.parametrize("axes", [None, ["vx", "vy", "vz"], ["vx", "vz"]])
@pytest.mark.parametrize("variant", ["paper", "torque_optimal"])
def test_sat7_free_flying_ime(twins, agree, axes, variant):
    from test_pinocchio import free_flying_reference

    t = twins("sat7", "floating")
    r = t.robot
    idx = list(range(6)) if axes is None else [spacearm.AXES.index(a) for a in axes]
    rng = np.random.default_rng(11)
    # World axes at each posture: CoM offset (0.3, 0.1, -0.2) m, principal moments 8, 10, 12 kg·m²
    # along the world axes; the Payload is its hand-frame description there (docs/theory.md §4.3).
    com_w, inertia_w = np.array([0.3, 0.1, -0.2]), np.diag([8.0, 10.0, 12.0])
    w = spatial_inertia(100.0, com_w, inertia_w)
    limits = r.effort_limits
    for _ in range(3):
        q = t.random_q(rng)
        payload = payload_in_hand(r, q, "hand", 100.0, com_w, inertia_w)
        ref = free_flying_reference(t, q, "hand")
        js, hs, k = ref["J_star"][idx], ref["H_star"], ref["K"]
        ws = w - w @ np.linalg.solve(k + w, w)  # W·S (Eq. 31)
        agree("sat7/flo", "effective_payload", r.free_flying(q, "hand").effective_payload(payload), ws)
        mp = effective_on_axes(ws, idx)
        a, q_mat, _ = np_torque_map(js, hs, mp, limits)
        zero = np.zeros(r.nq)
        c = zero
        if variant == "torque_optimal":
            a, c = torque_optimal(a, zero, js, hs, limits)
        e = r.ime(q, "hand", payload, axes=axes, variant=variant)
        cc, rr, ax, r2 = np_ellipsoid(a, c)
        tag = f"[{variant},{len(idx)}-D]"
        check_ellipsoid(agree, "sat7/flo", e, cc, rr, ax, r2, index=np.prod(np.linalg.svd(q_mat, compute_uv=False)), tag=tag)
        # W -> inf: the free-flying MFE, M_p = K on the task axes.
        mfe = r.mfe(q, "hand", axes=axes, variant=variant)
        a_k, _, _ = np_torque_map(js, hs, effective_on_axes(k, idx), limits)
        if variant == "torque_optimal":
            a_k, _ = torque_optimal(a_k, zero, js, hs, limits)
        check_ellipsoid(agree, "sat7/flo", mfe, *np_ellipsoid(a_k), tag=tag)
        dme = r.dme(q, "hand", axes=axes, variant=variant)
        lam = np.linalg.inv(js @ np.linalg.solve(hs, js.T))
        a_d = js.T @ lam / limits[:, None]
        if variant == "torque_optimal":
            a_d, _ = torque_optimal(a_d, zero, js, hs, limits)
        check_ellipsoid(agree, "sat7/flo", dme, *np_ellipsoid(a_d), tag=tag)


def test_free_flying_q_star_and_s(twins, agree):
    from test_pinocchio import free_flying_reference

    t = twins("sat7", "floating")
    r = t.robot
    q = np.array([0.3, -0.8, 0.2, 1.1, -0.4, 0.6, 0.1])
    ref = free_flying_reference(t, q, "hand")
    ff = r.free_flying(q, "hand")
    payload = spacearm.Payload(100.0, inertia=[8.0, 8.0, 8.0])
    w = payload.spatial_inertia()
    k = ref["K"]
    agree("sat7/flo", "s_matrix", ff.s_matrix(w), np.linalg.solve(k + w, k))
    js, hs = ref["J_star"], ref["H_star"]
    lam = np.linalg.inv(js @ np.linalg.solve(hs, js.T))
    agree("sat7/flo", "lambda_star", ff.lambda_star(), lam)
    q_star = js.T @ (np.eye(6) + lam @ (np.linalg.inv(w) + np.linalg.inv(k)))  # Eq. 35
    agree("sat7/flo", "q_star", ff.q_star(payload), q_star)
    agree("sat7/flo", "hb_inv_hbm", ff.hb_inv_hbm().shape, (6, r.nq))


def test_fixed_base_free_flying_is_a_value_error():
    r = spacearm.Robot.builtin("arm_7dof")
    with pytest.raises(ValueError, match="floating"):
        r.free_flying(r.neutral(), "hand")

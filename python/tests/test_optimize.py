"""spacearm.optimize_release / optimize_capture (docs/theory.md §5), checked from the outside: the torques
are re-derived from the free-flying terms at the returned posture, the grasp pose by forward
kinematics, runs are reproducible, bad input is a ValueError."""

import numpy as np
import pytest

import spacearm
from test_ime import spatial_inertia

A = np.array([0.0, -2.3, 0.0, 2.3, 0.0, 0.0, 0.0])
PUSH = np.array([0.1, 0, 0, 0, 0, 0.0])


@pytest.fixture(scope="module")
def sat7():
    return spacearm.Robot.builtin("sat7")


def cube(mass):
    # Hand frame: CoM 0.25 m along the hand's z axis (0.5 m cube held at one face).
    return spacearm.Payload(mass, com=[0, 0, 0.25], inertia=[mass * 0.25 / 6] * 3)


def world_inertia(robot, q, payload):
    """W world-aligned at the hand point at posture q, built in numpy from the hand-frame payload:
    c = R c_h, I_c = R I_h Rᵀ (docs/theory.md §4.3)."""
    r = robot.frame_placement(q, "hand")[:3, :3]
    return spatial_inertia(payload.mass, r @ payload.com, r @ payload.inertia @ r.T)


def test_release_torques_satisfy_the_free_flying_equations(sat7):
    res = spacearm.optimize_release(sat7, "hand", cube(100.0), PUSH, start=A, starts=4, seed=3)
    assert res.status in ("Optimal", "MaxIterations")
    # The KKT (criticality) residual: Optimal only below the default tolerance 1e-4 (1 + |f|).
    assert res.kkt_residual >= 0
    assert res.status != "Optimal" or res.kkt_residual <= 1e-4 * (1 + res.cost)
    assert res.cost <= res.start_cost + 1e-9
    assert res.cost == pytest.approx(np.abs(res.tau).sum(), rel=1e-9)
    # The starts that reached the best cost (the best one at least), and the same count from Rust's
    # side of the repr.
    assert 1 <= res.best_found_by <= res.starts == 5
    assert f"best_found_by={res.best_found_by}" in repr(res)
    # Independently: τ = H* φ̈ + J*ᵀ W V̇ and S J* φ̈ = V̇ (Eqs. 30, 32) at the returned posture.
    ff = sat7.free_flying(res.q, "hand")
    w = world_inertia(sat7, res.q, cube(100.0))
    np.testing.assert_allclose(ff.H_star @ res.accel + ff.J_star.T @ (w @ PUSH), res.tau, rtol=0, atol=1e-8)
    np.testing.assert_allclose(ff.s_matrix(w) @ ff.J_star @ res.accel, PUSH, rtol=0, atol=1e-9)
    assert res.residuals["max_torque_ratio"] <= 1 + 1e-9
    lo, hi = sat7.lower_limits, sat7.upper_limits
    assert np.all(res.q >= lo) and np.all(res.q <= hi)


def test_release_is_reproducible_and_reports_progress(sat7):
    calls = []
    a = spacearm.optimize_release(sat7, "hand", cube(50.0), PUSH, cost="max_ratio", starts=3, seed=9, progress=lambda f, t: calls.append((f, t)))
    b = spacearm.optimize_release(sat7, "hand", cube(50.0), PUSH, cost="max_ratio", starts=3, seed=9)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.cost == b.cost
    assert sorted(f for f, _ in calls) == [1, 2, 3] and all(t == 3 for _, t in calls)


def test_infeasible_release_is_reported(sat7):
    res = spacearm.optimize_release(sat7, "hand", cube(1000.0), [5.0, 0, 0, 0, 0, 0], starts=2)
    assert res.status == "Infeasible"
    assert res.residuals["max_torque_ratio"] > 1


def test_capture_holds_the_grasp_pose(sat7):
    pose = sat7.frame_placement(A, "hand")
    for objective in ("torque", "effective_mass", "ime_length"):
        res = spacearm.optimize_capture(
            sat7, "hand", cube(100.0), pose[:3, 3], approach=[-1, 0, 0], grasp_orientation=pose[:3, :3],
            relative_velocity=0.05, stop_time=0.5, objective=objective, start=A, starts=3,
        )
        assert res.status in ("Optimal", "MaxIterations", "Stalled"), objective
        got = sat7.frame_placement(res.q, "hand")
        np.testing.assert_allclose(got[:3, 3], pose[:3, 3], atol=1e-5)
        np.testing.assert_allclose(got[:3, :3], pose[:3, :3], atol=1e-5)
        assert res.cost <= res.start_cost + 1e-9 * abs(res.start_cost)


@pytest.mark.parametrize(
    "kwargs, arg",
    [
        (dict(cost="bogus"), "cost"),
        (dict(accel=[0.1, 0, 0]), "accel"),
        (dict(accel=[np.nan, 0, 0, 0, 0, 0]), "accel"),
        (dict(frame="nope"), "frame"),
        (dict(start=[0.0, 1.0]), "start"),
        (dict(torque_limits=[1.0] * 3), "torque_limits"),
        (dict(max_iterations=0), "max_iterations"),
    ],
)
def test_bad_input_is_a_value_error(sat7, kwargs, arg):
    call = dict(robot=sat7, frame="hand", payload=cube(10.0), accel=PUSH, starts=1)
    call.update(kwargs)
    with pytest.raises(ValueError, match=arg):
        spacearm.optimize_release(**call)


def test_capture_needs_one_deceleration(sat7):
    with pytest.raises(ValueError, match="deceleration"):
        spacearm.optimize_capture(sat7, "hand", 10.0, [4.6, 0, 1.5], approach=[-1, 0, 0], starts=1)


def test_default_starts_follow_the_problem(sat7):
    # starts=None: 128 pooled starts for a free release, 24 when a grasp pose is imposed (as Rust's
    # MultiStart::default_starts); an explicit count is taken as given.
    free = spacearm.optimize_release(sat7, "hand", cube(100.0), PUSH, min_singular_value=0.1, max_iterations=1)
    posed = spacearm.optimize_release(sat7, "hand", cube(100.0), PUSH, grasp_position=[3.5, 0.5, 1.0], max_iterations=1)
    given = spacearm.optimize_release(sat7, "hand", cube(100.0), PUSH, starts=7, max_iterations=1)
    assert (free.starts, posed.starts, given.starts) == (128, 24, 7)

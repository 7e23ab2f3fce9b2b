"""Events in ``Robot.simulate`` (docs/theory.md §6): contacts, locks and a capture given as
dicts, checked against closed forms and conservation, and the event log and plot."""

from __future__ import annotations

import math

import numpy as np
import pytest

import spacearm

G = 9.81


def block() -> spacearm.Robot:
    """A 2 kg box, floating, with a frame ``point`` at its CoM, under gravity."""
    urdf = """<robot name="block">
      <link name="box"><inertial><mass value="2"/><origin xyz="0 0 0"/>
        <inertia ixx="0.0216667" iyy="0.0333333" izz="0.0416667" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="point"/>
      <joint name="pj" type="fixed"><parent link="box"/><child link="point"/></joint>
    </robot>"""
    r = spacearm.Robot.from_urdf_string(urdf, base="floating")
    r.gravity = [0, 0, -G]
    return r


def test_free_fall_touches_down_at_the_closed_form_time():
    r = block()
    r.set_base_pose([0, 0, 0.3], [0, 0, 0, 1])
    traj = r.simulate(0.4, dt=1e-3, contacts=[{"frame": "point"}])
    kinds = [(e["kind"], e["index"]) for e in traj.events]
    assert kinds == [("touchdown", 0)]
    t_star = math.sqrt(2 * 0.3 / G)
    assert abs(traj.events[0]["time"] - t_star) < 2e-9
    assert traj.events[0]["impulse"][2] == pytest.approx(2 * G * t_star, rel=1e-8)
    assert traj.events[0]["energy_change"] == pytest.approx(-2 * G * 0.3, rel=1e-7)
    assert traj.contact_modes[-1, 0] == 1
    assert traj.contact_forces[-1, 0] == pytest.approx([0, 0, 2 * G], abs=1e-9)


def test_a_lock_zeroes_the_rate_and_keeps_the_momentum():
    r = spacearm.Robot.builtin("sat7")
    rng = np.random.default_rng(5)
    qd = rng.uniform(-0.3, 0.3, 7)
    traj = r.simulate(0.2, dt=1e-3, q=rng.uniform(-1, 1, 7), qd=qd, locks=[{"joint": 3, "at": 0.0, "unlock_at": 0.1}])
    assert [e["kind"] for e in traj.events] == ["lock", "unlock"]
    assert np.all(np.abs(traj.qd[1:100, 3]) < 1e-10)
    p = traj.linear_momentum
    assert np.max(np.linalg.norm(p - p[0], axis=1)) < 1e-10 * np.linalg.norm(p[0]) + 1e-12
    assert traj.events[0]["energy_change"] < 0


def test_capture_on_reach_conserves_the_total_momentum():
    r = spacearm.Robot.builtin("sat7")
    q = np.array([0.1, 0.4, -0.2, 0.8, 0.1, 0.5, 0.0])
    p_hand = np.asarray(r.frame_placement(q, "hand"))[:3, 3]
    target = spacearm.Payload(100.0, [0.2, 0.0, 0.0], np.diag([10.0, 8.0, 6.0]))
    cap = {"frame": "hand", "target": target, "position": p_hand + [0.05, 0, 0], "twist": [-0.05, 0, 0, 0, 0, 0], "reach_distance": 0.001}
    traj = r.simulate(1.5, dt=1e-3, q=q, capture=cap, record_every=10)
    ev = [e for e in traj.events if e["kind"] == "capture"]
    assert len(ev) == 1 and abs(ev[0]["time"] - 0.98) < 2e-9
    p = traj.linear_momentum
    assert np.max(np.linalg.norm(p - p[0], axis=1)) < 1e-9
    assert not traj.attached[0] and traj.attached[-1]


def test_bad_event_dicts_name_the_field():
    r = block()
    with pytest.raises(ValueError, match=r"contacts\[0\].*unknown key .mux."):
        r.simulate(0.01, contacts=[{"frame": "point", "mux": 1}])
    with pytest.raises(ValueError, match="mu"):
        r.simulate(0.01, contacts=[{"frame": "point", "mu": -1}])
    with pytest.raises(ValueError, match="frame"):
        r.simulate(0.01, contacts=[{"frame": "nope"}])
    s = spacearm.Robot.builtin("sat7")
    with pytest.raises(ValueError, match="joint"):
        s.simulate(0.01, locks=[{"joint": "nope", "at": 0}])
    with pytest.raises(ValueError, match="exactly one"):
        s.simulate(0.01, locks=[{"joint": 0}])


def test_plot_trajectory_draws_the_events():
    import matplotlib

    matplotlib.use("Agg")
    from spacearm import plot

    r = block()
    r.set_base_pose([0, 0, 0.1], [0, 0, 0, 1])
    traj = r.simulate(0.3, dt=1e-3, contacts=[{"frame": "point"}])
    axes = plot.trajectory(traj)
    assert len(axes) == 3
    vlines = [l for l in axes[0].get_lines() if len(set(l.get_xdata())) == 1]
    assert any(abs(l.get_xdata()[0] - traj.events[0]["time"]) < 1e-12 for l in vlines)

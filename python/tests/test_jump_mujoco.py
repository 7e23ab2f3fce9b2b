"""The jump's push-off (docs/theory.md §3.1) against an independent simulator, MuJoCo.

The leg of ``spacearm.models::jumping_leg_floating`` (1 kg, 1 m bars of 0.05 m square section, a
1 kg point mass at the hip), free-floating, its foot on the ground, the knee driven with
-300 N·m from rest with the hip above the foot. Compared: the lift-off time and the height the
centre of mass reaches after lift-off (``z_c + v_z²/2g``, ballistic, so independent of what the
knee does in flight).

Tolerances, and why: MuJoCo's contacts are soft (``solref`` time constant 5e-4 s here, the
foot a 0.5 mm sphere) and its friction is a regularized cone, while spacearm's contact is rigid
with exact Coulomb friction. With sticking friction in both (μ = 100) the push-off impulse is
the same and the CoM heights agree to 0.5 %; MuJoCo releases the contact a few milliseconds
earlier as the penetration relaxes (lift-off times within 12 %). With μ = 1 both slip before
lift-off, where the two friction models differ most: CoM heights within 10 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import spacearm

mujoco = pytest.importorskip("mujoco")

T = 0.05
I_T = T * T / 6
I_L = (1 + T * T) / 12
G = 9.81
URDF = f"""<robot name="leg">
 <link name="shank"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="{I_T}" iyy="{I_L}" izz="{I_L}" ixy="0" ixz="0" iyz="0"/></inertial></link>
 <link name="foot"/>
 <link name="thigh"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="{I_T}" iyy="{I_L}" izz="{I_L}" ixy="0" ixz="0" iyz="0"/></inertial></link>
 <link name="hip"><inertial><mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
 <joint name="foot_joint" type="fixed"><parent link="shank"/><child link="foot"/></joint>
 <joint name="knee" type="continuous"><parent link="shank"/><child link="thigh"/><origin xyz="1 0 0"/><axis xyz="0 -1 0"/><limit effort="1000" velocity="1000"/></joint>
 <joint name="hip_joint" type="fixed"><parent link="thigh"/><child link="hip"/><origin xyz="1 0 0"/></joint>
</robot>"""


def mujoco_pushoff(phi1: float, mu: float, dt: float = 5e-5, timeconst: float = 5e-4, radius: float = 5e-4):
    xml = f"""<mujoco>
  <option timestep="{dt}" gravity="0 0 -{G}" integrator="RK4" cone="elliptic"/>
  <worldbody>
    <geom type="plane" size="10 10 0.1" friction="{mu} 0 0" solref="{timeconst} 1"/>
    <body name="shank">
      <freejoint/>
      <inertial pos="0.5 0 0" mass="1" diaginertia="{I_T} {I_L} {I_L}"/>
      <geom type="sphere" size="{radius}" friction="{mu} 0 0" solref="{timeconst} 1"/>
      <body name="thigh" pos="1 0 0">
        <joint name="knee" type="hinge" axis="0 -1 0"/>
        <inertial pos="0.5 0 0" mass="1" diaginertia="{I_T} {I_L} {I_L}"/>
        <body name="hip" pos="1 0 0"><inertial pos="0 0 0" mass="1" diaginertia="1e-9 1e-9 1e-9"/></body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="knee" gear="1" ctrllimited="false"/></actuator>
</mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qpos[:3] = [0, 0, radius]
    d.qpos[3:7] = [math.cos(phi1 / 2), 0, -math.sin(phi1 / 2), 0]  # w, x, y, z: about -y
    d.qpos[7] = math.pi - 2 * phi1
    while d.time < 0.1:
        d.ctrl[0] = -300.0
        mujoco.mj_step(m, d)
        if d.time > 1e-3 and d.ncon == 0:
            mujoco.mj_subtreeVel(m, d)
            z, vz = d.subtree_com[1][2], d.subtree_linvel[1][2]
            return d.time, z + vz * vz / (2 * G)
    raise AssertionError("MuJoCo's leg did not lift off")


def spacearm_pushoff(phi1: float, mu: float):
    r = spacearm.Robot.from_urdf_string(URDF, base="floating")
    r.gravity = [0, 0, -G]
    r.set_base_pose([0, 0, 0], [0, -math.sin(phi1 / 2), 0, math.cos(phi1 / 2)])
    tr = r.simulate(0.1, dt=1e-4, q=[math.pi - 2 * phi1], torque=lambda t, q, qd: [-300.0], contacts=[{"frame": "foot", "mu": mu}])
    lift = [e for e in tr.events if e["kind"] == "liftoff"]
    assert lift, "spacearm's leg did not lift off"
    t = lift[0]["time"]
    i = int(np.searchsorted(tr.time, t))  # the first sample after it: ballistic from there
    vz = tr.linear_momentum[i][2] / 3.0
    r.set_base_pose(tr.base_position[i], tr.base_orientation[i])
    z = r.center_of_mass(tr.q[i])[2]
    return t, z + vz * vz / (2 * G)


@pytest.mark.parametrize("deg", [40, 50, 60, 70])
def test_sticking_pushoff_matches_mujoco(deg):
    phi1 = math.radians(deg)
    t_mj, h_mj = mujoco_pushoff(phi1, mu=100.0)
    t_sa, h_sa = spacearm_pushoff(phi1, mu=100.0)
    assert abs(h_sa - h_mj) < 5e-3 * h_mj, f"{deg}°: CoM apex {h_sa:.4f} m (spacearm) vs {h_mj:.4f} m (MuJoCo)"
    assert abs(t_sa - t_mj) < 0.12 * t_sa, f"{deg}°: lift-off {t_sa:.4f} s vs {t_mj:.4f} s"


@pytest.mark.parametrize("deg", [40, 60])
def test_slipping_pushoff_is_close_to_mujoco(deg):
    phi1 = math.radians(deg)
    _, h_mj = mujoco_pushoff(phi1, mu=1.0)
    _, h_sa = spacearm_pushoff(phi1, mu=1.0)
    assert abs(h_sa - h_mj) < 0.10 * h_mj, f"{deg}°: CoM apex {h_sa:.4f} m vs {h_mj:.4f} m"

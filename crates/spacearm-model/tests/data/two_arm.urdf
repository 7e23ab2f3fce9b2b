<?xml version="1.0"?>
<!--
  two_arm: a satellite with two 3-joint arms, for model and dynamics tests.

  Units SI. Every joint origin has rpy 0 except the two shoulder mounts.
  base (root, the satellite body): uniform cube, edge 2 m, 1000 kg, base frame at its centre,
    inertia 1000*(2^2+2^2)/12 = 666.67 kg m^2 about each axis.
  antenna: fixed to the base at (0, 0, 1) (centre of the +z face); uniform slender rod 2 m
    along its local +z, 50 kg, CoM (0, 0, 1) in its frame (world z = 2 at rest),
    Ixx = Iyy = 50*2^2/12 = 16.67, Izz = 0.
  Arms: "left" mounted at (0, +1, 0) (centre of the +y face) with rpy (0, 0, +pi/2), so its
    local x points along world +y; "right" mounted at (0, -1, 0) with rpy (0, 0, -pi/2), local
    x along world -y. Each arm, in its own frames:
      *_j1  revolute, axis z (yaw)   at the mount         -> *_link1
      *_j2  revolute, axis y (pitch) at (1, 0, 0) of link1 -> *_link2
      *_j3  revolute, axis y (pitch) at (1, 0, 0) of link2 -> *_link3
      limits +-pi rad, 100 N m, 1 rad/s.
    *_link1..3: uniform slender rods 1 m along local +x, 10 kg, CoM (0.5, 0, 0),
      Ixx = 0, Iyy = Izz = 10*1^2/12 = 0.8333 kg m^2.
    *_hand: fixed at (1, 0, 0) of link3 (the wrist); a 2 kg uniform sphere of radius 0.1 m
      centred at (0.1, 0, 0) of the hand frame, I = 2/5*2*0.1^2 = 0.008 kg m^2.
      Merged into link3: that body weighs 12 kg, CoM (0.6, 0, 0).
    *_tool: massless frame fixed at (0.2, 0, 0) of the hand (the tool centre point).
  At q = 0 the arms are straight: wrists at (0, +-4, 0), tool points at (0, +-4.2, 0).
  Totals: mass 1114 kg; nq = 6 (left_j1..3 then right_j1..3); 6 moving bodies; 12 frames;
  base body (base + antenna) 1050 kg with CoM (0, 0, 100/1050).
-->
<robot name="two_arm">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1000"/>
      <inertia ixx="666.6666666666666" ixy="0" ixz="0" iyy="666.6666666666666" iyz="0" izz="666.6666666666666"/>
    </inertial>
  </link>
  <link name="antenna">
    <inertial>
      <origin xyz="0 0 1" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="16.666666666666668" ixy="0" ixz="0" iyy="16.666666666666668" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="left_link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.8333333333333334"/>
    </inertial>
  </link>
  <link name="left_link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.8333333333333334"/>
    </inertial>
  </link>
  <link name="left_link3">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.8333333333333334"/>
    </inertial>
  </link>
  <link name="left_hand">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <link name="left_tool"/>
  <link name="right_link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.8333333333333334"/>
    </inertial>
  </link>
  <link name="right_link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.8333333333333334"/>
    </inertial>
  </link>
  <link name="right_link3">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.8333333333333334"/>
    </inertial>
  </link>
  <link name="right_hand">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <link name="right_tool"/>
  <joint name="antenna_mount" type="fixed">
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <parent link="base"/>
    <child link="antenna"/>
  </joint>
  <joint name="left_j1" type="revolute">
    <origin xyz="0 1 0" rpy="0 0 1.5707963267948966"/>
    <parent link="base"/>
    <child link="left_link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="1"/>
  </joint>
  <joint name="left_j2" type="revolute">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="left_link1"/>
    <child link="left_link2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="1"/>
  </joint>
  <joint name="left_j3" type="revolute">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="left_link2"/>
    <child link="left_link3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="1"/>
  </joint>
  <joint name="left_hand_mount" type="fixed">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="left_link3"/>
    <child link="left_hand"/>
  </joint>
  <joint name="left_tool_mount" type="fixed">
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <parent link="left_hand"/>
    <child link="left_tool"/>
  </joint>
  <joint name="right_j1" type="revolute">
    <origin xyz="0 -1 0" rpy="0 0 -1.5707963267948966"/>
    <parent link="base"/>
    <child link="right_link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="1"/>
  </joint>
  <joint name="right_j2" type="revolute">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="right_link1"/>
    <child link="right_link2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="1"/>
  </joint>
  <joint name="right_j3" type="revolute">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="right_link2"/>
    <child link="right_link3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="1"/>
  </joint>
  <joint name="right_hand_mount" type="fixed">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="right_link3"/>
    <child link="right_hand"/>
  </joint>
  <joint name="right_tool_mount" type="fixed">
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <parent link="right_hand"/>
    <child link="right_tool"/>
  </joint>
</robot>

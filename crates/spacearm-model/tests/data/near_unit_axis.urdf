<?xml version="1.0"?>
<!-- Joint axes whose norm is within 1e-9 of 1: accepted and normalized. -->
<robot name="near_unit_axis">
  <link name="base"/>
  <link name="a">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="b">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="j_long" type="revolute">
    <parent link="base"/>
    <child link="a"/>
    <axis xyz="0 0 1.0000000005"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="j_short" type="prismatic">
    <parent link="a"/>
    <child link="b"/>
    <axis xyz="0.5999999997 0.7999999996 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
</robot>

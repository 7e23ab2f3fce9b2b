<?xml version="1.0"?>
<!-- a 2-cycle a -> b -> a (no root at all) -->
<robot name="broken">
  <link name="cyc_a">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="cyc_b">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="j_ab" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="cyc_a"/>
    <child link="cyc_b"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="j_ba" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="cyc_b"/>
    <child link="cyc_a"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
</robot>

<?xml version="1.0"?>
<!-- The jumping leg of the IME paper (Kurazume & Hasegawa, Fig. 2; docs/theory.md §3).
     Planar 2-DOF leg in the x-z plane, foot pinned at the origin (fixed base).
     Links: 1 kg, 1 m uniform slender rods along local x (CoM at 0.5 m, I = m l^2 / 12).
     Joint axes -y: phi1 lifts the shank from the ground (+x) toward +z; phi2 is the knee's
     relative angle. Effort limits 10 N m. The body (1 kg point mass) is the payload at "hip". -->
<robot name="jumping_leg">
  <link name="foot"/>
  <link name="shank">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
  </link>
  <link name="thigh">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
  </link>
  <link name="hip"/>
  <joint name="ankle" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="foot"/>
    <child link="shank"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="20"/>
  </joint>
  <joint name="knee" type="revolute">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="shank"/>
    <child link="thigh"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="20"/>
  </joint>
  <joint name="hip_joint" type="fixed">
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <parent link="thigh"/>
    <child link="hip"/>
  </joint>
</robot>

<?xml version="1.0"?>
<robot name="sat7" version="1.2">
  <link name="satellite">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1000.0"/>
      <inertia ixx="666.6666666666666" ixy="0.0" ixz="0.0" iyy="666.6666666666666" iyz="0.0" izz="666.6666666666666"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 0.0 0.0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8416666666666667" ixy="0.0" ixz="0.0" iyy="0.8416666666666667" iyz="0.0" izz="0.01666666666666667"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 0.0 0.0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8416666666666667" ixy="0.0" ixz="0.0" iyy="0.8416666666666667" iyz="0.0" izz="0.01666666666666667"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 0.0 0.0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8416666666666667" ixy="0.0" ixz="0.0" iyy="0.8416666666666667" iyz="0.0" izz="0.01666666666666667"/>
    </inertial>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 0.0 0.0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8416666666666667" ixy="0.0" ixz="0.0" iyy="0.8416666666666667" iyz="0.0" izz="0.01666666666666667"/>
    </inertial>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 0.0 0.0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8416666666666667" ixy="0.0" ixz="0.0" iyy="0.8416666666666667" iyz="0.0" izz="0.01666666666666667"/>
    </inertial>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 0.0 0.0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8416666666666667" ixy="0.0" ixz="0.0" iyy="0.8416666666666667" iyz="0.0" izz="0.01666666666666667"/>
    </inertial>
  </link>
  <link name="link7">
    <inertial>
      <origin xyz="0.0 0.0 0.5" rpy="0.0 0.0 0.0"/>
      <mass value="10.0"/>
      <inertia ixx="0.8416666666666667" ixy="0.0" ixz="0.0" iyy="0.8416666666666667" iyz="0.0" izz="0.01666666666666667"/>
    </inertial>
  </link>
  <link name="hand"/>
  <joint name="joint1" type="revolute">
    <origin xyz="1.0 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/>
    <parent link="satellite"/>
    <child link="link1"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="1.0"/>
  </joint>
  <joint name="joint2" type="revolute">
    <origin xyz="0.0 0.0 1.0" rpy="0.0 0.0 0.0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="1.0"/>
  </joint>
  <joint name="joint3" type="revolute">
    <origin xyz="0.0 0.0 1.0" rpy="0.0 0.0 0.0"/>
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="1.0"/>
  </joint>
  <joint name="joint4" type="revolute">
    <origin xyz="0.0 0.0 1.0" rpy="0.0 0.0 0.0"/>
    <parent link="link3"/>
    <child link="link4"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="1.0"/>
  </joint>
  <joint name="joint5" type="revolute">
    <origin xyz="0.0 0.0 1.0" rpy="0.0 0.0 0.0"/>
    <parent link="link4"/>
    <child link="link5"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="1.0"/>
  </joint>
  <joint name="joint6" type="revolute">
    <origin xyz="0.0 0.0 1.0" rpy="0.0 0.0 0.0"/>
    <parent link="link5"/>
    <child link="link6"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="1.0"/>
  </joint>
  <joint name="joint7" type="revolute">
    <origin xyz="0.0 0.0 1.0" rpy="0.0 0.0 0.0"/>
    <parent link="link6"/>
    <child link="link7"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="1.0"/>
  </joint>
  <joint name="hand_joint" type="fixed">
    <origin xyz="0.0 0.0 1.0" rpy="0.0 0.0 0.0"/>
    <parent link="link7"/>
    <child link="hand"/>
    <axis xyz="1.0 0.0 0.0"/>
  </joint>
</robot>

<?xml version="1.0"?>
<!-- Hand-written URDF 1.2 for round-trip tests: rpy origins on joints and inertials, a
     quaternion origin, continuous joints with and without limits, a revolute joint whose
     omitted limits are infinite (URDF 1.2), a prismatic joint, fixed joints (one to a
     massless frame), an inertial with products of inertia, and names XML must escape. -->
<robot name="round &amp; trip &quot;robot&quot;" version="1.2">
  <link name="base">
    <inertial>
      <origin xyz="0.01 -0.02 0.03" rpy="0.1 -0.2 0.3"/>
      <mass value="12.5"/>
      <inertia ixx="0.5" ixy="0.01" ixz="-0.02" iyy="0.6" iyz="0.03" izz="0.7"/>
    </inertial>
  </link>
  <link name="shoulder">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0.785"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.03125" ixy="0" ixz="0" iyy="0.03125" iyz="0" izz="1e-4"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.2 0.001 -0.002" rpy="-0.3 0.2 0.1"/>
      <mass value="1.1"/>
      <inertia ixx="0.001" ixy="1e-5" ixz="-2e-5" iyy="0.015" iyz="3e-6" izz="0.015"/>
    </inertial>
  </link>
  <link name="slider">
    <inertial>
      <mass value="0.3"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/>
    </inertial>
  </link>
  <link name="wrist">
    <inertial>
      <origin xyz="0 0 0.02"/>
      <mass value="0.4"/>
      <inertia ixx="2e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="1e-4"/>
    </inertial>
  </link>
  <link name="camera">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 3.14159"/>
      <mass value="0.2"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/>
    </inertial>
  </link>
  <link name="tool &lt;tip&gt;"/>
  <joint name="shoulder_yaw" type="continuous">
    <origin xyz="0 0 0.3" rpy="0 0 0.5"/>
    <parent link="base"/>
    <child link="shoulder"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="shoulder_pitch" type="revolute">
    <origin xyz="0 0.05 0.1" quat_xyzw="0.0 0.3826834323650898 0.0 0.9238795325112867"/>
    <parent link="shoulder"/>
    <child link="upper_arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="1.25" effort="80" velocity="2.5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="0.5 0 0" rpy="-0.1 0.2 -0.3"/>
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <axis xyz="0 0.6 0.8"/>
    <limit/>
  </joint>
  <joint name="extend" type="prismatic">
    <origin xyz="0.4 0 0"/>
    <parent link="forearm"/>
    <child link="slider"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.15" effort="200" velocity="0.1"/>
  </joint>
  <joint name="wrist_roll" type="continuous">
    <origin xyz="0.05 0 0" rpy="0 -1.5707963267948966 0"/>
    <parent link="slider"/>
    <child link="wrist"/>
    <axis xyz="0 0 -1"/>
    <limit effort="5.5" velocity="6"/>
  </joint>
  <joint name="camera_mount" type="fixed">
    <origin xyz="0 0.03 0.02" rpy="1.2 0 -0.4"/>
    <parent link="wrist"/>
    <child link="camera"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <origin xyz="0 0 0.08" rpy="0 0 0.7853981633974483"/>
    <parent link="wrist"/>
    <child link="tool &lt;tip&gt;"/>
  </joint>
</robot>

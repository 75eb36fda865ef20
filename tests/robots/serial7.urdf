<?xml version="1.0"?>
<!-- A 7-DoF revolute servicing arm on a spacecraft bus, with a gripper fixed at its end.
     Written for the satfmu tests (tests/robots/README.md); SI units, radians. -->
<robot name="serial7">
  <link name="bus">
    <inertial>
      <origin xyz="0.03 -0.02 0.01" rpy="0 0 0"/>
      <mass value="1200.0"/>
      <inertia ixx="610.0" ixy="-7.5" ixz="4.2" iyy="580.0" iyz="-3.3" izz="530.0"/>
    </inertial>
  </link>
  <link name="shoulder_roll_link">
    <inertial>
      <origin xyz="0.0 0.02 0.14" rpy="0 0 0"/>
      <mass value="18.0"/>
      <inertia ixx="0.36" ixy="0.004" ixz="-0.006" iyy="0.34" iyz="0.011" izz="0.11"/>
    </inertial>
  </link>
  <link name="shoulder_pitch_link">
    <inertial>
      <origin xyz="0.0 -0.01 0.05" rpy="0.3 0 0.2"/>
      <mass value="14.0"/>
      <inertia ixx="0.15" ixy="-0.003" ixz="0.002" iyy="0.14" iyz="-0.004" izz="0.09"/>
    </inertial>
  </link>
  <link name="upper_boom">
    <inertial>
      <origin xyz="0.01 0.0 0.72" rpy="0 0 0"/>
      <mass value="32.0"/>
      <inertia ixx="6.10" ixy="0.012" ixz="-0.085" iyy="6.05" iyz="0.031" izz="0.16"/>
    </inertial>
  </link>
  <link name="elbow_link">
    <inertial>
      <origin xyz="0.0 0.03 0.04" rpy="0 0 0"/>
      <mass value="15.0"/>
      <inertia ixx="0.13" ixy="0.002" ixz="-0.001" iyy="0.12" iyz="0.005" izz="0.085"/>
    </inertial>
  </link>
  <link name="fore_boom">
    <inertial>
      <origin xyz="0.0 0.005 0.68" rpy="0.02 -0.03 0.0"/>
      <mass value="26.0"/>
      <inertia ixx="4.80" ixy="-0.009" ixz="0.06" iyy="4.77" iyz="-0.04" izz="0.12"/>
    </inertial>
  </link>
  <link name="wrist_pitch_link">
    <inertial>
      <origin xyz="0.0 0.0 -0.03" rpy="0 0 0"/>
      <mass value="11.0"/>
      <inertia ixx="0.075" ixy="0.001" ixz="0.0015" iyy="0.072" iyz="-0.002" izz="0.052"/>
    </inertial>
  </link>
  <link name="wrist_yaw_link">
    <inertial>
      <origin xyz="0.002 -0.001 0.08" rpy="0 0 0"/>
      <mass value="9.0"/>
      <inertia ixx="0.062" ixy="0.0008" ixz="-0.0012" iyy="0.060" iyz="0.0009" izz="0.028"/>
    </inertial>
  </link>
  <link name="gripper">
    <inertial>
      <origin xyz="0.01 0.0 0.06" rpy="0.1 0.2 0.3"/>
      <mass value="6.5"/>
      <inertia ixx="0.041" ixy="-0.0015" ixz="0.002" iyy="0.038" iyz="0.001" izz="0.022"/>
    </inertial>
  </link>

  <joint name="shoulder_roll" type="revolute">
    <parent link="bus"/>
    <child link="shoulder_roll_link"/>
    <origin xyz="0.85 -0.30 0.40" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.71" upper="4.71" effort="200.0" velocity="0.5"/>
  </joint>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="shoulder_roll_link"/>
    <child link="shoulder_pitch_link"/>
    <origin xyz="0.0 0.0 0.30" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="200.0" velocity="0.5"/>
  </joint>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="shoulder_pitch_link"/>
    <child link="upper_boom"/>
    <origin xyz="0.0 -0.12 0.0" rpy="1.5707963267948966 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.71" upper="4.71" effort="150.0" velocity="0.5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_boom"/>
    <child link="elbow_link"/>
    <origin xyz="0.0 0.0 1.45" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.97" upper="2.97" effort="150.0" velocity="0.6"/>
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="elbow_link"/>
    <child link="fore_boom"/>
    <origin xyz="0.0 -0.10 0.0" rpy="1.5707963267948966 0.05 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.71" upper="4.71" effort="80.0" velocity="0.8"/>
  </joint>
  <!-- an axis off the frame's axes (a canted wrist) -->
  <joint name="wrist_pitch" type="revolute">
    <parent link="fore_boom"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="0.0 0.0 1.40" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-3.14" upper="3.14" effort="80.0" velocity="0.8"/>
  </joint>
  <!-- a negative axis -->
  <joint name="wrist_yaw" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="wrist_yaw_link"/>
    <origin xyz="0.0 0.0 0.12" rpy="1.5707963267948966 0 -0.2"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-4.71" upper="4.71" effort="60.0" velocity="1.0"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="wrist_yaw_link"/>
    <child link="gripper"/>
    <origin xyz="0.0 0.0 0.25" rpy="0 -0.4 0.7"/>
  </joint>
</robot>

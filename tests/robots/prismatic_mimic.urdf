<?xml version="1.0"?>
<!-- A platform with a lifting mast, a yawing turret and a two-stage telescopic boom carrying a
     coupled wrist and a parallel gripper, plus a counter-rotor driven from the turret's yaw.
     Prismatic joints, and mimic joints (q = multiplier * q_source + offset): on a prismatic joint
     (boom_stage2, finger_right), a chain (wrist_roll follows wrist_yaw, which follows
     wrist_pitch), and one across branches (counter_rotor follows turret_yaw). Written for the
     satfmu tests (tests/robots/README.md); SI units, radians. -->
<robot name="prismatic_mimic">
  <link name="platform">
    <inertial>
      <origin xyz="0.01 0.02 -0.03" rpy="0 0 0"/>
      <mass value="700.0"/>
      <inertia ixx="310.0" ixy="-4.2" ixz="2.7" iyy="298.0" iyz="-1.9" izz="265.0"/>
    </inertial>
  </link>
  <link name="mast">
    <inertial>
      <origin xyz="0.0 0.0 -0.35" rpy="0 0 0.4"/>
      <mass value="25.0"/>
      <inertia ixx="1.12" ixy="0.008" ixz="-0.015" iyy="1.10" iyz="0.011" izz="0.09"/>
    </inertial>
  </link>
  <link name="turret">
    <inertial>
      <origin xyz="0.03 0.0 0.08" rpy="0 0 0"/>
      <mass value="14.0"/>
      <inertia ixx="0.092" ixy="0.003" ixz="0.004" iyy="0.105" iyz="-0.002" izz="0.081"/>
    </inertial>
  </link>
  <link name="boom_stage1">
    <inertial>
      <origin xyz="0.55 0.0 0.0" rpy="0.1 0 0"/>
      <mass value="17.0"/>
      <inertia ixx="0.045" ixy="0.009" ixz="-0.006" iyy="1.75" iyz="0.002" izz="1.73"/>
    </inertial>
  </link>
  <link name="boom_stage2">
    <inertial>
      <origin xyz="0.45 0.005 0.0" rpy="0 0 0"/>
      <mass value="11.0"/>
      <inertia ixx="0.021" ixy="-0.004" ixz="0.003" iyy="0.76" iyz="-0.001" izz="0.75"/>
    </inertial>
  </link>
  <link name="wrist_pitch_link">
    <inertial>
      <origin xyz="0.04 0.0 0.0" rpy="0 0 0"/>
      <mass value="4.5"/>
      <inertia ixx="0.0105" ixy="0.0004" ixz="-0.0003" iyy="0.0122" iyz="0.0002" izz="0.0118"/>
    </inertial>
  </link>
  <link name="wrist_yaw_link">
    <inertial>
      <origin xyz="0.03 0.0 0.0" rpy="0 0.3 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.0071" ixy="-0.0003" ixz="0.0002" iyy="0.0083" iyz="0.0001" izz="0.0079"/>
    </inertial>
  </link>
  <link name="hand">
    <inertial>
      <origin xyz="0.06 0.0 0.005" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0062" ixy="0.0002" ixz="-0.0004" iyy="0.0048" iyz="0.0001" izz="0.0055"/>
    </inertial>
  </link>
  <link name="finger_left_link">
    <inertial>
      <origin xyz="0.03 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00011" ixy="0.00001" ixz="-0.00001" iyy="0.00025" iyz="0.000005" izz="0.00022"/>
    </inertial>
  </link>
  <link name="finger_right_link">
    <inertial>
      <origin xyz="0.03 0.0 0.0" rpy="0.2 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00011" ixy="-0.00001" ixz="0.00001" iyy="0.00025" iyz="-0.000005" izz="0.00022"/>
    </inertial>
  </link>
  <link name="counter_rotor_link">
    <inertial>
      <origin xyz="0.0 0.0 0.01" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.052" ixy="0.0006" ixz="-0.0005" iyy="0.051" iyz="0.0004" izz="0.098"/>
    </inertial>
  </link>

  <joint name="mast_lift" type="prismatic">
    <parent link="platform"/>
    <child link="mast"/>
    <origin xyz="0.40 0.20 0.80" rpy="0.05 -0.08 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.6" effort="400.0" velocity="0.05"/>
  </joint>
  <joint name="turret_yaw" type="revolute">
    <parent link="mast"/>
    <child link="turret"/>
    <origin xyz="0.0 0.0 0.05" rpy="0 0 -0.25"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100.0" velocity="0.5"/>
  </joint>
  <joint name="boom_stage1" type="prismatic">
    <parent link="turret"/>
    <child link="boom_stage1"/>
    <origin xyz="0.10 0.0 0.12" rpy="0 -0.2 0.05"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.0" effort="300.0" velocity="0.05"/>
  </joint>
  <joint name="boom_stage2" type="prismatic">
    <parent link="boom_stage1"/>
    <child link="boom_stage2"/>
    <origin xyz="0.20 0.0 0.0" rpy="0.03 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.9" effort="300.0" velocity="0.05"/>
    <mimic joint="boom_stage1" multiplier="0.8" offset="0.05"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="boom_stage2"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="1.0 0.0 0.0" rpy="0 0 0.15"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="40.0" velocity="1.0"/>
  </joint>
  <joint name="wrist_yaw" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="wrist_yaw_link"/>
    <origin xyz="0.08 0.0 0.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="40.0" velocity="1.0"/>
    <mimic joint="wrist_pitch" multiplier="-0.5" offset="0.1"/>
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_yaw_link"/>
    <child link="hand"/>
    <origin xyz="0.07 0.0 0.0" rpy="0 0.1 -0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.0" upper="3.0" effort="20.0" velocity="1.5"/>
    <mimic joint="wrist_yaw" multiplier="2.0" offset="-0.2"/>
  </joint>
  <joint name="finger_left" type="prismatic">
    <parent link="hand"/>
    <child link="finger_left_link"/>
    <origin xyz="0.12 0.02 0.0" rpy="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="50.0" velocity="0.05"/>
  </joint>
  <joint name="finger_right" type="prismatic">
    <parent link="hand"/>
    <child link="finger_right_link"/>
    <origin xyz="0.12 -0.02 0.0" rpy="0 0 -0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0.0" effort="50.0" velocity="0.05"/>
    <mimic joint="finger_left" multiplier="-1.0" offset="-0.004"/>
  </joint>
  <joint name="counter_rotor" type="revolute">
    <parent link="platform"/>
    <child link="counter_rotor_link"/>
    <origin xyz="0.40 0.20 0.60" rpy="0.05 -0.08 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="100.0" velocity="2.0"/>
    <mimic joint="turret_yaw" multiplier="-2.5" offset="0.3"/>
  </joint>
</robot>

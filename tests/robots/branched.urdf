<?xml version="1.0"?>
<!-- A spacecraft bus with two arms: a 3-DoF left arm with a tool, and a right arm whose
     continuous wrist carries a palm branching into two 2-joint fingers. The joints are listed
     out of topological order on purpose (URDF allows any order). Written for the satfmu tests
     (tests/robots/README.md); SI units, radians. -->
<robot name="branched">
  <link name="bus">
    <inertial>
      <origin xyz="-0.02 0.01 0.04" rpy="0.05 0 -0.1"/>
      <mass value="950.0"/>
      <inertia ixx="480.0" ixy="5.5" ixz="-3.8" iyy="455.0" iyz="2.1" izz="410.0"/>
    </inertial>
  </link>
  <!-- a frame without mass (a camera's optical frame) -->
  <link name="camera_optical"/>
  <link name="left_base_link">
    <inertial>
      <origin xyz="0.0 0.0 0.06" rpy="0 0 0"/>
      <mass value="12.0"/>
      <inertia ixx="0.11" ixy="0.002" ixz="-0.003" iyy="0.10" iyz="0.0015" izz="0.07"/>
    </inertial>
  </link>
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0.45 0.01 0.0" rpy="0 0.1 0"/>
      <mass value="21.0"/>
      <inertia ixx="0.09" ixy="0.012" ixz="-0.004" iyy="1.48" iyz="0.003" izz="1.46"/>
    </inertial>
  </link>
  <link name="left_forearm">
    <inertial>
      <origin xyz="0.38 -0.005 0.01" rpy="0 0 0"/>
      <mass value="16.0"/>
      <inertia ixx="0.06" ixy="-0.008" ixz="0.002" iyy="0.82" iyz="-0.001" izz="0.80"/>
    </inertial>
  </link>
  <link name="left_tool">
    <inertial>
      <origin xyz="0.04 0.0 0.01" rpy="0.2 -0.1 0.4"/>
      <mass value="4.0"/>
      <inertia ixx="0.012" ixy="0.0007" ixz="-0.0004" iyy="0.015" iyz="0.0006" izz="0.011"/>
    </inertial>
  </link>
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0.0 0.0 0.50" rpy="0 0 0"/>
      <mass value="24.0"/>
      <inertia ixx="2.05" ixy="0.006" ixz="0.021" iyy="2.02" iyz="-0.015" izz="0.11"/>
    </inertial>
  </link>
  <link name="right_forearm">
    <inertial>
      <origin xyz="0.0 0.01 0.42" rpy="-0.05 0.0 0.15"/>
      <mass value="18.0"/>
      <inertia ixx="1.10" ixy="-0.004" ixz="0.013" iyy="1.08" iyz="0.009" izz="0.07"/>
    </inertial>
  </link>
  <!-- a flange fixed between the forearm and the wrist: a fixed joint inside the chain -->
  <link name="right_flange">
    <inertial>
      <origin xyz="0.0 0.0 0.02" rpy="0 0 0.3"/>
      <mass value="3.0"/>
      <inertia ixx="0.0052" ixy="0.0002" ixz="-0.0001" iyy="0.0050" iyz="0.0003" izz="0.0085"/>
    </inertial>
  </link>
  <link name="palm">
    <inertial>
      <origin xyz="0.005 0.0 0.05" rpy="0 0 0"/>
      <mass value="5.5"/>
      <inertia ixx="0.021" ixy="0.0011" ixz="-0.0007" iyy="0.018" iyz="0.0009" izz="0.014"/>
    </inertial>
  </link>
  <link name="finger_a_proximal">
    <inertial>
      <origin xyz="0.0 0.0 0.045" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00072" ixy="0.00002" ixz="-0.00003" iyy="0.00070" iyz="0.00001" izz="0.00018"/>
    </inertial>
  </link>
  <link name="finger_a_distal">
    <inertial>
      <origin xyz="0.0 0.002 0.035" rpy="0.15 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00031" ixy="-0.00001" ixz="0.00002" iyy="0.00030" iyz="0.00001" izz="0.00009"/>
    </inertial>
  </link>
  <link name="finger_b_proximal">
    <inertial>
      <origin xyz="0.0 0.0 0.045" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00072" ixy="-0.00002" ixz="0.00003" iyy="0.00070" iyz="-0.00001" izz="0.00018"/>
    </inertial>
  </link>
  <link name="finger_b_distal">
    <inertial>
      <origin xyz="0.0 -0.002 0.035" rpy="-0.15 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00031" ixy="0.00001" ixz="-0.00002" iyy="0.00030" iyz="-0.00001" izz="0.00009"/>
    </inertial>
  </link>

  <joint name="finger_a_tip" type="revolute">
    <parent link="finger_a_proximal"/>
    <child link="finger_a_distal"/>
    <origin xyz="0.0 0.0 0.09" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.6" effort="5.0" velocity="2.0"/>
  </joint>
  <joint name="left_yaw" type="revolute">
    <parent link="bus"/>
    <child link="left_base_link"/>
    <origin xyz="0.75 0.60 0.30" rpy="-1.5707963267948966 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="120.0" velocity="0.6"/>
  </joint>
  <joint name="right_wrist" type="continuous">
    <parent link="right_flange"/>
    <child link="palm"/>
    <origin xyz="0.0 0.0 0.04" rpy="0 0 0.5"/>
    <axis xyz="0 0 1"/>
    <limit effort="20.0" velocity="2.0"/>
  </joint>
  <joint name="left_pitch" type="revolute">
    <parent link="left_base_link"/>
    <child link="left_upper_arm"/>
    <origin xyz="0.0 0.0 0.12" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="120.0" velocity="0.6"/>
  </joint>
  <joint name="right_shoulder" type="revolute">
    <parent link="bus"/>
    <child link="right_upper_arm"/>
    <origin xyz="0.75 -0.60 0.30" rpy="0.3 1.2 -0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="120.0" velocity="0.6"/>
  </joint>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0.90 0.0 0.0" rpy="0 0 0.35"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="80.0" velocity="0.8"/>
  </joint>
  <joint name="left_tool_mount" type="fixed">
    <parent link="left_forearm"/>
    <child link="left_tool"/>
    <origin xyz="0.78 0.0 0.0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0.0 0.0 1.0" rpy="0 0 -0.6"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="80.0" velocity="0.8"/>
  </joint>
  <joint name="right_flange_mount" type="fixed">
    <parent link="right_forearm"/>
    <child link="right_flange"/>
    <origin xyz="0.0 0.0 0.86" rpy="0.1 -0.05 0.25"/>
  </joint>
  <joint name="finger_b_base" type="revolute">
    <parent link="palm"/>
    <child link="finger_b_proximal"/>
    <origin xyz="0.0 -0.035 0.10" rpy="0.25 0 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="1.6" effort="8.0" velocity="2.0"/>
  </joint>
  <joint name="finger_a_base" type="revolute">
    <parent link="palm"/>
    <child link="finger_a_proximal"/>
    <origin xyz="0.0 0.035 0.10" rpy="-0.25 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="1.6" effort="8.0" velocity="2.0"/>
  </joint>
  <joint name="finger_b_tip" type="revolute">
    <parent link="finger_b_proximal"/>
    <child link="finger_b_distal"/>
    <origin xyz="0.0 0.0 0.09" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.6" effort="5.0" velocity="2.0"/>
  </joint>
  <joint name="camera_mount" type="fixed">
    <parent link="bus"/>
    <child link="camera_optical"/>
    <origin xyz="0.90 0.0 0.55" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
</robot>

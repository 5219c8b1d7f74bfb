<?xml version="1.0"?>
<!-- Small floating-base test robot for the kinematics tests: a pelvis with two legs of
     different structure, an arm on a prismatic slider and a head behind a massless
     fixed mount. Rotated joint origins, off-axis (non-unit) joint axes, inertial
     origins with rpy, fixed joints in the middle of chains and at the leaves. -->
<robot name="branchy_robot">
  <link name="pelvis">
    <inertial>
      <origin xyz="0.02 -0.01 0.05" rpy="0.1 -0.2 0.3"/>
      <mass value="6.5"/>
      <inertia ixx="0.05" ixy="0.001" ixz="-0.002" iyy="0.04" iyz="0.0005" izz="0.03"/>
    </inertial>
  </link>

  <!-- IMU on a rotated fixed mount (a leaf frame with a small mass). -->
  <joint name="imu_mount" type="fixed">
    <parent link="pelvis"/>
    <child link="imu"/>
    <origin xyz="-0.05 0.01 0.12" rpy="3.14159 0.0 1.5708"/>
  </joint>
  <link name="imu">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/>
    </inertial>
  </link>

  <!-- Left leg: yaw about an off-axis direction, roll, knee, then fixed ankle and sole. -->
  <joint name="L_hip_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="L_hip"/>
    <origin xyz="0.01 0.09 -0.08" rpy="0.05 0.1 -0.2"/>
    <axis xyz="0.3 -0.5 2.0"/>
    <limit lower="-0.8" upper="0.8" effort="40" velocity="5"/>
  </joint>
  <link name="L_hip">
    <inertial>
      <origin xyz="0.0 0.01 -0.03" rpy="0.3 0.0 0.0"/>
      <mass value="1.1"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.0025"/>
    </inertial>
  </link>
  <joint name="L_hip_roll" type="revolute">
    <parent link="L_hip"/>
    <child link="L_thigh"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.4" upper="0.5" effort="200" velocity="3"/>
  </joint>
  <link name="L_thigh">
    <inertial>
      <origin xyz="0.01 0 -0.18" rpy="0 0.2 0.1"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.0001" ixz="0" iyy="0.021" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="L_knee" type="revolute">
    <parent link="L_thigh"/>
    <child link="L_shin"/>
    <origin xyz="0 0.02 -0.35" rpy="0 0.3 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.1" effort="240" velocity="2.6"/>
  </joint>
  <link name="L_shin">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.018" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <joint name="L_ankle_fix" type="fixed">
    <parent link="L_shin"/>
    <child link="L_foot"/>
    <origin xyz="0 0 -0.34" rpy="0.1 -0.3 0.05"/>
  </joint>
  <link name="L_foot">
    <inertial>
      <origin xyz="0.03 0 -0.05" rpy="0 0 0.4"/>
      <mass value="0.7"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0025"/>
    </inertial>
  </link>
  <!-- Massless leaf frame. -->
  <joint name="L_sole_fix" type="fixed">
    <parent link="L_foot"/>
    <child link="L_sole"/>
    <origin xyz="0.01 0 -0.093" rpy="0 0 0"/>
  </joint>
  <link name="L_sole"/>

  <!-- Right leg: a fixed joint in the middle of the chain, a tilted pitch axis. -->
  <joint name="R_hip_pitch" type="revolute">
    <parent link="pelvis"/>
    <child link="R_thigh"/>
    <origin xyz="0.0 -0.09 -0.1" rpy="-0.2 0 0.15"/>
    <axis xyz="0.1 1.0 -0.2"/>
    <limit lower="-1.3" upper="0.4" effort="115" velocity="5.5"/>
  </joint>
  <link name="R_thigh">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="R_thigh_cover" type="fixed">
    <parent link="R_thigh"/>
    <child link="R_thigh_lower"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0.7"/>
  </joint>
  <link name="R_thigh_lower">
    <inertial>
      <origin xyz="0 0.01 -0.05" rpy="0.2 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="R_knee" type="revolute">
    <parent link="R_thigh_lower"/>
    <child link="R_shin"/>
    <origin xyz="0 0 -0.15" rpy="0 0 -0.7"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.1" effort="240" velocity="2.6"/>
  </joint>
  <link name="R_shin">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.018" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.003"/>
    </inertial>
  </link>

  <!-- Arm: prismatic slider along an off-axis direction, then a continuous wrist. -->
  <joint name="arm_slide" type="prismatic">
    <parent link="pelvis"/>
    <child link="arm_base"/>
    <origin xyz="0.1 0.05 0.2" rpy="0.4 0.2 -0.1"/>
    <axis xyz="1 1 0"/>
    <limit lower="-0.1" upper="0.15" effort="100" velocity="0.5"/>
  </joint>
  <link name="arm_base">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0.5 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="wrist" type="continuous">
    <parent link="arm_base"/>
    <child link="hand"/>
    <origin xyz="0.12 0 0" rpy="0 -0.6 0"/>
    <axis xyz="0 0 -1"/>
    <limit effort="10" velocity="6"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.03 0.01 0" rpy="0.1 0.2 0.3"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/>
    </inertial>
  </link>

  <!-- Head behind a massless fixed mount. -->
  <joint name="neck_mount" type="fixed">
    <parent link="pelvis"/>
    <child link="neck_base"/>
    <origin xyz="0 0 0.35" rpy="0 0.1 0"/>
  </joint>
  <link name="neck_base"/>
  <joint name="neck_yaw" type="revolute">
    <parent link="neck_base"/>
    <child link="head"/>
    <origin xyz="0 0 0.05" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.0" effort="5" velocity="3"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.02 0 0.08" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.003"/>
    </inertial>
  </link>
</robot>

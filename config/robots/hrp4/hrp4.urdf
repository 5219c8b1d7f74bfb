<?xml version="1.0"?>
<!--
  HRP-4-class humanoid for softwalk (see README.md beside this file).
  Legs and pelvis: joint layout, limits and link masses of the public HRP-4 model
  (DESIGN.md section 5). Upper body: approximate, chosen so that total mass and
  half-sitting COM height match HRP-4. Inertias are those of the boxes given in the
  comments, expressed at the link's centre of mass, axes along the link frame.
  Every link frame sits on its joint axis and is aligned with the pelvis in the zero
  posture: x forward, y left, z up. Lengths in m, angles in rad, masses in kg,
  efforts in Nm, velocities in rad/s.
-->
<robot name="hrp4">

  <!-- pelvis, floating base -->
  <link name="body">
    <!-- inertia: uniform box 0.15 x 0.17 x 0.27 m -->
    <inertial>
      <origin xyz="-0.02 0 0.14" rpy="0 0 0"/>
      <mass value="6.93"/>
      <inertia ixx="0.0587895" ixy="0" ixz="0" iyy="0.0550935" iyz="0" izz="0.0296835"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.16 0.22 0.16"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.015 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.16 0.22 0.16"/></geometry>
    </collision>
  </link>

  <!-- IMU frame on the pelvis (HRP-4 accelerometer position) -->
  <link name="imu"/>
  <joint name="IMU_JOINT" type="fixed">
    <parent link="body"/>
    <child link="imu"/>
    <origin xyz="-0.0325 0 0.1095" rpy="0 0 0"/>
  </joint>

  <!-- right leg -->
  <link name="R_HIP_Y_LINK">
    <!-- inertia: uniform box 0.08 x 0.1 x 0.12 m -->
    <inertial>
      <origin xyz="-0.017 0 0.05" rpy="0 0 0"/>
      <mass value="1.136"/>
      <inertia ixx="0.00230987" ixy="0" ixz="0" iyy="0.00196907" iyz="0" izz="0.00155253"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="R_HIP_Y" type="revolute">
    <parent link="body"/>
    <child link="R_HIP_Y_LINK"/>
    <origin xyz="0 -0.0875 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785" upper="0.785" effort="41.7" velocity="5.08"/>
  </joint>
  <link name="R_HIP_R_LINK">
    <!-- inertia: uniform box 0.08 x 0.07 x 0.07 m -->
    <inertial>
      <origin xyz="-0.004 0 0" rpy="0 0 0"/>
      <mass value="0.585"/>
      <inertia ixx="0.00047775" ixy="0" ixz="0" iyy="0.000550875" iyz="0" izz="0.000550875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.05 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.05 0.03"/></geometry>
    </collision>
  </link>
  <joint name="R_HIP_R" type="revolute">
    <parent link="R_HIP_Y_LINK"/>
    <child link="R_HIP_R_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.436" upper="0.436" effort="224.9" velocity="2.83"/>
  </joint>
  <link name="R_HIP_P_LINK">
    <!-- inertia: uniform box 0.075 x 0.1 x 0.41 m -->
    <inertial>
      <origin xyz="0.004 0.01 -0.189" rpy="0 0 0"/>
      <mass value="2.065"/>
      <inertia ixx="0.030648" ixy="0" ixz="0" iyy="0.0298952" iyz="0" izz="0.0026888"/>
    </inertial>
    <visual>
      <origin xyz="0 0.01 -0.19" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.24"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.01 -0.19" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="R_HIP_P" type="revolute">
    <parent link="R_HIP_R_LINK"/>
    <child link="R_HIP_P_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.344" upper="0.419" effort="115" velocity="5.52"/>
  </joint>
  <link name="R_KNEE_P_LINK">
    <!-- inertia: uniform box 0.065 x 0.08 x 0.325 m -->
    <inertial>
      <origin xyz="-0.011 0 -0.153" rpy="0 0 0"/>
      <mass value="2.081"/>
      <inertia ixx="0.019427" ixy="0" ixz="0" iyy="0.0190498" iyz="0" izz="0.00184255"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.165" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.23"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.165" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.23"/></geometry>
    </collision>
  </link>
  <!-- knee 19 mm inboard of the hip axis -->
  <joint name="R_KNEE_P" type="revolute">
    <parent link="R_HIP_P_LINK"/>
    <child link="R_KNEE_P_LINK"/>
    <origin xyz="0 0.01905 -0.358" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.012" upper="2.176" effort="243" velocity="2.62"/>
  </joint>
  <link name="R_ANKLE_P_LINK">
    <!-- inertia: uniform box 0.04 x 0.05 x 0.075 m -->
    <inertial>
      <origin xyz="-0.004 0 0.001" rpy="0 0 0"/>
      <mass value="0.268"/>
      <inertia ixx="0.000181458" ixy="0" ixz="0" iyy="0.000161358" iyz="0" izz="9.15667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="R_ANKLE_P" type="revolute">
    <parent link="R_KNEE_P_LINK"/>
    <child link="R_ANKLE_P_LINK"/>
    <origin xyz="0 0 -0.341151" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.99" upper="0.267" effort="163" velocity="4.71"/>
  </joint>
  <link name="R_ANKLE_R_LINK">
    <!-- inertia: uniform box 0.08 x 0.08 x 0.1 m -->
    <inertial>
      <origin xyz="-0.003 0 -0.046" rpy="0 0 0"/>
      <mass value="0.723"/>
      <inertia ixx="0.0009881" ixy="0" ixz="0" iyy="0.0009881" iyz="0" izz="0.0007712"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.08 0.07 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.08 0.07 0.03"/></geometry>
    </collision>
  </link>
  <!-- ankle pitch and roll axes intersect -->
  <joint name="R_ANKLE_R" type="revolute">
    <parent link="R_ANKLE_P_LINK"/>
    <child link="R_ANKLE_R_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.593" upper="0.593" effort="42.1" velocity="5.03"/>
  </joint>
  <!-- foot: rigid body below the ankle 6-axis F/T sensor, on a fixed joint so that the
       sensor measures the wrench the foot transmits to the ankle-roll link. The foot
       origin (0.055 m below the ankle axes) is the sensor frame; the bottom face of the
       sole plate (0.093 m below the ankle axes) is the contact rectangle. -->
  <link name="R_FOOT_LINK">
    <!-- inertia: uniform box 0.224 x 0.13 x 0.03 m -->
    <inertial>
      <origin xyz="0.01 0 -0.024" rpy="0 0 0"/>
      <mass value="0.578"/>
      <inertia ixx="0.000857367" ixy="0" ixz="0" iyy="0.00246016" iyz="0" izz="0.00323083"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.023" rpy="0 0 0"/>
      <geometry><box size="0.224 0.13 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.023" rpy="0 0 0"/>
      <geometry><box size="0.224 0.13 0.03"/></geometry>
    </collision>
  </link>
  <joint name="R_FOOT" type="fixed">
    <parent link="R_ANKLE_R_LINK"/>
    <child link="R_FOOT_LINK"/>
    <origin xyz="0 0 -0.055" rpy="0 0 0"/>
  </joint>
  <!-- F/T sensor frame (= foot link origin) -->
  <link name="r_ankle_ft"/>
  <joint name="R_ANKLE_FT" type="fixed">
    <parent link="R_FOOT_LINK"/>
    <child link="r_ankle_ft"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- centre of the sole contact rectangle, on the contact surface -->
  <link name="r_sole"/>
  <joint name="R_SOLE" type="fixed">
    <parent link="R_FOOT_LINK"/>
    <child link="r_sole"/>
    <origin xyz="0 0 -0.038" rpy="0 0 0"/>
  </joint>

  <!-- left leg -->
  <link name="L_HIP_Y_LINK">
    <!-- inertia: uniform box 0.08 x 0.1 x 0.12 m -->
    <inertial>
      <origin xyz="-0.017 0 0.05" rpy="0 0 0"/>
      <mass value="1.136"/>
      <inertia ixx="0.00230987" ixy="0" ixz="0" iyy="0.00196907" iyz="0" izz="0.00155253"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="L_HIP_Y" type="revolute">
    <parent link="body"/>
    <child link="L_HIP_Y_LINK"/>
    <origin xyz="0 0.0875 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785" upper="0.785" effort="41.7" velocity="5.08"/>
  </joint>
  <link name="L_HIP_R_LINK">
    <!-- inertia: uniform box 0.08 x 0.07 x 0.07 m -->
    <inertial>
      <origin xyz="-0.004 0 0" rpy="0 0 0"/>
      <mass value="0.585"/>
      <inertia ixx="0.00047775" ixy="0" ixz="0" iyy="0.000550875" iyz="0" izz="0.000550875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.05 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.05 0.03"/></geometry>
    </collision>
  </link>
  <joint name="L_HIP_R" type="revolute">
    <parent link="L_HIP_Y_LINK"/>
    <child link="L_HIP_R_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.436" upper="0.436" effort="224.9" velocity="2.83"/>
  </joint>
  <link name="L_HIP_P_LINK">
    <!-- inertia: uniform box 0.075 x 0.1 x 0.41 m -->
    <inertial>
      <origin xyz="0.004 -0.01 -0.189" rpy="0 0 0"/>
      <mass value="2.065"/>
      <inertia ixx="0.030648" ixy="0" ixz="0" iyy="0.0298952" iyz="0" izz="0.0026888"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.01 -0.19" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.24"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.01 -0.19" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="L_HIP_P" type="revolute">
    <parent link="L_HIP_R_LINK"/>
    <child link="L_HIP_P_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.344" upper="0.419" effort="115" velocity="5.52"/>
  </joint>
  <link name="L_KNEE_P_LINK">
    <!-- inertia: uniform box 0.065 x 0.08 x 0.325 m -->
    <inertial>
      <origin xyz="-0.011 0 -0.153" rpy="0 0 0"/>
      <mass value="2.081"/>
      <inertia ixx="0.019427" ixy="0" ixz="0" iyy="0.0190498" iyz="0" izz="0.00184255"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.165" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.23"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.165" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.23"/></geometry>
    </collision>
  </link>
  <!-- knee 19 mm inboard of the hip axis -->
  <joint name="L_KNEE_P" type="revolute">
    <parent link="L_HIP_P_LINK"/>
    <child link="L_KNEE_P_LINK"/>
    <origin xyz="0 -0.01905 -0.358" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.012" upper="2.176" effort="243" velocity="2.62"/>
  </joint>
  <link name="L_ANKLE_P_LINK">
    <!-- inertia: uniform box 0.04 x 0.05 x 0.075 m -->
    <inertial>
      <origin xyz="-0.004 0 0.001" rpy="0 0 0"/>
      <mass value="0.268"/>
      <inertia ixx="0.000181458" ixy="0" ixz="0" iyy="0.000161358" iyz="0" izz="9.15667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="L_ANKLE_P" type="revolute">
    <parent link="L_KNEE_P_LINK"/>
    <child link="L_ANKLE_P_LINK"/>
    <origin xyz="0 0 -0.341151" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.99" upper="0.267" effort="163" velocity="4.71"/>
  </joint>
  <link name="L_ANKLE_R_LINK">
    <!-- inertia: uniform box 0.08 x 0.08 x 0.1 m -->
    <inertial>
      <origin xyz="-0.003 0 -0.046" rpy="0 0 0"/>
      <mass value="0.723"/>
      <inertia ixx="0.0009881" ixy="0" ixz="0" iyy="0.0009881" iyz="0" izz="0.0007712"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.08 0.07 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.08 0.07 0.03"/></geometry>
    </collision>
  </link>
  <!-- ankle pitch and roll axes intersect -->
  <joint name="L_ANKLE_R" type="revolute">
    <parent link="L_ANKLE_P_LINK"/>
    <child link="L_ANKLE_R_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.593" upper="0.593" effort="42.1" velocity="5.03"/>
  </joint>
  <!-- foot: rigid body below the ankle 6-axis F/T sensor, on a fixed joint so that the
       sensor measures the wrench the foot transmits to the ankle-roll link. The foot
       origin (0.055 m below the ankle axes) is the sensor frame; the bottom face of the
       sole plate (0.093 m below the ankle axes) is the contact rectangle. -->
  <link name="L_FOOT_LINK">
    <!-- inertia: uniform box 0.224 x 0.13 x 0.03 m -->
    <inertial>
      <origin xyz="0.01 0 -0.024" rpy="0 0 0"/>
      <mass value="0.578"/>
      <inertia ixx="0.000857367" ixy="0" ixz="0" iyy="0.00246016" iyz="0" izz="0.00323083"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.023" rpy="0 0 0"/>
      <geometry><box size="0.224 0.13 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.023" rpy="0 0 0"/>
      <geometry><box size="0.224 0.13 0.03"/></geometry>
    </collision>
  </link>
  <joint name="L_FOOT" type="fixed">
    <parent link="L_ANKLE_R_LINK"/>
    <child link="L_FOOT_LINK"/>
    <origin xyz="0 0 -0.055" rpy="0 0 0"/>
  </joint>
  <!-- F/T sensor frame (= foot link origin) -->
  <link name="l_ankle_ft"/>
  <joint name="L_ANKLE_FT" type="fixed">
    <parent link="L_FOOT_LINK"/>
    <child link="l_ankle_ft"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- centre of the sole contact rectangle, on the contact surface -->
  <link name="l_sole"/>
  <joint name="L_SOLE" type="fixed">
    <parent link="L_FOOT_LINK"/>
    <child link="l_sole"/>
    <origin xyz="0 0 -0.038" rpy="0 0 0"/>
  </joint>

  <!-- chest and head (approximate) -->
  <link name="CHEST_P_LINK">
    <!-- inertia: uniform box 0.1 x 0.12 x 0.08 m -->
    <inertial>
      <origin xyz="-0.004 0 0.037" rpy="0 0 0"/>
      <mass value="1.24"/>
      <inertia ixx="0.00214933" ixy="0" ixz="0" iyy="0.00169467" iyz="0" izz="0.00252133"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="CHEST_P" type="revolute">
    <parent link="body"/>
    <child link="CHEST_P_LINK"/>
    <origin xyz="0.01 0 0.197" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.209" upper="0.524" effort="115" velocity="4"/>
  </joint>
  <link name="torso">
    <!-- inertia: uniform box 0.16 x 0.22 x 0.27 m -->
    <inertial>
      <origin xyz="-0.03 0 0.19" rpy="0 0 0"/>
      <mass value="6.67"/>
      <inertia ixx="0.0674226" ixy="0" ixz="0" iyy="0.0547496" iyz="0" izz="0.0411317"/>
    </inertial>
    <visual>
      <origin xyz="-0.03 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.16 0.22 0.27"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.03 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.16 0.22 0.27"/></geometry>
    </collision>
  </link>
  <joint name="CHEST_Y" type="revolute">
    <parent link="CHEST_P_LINK"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.611" upper="0.611" effort="107" velocity="4"/>
  </joint>
  <link name="NECK_Y_LINK">
    <!-- inertia: uniform box 0.06 x 0.06 x 0.06 m -->
    <inertial>
      <origin xyz="-0.01 0 -0.02" rpy="0 0 0"/>
      <mass value="0.41"/>
      <inertia ixx="0.000246" ixy="0" ixz="0" iyy="0.000246" iyz="0" izz="0.000246"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="NECK_Y" type="revolute">
    <parent link="torso"/>
    <child link="NECK_Y_LINK"/>
    <origin xyz="-0.04 0 0.434" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.222" upper="1.222" effort="12.4" velocity="5"/>
  </joint>
  <link name="head">
    <!-- inertia: uniform box 0.14 x 0.14 x 0.14 m -->
    <inertial>
      <origin xyz="0.01 0 0.07" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00098" ixy="0" ixz="0" iyy="0.00098" iyz="0" izz="0.00098"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.075" rpy="0 0 0"/>
      <geometry><box size="0.14 0.14 0.14"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.01 0 0.075" rpy="0 0 0"/>
      <geometry><box size="0.14 0.14 0.14"/></geometry>
    </collision>
  </link>
  <joint name="NECK_P" type="revolute">
    <parent link="NECK_Y_LINK"/>
    <child link="head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.524" upper="0.436" effort="12.4" velocity="5"/>
  </joint>

  <!-- right arm (approximate) -->
  <link name="R_SHOULDER_P_LINK">
    <!-- inertia: uniform box 0.06 x 0.08 x 0.06 m -->
    <inertial>
      <origin xyz="0 -0.02 0" rpy="0 0 0"/>
      <mass value="0.42"/>
      <inertia ixx="0.00035" ixy="0" ixz="0" iyy="0.000252" iyz="0" izz="0.00035"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.01 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.035" length="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.01 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.035" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="R_SHOULDER_P" type="revolute">
    <parent link="torso"/>
    <child link="R_SHOULDER_P_LINK"/>
    <origin xyz="-0.04 -0.17 0.285" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.566" upper="1.047" effort="214" velocity="4"/>
  </joint>
  <link name="R_SHOULDER_R_LINK">
    <!-- inertia: uniform box 0.06 x 0.06 x 0.09 m -->
    <inertial>
      <origin xyz="0 0 -0.042" rpy="0 0 0"/>
      <mass value="0.52"/>
      <inertia ixx="0.000507" ixy="0" ixz="0" iyy="0.000507" iyz="0" izz="0.000312"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.01 -0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.01 -0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="R_SHOULDER_R" type="revolute">
    <parent link="R_SHOULDER_P_LINK"/>
    <child link="R_SHOULDER_R_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.553" upper="0.175" effort="60.6" velocity="4"/>
  </joint>
  <link name="R_SHOULDER_Y_LINK">
    <!-- inertia: uniform box 0.06 x 0.067 x 0.24 m -->
    <inertial>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <mass value="1.087"/>
      <inertia ixx="0.00562423" ixy="0" ixz="0" iyy="0.0055437" iyz="0" izz="0.000732729"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.19"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.19"/></geometry>
    </collision>
  </link>
  <joint name="R_SHOULDER_Y" type="revolute">
    <parent link="R_SHOULDER_R_LINK"/>
    <child link="R_SHOULDER_Y_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.606" upper="1.606" effort="63.8" velocity="4"/>
  </joint>
  <link name="R_ELBOW_P_LINK">
    <!-- inertia: uniform box 0.06 x 0.06 x 0.14 m -->
    <inertial>
      <origin xyz="-0.012 0 -0.073" rpy="0 0 0"/>
      <mass value="0.66"/>
      <inertia ixx="0.001276" ixy="0" ixz="0" iyy="0.001276" iyz="0" izz="0.000396"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.1"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="R_ELBOW_P" type="revolute">
    <parent link="R_SHOULDER_Y_LINK"/>
    <child link="R_ELBOW_P_LINK"/>
    <origin xyz="0 0 -0.283" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.147" upper="0.035" effort="47" velocity="5"/>
  </joint>
  <link name="R_WRIST_Y_LINK">
    <!-- inertia: uniform box 0.06 x 0.06 x 0.14 m -->
    <inertial>
      <origin xyz="-0.007 0 -0.17" rpy="0 0 0"/>
      <mass value="0.384"/>
      <inertia ixx="0.0007424" ixy="0" ixz="0" iyy="0.0007424" iyz="0" izz="0.0002304"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="R_WRIST_Y" type="revolute">
    <parent link="R_ELBOW_P_LINK"/>
    <child link="R_WRIST_Y_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.571" upper="1.571" effort="20" velocity="6"/>
  </joint>
  <link name="R_WRIST_P_LINK">
    <!-- inertia: uniform box 0.05 x 0.05 x 0.05 m -->
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.254"/>
      <inertia ixx="0.000105833" ixy="0" ixz="0" iyy="0.000105833" iyz="0" izz="0.000105833"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="R_WRIST_P" type="revolute">
    <parent link="R_WRIST_Y_LINK"/>
    <child link="R_WRIST_P_LINK"/>
    <origin xyz="0 0 -0.234" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.396" upper="1.396" effort="20" velocity="6"/>
  </joint>
  <link name="R_WRIST_R_LINK">
    <!-- inertia: uniform box 0.05 x 0.07 x 0.1 m -->
    <inertial>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <mass value="0.388"/>
      <inertia ixx="0.000481767" ixy="0" ixz="0" iyy="0.000404167" iyz="0" izz="0.000239267"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.05 0.07 0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.05 0.07 0.06"/></geometry>
    </collision>
  </link>
  <joint name="R_WRIST_R" type="revolute">
    <parent link="R_WRIST_P_LINK"/>
    <child link="R_WRIST_R_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.396" upper="1.396" effort="20" velocity="6"/>
  </joint>
  <link name="R_HAND_LINK">
    <!-- inertia: uniform box 0.04 x 0.08 x 0.08 m -->
    <inertial>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="0.000149333" ixy="0" ixz="0" iyy="9.33333e-05" iyz="0" izz="9.33333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.04 0.08 0.08"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.04 0.08 0.08"/></geometry>
    </collision>
  </link>
  <joint name="R_HAND" type="fixed">
    <parent link="R_WRIST_R_LINK"/>
    <child link="R_HAND_LINK"/>
    <origin xyz="0 0 -0.095" rpy="0 0 0"/>
  </joint>

  <!-- left arm (approximate) -->
  <link name="L_SHOULDER_P_LINK">
    <!-- inertia: uniform box 0.06 x 0.08 x 0.06 m -->
    <inertial>
      <origin xyz="0 0.02 0" rpy="0 0 0"/>
      <mass value="0.42"/>
      <inertia ixx="0.00035" ixy="0" ixz="0" iyy="0.000252" iyz="0" izz="0.00035"/>
    </inertial>
    <visual>
      <origin xyz="0 0.01 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.035" length="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.01 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.035" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="L_SHOULDER_P" type="revolute">
    <parent link="torso"/>
    <child link="L_SHOULDER_P_LINK"/>
    <origin xyz="-0.04 0.17 0.285" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.566" upper="1.047" effort="214" velocity="4"/>
  </joint>
  <link name="L_SHOULDER_R_LINK">
    <!-- inertia: uniform box 0.06 x 0.06 x 0.09 m -->
    <inertial>
      <origin xyz="0 0 -0.042" rpy="0 0 0"/>
      <mass value="0.52"/>
      <inertia ixx="0.000507" ixy="0" ixz="0" iyy="0.000507" iyz="0" izz="0.000312"/>
    </inertial>
    <visual>
      <origin xyz="0 0.01 -0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.01 -0.01" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <joint name="L_SHOULDER_R" type="revolute">
    <parent link="L_SHOULDER_P_LINK"/>
    <child link="L_SHOULDER_R_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.175" upper="1.553" effort="60.6" velocity="4"/>
  </joint>
  <link name="L_SHOULDER_Y_LINK">
    <!-- inertia: uniform box 0.06 x 0.067 x 0.24 m -->
    <inertial>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <mass value="1.087"/>
      <inertia ixx="0.00562423" ixy="0" ixz="0" iyy="0.0055437" iyz="0" izz="0.000732729"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.19"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.19"/></geometry>
    </collision>
  </link>
  <joint name="L_SHOULDER_Y" type="revolute">
    <parent link="L_SHOULDER_R_LINK"/>
    <child link="L_SHOULDER_Y_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.606" upper="1.606" effort="63.8" velocity="4"/>
  </joint>
  <link name="L_ELBOW_P_LINK">
    <!-- inertia: uniform box 0.06 x 0.06 x 0.14 m -->
    <inertial>
      <origin xyz="-0.012 0 -0.073" rpy="0 0 0"/>
      <mass value="0.66"/>
      <inertia ixx="0.001276" ixy="0" ixz="0" iyy="0.001276" iyz="0" izz="0.000396"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.1"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="L_ELBOW_P" type="revolute">
    <parent link="L_SHOULDER_Y_LINK"/>
    <child link="L_ELBOW_P_LINK"/>
    <origin xyz="0 0 -0.283" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.147" upper="0.035" effort="47" velocity="5"/>
  </joint>
  <link name="L_WRIST_Y_LINK">
    <!-- inertia: uniform box 0.06 x 0.06 x 0.14 m -->
    <inertial>
      <origin xyz="-0.007 0 -0.17" rpy="0 0 0"/>
      <mass value="0.384"/>
      <inertia ixx="0.0007424" ixy="0" ixz="0" iyy="0.0007424" iyz="0" izz="0.0002304"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="L_WRIST_Y" type="revolute">
    <parent link="L_ELBOW_P_LINK"/>
    <child link="L_WRIST_Y_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.571" upper="1.571" effort="20" velocity="6"/>
  </joint>
  <link name="L_WRIST_P_LINK">
    <!-- inertia: uniform box 0.05 x 0.05 x 0.05 m -->
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.254"/>
      <inertia ixx="0.000105833" ixy="0" ixz="0" iyy="0.000105833" iyz="0" izz="0.000105833"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="L_WRIST_P" type="revolute">
    <parent link="L_WRIST_Y_LINK"/>
    <child link="L_WRIST_P_LINK"/>
    <origin xyz="0 0 -0.234" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.396" upper="1.396" effort="20" velocity="6"/>
  </joint>
  <link name="L_WRIST_R_LINK">
    <!-- inertia: uniform box 0.05 x 0.07 x 0.1 m -->
    <inertial>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <mass value="0.388"/>
      <inertia ixx="0.000481767" ixy="0" ixz="0" iyy="0.000404167" iyz="0" izz="0.000239267"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.05 0.07 0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.05 0.07 0.06"/></geometry>
    </collision>
  </link>
  <joint name="L_WRIST_R" type="revolute">
    <parent link="L_WRIST_P_LINK"/>
    <child link="L_WRIST_R_LINK"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.396" upper="1.396" effort="20" velocity="6"/>
  </joint>
  <link name="L_HAND_LINK">
    <!-- inertia: uniform box 0.04 x 0.08 x 0.08 m -->
    <inertial>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="0.000149333" ixy="0" ixz="0" iyy="9.33333e-05" iyz="0" izz="9.33333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.04 0.08 0.08"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.04 0.08 0.08"/></geometry>
    </collision>
  </link>
  <joint name="L_HAND" type="fixed">
    <parent link="L_WRIST_R_LINK"/>
    <child link="L_HAND_LINK"/>
    <origin xyz="0 0 -0.095" rpy="0 0 0"/>
  </joint>

</robot>

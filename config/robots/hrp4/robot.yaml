# HRP-4-class robot description for softwalk (what the controller needs beyond the URDF).
# Units are in the key names or the comments; angles in degrees only in half_sitting_deg.
# Sources of the numbers: README.md beside this file.
name: hrp4                 # robot name (string)
urdf: hrp4.urdf            # URDF path, relative to this file
base_link: body            # floating-base link (pelvis)
frames:                    # URDF link names of the frames the controller uses; each may instead be
                           # {link: L, xyz_m: [x, y, z], rpy_rad: [r, p, y]}: a frame fixed on link L at
                           # that offset (URDF convention; both default to zero), for URDFs without sole,
                           # F/T or IMU links. The controller and the simulator add it as the massless
                           # link "softwalk_<key>" (e.g. left_sole: {link: L_FOOT_LINK, xyz_m: [0, 0, -0.038]}
                           # is this robot's l_sole).
  left_sole: l_sole        # centre of the left sole's contact rectangle, on the contact surface, z up, x forward
  right_sole: r_sole       # same, right foot
  left_ft_sensor: l_ankle_ft   # left ankle 6-axis F/T sensor frame (wrench from the foot onto the ankle)
  right_ft_sensor: r_ankle_ft  # right ankle 6-axis F/T sensor frame
  imu: imu                 # IMU frame, fixed to the pelvis
  torso: torso             # torso link, kept upright by the whole-body kinematics
leg_joints:                # hip to ankle, in kinematic order (URDF joint names)
  left: [L_HIP_Y, L_HIP_R, L_HIP_P, L_KNEE_P, L_ANKLE_P, L_ANKLE_R]
  right: [R_HIP_Y, R_HIP_R, R_HIP_P, R_KNEE_P, R_ANKLE_P, R_ANKLE_R]
half_sitting_deg:          # joint name -> angle [deg]; joints not listed are at 0
  # Legs: HRP-4 half-sitting (pitch). The +-1 deg hip roll (outward) with the opposite
  # ankle roll widens the stance to +-0.080 m (0.068 without it) and keeps the soles flat in roll.
  R_HIP_R: -1.0
  R_HIP_P: -22.2
  R_KNEE_P: 41.2
  R_ANKLE_P: -18.9
  R_ANKLE_R: 1.0
  L_HIP_R: 1.0
  L_HIP_P: -22.2
  L_KNEE_P: 41.2
  L_ANKLE_P: -18.9
  L_ANKLE_R: -1.0
  CHEST_P: 8.0
  R_SHOULDER_P: -3.0
  R_SHOULDER_R: -10.0      # arms away from the body
  R_ELBOW_P: -30.0
  L_SHOULDER_P: -3.0
  L_SHOULDER_R: 10.0
  L_ELBOW_P: -30.0
sole:                      # contact rectangle centred on the sole frame
  half_length_m: 0.112     # half extent along the sole frame's x [m]
  half_width_m: 0.065      # half extent along the sole frame's y [m]
  friction: 0.7            # Coulomb friction coefficient [-]
soft_sole:                 # the soft sole this robot wears when a scenario says soles.kind: soft
                           # (a scenario's soles.young_modulus_MPa / poisson_ratio / thickness_m override it)
  young_modulus_MPa: 0.32  # the paper's foam (section VI) [MPa]
  poisson_ratio: 0.31      # [-]
  thickness_m: 0.03        # [m]
servo:                     # position-servo model used by the simulator
  # tau = kp (q_ref - q) - kd qdot - damping qdot, saturated at the URDF effort limit;
  # armature = rotor inertia reflected through the gear, added to the joint's inertia.
  # kp [Nm/rad], kd [Nms/rad], armature [kg m^2], damping (viscous friction) [Nms/rad].
  # Stability at a 1 ms step: sqrt(kp/armature)*0.001 <= 0.13 for every joint.
  default: {kp_Nm_per_rad: 4000.0, kd_Nms_per_rad: 160.0, armature_kgm2: 0.300, damping_Nms_per_rad: 2.0}  # hip roll, hip pitch
  overrides:               # per joint; each entry gives all four keys
    R_HIP_Y: {kp_Nm_per_rad: 2000.0, kd_Nms_per_rad: 40.0, armature_kgm2: 0.150, damping_Nms_per_rad: 1.0}
    R_KNEE_P: {kp_Nm_per_rad: 4000.0, kd_Nms_per_rad: 95.0, armature_kgm2: 0.300, damping_Nms_per_rad: 2.0}
    R_ANKLE_P: {kp_Nm_per_rad: 3000.0, kd_Nms_per_rad: 50.0, armature_kgm2: 0.200, damping_Nms_per_rad: 1.0}
    R_ANKLE_R: {kp_Nm_per_rad: 2000.0, kd_Nms_per_rad: 35.0, armature_kgm2: 0.150, damping_Nms_per_rad: 1.0}
    L_HIP_Y: {kp_Nm_per_rad: 2000.0, kd_Nms_per_rad: 40.0, armature_kgm2: 0.150, damping_Nms_per_rad: 1.0}
    L_KNEE_P: {kp_Nm_per_rad: 4000.0, kd_Nms_per_rad: 95.0, armature_kgm2: 0.300, damping_Nms_per_rad: 2.0}
    L_ANKLE_P: {kp_Nm_per_rad: 3000.0, kd_Nms_per_rad: 50.0, armature_kgm2: 0.200, damping_Nms_per_rad: 1.0}
    L_ANKLE_R: {kp_Nm_per_rad: 2000.0, kd_Nms_per_rad: 35.0, armature_kgm2: 0.150, damping_Nms_per_rad: 1.0}
    CHEST_P: {kp_Nm_per_rad: 4000.0, kd_Nms_per_rad: 128.0, armature_kgm2: 0.300, damping_Nms_per_rad: 2.0}
    CHEST_Y: {kp_Nm_per_rad: 3000.0, kd_Nms_per_rad: 95.0, armature_kgm2: 0.200, damping_Nms_per_rad: 2.0}
    NECK_Y: {kp_Nm_per_rad: 200.0, kd_Nms_per_rad: 4.0, armature_kgm2: 0.020, damping_Nms_per_rad: 0.1}
    NECK_P: {kp_Nm_per_rad: 200.0, kd_Nms_per_rad: 4.0, armature_kgm2: 0.020, damping_Nms_per_rad: 0.1}
    R_SHOULDER_P: {kp_Nm_per_rad: 1000.0, kd_Nms_per_rad: 44.0, armature_kgm2: 0.080, damping_Nms_per_rad: 0.5}
    R_SHOULDER_R: {kp_Nm_per_rad: 1000.0, kd_Nms_per_rad: 44.0, armature_kgm2: 0.080, damping_Nms_per_rad: 0.5}
    R_SHOULDER_Y: {kp_Nm_per_rad: 600.0, kd_Nms_per_rad: 13.0, armature_kgm2: 0.050, damping_Nms_per_rad: 0.3}
    R_ELBOW_P: {kp_Nm_per_rad: 800.0, kd_Nms_per_rad: 20.0, armature_kgm2: 0.050, damping_Nms_per_rad: 0.3}
    R_WRIST_Y: {kp_Nm_per_rad: 200.0, kd_Nms_per_rad: 4.0, armature_kgm2: 0.015, damping_Nms_per_rad: 0.1}
    R_WRIST_P: {kp_Nm_per_rad: 200.0, kd_Nms_per_rad: 4.0, armature_kgm2: 0.015, damping_Nms_per_rad: 0.1}
    R_WRIST_R: {kp_Nm_per_rad: 200.0, kd_Nms_per_rad: 4.0, armature_kgm2: 0.015, damping_Nms_per_rad: 0.1}
    L_SHOULDER_P: {kp_Nm_per_rad: 1000.0, kd_Nms_per_rad: 44.0, armature_kgm2: 0.080, damping_Nms_per_rad: 0.5}
    L_SHOULDER_R: {kp_Nm_per_rad: 1000.0, kd_Nms_per_rad: 44.0, armature_kgm2: 0.080, damping_Nms_per_rad: 0.5}
    L_SHOULDER_Y: {kp_Nm_per_rad: 600.0, kd_Nms_per_rad: 13.0, armature_kgm2: 0.050, damping_Nms_per_rad: 0.3}
    L_ELBOW_P: {kp_Nm_per_rad: 800.0, kd_Nms_per_rad: 20.0, armature_kgm2: 0.050, damping_Nms_per_rad: 0.3}
    L_WRIST_Y: {kp_Nm_per_rad: 200.0, kd_Nms_per_rad: 4.0, armature_kgm2: 0.015, damping_Nms_per_rad: 0.1}
    L_WRIST_P: {kp_Nm_per_rad: 200.0, kd_Nms_per_rad: 4.0, armature_kgm2: 0.015, damping_Nms_per_rad: 0.1}
    L_WRIST_R: {kp_Nm_per_rad: 200.0, kd_Nms_per_rad: 4.0, armature_kgm2: 0.015, damping_Nms_per_rad: 0.1}

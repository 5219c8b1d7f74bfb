# g1 robot description for softwalk (what the controller needs beyond the URDF),
# written by softwalk-robot-setup from g1_29dof.urdf.
# Every value marked "guess:" comes from the URDF alone: check it on the real robot
# (docs/robot_setup.md says what the tool found, what it guessed and what to check), then
# run softwalk-robot-setup --check on this file.
# Units are in the key names or the comments; angles in degrees only in half_sitting_deg.
name: g1                   # robot name (string)
urdf: g1_29dof.urdf        # URDF path, relative to this file
base_link: pelvis          # floating-base link (pelvis): the URDF's root
frames:                    # URDF link names of the frames the controller uses; each may instead be
                           # {link: L, xyz_m: [x, y, z], rpy_rad: [r, p, y]}: a frame fixed on link L at
                           # that offset (URDF convention; both default to zero), for URDFs without sole,
                           # F/T or IMU links. The controller and the simulator add it as the massless
                           # link "softwalk_<key>".
  left_sole: {link: left_ankle_roll_link, xyz_m: [0.035, 0, -0.035]} # guess: the contact rectangle of the collision shapes; measure the real sole (its centre and bottom). centre of the left sole's contact rectangle, on the contact surface, z up, x forward; centre of the lowest points of the spheres of link "left_ankle_roll_link" at q = 0
  right_sole: {link: right_ankle_roll_link, xyz_m: [0.035, 0, -0.035]} # guess: the contact rectangle of the collision shapes; measure the real sole (its centre and bottom). same, right foot; centre of the lowest points of the spheres of link "right_ankle_roll_link" at q = 0
  left_ft_sensor: {link: left_ankle_roll_link} # guess: the URDF has no F/T link; the real robot's sensor frame goes here (or the frame its force estimate is given in). left ankle 6-axis F/T sensor frame (wrench from the foot onto the ankle); at the ankle joint left_ankle_roll_joint's origin
  right_ft_sensor: {link: right_ankle_roll_link} # guess: the URDF has no F/T link; the real robot's sensor frame goes here (or the frame its force estimate is given in). right ankle 6-axis F/T sensor frame; at the ankle joint right_ankle_roll_joint's origin
  imu: imu_in_pelvis       # IMU frame, fixed to the pelvis; the URDF's IMU link, fixed to the base
  torso: torso_link        # torso link, kept upright by the whole-body kinematics; the URDF's torso link
leg_joints:                # hip to ankle, in kinematic order (URDF joint names): the 6 actuated joints
                           # from the base to each of the two lowest links at q = 0 (left: y > 0)
  left: [left_hip_pitch_joint, left_hip_roll_joint, left_hip_yaw_joint, left_knee_joint, left_ankle_pitch_joint, left_ankle_roll_joint]
  right: [right_hip_pitch_joint, right_hip_roll_joint, right_hip_yaw_joint, right_knee_joint, right_ankle_pitch_joint, right_ankle_roll_joint]
half_sitting_deg:          # joint name -> angle [deg]; joints not listed are at 0
  # guess: found by inverse kinematics on the URDF: soles level (z up, no yaw) at one height and at
  # their q = 0 lateral spacing (0.16 m apart), knee 30 deg, the whole-body COM 0.7031 m
  # above the soles and above their middle in x (0 mm), upper body at 0. Compare with the real robot's
  # half-sitting (and its joint calibration) before running on it.
  left_hip_pitch_joint: -14.145675
  left_hip_roll_joint: -3.285058
  left_hip_yaw_joint: 1.472938
  left_knee_joint: 30
  left_ankle_pitch_joint: -15.896564
  left_ankle_roll_joint: 3.59983
  right_hip_pitch_joint: -14.145675
  right_hip_roll_joint: 3.285058
  right_hip_yaw_joint: -1.472938
  right_knee_joint: 30
  right_ankle_pitch_joint: -15.896564
  right_ankle_roll_joint: -3.59983
sole:                      # contact rectangle centred on the sole frame
  half_length_m: 0.085     # guess: from the lowest points of the spheres of link "left_ankle_roll_link" at q = 0; measure the real sole. Half extent along the sole frame's x [m]
  half_width_m: 0.03       # guess: as half_length_m. Half extent along the sole frame's y [m]
  friction: 0.7            # guess: HRP-4's rubber soles; measure on the lab's floor. Coulomb friction coefficient [-]
soft_sole:                 # the soft sole this robot wears when a scenario says soles.kind: soft
                           # (a scenario's soles.young_modulus_MPa / poisson_ratio / thickness_m override it)
  young_modulus_MPa: 0.32  # guess: the paper's foam (section VI), as HRP-4; the lab's foam if it has one [MPa]
  poisson_ratio: 0.31      # [-]
  thickness_m: 0.01        # guess: the paper's 30 mm thinned for this narrow sole: roll stiffness 97.92 Nm/rad, at least 0.4 m g h (docs/robot_setup.md) [m]
servo:                     # position-servo model used by the simulator
  # tau = kp (q_ref - q) - kd qdot - damping qdot, saturated at the URDF effort limit;
  # armature = rotor inertia reflected through the gear, added to the joint's inertia.
  # kp [Nm/rad], kd [Nms/rad], armature [kg m^2], damping (viscous friction) [Nms/rad].
  # guess: proposed from each joint's URDF effort and the inertia it moves at half-sitting
  # I = the inertia the joint moves about its axis at half-sitting (leg joints: the larger of the
  # leg beyond it swinging and the robot above it on a planted foot), kp = 180 sqrt(effort)
  # I^0.2, for leg joints at least |tau_ssp| / 0.008 rad (tau_ssp: the whole weight up under the
  # COM, about the joint's axis), in [50, 6000], armature = kp / 115^2, kd = 2 sqrt(kp (armature
  # + I_swing)) (critical), damping = 0.0005 kp. Put the real servos' gains and rotor inertias
  # here when known.
  # Simulator's Euler bound 2 b + a <= 3 (docs/simulation.md, "Stepping"): 0.985 at 1 ms, 2.5 at 2.5 ms, 0.279 at 5 ms (kd as joint damping).
  default: {kp_Nm_per_rad: 1900, kd_Nms_per_rad: 36, armature_kgm2: 0.17, damping_Nms_per_rad: 1} # left_ankle_pitch_joint, left_ankle_roll_joint, right_ankle_pitch_joint, right_ankle_roll_joint
  overrides:               # per joint; each entry gives all four keys
    left_hip_pitch_joint: {kp_Nm_per_rad: 2100, kd_Nms_per_rad: 95, armature_kgm2: 0.19, damping_Nms_per_rad: 1} # effort 88 Nm, I 2.72 kg m^2 on a planted foot, swinging 0.875, single support 12 Nm
    left_hip_roll_joint: {kp_Nm_per_rad: 4400, kd_Nms_per_rad: 140, armature_kgm2: 0.4, damping_Nms_per_rad: 2} # effort 88 Nm, I 3.17 kg m^2 on a planted foot, swinging 0.681, single support 35.5 Nm
    left_hip_yaw_joint: {kp_Nm_per_rad: 1800, kd_Nms_per_rad: 44, armature_kgm2: 0.16, damping_Nms_per_rad: 0.9} # effort 88 Nm, I 1.29 kg m^2 on a planted foot, swinging 0.107, single support 14.1 Nm
    left_knee_joint: {kp_Nm_per_rad: 3200, kd_Nms_per_rad: 72, armature_kgm2: 0.29, damping_Nms_per_rad: 2} # effort 139 Nm, I 7.9 kg m^2 on a planted foot, swinging 0.113, single support 16.2 Nm
    right_hip_pitch_joint: {kp_Nm_per_rad: 2100, kd_Nms_per_rad: 95, armature_kgm2: 0.19, damping_Nms_per_rad: 1} # effort 88 Nm, I 2.72 kg m^2 on a planted foot, swinging 0.875, single support 12 Nm
    right_hip_roll_joint: {kp_Nm_per_rad: 4400, kd_Nms_per_rad: 140, armature_kgm2: 0.4, damping_Nms_per_rad: 2} # effort 88 Nm, I 3.17 kg m^2 on a planted foot, swinging 0.681, single support 35.5 Nm
    right_hip_yaw_joint: {kp_Nm_per_rad: 1800, kd_Nms_per_rad: 44, armature_kgm2: 0.16, damping_Nms_per_rad: 0.9} # effort 88 Nm, I 1.29 kg m^2 on a planted foot, swinging 0.107, single support 14.1 Nm
    right_knee_joint: {kp_Nm_per_rad: 3200, kd_Nms_per_rad: 72, armature_kgm2: 0.29, damping_Nms_per_rad: 2} # effort 139 Nm, I 7.9 kg m^2 on a planted foot, swinging 0.113, single support 16.2 Nm
    waist_yaw_joint: {kp_Nm_per_rad: 1300, kd_Nms_per_rad: 45, armature_kgm2: 0.12, damping_Nms_per_rad: 0.7} # effort 88 Nm, I 0.266 kg m^2
    waist_roll_joint: {kp_Nm_per_rad: 1000, kd_Nms_per_rad: 60, armature_kgm2: 0.091, damping_Nms_per_rad: 0.5} # effort 35 Nm, I 0.818 kg m^2
    waist_pitch_joint: {kp_Nm_per_rad: 970, kd_Nms_per_rad: 53, armature_kgm2: 0.088, damping_Nms_per_rad: 0.5} # effort 35 Nm, I 0.64 kg m^2
    left_shoulder_pitch_joint: {kp_Nm_per_rad: 600, kd_Nms_per_rad: 21, armature_kgm2: 0.054, damping_Nms_per_rad: 0.3} # effort 25 Nm, I 0.13 kg m^2
    left_shoulder_roll_joint: {kp_Nm_per_rad: 540, kd_Nms_per_rad: 17, armature_kgm2: 0.049, damping_Nms_per_rad: 0.3} # effort 25 Nm, I 0.081 kg m^2
    left_shoulder_yaw_joint: {kp_Nm_per_rad: 480, kd_Nms_per_rad: 13, armature_kgm2: 0.044, damping_Nms_per_rad: 0.2} # effort 25 Nm, I 0.0412 kg m^2
    left_elbow_joint: {kp_Nm_per_rad: 460, kd_Nms_per_rad: 12, armature_kgm2: 0.042, damping_Nms_per_rad: 0.2} # effort 25 Nm, I 0.0345 kg m^2
    left_wrist_roll_joint: {kp_Nm_per_rad: 180, kd_Nms_per_rad: 3.4, armature_kgm2: 0.016, damping_Nms_per_rad: 0.09} # effort 25 Nm, I 0.000366 kg m^2
    left_wrist_pitch_joint: {kp_Nm_per_rad: 140, kd_Nms_per_rad: 3.2, armature_kgm2: 0.013, damping_Nms_per_rad: 0.07} # effort 5 Nm, I 0.0048 kg m^2
    left_wrist_yaw_joint: {kp_Nm_per_rad: 110, kd_Nms_per_rad: 2.3, armature_kgm2: 0.01, damping_Nms_per_rad: 0.06} # effort 5 Nm, I 0.00184 kg m^2
    right_shoulder_pitch_joint: {kp_Nm_per_rad: 600, kd_Nms_per_rad: 21, armature_kgm2: 0.054, damping_Nms_per_rad: 0.3} # effort 25 Nm, I 0.13 kg m^2
    right_shoulder_roll_joint: {kp_Nm_per_rad: 540, kd_Nms_per_rad: 17, armature_kgm2: 0.049, damping_Nms_per_rad: 0.3} # effort 25 Nm, I 0.081 kg m^2
    right_shoulder_yaw_joint: {kp_Nm_per_rad: 480, kd_Nms_per_rad: 13, armature_kgm2: 0.044, damping_Nms_per_rad: 0.2} # effort 25 Nm, I 0.0412 kg m^2
    right_elbow_joint: {kp_Nm_per_rad: 460, kd_Nms_per_rad: 12, armature_kgm2: 0.042, damping_Nms_per_rad: 0.2} # effort 25 Nm, I 0.0345 kg m^2
    right_wrist_roll_joint: {kp_Nm_per_rad: 180, kd_Nms_per_rad: 3.4, armature_kgm2: 0.016, damping_Nms_per_rad: 0.09} # effort 25 Nm, I 0.000366 kg m^2
    right_wrist_pitch_joint: {kp_Nm_per_rad: 140, kd_Nms_per_rad: 3.2, armature_kgm2: 0.013, damping_Nms_per_rad: 0.07} # effort 5 Nm, I 0.0048 kg m^2
    right_wrist_yaw_joint: {kp_Nm_per_rad: 110, kd_Nms_per_rad: 2.3, armature_kgm2: 0.01, damping_Nms_per_rad: 0.06} # effort 5 Nm, I 0.00184 kg m^2

# Warnings of softwalk-robot-setup. The inertial data are the URDF's: this file cannot fix them
# (the controller and the simulator both read the URDF); correct the URDF, or give COM corrections
# as a scenario's robot_com_offset_m.
#   servo: armatures raised 1.2x above the rule to keep the simulator's Euler step stable at 2.5 ms

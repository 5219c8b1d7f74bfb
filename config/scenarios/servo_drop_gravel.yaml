# The paper's walk on 10/20 mm gravel, eight steps, with the servos losing half their
# stiffness at 13 s (in the double support before the fourth step; the walk runs from 2.6 to
# 26.6 s): the plant's ZMP lag changes
# mid-walk, which the controller can only learn from its measurements (issue 15; the
# online estimate and the adaptation, docs/identification.md). Everything else is
# paper_gravel's.
name: servo_drop_gravel
robot: ../robots/hrp4/robot.yaml
duration_s: 36.0
timing:
  control_period_s: 0.005
  physics_step_s: 0.005    # one physics step per tick: the servos' kd as joint damping,
  servo_damping: joint     # implicit in the Euler step (docs/simulation.md, "Stepping")
terrain:
  kind: gravel
  gravel:
    stone_diameter_min_m: 0.010
    stone_diameter_max_m: 0.020
soles:
  kind: soft               # the robot's own soft sole (robot.yaml soft_sole; HRP-4: the paper's foam)
plant:                     # the simulated servos only; the controller keeps the description's
  servo_changes:
    - {at_s: 13.0, stiffness_scale: 0.5}   # every kp halves (kd stays)
sensor_noise:              # seeded by --seed; a small, realistic level
  joint_position_std_rad: 0.0002
  joint_velocity_std_radps: 0.005
  ft_force_std_N: 1.0
  ft_torque_std_Nm: 0.05
  ft_force_bias_std_N: 2.0
  ft_torque_bias_std_Nm: 0.1
  imu_gyro_std_radps: 0.005
  imu_orientation_std_rad: 0.002
  imu_accel_std_mps2: 0.05
task:
  kind: walk
  posture_transition_s: 0.0
  stand_before_walk_s: 1.0
walk:
  steps: 8
  step_length_m: 0.0667
  sizes_for_robot: ../robots/hrp4/robot.yaml  # the sizes here are HRP-4's: another robot's scale by its
                           # half-sitting COM height over HRP-4's; the width is the robot's own stance
  ssp_s: 1.0
  dsp_s: 2.0
  first_foot: right
  swing_height_m: 0.04
controller:
  stabilizer: true
  zmp_com:
    poles: [-4, -4, -3, -omega]
    zmp_lag_s: 0.11
    window_s: 0.4
  admittance:
    decay_rate_per_s: 50
    kf_dsp_min: 0.5
    kf_dsp_max: 1.5
    kf_ssp: 0.9

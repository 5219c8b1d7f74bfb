# A faster gait: 0.25 m/s on 10/20 mm gravel, 0.2 m steps, SSP 0.7 s, DSP 0.1 s (one
# step every 0.8 s), soft soles, the paper's gains.
name: fast_gravel
robot: ../robots/hrp4/robot.yaml
duration_s: 20.0
timing:
  control_period_s: 0.005
  physics_step_s: 0.005    # one physics step per tick: the servos' kd as joint damping,
  servo_damping: joint     # implicit in the Euler step (docs/simulation.md, "Stepping")
terrain:
  kind: gravel
  gravel:
    x_min_m: -0.5
    x_max_m: 3.0
    stone_diameter_min_m: 0.010
    stone_diameter_max_m: 0.020
soles:
  kind: soft               # the robot's own soft sole (robot.yaml soft_sole; HRP-4: the paper's foam)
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
  steps: 10
  step_length_m: 0.2
  sizes_for_robot: ../robots/hrp4/robot.yaml  # the sizes here are HRP-4's: another robot's scale by its
                           # half-sitting COM height over HRP-4's; the width is the robot's own stance
  ssp_s: 0.7
  dsp_s: 0.1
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

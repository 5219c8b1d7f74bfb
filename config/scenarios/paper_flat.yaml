# The paper's experiment (section VI) on flat ground: 4 footsteps over 20 cm, SSP 1 s,
# DSP 2 s, ZMP-COM poles (-4, -4, -3, -omega), T_p 0.11 s, anti-windup window 400 ms,
# k_f saturated to [0.5, 1.5] in DSP and 0.9 in SSP, soft soles E = 0.32 MPa, nu = 0.31.
name: paper_flat
robot: ../robots/hrp4/robot.yaml
duration_s: 22.0
timing:
  control_period_s: 0.005
  physics_step_s: 0.005    # one physics step per tick: the servos' kd as joint damping,
  servo_damping: joint     # implicit in the Euler step (docs/simulation.md, "Stepping")
terrain:
  kind: flat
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
  steps: 4
  step_length_m: 0.0667     # footsteps land at x = 0.067, 0.133, 0.2, 0.2 (docs/walking_pattern.md)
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

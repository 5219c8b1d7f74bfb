# Every fault kind of the CAN servo emulator, injected during the paper's gravel walk
# (paper_gravel.yaml), one episode per fault: softwalk-sim --scenario can_faults.yaml --hal can.
# Each episode walks the same walk with that fault alone, from at_s until at_s +
# can.episode_after_s, and passes when the fault is detected (the expected safety event
# after the injection), reported, and the run ends in the documented safe state with no
# non-finite value and no HAL error (docs/safety.md, "CAN faults"). At 4.8 s the right
# foot is in the air (first step, 4.5 to 5.5 s) and the left leg carries the robot.
name: can_faults
robot: ../robots/hrp4/robot.yaml
duration_s: 22.0
timing:
  control_period_s: 0.005
  physics_step_s: 0.001
terrain:
  kind: gravel
  gravel:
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
can:
  episode_after_s: 1.5
  faults:
    # Link faults on one joint's frames.
    - {kind: drop, direction: feedback, joint: L_KNEE_P, at_s: 4.8, duration_s: 0.1,
       expect_event: joint_stale, expect_safe_state: damped_hold}
    - {kind: drop, direction: command, joint: R_ANKLE_P, at_s: 4.8, duration_s: 0.1,
       expect_event: servo_safe_state, expect_safe_state: damped_hold}
    - {kind: duplicate, direction: feedback, joint: L_HIP_P, at_s: 4.8, duration_s: 0.2,
       expect_event: link_errors, expect_safe_state: damped_hold}
    - {kind: delay, direction: feedback, joint: L_ANKLE_R, at_s: 4.8, duration_s: 0.2, delay_ticks: 2,
       expect_event: link_errors, expect_safe_state: damped_hold}
    - {kind: corrupt_crc, direction: feedback, joint: R_HIP_R, at_s: 4.8, duration_s: 0.2,
       expect_event: link_errors, expect_safe_state: damped_hold}
    - {kind: corrupt_crc, direction: command, joint: L_HIP_R, at_s: 4.8, duration_s: 0.2,
       expect_event: servo_safe_state, expect_safe_state: damped_hold}
    # Servo faults.
    - {kind: stuck, joint: R_KNEE_P, at_s: 4.6,
       expect_event: servo_fault, expect_safe_state: servo_off}
    - {kind: servo_fault, fault: over_temperature, joint: R_KNEE_P, at_s: 4.8,
       expect_event: servo_fault, expect_safe_state: servo_off}
    - {kind: servo_fault, fault: driver, joint: L_ANKLE_P, at_s: 4.8,
       expect_event: servo_fault, expect_safe_state: servo_off}
    # A bus: bus-off, silence both ways, the controller restarts after 100 ms.
    - {kind: bus_off, bus: can1, at_s: 4.8, duration_s: 0.1,
       expect_event: bus_off, expect_safe_state: damped_hold}

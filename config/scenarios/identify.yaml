# Excitation for softwalk-identify (docs/identification.md): flat ground, the paper's soft
# soles, realistic sensor noise, and a slow walk that goes nowhere. The controller has no
# scripted ZMP/COM sway, so the excitation is made of footsteps: two steps in place (weight
# shifts side to side: lateral ZMP sweeps of +-8 cm, each sole's vertical force from ~0 to
# the full weight, single supports), two steps 6 cm forward and two back (forward ZMP
# sweeps, CoP travelling along the soles), then two in place again. Long double supports
# (1.5 s) make slow, wide force transfers; single supports (1 s) load one sole alone.
name: identify
robot: ../robots/hrp4/robot.yaml
duration_s: 26.0
timing:
  control_period_s: 0.005
  physics_step_s: 0.005    # one physics step per tick: the servos' kd as joint damping,
  servo_damping: joint     # implicit in the Euler step (docs/simulation.md, "Stepping")
terrain:
  kind: flat
soles:
  kind: soft               # the robot's own soft sole (robot.yaml soft_sole; HRP-4: the paper's foam)
sensor_noise:              # as paper_gravel: seeded by --seed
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
  ssp_s: 1.0
  dsp_s: 1.5
  first_foot: right
  swing_height_m: 0.03
  footsteps:               # initial-stance frame: midpoint of the feet, x forward, y left
    - {side: right, x_m: 0.0, y_m: -0.08}
    - {side: left, x_m: 0.0, y_m: 0.08}
    - {side: right, x_m: 0.06, y_m: -0.08}
    - {side: left, x_m: 0.06, y_m: 0.08}
    - {side: right, x_m: 0.0, y_m: -0.08}
    - {side: left, x_m: 0.0, y_m: 0.08}
    - {side: right, x_m: 0.0, y_m: -0.08}
    - {side: left, x_m: 0.0, y_m: 0.08}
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
    # The paper's per-foot law for the common-mode z offset: the default leak (tau 0.2 s)
    # adds to the closed-loop ZMP response a part the first-order lag does not model (on
    # this run T_p x 0.045 +- 0.006 s, y 0.026 +- 0.005 s with a 42 ms delay, R^2 0.98,
    # not determined; 0.036 / 0.051 s, R^2 0.99 with the paper's law).
    dsp_common_mode_z: per_foot

# The robot starts in half-sitting on flat ground and holds it for 10 s.
name: standing
robot: ../robots/hrp4/robot.yaml
duration_s: 10.0
timing:
  control_period_s: 0.005   # 200 Hz, as HRP-4
  physics_step_s: 0.0025   # Euler holds HRP-4's servos up to 2.5 ms (docs/simulation.md)
terrain:
  kind: flat
task:
  kind: stand
  posture_transition_s: 0.0  # already in half-sitting at start
fall_detection:
  max_tilt_deg: 30.0
  min_com_height_m: 0.45

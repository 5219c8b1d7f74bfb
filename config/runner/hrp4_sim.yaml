# Desk test of the robot runner: HRP-4 standing in half-sitting in MuJoCo, paced in real
# time by softwalk-robot, until SIGINT or SIGTERM. The real-time steps are tried but not
# required: without the privileges they print a warning and the run goes on.
scenario: ../scenarios/standing.yaml
hal:
  kind: mujoco
  seed: 0
realtime:
  lock_memory: true
  fifo_priority: 80
  cpu: 1
  required: false
duration_s: 0          # until a signal
stop:
  hold_ticks: 200      # 1 s of damped hold at 200 Hz before deactivate
progress_period_s: 5

# The campaign machinery at scale: 1,000 short tasks (2 variants x 5 ZMP lags x 100 seeds)
# of 0.4 s standing with sensor noise, each about 0.05 s of simulation. It measures the
# overhead of the tool, GNU parallel and the task records, not the controller.
#   tools/softwalk-campaign config/campaigns/machinery_1000.yaml --out /tmp/machinery
name: machinery_1000
description: >
  1,000 tasks of 0.4 s standing (sensor noise seeded per task), the stabilizer against
  open loop, five ZMP lags T_p; a check of the campaign machinery, not of the controller.
scenarios: [../scenarios/standing.yaml]
seeds: {first: 0, count: 100}
set:
  duration_s: 0.4
  sensor_noise:
    joint_position_std_rad: 0.0002
    ft_force_std_N: 1.0
    imu_gyro_std_radps: 0.005
    imu_orientation_std_rad: 0.002
variants:
  - name: stabilized
  - name: open_loop
    args: [--open-loop]
grid:
  - name: zmp_lag_s
    values: [0.07, 0.09, 0.11, 0.13, 0.15]
    set: {controller.zmp_com.zmp_lag_s: "${zmp_lag_s}"}
plots:
  - name: success
    x: zmp_lag_s
    series: variant
    y: success_rate
  - name: max_tilt
    x: zmp_lag_s
    series: variant
    y: {median: max_tilt_deg}
slurm: {time: "00:05:00", mem: "1G", throttle: 200}

# A few short tasks through the whole machinery: 2 variants x 2 lags x 2 seeds = 8 tasks of
# 0.3 s standing (about 0.1 s of wall time each).
#   tools/softwalk-campaign config/campaigns/smoke.yaml --out /tmp/smoke
name: smoke
description: Standing 0.3 s, the stabilizer against open loop, two ZMP lags, with sensor noise.
scenarios: [../scenarios/standing.yaml]
seeds: [1, 2]
set:
  duration_s: 0.3
  sensor_noise: {ft_force_std_N: 1.0, imu_gyro_std_radps: 0.005}
variants:
  - name: stabilized
  - name: open_loop
    args: [--open-loop]
grid:
  - name: zmp_lag_s
    values: [0.09, 0.13]
    set: {controller.zmp_com.zmp_lag_s: "${zmp_lag_s}"}
plots:
  - name: success
    x: zmp_lag_s
    series: variant
    y: success_rate
  - name: tilt
    x: zmp_lag_s
    series: variant
    y: {median: max_tilt_deg}
threshold: {axis: zmp_lag_s, rate: 0.95}

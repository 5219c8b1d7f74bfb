# The best fixed T_p (controller.zmp_com.zmp_lag_s, both axes) for paper_gravel and
# brisk_gravel: the baseline an online estimate of the lag has to match. 20 fresh seeds
# per cell, T_p from a quarter of the paper's 0.11 s to 1 s.
name: zmp_lag_sweep
description: >-
  paper_gravel and brisk_gravel with a fixed controller T_p from 0.0275 s to 1 s;
  success = the walk completed; the COM error of the completed walks.
scenarios: [../scenarios/paper_gravel.yaml, ../scenarios/brisk_gravel.yaml]
seeds: {first: 8000, count: 20}
grid:
  - name: tp
    values: [0.0275, 0.055, 0.11, 0.22, 0.33, 0.44, 0.66, 1.0]
    set: {controller.zmp_com.zmp_lag_s: "${tp}"}
plots:
  - {name: success_by_tp, x: tp, series: scenario}
  - {name: com_error_by_tp, x: tp, series: scenario, y: {median: com_error_rms_m}}

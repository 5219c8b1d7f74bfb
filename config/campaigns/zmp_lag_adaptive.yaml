# Online T_p adaptation (controller.zmp_lag_adaptation) started from wrong values: a
# quarter of the paper's 0.11 s and 1 s, on the seeds of zmp_lag_sweep.yaml (8000-8019),
# whose best fixed T_p (0.22 s) is the baseline: the adaptive walks' median COM error has to
# be within 15 % of it. The adaptation's settings were chosen from the sweep's seeds
# 8000-8005 (design ratio 10: best design T_p over measured lag, docs/identification.md).
name: zmp_lag_adaptive
description: >-
  paper_gravel and brisk_gravel with T_p adapted online from the lag estimate, started at
  0.0275 s and at 1 s; success = the walk completed; the COM error of the completed walks.
scenarios: [../scenarios/paper_gravel.yaml, ../scenarios/brisk_gravel.yaml]
seeds: {first: 8000, count: 20}
set: {controller.zmp_lag_adaptation.enabled: true}
grid:
  - name: tp_start
    values: [0.0275, 1.0]
    set: {controller.zmp_com.zmp_lag_s: "${tp_start}"}
plots:
  - {name: success_by_start, x: tp_start, series: scenario}
  - {name: com_error_by_start, x: tp_start, series: scenario, y: {median: com_error_rms_m}}

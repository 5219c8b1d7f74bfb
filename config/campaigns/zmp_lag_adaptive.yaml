# Online T_p adaptation (controller.zmp_lag_adaptation) started from wrong values, a
# quarter of the paper's 0.11 s and 1 s, and from the best fixed value 0.22 s, side by side
# with the same fixed T_p, on the seeds of zmp_lag_sweep.yaml (8000-8019) and 40 more: the
# adaptive walks' median COM error has to be within 15 % of the best fixed T_p's (0.22 s).
# The adaptation's settings were chosen on seeds 8100-8109 (docs/identification.md).
name: zmp_lag_adaptive
description: >-
  paper_gravel and brisk_gravel with a fixed T_p of 0.0275, 0.22 and 1 s against T_p adapted
  online from the lag estimate, started there; success = the walk completed; the COM error
  of the completed walks.
scenarios: [../scenarios/paper_gravel.yaml, ../scenarios/brisk_gravel.yaml]
seeds: {first: 8000, count: 60}
variants:
  - {name: fixed}
  - {name: adaptive, set: {controller.zmp_lag_adaptation.enabled: true}}
grid:
  - name: tp
    values: [0.0275, 0.22, 1.0]
    set: {controller.zmp_com.zmp_lag_s: "${tp}"}
plots:
  - {name: success_by_tp, x: tp, series: variant}
  - {name: com_error_by_tp, x: tp, series: variant, y: {median: com_error_rms_m}}

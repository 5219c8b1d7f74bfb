# Walks whose ZMP lag changes on the way, on 20 fresh seeds: servo_drop_gravel (the simulated
# servos' kp halves at 13 s) and plank_to_gravel (a wooden plank, then gravel). The fixed T_p
# that suits each plant alone (0.22 s the nominal servos, 0.44-0.88 s servos half as stiff:
# zmp_lag_sweep.yaml and docs/identification.md) against the adaptive controller started at
# the same values.
name: lag_change
description: >-
  servo_drop_gravel and plank_to_gravel: fixed T_p 0.11 to 0.88 s against online
  adaptation started there; success = the walk completed; the COM error of the completed walks.
scenarios: [../scenarios/servo_drop_gravel.yaml, ../scenarios/plank_to_gravel.yaml]
seeds: {first: 8200, count: 20}
variants:
  - {name: fixed}
  - {name: adaptive, set: {controller.zmp_lag_adaptation.enabled: true}}
grid:
  - name: tp
    values: [0.11, 0.22, 0.44, 0.88]
    set: {controller.zmp_com.zmp_lag_s: "${tp}"}
plots:
  - {name: success_by_tp, x: tp, series: variant}
  - {name: com_error_by_tp, x: tp, series: variant, y: {median: com_error_rms_m}}

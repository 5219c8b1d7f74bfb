# The simulated robot differs from the controller's model, one departure at a time
# (plant.* keys; the controller's T_p itself for the lag cases), paper_gravel, 20 fresh
# seeds per cell: the defaults against the paper's per-foot common-mode law.
name: mismatch
description: >-
  paper_gravel with one plant mismatch at a time; success = the walk completed.
  Variants: the defaults, and the paper's per-foot law for the common-mode z offset.
scenarios: [../scenarios/paper_gravel.yaml]
seeds: {first: 6000, count: 20}
variants:
  - {name: defaults}
  - {name: paper_common_mode, set: {controller.admittance.dsp_common_mode_z: per_foot}}
grid:
  - name: case
    values:
      - {name: nominal, set: {}}
      - {name: tp_x0.5, set: {controller.zmp_com.zmp_lag_s: 0.055}}
      - {name: tp_x2, set: {controller.zmp_com.zmp_lag_s: 0.22}}
      - {name: com_x+3cm, set: {plant.com_offset_m: {torso: [0.03, 0, 0]}}}
      - {name: com_x-3cm, set: {plant.com_offset_m: {torso: [-0.03, 0, 0]}}}
      - {name: com_y+2cm, set: {plant.com_offset_m: {torso: [0, 0.02, 0]}}}
      - {name: com_y-2cm, set: {plant.com_offset_m: {torso: [0, -0.02, 0]}}}
      - {name: mass_x1.1, set: {plant.mass_scale: 1.1}}
      - {name: mass_x0.9, set: {plant.mass_scale: 0.9}}
      - {name: sole_x0.5, set: {plant.sole_stiffness_scale: 0.5}}
      - {name: sole_x2, set: {plant.sole_stiffness_scale: 2.0}}
      - {name: servo_kp_x0.5, set: {plant.servo_stiffness_scale: 0.5}}
plots:
  - {name: success_by_case, x: case, series: variant}
  - {name: com_error_by_case, x: case, series: variant, y: {median: com_error_rms_m}}

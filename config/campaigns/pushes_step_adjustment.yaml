# The cut of pushes_mid_ssp.yaml that shows what step adjustment changes: the three
# controllers at 5, 10 and 15 N s in each direction, 10 seeds per cell (360 episodes,
# about 5 minutes on 2 cores). Same seeds as the first half of pushes_mid_ssp.
name: pushes_step_adjustment
description: >-
  paper_gravel with one push on the torso (0.1 s) at mid SSP of step 1; success = the walk
  completed. Curves of success against impulse per direction and controller.
scenarios: [../scenarios/paper_gravel.yaml]
seeds: {first: 5000, count: 10}
variants:
  - {name: open_loop, args: [--open-loop], description: WPG references straight to the whole-body kinematics}
  - {name: paper, description: "the paper's stabilizer (ZMP-COM tracking, distribution, admittance)"}
  - name: step_adjustment
    set: {controller.step_adjustment.enabled: true}
    description: the paper's stabilizer with DCM step adjustment and early touch-down
grid:
  - name: impulse_Ns
    values: [5, 10, 15]
  - name: direction
    values:
      - {label: "+x", vector: [1, 0, 0]}
      - {label: "-x", vector: [-1, 0, 0]}
      - {label: "+y", vector: [0, 1, 0]}
      - {label: "-y", vector: [0, -1, 0]}
    set:
      disturbances.pushes:
        - at: {step: 1, phase: ssp, fraction: 0.5}
          impulse_Ns: "${impulse_Ns * direction.vector}"
          duration_s: 0.1
plots:
  - {name: success_vs_impulse, x: impulse_Ns, series: variant, facet: direction}
  - {name: tilt_vs_impulse, x: impulse_Ns, series: variant, facet: direction, y: {median: max_tilt_deg}}
threshold: {axis: impulse_Ns, rate: 0.95}

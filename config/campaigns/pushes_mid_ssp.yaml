# Pushes on the torso at mid single support (step 1, the second footstep: the left foot
# swings over the right), each direction of each horizontal axis, magnitude swept until
# the robot falls; open loop, the paper's stabilizer and step adjustment side by side.
# 20 fresh seeds per cell (1,920 episodes; config/campaigns/pushes_step_adjustment.yaml is
# the 10-seed, 5-15 N s cut of it).
name: pushes_mid_ssp
description: >-
  paper_gravel with one push on the torso (0.1 s) at mid SSP of step 1; success = the walk
  completed. Curves of success against impulse per direction and controller.
scenarios: [../scenarios/paper_gravel.yaml]
seeds: {first: 5000, count: 20}
variants:
  - {name: open_loop, args: [--open-loop], description: WPG references straight to the whole-body kinematics}
  - {name: paper, description: "the paper's stabilizer (ZMP-COM tracking, distribution, admittance)"}
  - name: step_adjustment
    set: {controller.step_adjustment.enabled: true}
    description: the paper's stabilizer with DCM step adjustment and early touch-down
grid:
  - name: impulse_Ns
    values: [0, 5, 10, 15, 20, 25, 30, 40]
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

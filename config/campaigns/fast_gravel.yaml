# The faster gait (0.25 m/s on gravel: 0.2 m steps, SSP 0.7 s, DSP 0.1 s) on 20 fresh seeds,
# the paper's stabilizer against open loop.
name: fast_gravel
description: fast_gravel.yaml on seeds 7000..7019; success = the walk completed.
scenarios: [../scenarios/fast_gravel.yaml]
seeds: {first: 7000, count: 20}
variants:
  - {name: paper}
  - {name: open_loop, args: [--open-loop]}
plots:
  - {name: success, x: variant}

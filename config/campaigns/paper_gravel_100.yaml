# The nominal campaign: the paper's walk on gravel (config/scenarios/paper_gravel.yaml) as
# it is, on 100 fresh seeds (1000..1099: the gravel bed and the sensor noise of each). No
# overrides, one variant: the success rate of the controller as configured, with its 95 %
# Wilson interval in results.md. Each task simulates 22 s.
#   tools/softwalk-campaign config/campaigns/paper_gravel_100.yaml --out /tmp/paper_gravel_100
name: paper_gravel_100
description: paper_gravel.yaml as it is, on 100 fresh seeds (first 1000); no overrides.
scenarios: [../scenarios/paper_gravel.yaml]
seeds: {first: 1000, count: 100}
slurm: {time: "00:20:00", mem: "2G", throttle: 100}

# RockSample(4,4) rows of Tables I and II at the paper's budget (3M steps) and the paper's settings
# (COPOS: KL and entropy bound 0.01, the defaults): COPOS and TRPO on the partial view,
# COPOS-guided, and COPOS and TRPO on the full view. 5 seeds per cell (the paper: 50). One actor
# with 32 boards per cell (the task preset), so two cells run side by side on 2 cores. The same grid
# with the lab script's bounds (0.005) is rocksample-4-4-lab-bounds.yaml.
#   pogrl experiment experiments/rocksample-4-4.yaml --parallel 2
#   pogrl report runs/experiments/rocksample-4-4
name: rocksample-4-4
description: RockSample(4,4), paper budget (3M steps) and bounds (0.01), COPOS / COPOS-guided / TRPO, 5 seeds.
base:
  steps: 3000000
  actors: 1
  envs_per_actor: 32
axes:
  tasks: [rocksample-4-4]
  algos: [copos, trpo]
  obs: [partial, guided, full]
  seeds: 5
exclude:
  - {algo: trpo, obs: guided}  # guided: COPOS only in the paper's RockSample rows

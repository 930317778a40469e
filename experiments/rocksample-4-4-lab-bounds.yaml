# RockSample(4,4) rows of Tables I and II at the paper's budget (3M steps) with the lab's RockSample
# script's trust region (KL and entropy bound 0.005; the paper's table and our default: 0.01):
# COPOS and TRPO on the partial view, COPOS-guided, and COPOS and TRPO on the full view. 5 seeds per
# cell (the paper: 50). One actor with 32 boards per cell (the task preset), so two cells run side by
# side on 2 cores. The default-settings grid is rocksample-4-4.yaml.
#   pogrl experiment experiments/rocksample-4-4-lab-bounds.yaml --parallel 2
#   pogrl report runs/experiments/rocksample-4-4-lab-bounds
name: rocksample-4-4-lab-bounds
description: RockSample(4,4), 3M steps, the lab script's bounds (0.005), COPOS / COPOS-guided / TRPO, 5 seeds.
base:
  steps: 3000000
  actors: 1
  envs_per_actor: 32
  copos: {kl: 0.005, entropy_bound_discrete: 0.005}
axes:
  tasks: [rocksample-4-4]
  algos: [copos, trpo]
  obs: [partial, guided, full]
  seeds: 5
exclude:
  - {algo: trpo, obs: guided}  # guided: COPOS only in the paper's RockSample rows

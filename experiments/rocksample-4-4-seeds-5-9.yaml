# RockSample(4,4), COPOS on the partial view and COPOS-guided, seeds 5-9 at the paper's budget and settings:
# with rocksample-4-4.yaml's seeds 0-4 they make the 10 seeds a verdict within one summed s.e. needs.
#   pogrl experiment experiments/rocksample-4-4-seeds-5-9.yaml --parallel 2
name: rocksample-4-4-seeds-5-9
description: RockSample(4,4), paper budget (3M steps) and bounds (0.01), COPOS partial and guided, seeds 5-9.
base:
  steps: 3000000
  actors: 1
  envs_per_actor: 32
axes:
  tasks: [rocksample-4-4]
  algos: [copos]
  obs: [partial, guided]
  seeds: [5, 6, 7, 8, 9]

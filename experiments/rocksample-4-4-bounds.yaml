# RockSample(4,4) at the paper's table bounds (KL 0.01, entropy 0.01) instead of the lab script's
# 0.005 (the task preset): COPOS on the partial view and COPOS-guided, 5 seeds, 3M steps. With
# 0.005, COPOS on the partial view finds rock sampling on 3 of 5 seeds (docs/results/README.md); this
# grid asks whether the paper's gap between the two (9.95 against 11.83) comes from the bounds.
#   pogrl experiment experiments/rocksample-4-4-bounds.yaml --parallel 2
#   pogrl report runs/experiments/rocksample-4-4-bounds
name: rocksample-4-4-bounds
description: RockSample(4,4), 3M steps, COPOS partial and guided at the paper's bounds (0.01), 5 seeds.
base:
  steps: 3000000
  actors: 1
  envs_per_actor: 32
axes:
  tasks: [rocksample-4-4]
  algos: [copos]
  obs: [partial, guided]
  seeds: 5
overrides:
  - {name: bounds0.01, config: {copos: {kl: 0.01, entropy_bound_discrete: 0.01}}}

# The LunarLander-POMDP row of Table II on the thesis' narrower blind band (top at 5/8 of H, the
# default until 2026-12-17): COPOS partial, COPOS-guided and TRPO partial, 5M steps, seeds 0-1. On
# this band our partial-view TRPO reached +169 (the paper: -52), so the default band is now 3/4 and
# the Table II grid is lunarlander-band.yaml; this one keeps the 5/8 runs reproducible.
#   pogrl experiment experiments/lunarlander-copos.yaml --parallel 2 --resume
#   pogrl report runs/experiments/lunarlander-copos
name: lunarlander-copos
description: LunarLander-POMDP on the thesis' band (top at 5/8 H), 5M steps, COPOS partial / guided and TRPO partial, 2 seeds.
base:
  steps: 5000000
  actors: 1
  envs_per_actor: 32
  task_options: {block_high: 0.625}
axes:
  tasks: [lunarlander-pomdp]
  algos: [copos, trpo]
  obs: [partial, guided]
  seeds: 2
exclude:
  - {algo: trpo, obs: guided}

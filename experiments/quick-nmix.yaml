# Quick variant of nmix-sensitivity: COPOS-guided on Hopper, 3 N_MIX, 2 seeds, 4000 steps.
#   pogrl experiment experiments/quick-nmix.yaml --parallel 2
#   pogrl report runs/experiments/quick-nmix
name: quick-nmix
description: COPOS-guided on Hopper with N_MIX at 25, 50 and 100 percent of 4000 steps.
base:
  steps: 4000
  actors: 1
  envs_per_actor: 2
  chunk_rows: 32
  mixing_interval_s: 0.1
  copos: {batch_steps: 500, vf_iters: 1}
axes:
  tasks: [hopper]
  algos: [copos]
  obs: [guided]
  seeds: 2
overrides:
  - {name: nmix25, n_mix_fraction: 0.25}
  - {name: nmix50, n_mix_fraction: 0.50}
  - {name: nmix100, n_mix_fraction: 1.00}

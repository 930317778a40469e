# Quick variant of table2-partial: the same kinds of cells with tiny budgets, to check the whole
# pipeline (grid -> runs -> report) in a minute or two on a laptop. The numbers mean nothing.
#   pogrl experiment experiments/quick-table2.yaml --parallel 2 --out runs/experiments/quick-table2
#   pogrl report runs/experiments/quick-table2
name: quick-table2
description: Table II cells on RockSample(4,4) and Hopper, 2 seeds, 3000 steps each.
base:
  steps: 3000
  actors: 1
  envs_per_actor: 2
  chunk_rows: 32
  mixing_interval_s: 0.1
  copos: {batch_steps: 500, vf_iters: 1}
  trpo: {batch_steps: 500, vf_iters: 1}
  sac: {hidden: [64, 64], batch_size: 64, learning_starts: 500, iteration_updates: 250}
axes:
  tasks: [rocksample-4-4, hopper]
  algos: [copos, trpo, sac]
  obs: [partial, guided]
  seeds: 2
exclude:
  - {algo: trpo, obs: guided}
  - {task: rocksample-4-4, algo: sac}

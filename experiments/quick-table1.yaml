# Quick variant of table1-full: full-view COPOS and TRPO on RockSample(4,4) and Swimmer, tiny budgets.
#   pogrl experiment experiments/quick-table1.yaml --parallel 2
name: quick-table1
description: Table I cells on RockSample(4,4) and Swimmer, 2 seeds, 3000 steps each.
base:
  steps: 3000
  actors: 1
  envs_per_actor: 2
  chunk_rows: 32
  mixing_interval_s: 0.1
  copos: {batch_steps: 500, vf_iters: 1}
  trpo: {batch_steps: 500, vf_iters: 1}
axes:
  tasks: [rocksample-4-4, swimmer]
  algos: [copos, trpo]
  obs: [full]
  seeds: 2

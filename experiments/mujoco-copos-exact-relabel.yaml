# COPOS-guided on masked Hopper in relabel mode, the paper's Algorithm 1: actors act on full views
# while the schedule is below 1 and the learner makes exactly the schedule's share of each batch
# partial before the update (the default, act mode, draws each step's view on the actor and acts on
# it). At 10 seeds act mode learns faster than partial COPOS while the batches are mostly full,
# then stalls while the views mix and ends level with it. Same settings as mujoco-copos-exact.yaml,
# whose name this file shares (the report sets the relabel row beside partial COPOS). 5 seeds.
#   pogrl experiment experiments/mujoco-copos-exact-relabel.yaml --parallel 2 --resume
#   pogrl report runs/experiments/mujoco-copos-exact
name: mujoco-copos-exact
description: Masked Hopper (Table II), 1M steps, COPOS-guided in relabel mode (the paper's Algorithm 1), the exact entropy schedule, 5 seeds.
base:
  steps: 1000000
  actors: 1
  envs_per_actor: 8
  copos: {entropy_exact_continuous: true}
axes:
  tasks: [hopper]
  algos: [copos]
  obs: [guided]
  seeds: 5
overrides:
  - {name: relabel, config: {guided_mode: relabel}}

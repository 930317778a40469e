# Our PPO on masked Hopper and Swimmer (Table II's PPO rows), partial and guided (PPO-guided is ours:
# the paper applies PO-GRL to COPOS and SAC only), 1M steps, 5 seeds, with input standardisation
# (`ppo: {obs_norm: true}`: running statistics as the SB3 peers' `--obs-norm`; the paper's PPO ran
# on the lab's baselines). The `raw` cells are the same runs without it, partial only.
#   pogrl experiment experiments/ppo-mujoco.yaml --parallel 2 --resume
#   pogrl report runs/experiments/ppo-mujoco
name: ppo-mujoco
description: Masked Hopper and Swimmer, our PPO partial and PPO-guided with standardised input (and partial raw), 1M steps, 5 seeds.
base:
  steps: 1000000
  actors: 1
  envs_per_actor: 8
axes:
  tasks: [hopper, swimmer]
  algos: [ppo]
  obs: [partial, guided]
  seeds: 5
overrides:
  - {name: obsnorm, config: {ppo: {obs_norm: true}}}
  - {name: raw, match: {obs: partial}}

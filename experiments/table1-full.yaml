# Table I of the paper (fully observable): COPOS, TRPO and SAC on the full view, paper budgets
# (Noisy-LunarLander: 5M with the full view), 50 seeds. The notes quote Table I only in part; the
# report shows "-" where no paper number is known.
#   pogrl experiment experiments/table1-full.yaml --parallel 4
name: table1-full
description: Paper Table I, fully observable, paper budgets, 50 seeds.
base:
  actors: 2
  envs_per_actor: 4
axes:
  tasks: [rocksample-4-4, rocksample-5-7, lunarlander-pomdp, noisy-lunarlander, halfcheetah, hopper,
          inverted-double-pendulum, reacher, swimmer, walker2d]
  algos: [copos, trpo, sac]
  obs: [full]
  seeds: 50
task_overrides:
  rocksample-4-4: {steps: 3000000}
  rocksample-5-7: {steps: 10000000}
  lunarlander-pomdp: {steps: 5000000}
  noisy-lunarlander: {steps: 5000000}
  halfcheetah: &mujoco {steps: 1000000, copos: {batch_steps: 2000}, trpo: {batch_steps: 2000}}
  hopper: *mujoco
  inverted-double-pendulum: *mujoco
  reacher: *mujoco
  swimmer: *mujoco
  walker2d: *mujoco
exclude:
  - {task: [rocksample-4-4, rocksample-5-7], algo: sac}  # SAC needs continuous actions

# Table II of the paper (partially observable): COPOS, COPOS-guided, TRPO, PPO, PPO-LSTM, SAC,
# SAC-guided on the ten tasks, at the paper's budgets, 50 seeds. Only the cells the paper reports
# are run ("-" in the table: excluded). About 2,400 runs: use --parallel and expect days.
#   pogrl experiment experiments/table2-partial.yaml --parallel 4
#   pogrl report runs/experiments/table2-partial
name: table2-partial
description: Paper Table II, partially observable tasks, paper budgets, 50 seeds.
base:
  actors: 2
  envs_per_actor: 4
  # algorithm settings: the defaults are the paper's (supplementary table); batch sizes per task below
axes:
  tasks: [rocksample-4-4, rocksample-5-7, lunarlander-pomdp, noisy-lunarlander, halfcheetah, hopper,
          inverted-double-pendulum, reacher, swimmer, walker2d]
  algos: [copos, trpo, ppo, ppo-lstm, sac]
  obs: [partial, guided]
  seeds: 50
# the paper's budgets; COPOS/TRPO batch 5000 on RockSample/LunarLander (default), 2000 on MuJoCo. PPO and
# PPO-LSTM standardise their input on MuJoCo: the paper's PPO settings (2048 steps, 32 minibatches) are
# OpenAI baselines' ppo2 MuJoCo script's, which wraps the task in VecNormalize; with it our PPO is at the
# paper's PPO on Hopper and Swimmer (5 seeds, docs/results/mujoco/ppo). Not on RockSample or LunarLander.
task_overrides:
  rocksample-4-4: {steps: 3000000}
  rocksample-5-7: {steps: 10000000}
  lunarlander-pomdp: {steps: 5000000}
  noisy-lunarlander: {steps: 10000000}
  halfcheetah: &mujoco {steps: 1000000, copos: {batch_steps: 2000}, trpo: {batch_steps: 2000},
                        ppo: {obs_norm: true}, ppo_lstm: {obs_norm: true}}
  hopper: *mujoco
  inverted-double-pendulum: *mujoco
  reacher: *mujoco
  swimmer: *mujoco
  walker2d: *mujoco
exclude:
  - {algo: [trpo, ppo, ppo-lstm], obs: guided}  # guided: COPOS and SAC only in the paper
  - {task: [rocksample-4-4, rocksample-5-7], algo: [ppo, ppo-lstm, sac]}  # discrete; the paper ran COPOS/TRPO
  - {task: lunarlander-pomdp, algo: sac, obs: guided}
  - {task: noisy-lunarlander, algo: sac}

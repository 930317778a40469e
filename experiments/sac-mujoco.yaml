# The SAC rows of Table II on Hopper and HalfCheetah at a reduced budget: 100k steps (the paper:
# 1M), SAC on the partial view and SAC-guided in both mixing modes of the replay: `insert` (a
# sample's view is drawn once, when it enters the buffer, with the p_partial of that moment) and
# `sample` (each minibatch draws every sample's view with the current p_partial). N_MIX is half the
# budget, as in the paper; the first 10k steps are random actions (learning_starts). One SAC cell
# makes about 54 updates per second on this 2-core machine (30 minutes for 100k), seed-major.
#   pogrl experiment experiments/sac-mujoco.yaml --parallel 2 --resume
#   pogrl report runs/experiments/sac-mujoco
name: sac-mujoco
description: Masked Hopper and HalfCheetah (Table II), SAC partial and SAC-guided (insert and sample mixing), 100k steps (paper 1M), 5 seeds.
base:
  steps: 100000
  actors: 1
  envs_per_actor: 1
axes:
  tasks: [hopper, halfcheetah]
  algos: [sac]
  obs: [partial, guided]
  seeds: 5
overrides:
  - {name: insert, config: {sac: {replay_mode: insert}}, match: {obs: guided}}
  - {name: sample, config: {sac: {replay_mode: sample}}, match: {obs: guided}}
  - {name: baseline, match: {obs: partial}}  # the partial run, once per seed

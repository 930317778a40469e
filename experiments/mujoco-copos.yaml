# The MuJoCo rows of Table II at the paper's budget (1M steps, batches of 2000): COPOS and TRPO on
# the partial (masked) view, and COPOS-guided, on Hopper, Swimmer, Reacher and
# InvertedDoublePendulum. 5 seeds per cell (the paper: 50). One actor of 8 environments per cell,
# so two cells run side by side on 2 cores; seed-major order, so a grid cut short has whole seeds.
# COPOS here keeps the entropy bound an inequality (the MuJoCo preset's exact schedule pinned off):
# these are the runs before 2026-12-17; mujoco-copos-exact.yaml is the reference's schedule.
#   pogrl experiment experiments/mujoco-copos.yaml --parallel 2 --resume
#   pogrl report runs/experiments/mujoco-copos
name: mujoco-copos
description: Masked MuJoCo (Table II), 1M steps, COPOS (entropy bound an inequality) / COPOS-guided / TRPO, 5 seeds.
base:
  steps: 1000000
  actors: 1
  envs_per_actor: 8
  copos: {entropy_exact_continuous: false}
axes:
  tasks: [swimmer, reacher, inverted-double-pendulum, hopper]
  algos: [copos, trpo]
  obs: [partial, guided]
  seeds: 5
exclude:
  - {algo: trpo, obs: guided}  # guided: COPOS only in the paper's on-policy rows

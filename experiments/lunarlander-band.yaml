# The LunarLander-POMDP row of Table II at the paper's budget, on the default blind band (its top at
# 3/4 of H, as in the lab's later copy of the task): COPOS partial, COPOS-guided (N_MIX half the
# budget) and TRPO partial, 5M steps, 5 seeds, seed-major (a grid cut short has whole seeds). The
# band is written out so each run's config records it. One actor stepping 32 landers: a cell takes
# about 25 minutes beside another on 2 cores (TRPO about 16). lunarlander-copos.yaml is the same
# grid on the thesis' narrower band (5/8), the default before 2026-12-17.
#   pogrl experiment experiments/lunarlander-band.yaml --parallel 2 --resume
#   pogrl report runs/experiments/lunarlander-band
name: lunarlander-band
description: LunarLander-POMDP (Table II) on the default band (top at 3/4 H), 5M steps, COPOS partial / guided and TRPO partial, 5 seeds.
base:
  steps: 5000000
  actors: 1
  envs_per_actor: 32
  task_options: {block_high: 0.75}
axes:
  tasks: [lunarlander-pomdp]
  algos: [copos, trpo]
  obs: [partial, guided]
  seeds: 5
exclude:
  - {algo: trpo, obs: guided}

# The LunarLander-POMDP row of Table II at the paper's budget:
# COPOS partial, COPOS-guided (N_MIX half the budget) and TRPO partial, 5M steps, 5 seeds,
# seed-major (a grid cut short has whole seeds). One actor stepping 32 landers: a cell then takes
# about 25 minutes beside another on 2 cores (8 landers: about 30).
#   pogrl experiment experiments/lunarlander-copos.yaml --parallel 2 --resume
#   pogrl report runs/experiments/lunarlander-copos
name: lunarlander-copos
description: LunarLander-POMDP (Table II), 5M steps, COPOS partial / guided and TRPO partial, 5 seeds.
base:
  steps: 5000000
  actors: 1
  envs_per_actor: 32
axes:
  tasks: [lunarlander-pomdp]
  algos: [copos, trpo]
  obs: [partial, guided]
  seeds: 5
exclude:
  - {algo: trpo, obs: guided}

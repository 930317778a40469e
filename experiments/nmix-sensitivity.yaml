# Mixing-rate sensitivity, the paper's figure: COPOS-guided on LunarLander-POMDP at the paper's
# budget (5M steps) with N_MIX at 10%..100% of the budget, 10 seeds (the figure's), and COPOS on the
# partial view beside them (the paper: "for all schedules COPOS-guided outperformed COPOS"; it uses
# half of the iterations everywhere else). Two cells side by side on 2 cores.
#   pogrl experiment experiments/nmix-sensitivity.yaml --parallel 2
#   pogrl report runs/experiments/nmix-sensitivity      # sensitivity-lunarlander-pomdp-copos.png
name: nmix-sensitivity
description: COPOS-guided on LunarLander-POMDP, N_MIX at 10, 25, 50, 75 and 100 percent of 5M steps; COPOS partial.
base:
  actors: 1
  envs_per_actor: 8
  steps: 5000000
axes:
  tasks: [lunarlander-pomdp]
  algos: [copos]
  obs: [partial, guided]
  seeds: 10
overrides:
  - {name: nmix10, n_mix_fraction: 0.10, match: {obs: guided}}
  - {name: nmix25, n_mix_fraction: 0.25, match: {obs: guided}}
  - {name: nmix50, n_mix_fraction: 0.50, match: {obs: guided}}
  - {name: nmix75, n_mix_fraction: 0.75, match: {obs: guided}}
  - {name: nmix100, n_mix_fraction: 1.00, match: {obs: guided}}
  - {name: baseline, match: {obs: partial}}  # the partial run, once per seed

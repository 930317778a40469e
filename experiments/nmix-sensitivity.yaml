# Mixing-rate sensitivity (the paper: "results are not sensitive to N_MIX"; it uses half of the
# iterations). COPOS-guided on Hopper at the paper's budget with N_MIX at 10%..100% of the budget.
# The paper gives no numbers for this; 10 seeds per N_MIX here.
#   pogrl experiment experiments/nmix-sensitivity.yaml --parallel 4
#   pogrl report runs/experiments/nmix-sensitivity      # sensitivity-hopper-copos.png
name: nmix-sensitivity
description: COPOS-guided on Hopper, N_MIX at 10, 25, 50, 75 and 100 percent of 1M steps.
base:
  actors: 2
  envs_per_actor: 4
  steps: 1000000
  copos: {batch_steps: 2000}
axes:
  tasks: [hopper]
  algos: [copos]
  obs: [guided]
  seeds: 10
overrides:
  - {name: nmix10, n_mix_fraction: 0.10}
  - {name: nmix25, n_mix_fraction: 0.25}
  - {name: nmix50, n_mix_fraction: 0.50}
  - {name: nmix75, n_mix_fraction: 0.75}
  - {name: nmix100, n_mix_fraction: 1.00}

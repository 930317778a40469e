# Mixing-rate sensitivity, reduced to fit a session: COPOS-guided on LunarLander-POMDP (default
# band, 5M steps) with N_MIX at 10, 25, 75 and 100 percent of the budget, seeds 0-1 (the paper's
# figure: 10 seeds). It shares the name of lunarlander-band.yaml, so its runs land in the same
# directory and the report draws them beside that grid's N_MIX=50% guided cell and its partial
# COPOS baseline (the figure's comparison). About 25 minutes a cell, two side by side on 2 cores.
# nmix-sensitivity.yaml is the full figure (10 seeds, its own directory).
#   pogrl experiment experiments/lunarlander-nmix.yaml --parallel 2 --resume
#   pogrl report runs/experiments/lunarlander-band     # sensitivity-lunarlander-pomdp-copos.png
name: lunarlander-band
description: LunarLander-POMDP on the default band, COPOS-guided with N_MIX at 10, 25, 75 and 100 percent of 5M steps, seeds 0-1.
base:
  steps: 5000000
  actors: 1
  envs_per_actor: 32
  task_options: {block_high: 0.75}
axes:
  tasks: [lunarlander-pomdp]
  algos: [copos]
  obs: [guided]
  seeds: [0, 1]
overrides:
  - {name: nmix10, n_mix_fraction: 0.10}
  - {name: nmix25, n_mix_fraction: 0.25}
  - {name: nmix75, n_mix_fraction: 0.75}
  - {name: nmix100, n_mix_fraction: 1.00}

# The MuJoCo COPOS rows of Table II with the reference's Gaussian entropy schedule: the lab's dual
# lets omega go negative (omega >= -100), so the entropy falls by exactly beta_H = 2 H_init / 500
# per update (H_init to -H_init over the run) instead of by at most beta_H (mujoco-copos.yaml,
# `entropy_exact_continuous: false`). COPOS partial, COPOS-guided and COPOS on the full view (Table I),
# 1M steps, 5 seeds, seed-major.
#   pogrl experiment experiments/mujoco-copos-exact.yaml --parallel 2 --resume
#   pogrl report runs/experiments/mujoco-copos-exact
name: mujoco-copos-exact
description: Masked MuJoCo (Tables I and II), 1M steps, COPOS partial / guided / full with the reference's exact entropy schedule, 5 seeds.
base:
  steps: 1000000
  actors: 1
  envs_per_actor: 8
  copos: {entropy_exact_continuous: true}
axes:
  tasks: [reacher, inverted-double-pendulum, hopper, swimmer]
  algos: [copos]
  obs: [partial, guided, full]
  seeds: 5

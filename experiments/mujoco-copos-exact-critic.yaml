# COPOS on masked Hopper with an asymmetric critic (`copos: {critic_view: full}`: the value function
# reads the full-view history while the policy reads its own view), partial and guided. The partial
# row asks whether a privileged critic alone does what guidance is meant to do; the guided row
# whether the cost guided runs pay while the views mix comes from the value function, which then
# never changes its input. Same settings as mujoco-copos-exact.yaml, whose name this file shares
# (the report sets these rows beside the plain ones). 5 seeds.
#   pogrl experiment experiments/mujoco-copos-exact-critic.yaml --parallel 2 --resume
#   pogrl report runs/experiments/mujoco-copos-exact
name: mujoco-copos-exact
description: Masked Hopper (Table II), 1M steps, COPOS partial and guided with the value function on the full view, the exact entropy schedule, 5 seeds.
base:
  steps: 1000000
  actors: 1
  envs_per_actor: 8
  copos: {entropy_exact_continuous: true}
axes:
  tasks: [hopper]
  algos: [copos]
  obs: [partial, guided]
  seeds: 5
overrides:
  - {name: critic-full, config: {copos: {critic_view: full}}}

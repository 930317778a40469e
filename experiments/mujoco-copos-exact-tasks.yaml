# HalfCheetah and Walker2d, the two masked MuJoCo tasks of Table II that mujoco-copos-exact.yaml
# leaves out: COPOS partial, COPOS-guided and COPOS on the full view (Table I), the same settings
# (1M steps, batch 2000, the reference's exact entropy schedule), 5 seeds. The paper's guided gain
# is nil on HalfCheetah (1490.79 vs 1491.02) and 213 on Walker2d (780.44 vs 993.29). The file
# shares mujoco-copos-exact's name, so its runs land in that directory and the report tables all
# six tasks. About 3 (HalfCheetah) to 6 (Walker2d) minutes a cell, two side by side on 2 cores.
#   pogrl experiment experiments/mujoco-copos-exact-tasks.yaml --parallel 2 --resume
#   pogrl report runs/experiments/mujoco-copos-exact
name: mujoco-copos-exact
description: Masked HalfCheetah and Walker2d (Table II), 1M steps, COPOS partial, guided and full with the reference's exact entropy schedule, 5 seeds.
base:
  steps: 1000000
  actors: 1
  envs_per_actor: 8
  copos: {entropy_exact_continuous: true}
axes:
  tasks: [halfcheetah, walker2d]
  algos: [copos]
  obs: [partial, guided, full]
  seeds: 5

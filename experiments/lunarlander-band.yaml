# The LunarLander-POMDP band check: the same cells as lunarlander-copos.yaml (COPOS partial,
# COPOS-guided, TRPO partial; 5M steps) with the blind band's top at 3/4 of H, as in the lab's later
# copy of the task (our default is 5/8, the thesis' argument parser). Our partial baselines came out
# far above the paper's at 5/8; this asks whether the wider band is the paper's task. 2 seeds.
#   pogrl experiment experiments/lunarlander-band.yaml --parallel 2 --resume
#   pogrl report runs/experiments/lunarlander-band
name: lunarlander-band
description: LunarLander-POMDP with the band top at 3/4 H (the lab's later copy), 5M steps, COPOS partial / guided and TRPO partial, 2 seeds.
base:
  steps: 5000000
  actors: 1
  envs_per_actor: 32
  task_options: {block_high: 0.75}
axes:
  tasks: [lunarlander-pomdp]
  algos: [copos, trpo]
  obs: [partial, guided]
  seeds: 2
exclude:
  - {algo: trpo, obs: guided}

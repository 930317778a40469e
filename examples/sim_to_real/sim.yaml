# Ball-in-a-cup in simulation, COPOS-guided (docs/robot.md): 1M samples, 35 min on 2 cores (the paper: 2M).
# Raise steps and n_mix together for a longer run.
run_id: ball-in-cup
task: ball-in-cup
algo: copos
obs: guided
steps: 1000000
n_mix: 500000         # p_partial reaches 1 here and stays 1, also when the run is resumed with more steps
actors: 1
envs_per_actor: 4
chunk_rows: 100
copos:
  batch_steps: 4000   # one iteration = 20 episodes of 200 steps (more when episodes end early in success)
checkpoint_every: 1

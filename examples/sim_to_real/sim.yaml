# Ball-in-a-cup in simulation, COPOS-guided (docs/robot.md). A reduced budget for a small machine:
# raise steps and n_mix together for a real run (the paper trained for far longer).
run_id: ball-in-cup
task: ball-in-cup
algo: copos
obs: guided
steps: 40000
n_mix: 20000          # p_partial reaches 1 here and stays 1, also when the run is resumed with more steps
actors: 1
envs_per_actor: 4
chunk_rows: 100
copos:
  batch_steps: 4000   # one iteration = 20 episodes of 200 steps (more when episodes end early in success)
checkpoint_every: 1

# The robot side (pogrl robot / pogrl eval --robot): ball-in-a-cup with perturbed dynamics standing in
# for the real arm. Every task option here replaces the simulation's.
actor_id: robot-0
control_hz: 500.0       # 10x the simulation's 50 Hz control rate: a simulated robot can run faster than
                        # real time; use 50 for a real arm
separate_process: true  # the simulated robot runs in its own process, as a robot controller would
full_observation: true  # the stand-in also measures the ball velocity; a real setup may not (set false)
task_options:
  string_length: 0.38   # 0.35 in simulation
  ball_mass: 0.036      # 0.03
  arm_mass_scale: 1.1
  joint_friction: 0.03  # 0.01
  joint_damping: 0.7    # 0.5
  action_delay: 1       # control steps (0 in simulation)

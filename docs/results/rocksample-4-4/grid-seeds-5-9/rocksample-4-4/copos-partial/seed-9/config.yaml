run_id: rocksample-4-4-seeds-5-9.rocksample-4-4.copos-partial.s9
task: rocksample-4-4
mask: null
observation: null
task_options: {}
algo: copos
plugins: []
presets:
- rocksample-throughput
obs: partial
steps: 3000000
n_mix: null
schedule:
  kind: linear
  levels: 4
  rate: 5.0
  table: []
guided_mode: act
actors: 1
envs_per_actor: 32
history_length: 4
chunk_rows: 64
seed: 9
torch_threads: 1
ppo:
  batch_steps: 2048
  minibatches: 32
  epochs: 10
  clip: 0.2
  gamma: 0.99
  gae_lambda: 0.95
  lr: 0.0003
  hidden:
  - 64
  - 64
  activation: tanh
  critic_view: same
  value_coef: 0.5
  entropy_coef: 0.0
  max_grad_norm: 0.5
  normalize_advantages: true
  obs_norm: false
ppo_lstm:
  batch_steps: 2048
  minibatches: 1
  epochs: 10
  clip: 0.2
  gamma: 0.99
  gae_lambda: 0.95
  lr: 0.0003
  lstm_hidden: 32
  value_coef: 0.5
  entropy_coef: 0.0
  max_grad_norm: 0.5
  normalize_advantages: true
  critic_view: same
  obs_norm: false
copos:
  batch_steps: 5000
  gamma: 0.99
  gae_lambda: 0.98
  hidden:
  - 32
  - 32
  activation: tanh
  critic_view: same
  obs_norm: true
  kl: 0.01
  entropy_bound_discrete: 0.01
  entropy_bound_continuous: auto
  entropy_exact_continuous: false
  total_steps: 3000000
  cg_iters: 10
  cg_damping: 0.1
  fvp_subsample: 5
  eta_search_steps: 10
  eta_ratio_min: 0.1
  eta_ratio_max: 10.0
  eta_floor_fraction: 0.1
  eta_search_rounds: null
  init_eta: null
  init_omega: null
  entropy_in_line_search: true
  final_tolerance: 1.5
  vf_iters: 5
  vf_lr: 0.001
  vf_minibatch: 64
  value_fit: numpy
trpo:
  batch_steps: 5000
  gamma: 0.99
  gae_lambda: 0.98
  hidden:
  - 32
  - 32
  activation: tanh
  critic_view: same
  obs_norm: true
  max_kl: 0.01
  kl_tolerance: 1.5
  cg_iters: 10
  cg_damping: 0.1
  fvp_subsample: 5
  line_search_steps: 10
  line_search_shrink: 0.5
  vf_iters: 5
  vf_lr: 0.001
  vf_minibatch: 64
  value_fit: numpy
sac:
  hidden:
  - 256
  - 256
  activation: relu
  lr: 0.0003
  batch_size: 256
  buffer_size: 500000
  gamma: 0.99
  tau: 0.005
  target_update_interval: 1
  updates_per_step: 1.0
  learning_starts: 10000
  init_alpha: 1.0
  target_entropy: null
  replay_mode: insert
  critic_view: same
  iteration_updates: 1000
  max_ahead_steps: 1000
  replay_checkpoint_every: 0
plugin_sections: {}
max_policy_lag: null
bus:
  mode: client
  connect: []
  listen: []
  multicast_scouting: false
  connect_timeout_s: 10.0
  security:
    tls: null
    usrpwd:
      user: null
      password_file: null
      credentials_file: /work/exp/runs/experiments/rocksample-4-4/copos-partial/seed-9/secrets/users
      dictionary_file: /work/exp/runs/experiments/rocksample-4-4/copos-partial/seed-9/secrets/users
    access_control: null
    access_control_file: /work/exp/runs/experiments/rocksample-4-4/copos-partial/seed-9/secrets/access_control.json
api:
  host: 127.0.0.1
  port: 8000
  token_file: null
  read_requires_token: null
  actor_timeout_s: 5.0
  timeline_interval_s: 1.0
  history: 20000
  rate_window_s: 10.0
mixing_interval_s: 0.5
stats_interval_s: 1.0
checkpoint_every: 10
checkpoint_interval_s: 60.0
log:
- jsonl
- csv
- tensorboard

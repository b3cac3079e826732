method: alt
seed: 2
device: cpu
threads: 1
compile: false
precision: fp32
torchrl_fast_paths: true
run_dir: null
resume: null
env:
  modalities:
  - track
  - car
  num_envs: 1
  frame_skip: 5
  grace_period_s: 5.0
  stop_speed_mps: 0.5
  max_episode_steps: 2000
  runoff_m: 5.0
  actions: discrete
  backend: torcs
  train_track: e-track-3
  test_tracks:
  - g-track-1
  - e-track-2
  - e-track-4
model:
  embedding_dim: 30
init:
  model: null
  fixed_representation: false
srl:
  terms:
  - autoencoding_track
  - slowness
  - diversity
  - inverse_dynamics
  - forward_dynamics
  probe: []
  coefs:
    autoencoding_track: 0.1068
    slowness: 4.517
    diversity: 0.09912
    inverse_dynamics: 0.2507
    forward_dynamics: 0.06112
  dynamic:
    refresh_updates: 100
    horizon_updates: 2000
  coefs_table:
    name: torcs_track_car
    sha256: 6957097e806260ee
  srl_coef: 0.5
  qfix_coef: 0.4801
  qfix_actions: all
  alt_phase_updates: 256
collector:
  init_random_steps: 2000
rl:
  gamma: 0.95
  epsilon: 0.15
  reward_scale: 0.05
  target_update_interval: 500
optim:
  lr: 0.0003
  betas:
  - 0.9
  - 0.999
  max_grad_norm: null
buffer:
  capacity: 20000
  batch_size: 16
  sample_reuse: 16
  min_size: 256
  random_shift: 0
eval:
  interval_steps: 10000
  steps: 2000
  epsilon: 0.05
  diagnostics_samples: 2000
checkpoint:
  interval_steps: 10000
  interval_minutes: 10
  include_replay_buffer: true
logger:
  progress_bar: false
pretrain:
  track: forza
total_steps: 40000

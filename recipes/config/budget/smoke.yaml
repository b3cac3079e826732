# @package _global_
# The whole pipeline in well under 2 minutes on 2 cores: collection, every loss term, one
# evaluation, logs and a checkpoint. Used by the tests.
total_steps: 600
collector:
  init_random_steps: 100
buffer:
  min_size: 64
  sample_reuse: 1
  capacity: 2000
eval:
  interval_steps: 500
  steps: 50
checkpoint:
  interval_steps: 300
env:
  max_episode_steps: 200
rl:
  target_update_interval: 20
srl:
  alt_phase_updates: 16
pretrain:
  collect_steps: 300
  sample_reuse: 1

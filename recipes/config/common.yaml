# Settings shared by every recipe. Each value of the paper's appendix appears once, with its source.
method: alt              # rl | sim | alt (eq. 2 / eq. 9 / eq. 10-11) | sac, set by each recipe
seed: 0
device: cpu
# torch intra-op threads. On the 2-vCPU dev VMs 1 thread is steadier for the small ops of RL
# (replay indexing, MLPs stall ~8 ms with 2) while 2 threads speed up the pixel conv; measured
# by bench/update_cost.py. A config value, never a hidden global.
threads: 1
# torch.compile each loss of the update (same maths; the compile time is logged). Off: on the
# 2-core CPU VM it made an rl update ~1.5x slower (bench/update_cost.py --compile both).
compile: false
# fp32 | bf16: bf16 runs the pixel encoder's convolutions in the updates in bfloat16 (other maths;
# no learning check supports it yet, so off; acting, evaluation, parameters and Adam stay fp32).
# Its speed: docs/benchmarks.md (bench/training_rate.py --set precision=bf16).
precision: fp32
# true: our fast replacements of TorchRL pieces (the env's step and rollout, the one-car episode
# collector, double DQN without parameter swaps, replay sampling); false: TorchRL's
# EnvBase.step/rollout, Collector, DQNLoss(double_dqn=True) and ReplayBuffer.sample. Same
# records (tests/training/test_fast_paths.py); the gains: docs/benchmarks.md.
torchrl_fast_paths: true
run_dir: null            # null: Hydra's output directory (runs/<recipe>/<date>/<time>)
resume: null             # a run directory: continue that run from its latest checkpoint

env:
  # backend, train_track and test_tracks come from the tracks group (tracks/procedural.yaml):
  # paper §IV, train on one of four tracks and test on the other three.
  modalities: [pixels, track, car]       # §IV: o^RGB, o^T, o^C
  num_envs: 1            # cars collected in parallel; the update-to-data ratio stays K/k
  frame_skip: 5          # torchrl_srl.envs.constants.DEFAULT_FRAME_SKIP: 0.1 s per env step
  grace_period_s: 5.0    # §IV "when the car stops after an initial grace period" (ours: 5 s)
  stop_speed_mps: 0.5    # ours: below this speed the car counts as stopped
  max_episode_steps: 2000  # ours: truncation (bootstrapped), a lap takes ~700-1500 steps
  runoff_m: 5.0          # stand-in only: a barrier this far beyond each road edge stops the car
  actions: discrete      # appendix: the six discrete actions; sac_torcs takes continuous

model:
  embedding_dim: 30      # §IV: 30-d shared state representation

init:
  model: null            # a model state_dict (.pt) to start from, e.g. written by pre-training
  fixed_representation: false  # §V "SR fixed": only the RL decoder (the Q head) learns

srl:
  # §IV: both o^RGB and o^T auto-encoded, reward prediction, slowness, diversity, inverse and
  # forward dynamics. Terms whose modality the env lacks are dropped.
  terms: [autoencoding_pixels, autoencoding_track, reward_prediction, slowness, diversity,
          inverse_dynamics, forward_dynamics]
  probe: []              # terms whose heads train without shaping the encoder (diagnostics)
  # c_i of eq. (9)/(10): "auto" calibrates them at the first update so the gradient 2-norms
  # w.r.t. the embedding are of the same order (§III-A); or give a mapping term -> value;
  # "dynamic" calibrates as auto and then keeps the rule while learning (§V's future work,
  # torchrl_srl/objectives/dynamic.py).
  coefs: auto
  dynamic:
    # ours: updates between two measurements of the terms' embedding-gradient norms; one
    # measurement costs about one update, so 100 keeps the cost near 1% of the updates.
    refresh_updates: 100
    # ours: updates the moving averages of the norms span (20 measurements): a single batch's
    # norms are noisy, while the balance should follow learning over thousands of updates.
    horizon_updates: 2000
  # Set by a grid launch: the shared c_i table's name and sha256 (experiments/coefs.py).
  coefs_table: null
  srl_coef: 0.5          # c_SRL, §V: 0.5 for both sim and alt
  # c_Qfix of eq. (10): "auto" makes its embedding-gradient norm similar to the RL term's (§V);
  # 0 is the paper's "alt without Q-fix".
  qfix_coef: auto
  # eq. (11) reads Q(s(o), a) of the pre-determined experiences, which can mean every action's
  # value or only the taken action's: all (ours: the policy is the ordering of all of them, so
  # all are held in place) | taken.
  qfix_actions: all
  # ours: most updates per alt phase (bounds the pre-drawn experiences). "auto" c_Qfix is
  # measured on the Q drift of one phase of this length (§V: Q-fix counters a phase's drift).
  alt_phase_updates: 256

collector:
  # ours (the paper is silent; Nature DQN does the same with a uniform policy): random actions
  # for the first steps. From a standing start an untrained greedy policy that brakes never
  # moves the car, standing still earns 0, and Q-learning gets no signal to drive at all.
  init_random_steps: 2000

rl:
  gamma: 0.95            # appendix: discount factor
  epsilon: 0.15          # appendix: epsilon-greedy during training
  # ours: the learner's rewards are eq. (12) times this (v in units of 20 m/s; eq. (12) leaves
  # v's unit open). Stored, logged and evaluated rewards stay eq. (12) in m/s. With raw m/s
  # rewards (Q ~ 500) Adam at 3e-4 fitted Q too slowly: the greedy policy still drove straight
  # into the first corner after 40k steps; bench/learning_check.py measures both.
  reward_scale: 0.05
  target_update_interval: 500  # ours: RL updates between target refreshes (paper: "periodically")

optim:
  lr: 3.0e-4             # appendix: Adam learning rate
  betas: [0.9, 0.999]    # appendix: Adam beta_1, beta_2
  max_grad_norm: null

buffer:
  capacity: 20000        # appendix: replay capacity 2 * 10^4
  batch_size: 16         # appendix: k = 16
  sample_reuse: 16       # appendix: K = 16 (each experience sampled 16 times in expectation)
  min_size: 256          # ours: no update before this many transitions are stored
  random_shift: 0        # ours: DrQ's shift of replayed pixels by up to N px; 0 (paper): none

eval:
  interval_steps: 10000  # Fig. 3: every 10^4 env steps ...
  steps: 2000            # appendix: ... 2000 env steps on each test track ...
  epsilon: 0.05          # appendix: ... with epsilon = 0.05
  # ours: training-track states (evenly spaced over the replay buffer) the representation
  # diagnostics fit their linear probes on (docs/diagnostics.md); 0 turns the diagnostics off.
  diagnostics_samples: 2000

checkpoint:
  interval_steps: 10000
  interval_minutes: 10   # ours: also this often by wall-clock time, so a kill loses little work
  include_replay_buffer: true

logger:
  progress_bar: true

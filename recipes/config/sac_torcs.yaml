defaults:
  - common
  - _self_
  - tracks: procedural  # tracks=torcs for the real simulator
  - budget: full  # last, so that budget=smoke overrides this file too

# TorchRL's SACLoss plus c_SRL times the weighted SRL terms (as sim, eq. 9), on continuous
# actions. The paper has no SAC: everything under sac: is ours; the rest (encoder, SRL terms,
# c_SRL, gamma, Adam, replay, K, k, evaluation) is common.yaml's paper setting.
method: sac
env:
  actions: continuous    # steering and acceleration/brake in [-1, 1], what TORCS itself takes
sac:
  hidden: [64]           # ours: one hidden layer of the actor and of each critic, on the embedding
  tau: 0.005             # ours: Polyak rate of the target critics (Haarnoja et al. 2018)
  alpha_init: 1.0        # ours: initial entropy temperature, then learned (target -dim(action))
hydra:
  run:
    dir: runs/sac_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}

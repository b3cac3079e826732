# @package _global_
# Real TORCS (python -m torchrl_srl.envs.torcs.install first). The paper shows its four tracks
# only as pictures (Fig. 2) without names; these are four of Debian's road tracks, the fifth
# (forza) for pre-training. "pixels" in env.modalities runs GUI TORCS on Xvfb (slower).
env:
  backend: torcs
  train_track: g-track-1
  test_tracks: [e-track-2, e-track-3, e-track-4]
pretrain:
  track: forza

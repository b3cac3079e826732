# @package _global_
# The stand-in's four tracks (the paper's train/test pool) and its fifth for pre-training.
env:
  backend: procedural
  train_track: track1
  test_tracks: [track2, track3, track4]
pretrain:
  track: pretrain

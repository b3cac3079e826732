defaults:
  - common
  - _self_
  - tracks: procedural  # tracks=torcs for the real simulator
  - budget: full  # last, so that budget=smoke overrides this file too

method: alt
hydra:
  run:
    dir: runs/alt_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}

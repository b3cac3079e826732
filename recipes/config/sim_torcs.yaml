defaults:
  - common
  - _self_
  - tracks: procedural  # tracks=torcs for the real simulator
  - budget: full  # last, so that budget=smoke overrides this file too

method: sim
hydra:
  run:
    dir: runs/sim_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}

defaults:
  - common
  - _self_
  - budget: full  # last, so that budget=smoke overrides this file too

method: sim
hydra:
  run:
    dir: runs/sim_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}

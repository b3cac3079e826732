defaults:
  - common
  - _self_
  - budget: full  # last, so that budget=smoke overrides this file too

method: rl
hydra:
  run:
    dir: runs/rl_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}

defaults:
  - common
  - budget: full
  - _self_

method: rl
hydra:
  run:
    dir: runs/rl_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}

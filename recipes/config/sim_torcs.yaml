defaults:
  - common
  - budget: full
  - _self_

method: sim
hydra:
  run:
    dir: runs/sim_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}

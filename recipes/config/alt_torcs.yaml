defaults:
  - common
  - budget: full
  - _self_

method: alt
hydra:
  run:
    dir: runs/alt_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}

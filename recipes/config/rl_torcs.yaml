defaults:
  - common
  - _self_
  - tracks: procedural  # tracks=torcs for the real simulator
  - budget: full  # last, so that budget=smoke overrides this file too

method: rl
hydra:
  run:
    # The run directory itself, so that Hydra leaves no second directory (recipe.py).
    dir: ${first_set:${resume},${run_dir},runs/rl_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}}

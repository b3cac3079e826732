defaults:
  - common
  - _self_
  - tracks: procedural  # tracks=torcs for the real simulator
  - budget: full  # last, so that budget=smoke overrides this file too

# The on-line method after pre-training: rl | alt | fixed (representation fixed, §V "SR fixed").
method: alt
pretrain:
  # track: from the tracks group; §IV: experiences from a separate fifth track
  collect_steps: 20000     # ours: one replay buffer (appendix capacity 2 * 10^4) of rl experience
  objective: srl_rl        # §V: pre-train with the SRL objectives (srl) or with them plus RL (srl_rl)
  sample_reuse: 16         # appendix K, applied to the fixed dataset
  dataset: null            # a collection directory shared by several runs (fig6); null: <run>/collect
hydra:
  run:
    # The run directory itself, so that Hydra leaves no second directory (recipe.py).
    dir: ${first_set:${resume},${run_dir},runs/pretrain_torcs/${now:%Y-%m-%d}/${now:%H-%M-%S}}

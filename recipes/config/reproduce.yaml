# python recipes/reproduce.py experiment=<name> budget=<smoke|short|full> [seeds=N] [hydra/launcher=...]
defaults:
  - experiment: fig3       # recipes/config/experiment/<name>.yaml
  - budget: short          # passed to every run as budget=<name>; part of the folder name
  - tracks: procedural     # the recipes' simulator and track pool (tracks/<name>.yaml); torcs: real TORCS
  - _self_

seeds: 2                   # §IV: "two trials per training track" (8 train, 24 test runs a variant)
results_root: results      # runs go to <results_root>/<experiment>-<budget>/<variant>/<track>/seed<N>
variants: null             # a list of the experiment's variants to run only those; null: all
track_set: ${hydra:runtime.choices.tracks}  # the tracks choice, by name (set tracks=<name>, not this)
modalities: null           # e.g. [track,car]: every run's env.modalities; null: the recipes' three
train_tracks: null         # a list of the pool's tracks to train on only those; null: all four
stop_by: null              # HH:MM or YYYY-MM-DDTHH:MM (local): start no run that would end after it
run_minutes: null          # with stop_by: the longest a run of this launch takes, in minutes
run_id: null               # set by reproduce for each job it launches: the run that job makes

hydra:
  job:
    chdir: false
  run:
    dir: ${results_root}/launches/${experiment.name}-${track_set}-${hydra:runtime.choices.budget}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:                   # each job's log: launches/<date_time>/<job number>/
    dir: ${hydra.run.dir}
    subdir: ${hydra.job.num}

experiment: fig3
figure: fig3
budget: 40k
seeds: 5
modalities:
- track
- car
track_set: torcs
coefs_table:
  name: torcs_track_car
  sha256: 6957097e806260ee
compare:
- - sim
  - rl
- - alt
  - rl
- - alt_noqfix
  - rl
- - alt
  - sim
- - alt
  - alt_noqfix
variants:
- rl
- sim
- alt
- alt_noqfix
runs:
- variant: rl
  train_track: e-track-2
  seed: 0
  dir: rl/e-track-2/seed0
- variant: rl
  train_track: e-track-3
  seed: 0
  dir: rl/e-track-3/seed0
- variant: rl
  train_track: e-track-4
  seed: 0
  dir: rl/e-track-4/seed0
- variant: rl
  train_track: g-track-1
  seed: 0
  dir: rl/g-track-1/seed0
- variant: rl
  train_track: e-track-2
  seed: 1
  dir: rl/e-track-2/seed1
- variant: rl
  train_track: e-track-3
  seed: 1
  dir: rl/e-track-3/seed1
- variant: rl
  train_track: e-track-4
  seed: 1
  dir: rl/e-track-4/seed1
- variant: rl
  train_track: g-track-1
  seed: 1
  dir: rl/g-track-1/seed1
- variant: rl
  train_track: e-track-2
  seed: 2
  dir: rl/e-track-2/seed2
- variant: rl
  train_track: e-track-3
  seed: 2
  dir: rl/e-track-3/seed2
- variant: rl
  train_track: e-track-4
  seed: 2
  dir: rl/e-track-4/seed2
- variant: rl
  train_track: g-track-1
  seed: 2
  dir: rl/g-track-1/seed2
- variant: rl
  train_track: e-track-2
  seed: 3
  dir: rl/e-track-2/seed3
- variant: rl
  train_track: e-track-3
  seed: 3
  dir: rl/e-track-3/seed3
- variant: rl
  train_track: e-track-4
  seed: 3
  dir: rl/e-track-4/seed3
- variant: rl
  train_track: g-track-1
  seed: 3
  dir: rl/g-track-1/seed3
- variant: rl
  train_track: e-track-2
  seed: 4
  dir: rl/e-track-2/seed4
- variant: rl
  train_track: e-track-3
  seed: 4
  dir: rl/e-track-3/seed4
- variant: rl
  train_track: e-track-4
  seed: 4
  dir: rl/e-track-4/seed4
- variant: rl
  train_track: g-track-1
  seed: 4
  dir: rl/g-track-1/seed4
- variant: sim
  train_track: e-track-2
  seed: 0
  dir: sim/e-track-2/seed0
- variant: sim
  train_track: e-track-3
  seed: 0
  dir: sim/e-track-3/seed0
- variant: sim
  train_track: e-track-4
  seed: 0
  dir: sim/e-track-4/seed0
- variant: sim
  train_track: g-track-1
  seed: 0
  dir: sim/g-track-1/seed0
- variant: sim
  train_track: e-track-2
  seed: 1
  dir: sim/e-track-2/seed1
- variant: sim
  train_track: e-track-3
  seed: 1
  dir: sim/e-track-3/seed1
- variant: sim
  train_track: e-track-4
  seed: 1
  dir: sim/e-track-4/seed1
- variant: sim
  train_track: g-track-1
  seed: 1
  dir: sim/g-track-1/seed1
- variant: sim
  train_track: e-track-2
  seed: 2
  dir: sim/e-track-2/seed2
- variant: sim
  train_track: e-track-3
  seed: 2
  dir: sim/e-track-3/seed2
- variant: sim
  train_track: e-track-4
  seed: 2
  dir: sim/e-track-4/seed2
- variant: sim
  train_track: g-track-1
  seed: 2
  dir: sim/g-track-1/seed2
- variant: sim
  train_track: e-track-2
  seed: 3
  dir: sim/e-track-2/seed3
- variant: sim
  train_track: e-track-3
  seed: 3
  dir: sim/e-track-3/seed3
- variant: sim
  train_track: e-track-4
  seed: 3
  dir: sim/e-track-4/seed3
- variant: sim
  train_track: g-track-1
  seed: 3
  dir: sim/g-track-1/seed3
- variant: sim
  train_track: e-track-2
  seed: 4
  dir: sim/e-track-2/seed4
- variant: sim
  train_track: e-track-3
  seed: 4
  dir: sim/e-track-3/seed4
- variant: sim
  train_track: e-track-4
  seed: 4
  dir: sim/e-track-4/seed4
- variant: sim
  train_track: g-track-1
  seed: 4
  dir: sim/g-track-1/seed4
- variant: alt
  train_track: e-track-2
  seed: 0
  dir: alt/e-track-2/seed0
- variant: alt
  train_track: e-track-3
  seed: 0
  dir: alt/e-track-3/seed0
- variant: alt
  train_track: e-track-4
  seed: 0
  dir: alt/e-track-4/seed0
- variant: alt
  train_track: g-track-1
  seed: 0
  dir: alt/g-track-1/seed0
- variant: alt
  train_track: e-track-2
  seed: 1
  dir: alt/e-track-2/seed1
- variant: alt
  train_track: e-track-3
  seed: 1
  dir: alt/e-track-3/seed1
- variant: alt
  train_track: e-track-4
  seed: 1
  dir: alt/e-track-4/seed1
- variant: alt
  train_track: g-track-1
  seed: 1
  dir: alt/g-track-1/seed1
- variant: alt
  train_track: e-track-2
  seed: 2
  dir: alt/e-track-2/seed2
- variant: alt
  train_track: e-track-3
  seed: 2
  dir: alt/e-track-3/seed2
- variant: alt
  train_track: e-track-4
  seed: 2
  dir: alt/e-track-4/seed2
- variant: alt
  train_track: g-track-1
  seed: 2
  dir: alt/g-track-1/seed2
- variant: alt
  train_track: e-track-2
  seed: 3
  dir: alt/e-track-2/seed3
- variant: alt
  train_track: e-track-3
  seed: 3
  dir: alt/e-track-3/seed3
- variant: alt
  train_track: e-track-4
  seed: 3
  dir: alt/e-track-4/seed3
- variant: alt
  train_track: g-track-1
  seed: 3
  dir: alt/g-track-1/seed3
- variant: alt
  train_track: e-track-2
  seed: 4
  dir: alt/e-track-2/seed4
- variant: alt
  train_track: e-track-3
  seed: 4
  dir: alt/e-track-3/seed4
- variant: alt
  train_track: e-track-4
  seed: 4
  dir: alt/e-track-4/seed4
- variant: alt
  train_track: g-track-1
  seed: 4
  dir: alt/g-track-1/seed4
- variant: alt_noqfix
  train_track: e-track-2
  seed: 0
  dir: alt_noqfix/e-track-2/seed0
- variant: alt_noqfix
  train_track: e-track-3
  seed: 0
  dir: alt_noqfix/e-track-3/seed0
- variant: alt_noqfix
  train_track: e-track-4
  seed: 0
  dir: alt_noqfix/e-track-4/seed0
- variant: alt_noqfix
  train_track: g-track-1
  seed: 0
  dir: alt_noqfix/g-track-1/seed0
- variant: alt_noqfix
  train_track: e-track-2
  seed: 1
  dir: alt_noqfix/e-track-2/seed1
- variant: alt_noqfix
  train_track: e-track-3
  seed: 1
  dir: alt_noqfix/e-track-3/seed1
- variant: alt_noqfix
  train_track: e-track-4
  seed: 1
  dir: alt_noqfix/e-track-4/seed1
- variant: alt_noqfix
  train_track: g-track-1
  seed: 1
  dir: alt_noqfix/g-track-1/seed1
- variant: alt_noqfix
  train_track: e-track-2
  seed: 2
  dir: alt_noqfix/e-track-2/seed2
- variant: alt_noqfix
  train_track: e-track-3
  seed: 2
  dir: alt_noqfix/e-track-3/seed2
- variant: alt_noqfix
  train_track: e-track-4
  seed: 2
  dir: alt_noqfix/e-track-4/seed2
- variant: alt_noqfix
  train_track: g-track-1
  seed: 2
  dir: alt_noqfix/g-track-1/seed2
- variant: alt_noqfix
  train_track: e-track-2
  seed: 3
  dir: alt_noqfix/e-track-2/seed3
- variant: alt_noqfix
  train_track: e-track-3
  seed: 3
  dir: alt_noqfix/e-track-3/seed3
- variant: alt_noqfix
  train_track: e-track-4
  seed: 3
  dir: alt_noqfix/e-track-4/seed3
- variant: alt_noqfix
  train_track: g-track-1
  seed: 3
  dir: alt_noqfix/g-track-1/seed3
- variant: alt_noqfix
  train_track: e-track-2
  seed: 4
  dir: alt_noqfix/e-track-2/seed4
- variant: alt_noqfix
  train_track: e-track-3
  seed: 4
  dir: alt_noqfix/e-track-3/seed4
- variant: alt_noqfix
  train_track: e-track-4
  seed: 4
  dir: alt_noqfix/e-track-4/seed4
- variant: alt_noqfix
  train_track: g-track-1
  seed: 4
  dir: alt_noqfix/g-track-1/seed4

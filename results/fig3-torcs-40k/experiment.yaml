experiment: fig3
figure: fig3
budget: 40k
seeds: 1
modalities:
- track
- car
compare:
- - sim
  - rl
- - alt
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
  train_track: g-track-1
  seed: 0
  dir: rl/g-track-1/seed0
- variant: sim
  train_track: g-track-1
  seed: 0
  dir: sim/g-track-1/seed0
- variant: alt
  train_track: e-track-2
  seed: 0
  dir: alt/e-track-2/seed0
- variant: alt
  train_track: g-track-1
  seed: 0
  dir: alt/g-track-1/seed0
- variant: alt_noqfix
  train_track: g-track-1
  seed: 0
  dir: alt_noqfix/g-track-1/seed0

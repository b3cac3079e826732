experiment: fig3
figure: fig3
budget: short
seeds: 4
modalities: null
track_set: procedural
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
  train_track: track1
  seed: 0
  dir: rl/track1/seed0
- variant: rl
  train_track: track2
  seed: 0
  dir: rl/track2/seed0
- variant: rl
  train_track: track3
  seed: 0
  dir: rl/track3/seed0
- variant: rl
  train_track: track4
  seed: 0
  dir: rl/track4/seed0
- variant: rl
  train_track: track1
  seed: 1
  dir: rl/track1/seed1
- variant: rl
  train_track: track2
  seed: 1
  dir: rl/track2/seed1
- variant: rl
  train_track: track3
  seed: 1
  dir: rl/track3/seed1
- variant: rl
  train_track: track4
  seed: 1
  dir: rl/track4/seed1
- variant: rl
  train_track: track1
  seed: 2
  dir: rl/track1/seed2
- variant: rl
  train_track: track2
  seed: 2
  dir: rl/track2/seed2
- variant: rl
  train_track: track3
  seed: 2
  dir: rl/track3/seed2
- variant: rl
  train_track: track4
  seed: 2
  dir: rl/track4/seed2
- variant: rl
  train_track: track1
  seed: 3
  dir: rl/track1/seed3
- variant: rl
  train_track: track2
  seed: 3
  dir: rl/track2/seed3
- variant: sim
  train_track: track1
  seed: 0
  dir: sim/track1/seed0
- variant: sim
  train_track: track2
  seed: 0
  dir: sim/track2/seed0
- variant: sim
  train_track: track3
  seed: 0
  dir: sim/track3/seed0
- variant: sim
  train_track: track4
  seed: 0
  dir: sim/track4/seed0
- variant: sim
  train_track: track1
  seed: 1
  dir: sim/track1/seed1
- variant: sim
  train_track: track2
  seed: 1
  dir: sim/track2/seed1
- variant: sim
  train_track: track3
  seed: 1
  dir: sim/track3/seed1
- variant: sim
  train_track: track4
  seed: 1
  dir: sim/track4/seed1
- variant: sim
  train_track: track1
  seed: 2
  dir: sim/track1/seed2
- variant: sim
  train_track: track2
  seed: 2
  dir: sim/track2/seed2
- variant: alt
  train_track: track1
  seed: 0
  dir: alt/track1/seed0
- variant: alt
  train_track: track2
  seed: 0
  dir: alt/track2/seed0
- variant: alt
  train_track: track3
  seed: 0
  dir: alt/track3/seed0
- variant: alt
  train_track: track4
  seed: 0
  dir: alt/track4/seed0
- variant: alt
  train_track: track1
  seed: 1
  dir: alt/track1/seed1
- variant: alt
  train_track: track2
  seed: 1
  dir: alt/track2/seed1
- variant: alt
  train_track: track3
  seed: 1
  dir: alt/track3/seed1
- variant: alt
  train_track: track4
  seed: 1
  dir: alt/track4/seed1
- variant: alt_noqfix
  train_track: track1
  seed: 0
  dir: alt_noqfix/track1/seed0
- variant: alt_noqfix
  train_track: track2
  seed: 0
  dir: alt_noqfix/track2/seed0
- variant: alt_noqfix
  train_track: track3
  seed: 0
  dir: alt_noqfix/track3/seed0
- variant: alt_noqfix
  train_track: track4
  seed: 0
  dir: alt_noqfix/track4/seed0
- variant: alt_noqfix
  train_track: track1
  seed: 1
  dir: alt_noqfix/track1/seed1
- variant: alt_noqfix
  train_track: track2
  seed: 1
  dir: alt_noqfix/track2/seed1
- variant: alt_noqfix
  train_track: track3
  seed: 1
  dir: alt_noqfix/track3/seed1
- variant: alt_noqfix
  train_track: track4
  seed: 1
  dir: alt_noqfix/track4/seed1

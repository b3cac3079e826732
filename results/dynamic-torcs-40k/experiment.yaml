experiment: dynamic
figure: dynamic
budget: 40k
seeds: 2
modalities:
- track
- car
track_set: torcs
coefs_table:
  name: torcs_track_car
  sha256: 6957097e806260ee
compare:
- - sim_dynamic
  - sim
- - alt_dynamic
  - alt
claims:
- claim: dynamic scaling matches or beats the once-chosen table on the training tracks
  expect:
  - sim_dynamic > sim on train
  - alt_dynamic > alt on train
- claim: dynamic scaling matches or beats the once-chosen table on the test tracks
  expect:
  - sim_dynamic > sim on test
  - alt_dynamic > alt on test
variants:
- sim_dynamic
- alt_dynamic
- sim
- alt
runs:
- variant: sim_dynamic
  train_track: e-track-2
  seed: 0
  dir: sim_dynamic/e-track-2/seed0
- variant: sim_dynamic
  train_track: e-track-3
  seed: 0
  dir: sim_dynamic/e-track-3/seed0
- variant: sim_dynamic
  train_track: e-track-4
  seed: 0
  dir: sim_dynamic/e-track-4/seed0
- variant: sim_dynamic
  train_track: g-track-1
  seed: 0
  dir: sim_dynamic/g-track-1/seed0
- variant: sim_dynamic
  train_track: e-track-2
  seed: 1
  dir: sim_dynamic/e-track-2/seed1
- variant: sim_dynamic
  train_track: e-track-3
  seed: 1
  dir: sim_dynamic/e-track-3/seed1
- variant: sim_dynamic
  train_track: e-track-4
  seed: 1
  dir: sim_dynamic/e-track-4/seed1
- variant: sim_dynamic
  train_track: g-track-1
  seed: 1
  dir: sim_dynamic/g-track-1/seed1
- variant: alt_dynamic
  train_track: e-track-2
  seed: 0
  dir: alt_dynamic/e-track-2/seed0
- variant: alt_dynamic
  train_track: e-track-3
  seed: 0
  dir: alt_dynamic/e-track-3/seed0
- variant: alt_dynamic
  train_track: e-track-4
  seed: 0
  dir: alt_dynamic/e-track-4/seed0
- variant: alt_dynamic
  train_track: g-track-1
  seed: 0
  dir: alt_dynamic/g-track-1/seed0
- variant: alt_dynamic
  train_track: e-track-2
  seed: 1
  dir: alt_dynamic/e-track-2/seed1
- variant: alt_dynamic
  train_track: e-track-3
  seed: 1
  dir: alt_dynamic/e-track-3/seed1
- variant: alt_dynamic
  train_track: e-track-4
  seed: 1
  dir: alt_dynamic/e-track-4/seed1
- variant: alt_dynamic
  train_track: g-track-1
  seed: 1
  dir: alt_dynamic/g-track-1/seed1
- variant: sim
  train_track: e-track-2
  seed: 0
  dir: ../fig3-torcs-40k/sim/e-track-2/seed0
- variant: sim
  train_track: e-track-3
  seed: 0
  dir: ../fig3-torcs-40k/sim/e-track-3/seed0
- variant: sim
  train_track: e-track-4
  seed: 0
  dir: ../fig3-torcs-40k/sim/e-track-4/seed0
- variant: sim
  train_track: g-track-1
  seed: 0
  dir: ../fig3-torcs-40k/sim/g-track-1/seed0
- variant: sim
  train_track: e-track-2
  seed: 1
  dir: ../fig3-torcs-40k/sim/e-track-2/seed1
- variant: sim
  train_track: e-track-3
  seed: 1
  dir: ../fig3-torcs-40k/sim/e-track-3/seed1
- variant: sim
  train_track: e-track-4
  seed: 1
  dir: ../fig3-torcs-40k/sim/e-track-4/seed1
- variant: sim
  train_track: g-track-1
  seed: 1
  dir: ../fig3-torcs-40k/sim/g-track-1/seed1
- variant: alt
  train_track: e-track-2
  seed: 0
  dir: ../fig3-torcs-40k/alt/e-track-2/seed0
- variant: alt
  train_track: e-track-3
  seed: 0
  dir: ../fig3-torcs-40k/alt/e-track-3/seed0
- variant: alt
  train_track: e-track-4
  seed: 0
  dir: ../fig3-torcs-40k/alt/e-track-4/seed0
- variant: alt
  train_track: g-track-1
  seed: 0
  dir: ../fig3-torcs-40k/alt/g-track-1/seed0
- variant: alt
  train_track: e-track-2
  seed: 1
  dir: ../fig3-torcs-40k/alt/e-track-2/seed1
- variant: alt
  train_track: e-track-3
  seed: 1
  dir: ../fig3-torcs-40k/alt/e-track-3/seed1
- variant: alt
  train_track: e-track-4
  seed: 1
  dir: ../fig3-torcs-40k/alt/e-track-4/seed1
- variant: alt
  train_track: g-track-1
  seed: 1
  dir: ../fig3-torcs-40k/alt/g-track-1/seed1

experiment: fig4
figure: fig4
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
- - rl_k32
  - rl
- - rl
  - rl_k8
- - alt_k32
  - alt
- - alt
  - alt_k8
- - alt_k32
  - rl_k32
claims:
- claim: there is little to be gained from increasing the sample reuse beyond 16
  expect_no_gain:
  - rl_k32 > rl on train
  - alt_k32 > alt on train
  - rl_k32 > rl on test
  - alt_k32 > alt on test
claims_by: paper
variants:
- rl_k8
- rl
- rl_k32
- alt_k8
- alt
- alt_k32
runs:
- variant: rl_k8
  train_track: e-track-2
  seed: 0
  dir: rl_k8/e-track-2/seed0
- variant: rl_k8
  train_track: e-track-3
  seed: 0
  dir: rl_k8/e-track-3/seed0
- variant: rl_k8
  train_track: e-track-4
  seed: 0
  dir: rl_k8/e-track-4/seed0
- variant: rl_k8
  train_track: g-track-1
  seed: 0
  dir: rl_k8/g-track-1/seed0
- variant: rl_k8
  train_track: e-track-2
  seed: 1
  dir: rl_k8/e-track-2/seed1
- variant: rl_k8
  train_track: e-track-3
  seed: 1
  dir: rl_k8/e-track-3/seed1
- variant: rl_k8
  train_track: e-track-4
  seed: 1
  dir: rl_k8/e-track-4/seed1
- variant: rl_k8
  train_track: g-track-1
  seed: 1
  dir: rl_k8/g-track-1/seed1
- variant: rl
  train_track: e-track-2
  seed: 0
  dir: ../fig3-torcs-40k/rl/e-track-2/seed0
- variant: rl
  train_track: e-track-3
  seed: 0
  dir: ../fig3-torcs-40k/rl/e-track-3/seed0
- variant: rl
  train_track: e-track-4
  seed: 0
  dir: ../fig3-torcs-40k/rl/e-track-4/seed0
- variant: rl
  train_track: g-track-1
  seed: 0
  dir: ../fig3-torcs-40k/rl/g-track-1/seed0
- variant: rl
  train_track: e-track-2
  seed: 1
  dir: ../fig3-torcs-40k/rl/e-track-2/seed1
- variant: rl
  train_track: e-track-3
  seed: 1
  dir: ../fig3-torcs-40k/rl/e-track-3/seed1
- variant: rl
  train_track: e-track-4
  seed: 1
  dir: ../fig3-torcs-40k/rl/e-track-4/seed1
- variant: rl
  train_track: g-track-1
  seed: 1
  dir: ../fig3-torcs-40k/rl/g-track-1/seed1
- variant: rl_k32
  train_track: e-track-2
  seed: 0
  dir: rl_k32/e-track-2/seed0
- variant: rl_k32
  train_track: e-track-3
  seed: 0
  dir: rl_k32/e-track-3/seed0
- variant: rl_k32
  train_track: e-track-4
  seed: 0
  dir: rl_k32/e-track-4/seed0
- variant: rl_k32
  train_track: g-track-1
  seed: 0
  dir: rl_k32/g-track-1/seed0
- variant: rl_k32
  train_track: e-track-2
  seed: 1
  dir: rl_k32/e-track-2/seed1
- variant: rl_k32
  train_track: e-track-3
  seed: 1
  dir: rl_k32/e-track-3/seed1
- variant: rl_k32
  train_track: e-track-4
  seed: 1
  dir: rl_k32/e-track-4/seed1
- variant: rl_k32
  train_track: g-track-1
  seed: 1
  dir: rl_k32/g-track-1/seed1
- variant: alt_k8
  train_track: e-track-2
  seed: 0
  dir: alt_k8/e-track-2/seed0
- variant: alt_k8
  train_track: e-track-3
  seed: 0
  dir: alt_k8/e-track-3/seed0
- variant: alt_k8
  train_track: e-track-4
  seed: 0
  dir: alt_k8/e-track-4/seed0
- variant: alt_k8
  train_track: g-track-1
  seed: 0
  dir: alt_k8/g-track-1/seed0
- variant: alt_k8
  train_track: e-track-2
  seed: 1
  dir: alt_k8/e-track-2/seed1
- variant: alt_k8
  train_track: e-track-3
  seed: 1
  dir: alt_k8/e-track-3/seed1
- variant: alt_k8
  train_track: e-track-4
  seed: 1
  dir: alt_k8/e-track-4/seed1
- variant: alt_k8
  train_track: g-track-1
  seed: 1
  dir: alt_k8/g-track-1/seed1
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
- variant: alt_k32
  train_track: e-track-2
  seed: 0
  dir: alt_k32/e-track-2/seed0
- variant: alt_k32
  train_track: e-track-3
  seed: 0
  dir: alt_k32/e-track-3/seed0
- variant: alt_k32
  train_track: e-track-4
  seed: 0
  dir: alt_k32/e-track-4/seed0
- variant: alt_k32
  train_track: g-track-1
  seed: 0
  dir: alt_k32/g-track-1/seed0
- variant: alt_k32
  train_track: e-track-2
  seed: 1
  dir: alt_k32/e-track-2/seed1
- variant: alt_k32
  train_track: e-track-3
  seed: 1
  dir: alt_k32/e-track-3/seed1
- variant: alt_k32
  train_track: e-track-4
  seed: 1
  dir: alt_k32/e-track-4/seed1
- variant: alt_k32
  train_track: g-track-1
  seed: 1
  dir: alt_k32/g-track-1/seed1

experiment: fig5
figure: fig5
budget: 40k
seeds: 3
modalities:
- track
- car
track_set: torcs
coefs_table:
  name: torcs_track_car
  sha256: 6957097e806260ee
compare:
- - alt
  - alt_no_temporal
- - alt_no_temporal
  - rl
- - alt
  - rl
- - alt
  - alt_no_dynamics
- - alt
  - alt_no_slowness_diversity
claims:
- claim: the (inverse) dynamics loss is what slows learning on the training track
  expect:
  - alt_no_dynamics > alt on speed
- claim: leaving out the (inverse) dynamics loss drops generalisation
  expect:
  - alt > alt_no_dynamics on test
- claim: leaving out slowness and diversity drops generalisation
  expect:
  - alt > alt_no_slowness_diversity on test
- claim: without the temporal losses generalisation falls to rl's level
  expect:
  - alt > alt_no_temporal on test
variants:
- alt_no_autoencoding
- alt_no_reward_prediction
- alt_no_slowness_diversity
- alt_no_dynamics
- alt_no_temporal
- alt
- rl
runs:
- variant: alt_no_autoencoding
  train_track: e-track-2
  seed: 0
  dir: alt_no_autoencoding/e-track-2/seed0
- variant: alt_no_autoencoding
  train_track: e-track-3
  seed: 0
  dir: alt_no_autoencoding/e-track-3/seed0
- variant: alt_no_autoencoding
  train_track: e-track-4
  seed: 0
  dir: alt_no_autoencoding/e-track-4/seed0
- variant: alt_no_autoencoding
  train_track: g-track-1
  seed: 0
  dir: alt_no_autoencoding/g-track-1/seed0
- variant: alt_no_autoencoding
  train_track: e-track-2
  seed: 1
  dir: alt_no_autoencoding/e-track-2/seed1
- variant: alt_no_autoencoding
  train_track: e-track-3
  seed: 1
  dir: alt_no_autoencoding/e-track-3/seed1
- variant: alt_no_autoencoding
  train_track: e-track-4
  seed: 1
  dir: alt_no_autoencoding/e-track-4/seed1
- variant: alt_no_autoencoding
  train_track: g-track-1
  seed: 1
  dir: alt_no_autoencoding/g-track-1/seed1
- variant: alt_no_autoencoding
  train_track: e-track-2
  seed: 2
  dir: alt_no_autoencoding/e-track-2/seed2
- variant: alt_no_autoencoding
  train_track: e-track-3
  seed: 2
  dir: alt_no_autoencoding/e-track-3/seed2
- variant: alt_no_autoencoding
  train_track: e-track-4
  seed: 2
  dir: alt_no_autoencoding/e-track-4/seed2
- variant: alt_no_autoencoding
  train_track: g-track-1
  seed: 2
  dir: alt_no_autoencoding/g-track-1/seed2
- variant: alt_no_reward_prediction
  train_track: e-track-2
  seed: 0
  dir: alt_no_reward_prediction/e-track-2/seed0
- variant: alt_no_reward_prediction
  train_track: e-track-3
  seed: 0
  dir: alt_no_reward_prediction/e-track-3/seed0
- variant: alt_no_reward_prediction
  train_track: e-track-4
  seed: 0
  dir: alt_no_reward_prediction/e-track-4/seed0
- variant: alt_no_reward_prediction
  train_track: g-track-1
  seed: 0
  dir: alt_no_reward_prediction/g-track-1/seed0
- variant: alt_no_reward_prediction
  train_track: e-track-2
  seed: 1
  dir: alt_no_reward_prediction/e-track-2/seed1
- variant: alt_no_reward_prediction
  train_track: e-track-3
  seed: 1
  dir: alt_no_reward_prediction/e-track-3/seed1
- variant: alt_no_reward_prediction
  train_track: e-track-4
  seed: 1
  dir: alt_no_reward_prediction/e-track-4/seed1
- variant: alt_no_reward_prediction
  train_track: g-track-1
  seed: 1
  dir: alt_no_reward_prediction/g-track-1/seed1
- variant: alt_no_reward_prediction
  train_track: e-track-2
  seed: 2
  dir: alt_no_reward_prediction/e-track-2/seed2
- variant: alt_no_reward_prediction
  train_track: e-track-3
  seed: 2
  dir: alt_no_reward_prediction/e-track-3/seed2
- variant: alt_no_reward_prediction
  train_track: e-track-4
  seed: 2
  dir: alt_no_reward_prediction/e-track-4/seed2
- variant: alt_no_reward_prediction
  train_track: g-track-1
  seed: 2
  dir: alt_no_reward_prediction/g-track-1/seed2
- variant: alt_no_slowness_diversity
  train_track: e-track-2
  seed: 0
  dir: alt_no_slowness_diversity/e-track-2/seed0
- variant: alt_no_slowness_diversity
  train_track: e-track-3
  seed: 0
  dir: alt_no_slowness_diversity/e-track-3/seed0
- variant: alt_no_slowness_diversity
  train_track: e-track-4
  seed: 0
  dir: alt_no_slowness_diversity/e-track-4/seed0
- variant: alt_no_slowness_diversity
  train_track: g-track-1
  seed: 0
  dir: alt_no_slowness_diversity/g-track-1/seed0
- variant: alt_no_slowness_diversity
  train_track: e-track-2
  seed: 1
  dir: alt_no_slowness_diversity/e-track-2/seed1
- variant: alt_no_slowness_diversity
  train_track: e-track-3
  seed: 1
  dir: alt_no_slowness_diversity/e-track-3/seed1
- variant: alt_no_slowness_diversity
  train_track: e-track-4
  seed: 1
  dir: alt_no_slowness_diversity/e-track-4/seed1
- variant: alt_no_slowness_diversity
  train_track: g-track-1
  seed: 1
  dir: alt_no_slowness_diversity/g-track-1/seed1
- variant: alt_no_slowness_diversity
  train_track: e-track-2
  seed: 2
  dir: alt_no_slowness_diversity/e-track-2/seed2
- variant: alt_no_slowness_diversity
  train_track: e-track-3
  seed: 2
  dir: alt_no_slowness_diversity/e-track-3/seed2
- variant: alt_no_slowness_diversity
  train_track: e-track-4
  seed: 2
  dir: alt_no_slowness_diversity/e-track-4/seed2
- variant: alt_no_slowness_diversity
  train_track: g-track-1
  seed: 2
  dir: alt_no_slowness_diversity/g-track-1/seed2
- variant: alt_no_dynamics
  train_track: e-track-2
  seed: 0
  dir: alt_no_dynamics/e-track-2/seed0
- variant: alt_no_dynamics
  train_track: e-track-3
  seed: 0
  dir: alt_no_dynamics/e-track-3/seed0
- variant: alt_no_dynamics
  train_track: e-track-4
  seed: 0
  dir: alt_no_dynamics/e-track-4/seed0
- variant: alt_no_dynamics
  train_track: g-track-1
  seed: 0
  dir: alt_no_dynamics/g-track-1/seed0
- variant: alt_no_dynamics
  train_track: e-track-2
  seed: 1
  dir: alt_no_dynamics/e-track-2/seed1
- variant: alt_no_dynamics
  train_track: e-track-3
  seed: 1
  dir: alt_no_dynamics/e-track-3/seed1
- variant: alt_no_dynamics
  train_track: e-track-4
  seed: 1
  dir: alt_no_dynamics/e-track-4/seed1
- variant: alt_no_dynamics
  train_track: g-track-1
  seed: 1
  dir: alt_no_dynamics/g-track-1/seed1
- variant: alt_no_dynamics
  train_track: e-track-2
  seed: 2
  dir: alt_no_dynamics/e-track-2/seed2
- variant: alt_no_dynamics
  train_track: e-track-3
  seed: 2
  dir: alt_no_dynamics/e-track-3/seed2
- variant: alt_no_dynamics
  train_track: e-track-4
  seed: 2
  dir: alt_no_dynamics/e-track-4/seed2
- variant: alt_no_dynamics
  train_track: g-track-1
  seed: 2
  dir: alt_no_dynamics/g-track-1/seed2
- variant: alt_no_temporal
  train_track: e-track-2
  seed: 0
  dir: alt_no_temporal/e-track-2/seed0
- variant: alt_no_temporal
  train_track: e-track-3
  seed: 0
  dir: alt_no_temporal/e-track-3/seed0
- variant: alt_no_temporal
  train_track: e-track-4
  seed: 0
  dir: alt_no_temporal/e-track-4/seed0
- variant: alt_no_temporal
  train_track: g-track-1
  seed: 0
  dir: alt_no_temporal/g-track-1/seed0
- variant: alt_no_temporal
  train_track: e-track-2
  seed: 1
  dir: alt_no_temporal/e-track-2/seed1
- variant: alt_no_temporal
  train_track: e-track-3
  seed: 1
  dir: alt_no_temporal/e-track-3/seed1
- variant: alt_no_temporal
  train_track: e-track-4
  seed: 1
  dir: alt_no_temporal/e-track-4/seed1
- variant: alt_no_temporal
  train_track: g-track-1
  seed: 1
  dir: alt_no_temporal/g-track-1/seed1
- variant: alt_no_temporal
  train_track: e-track-2
  seed: 2
  dir: alt_no_temporal/e-track-2/seed2
- variant: alt_no_temporal
  train_track: e-track-3
  seed: 2
  dir: alt_no_temporal/e-track-3/seed2
- variant: alt_no_temporal
  train_track: e-track-4
  seed: 2
  dir: alt_no_temporal/e-track-4/seed2
- variant: alt_no_temporal
  train_track: g-track-1
  seed: 2
  dir: alt_no_temporal/g-track-1/seed2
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
- variant: alt
  train_track: e-track-2
  seed: 2
  dir: ../fig3-torcs-40k/alt/e-track-2/seed2
- variant: alt
  train_track: e-track-3
  seed: 2
  dir: ../fig3-torcs-40k/alt/e-track-3/seed2
- variant: alt
  train_track: e-track-4
  seed: 2
  dir: ../fig3-torcs-40k/alt/e-track-4/seed2
- variant: alt
  train_track: g-track-1
  seed: 2
  dir: ../fig3-torcs-40k/alt/g-track-1/seed2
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
- variant: rl
  train_track: e-track-2
  seed: 2
  dir: ../fig3-torcs-40k/rl/e-track-2/seed2
- variant: rl
  train_track: e-track-3
  seed: 2
  dir: ../fig3-torcs-40k/rl/e-track-3/seed2
- variant: rl
  train_track: e-track-4
  seed: 2
  dir: ../fig3-torcs-40k/rl/e-track-4/seed2
- variant: rl
  train_track: g-track-1
  seed: 2
  dir: ../fig3-torcs-40k/rl/g-track-1/seed2

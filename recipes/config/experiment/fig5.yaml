# Fig. 5 (§V "Individual SRL losses"): alt with each SRL loss turned off in turn; "no temporal"
# drops slowness, diversity and both dynamics losses. alt and rl (fig3's runs) for comparison.
# Each ablation names the terms it leaves out: a run trains the paper's terms its sensors
# observe, less those (without the camera the auto-encoder is autoencoding_track alone), and
# its config.yaml lists exactly the terms it trained.
name: fig5
figure: fig5
coefs: setting
variants:
  alt_no_autoencoding:
    recipe: alt_torcs
    without: [autoencoding_pixels, autoencoding_track]
  alt_no_reward_prediction:
    recipe: alt_torcs
    without: [reward_prediction]
  alt_no_slowness_diversity:
    recipe: alt_torcs
    without: [slowness, diversity]
  alt_no_dynamics:
    recipe: alt_torcs
    without: [inverse_dynamics, forward_dynamics]
  alt_no_temporal:
    recipe: alt_torcs
    without: [slowness, diversity, inverse_dynamics, forward_dynamics]
  alt: {from: fig3}
  rl: {from: fig3}
compare: [[alt, alt_no_temporal], [alt_no_temporal, rl], [alt, rl], [alt, alt_no_dynamics],
          [alt, alt_no_slowness_diversity]]
# The paper's statements on Fig. 5 (§V "Individual SRL losses"); see fig3.yaml for the checks.
claims:
  - claim: "the (inverse) dynamics loss is what slows learning on the training track"
    expect: [alt_no_dynamics > alt on speed]
  - claim: "leaving out the (inverse) dynamics loss drops generalisation"
    expect: [alt > alt_no_dynamics on test]
  - claim: "leaving out slowness and diversity drops generalisation"
    expect: [alt > alt_no_slowness_diversity on test]
  - claim: "without the temporal losses generalisation falls to rl's level"
    expect: [alt > alt_no_temporal on test]

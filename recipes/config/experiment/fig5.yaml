# Fig. 5 (§V "Individual SRL losses"): alt with each SRL loss turned off in turn; "no temporal"
# drops slowness, diversity and both dynamics losses. alt and rl (fig3's runs) for comparison.
name: fig5
figure: fig5
coefs: setting
variants:
  alt_no_autoencoding:
    recipe: alt_torcs
    overrides: ["srl.terms=[reward_prediction,slowness,diversity,inverse_dynamics,forward_dynamics]"]
  alt_no_reward_prediction:
    recipe: alt_torcs
    overrides: ["srl.terms=[autoencoding_pixels,autoencoding_track,slowness,diversity,inverse_dynamics,forward_dynamics]"]
  alt_no_slowness_diversity:
    recipe: alt_torcs
    overrides: ["srl.terms=[autoencoding_pixels,autoencoding_track,reward_prediction,inverse_dynamics,forward_dynamics]"]
  alt_no_dynamics:
    recipe: alt_torcs
    overrides: ["srl.terms=[autoencoding_pixels,autoencoding_track,reward_prediction,slowness,diversity]"]
  alt_no_temporal:
    recipe: alt_torcs
    overrides: ["srl.terms=[autoencoding_pixels,autoencoding_track,reward_prediction]"]
  alt: {from: fig3}
  rl: {from: fig3}
compare: [[alt, alt_no_temporal], [alt_no_temporal, rl], [alt, rl]]

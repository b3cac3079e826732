# Ours, not the paper's: the augmentation-only baseline of Li et al. (2022, "Does
# self-supervised learning really improve reinforcement learning from pixels?"), who found that
# SRL losses rarely beat image augmentation alone given the same data. rl and alt with DrQ's
# random shift of the replayed pixels (up to 4 px, DrQ's pad), against fig3's rl and alt.
name: augment
figure: augment
coefs: setting
variants:
  rl_shift: {recipe: rl_torcs, overrides: [buffer.random_shift=4]}
  alt_shift: {recipe: alt_torcs, overrides: [buffer.random_shift=4]}
  rl: {from: fig3}
  alt: {from: fig3}
compare: [[rl_shift, rl], [alt, rl_shift], [alt_shift, alt]]

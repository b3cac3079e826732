# Table I (§V): the best variant per (train track, evaluation track) pair, from fig3's runs.
name: table1
figure: fig3
coefs: setting
variants:
  rl: {from: fig3}       # "from": the run of that experiment's variant, in its folder
  sim: {from: fig3}
  alt: {from: fig3}
  alt_noqfix: {from: fig3}
compare: [[sim, rl], [alt, rl], [alt, sim]]

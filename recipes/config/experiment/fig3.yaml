# Fig. 3 (§V): train and test performance of rl, sim and alt, and alt without Q-fix.
# Each variant is a recipe config plus overrides; every run of the grid is that recipe run on
# one train track (tested on the other three), with one seed, at the launch's budget.
name: fig3
figure: fig3             # the report draws <figure>.png
coefs: setting           # the c_i table of the launch's setting (recipes/config/coefs/); null: per-run auto
variants:
  rl: {recipe: rl_torcs}
  sim: {recipe: sim_torcs}
  alt: {recipe: alt_torcs}
  alt_noqfix: {recipe: alt_torcs, overrides: [srl.qfix_coef=0]}  # §V "alt without Q-fix"
# Pairs the report's finding lines compare: [better?, baseline]
compare: [[sim, rl], [alt, rl], [alt_noqfix, rl], [alt, sim], [alt, alt_noqfix]]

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
# The paper's statements (§V) the report gives a verdict on: each check is P(a > b) with its
# 95% CI ("on test": the (train, test) pairs; "on train": the train tracks; "on speed": the mean
# of the train curve over the evaluations).
claims:
  - claim: "rl alone generalises worse than with the SRL terms"
    expect: [sim > rl on test, alt > rl on test, alt_noqfix > rl on test]
  - claim: "alt with Q-fix is best on the training tracks"
    expect: [alt > rl on train, alt > sim on train, alt > alt_noqfix on train]
  - claim: "alt without Q-fix generalises best"
    expect: [alt_noqfix > rl on test, alt_noqfix > sim on test, alt_noqfix > alt on test]

# Fig. 6 (§V "Pre-training"): pre-train with the SRL objectives (srl) or with them plus RL
# (srl_rl) on one fixed dataset, "obtained by a reinforcement learning controller on a separate
# track" (the tracks group's pretrain.track), collected once and shared by every run; then
# learn on-line with the representation fixed (SR fixed: only the Q head), rl or alt.
name: fig6
figure: fig6
coefs: setting
shared_dataset: true     # one collection run, <folder>/dataset, before the grid
variants:
  srl_fixed: {recipe: pretrain_torcs, overrides: [pretrain.objective=srl, method=fixed]}
  srl_rl: {recipe: pretrain_torcs, overrides: [pretrain.objective=srl, method=rl]}
  srl_alt: {recipe: pretrain_torcs, overrides: [pretrain.objective=srl, method=alt]}
  srlrl_fixed: {recipe: pretrain_torcs, overrides: [pretrain.objective=srl_rl, method=fixed]}
  srlrl_rl: {recipe: pretrain_torcs, overrides: [pretrain.objective=srl_rl, method=rl]}
  srlrl_alt: {recipe: pretrain_torcs, overrides: [pretrain.objective=srl_rl, method=alt]}
  rl: {from: fig3}
  alt: {from: fig3}
compare: [[srl_rl, rl], [srlrl_rl, rl], [srl_alt, alt], [srlrl_alt, alt], [alt, srlrl_fixed]]
# The paper's statements on Fig. 6 (§V "Pre-training"); see fig3.yaml for the checks.
claims:
  - claim: "pre-training enables quick adaptation to a new track"
    expect: [srl_rl > rl on speed, srlrl_rl > rl on speed, srl_alt > alt on speed,
             srlrl_alt > alt on speed]
  - claim: "pre-training can help generalisation"
    expect: [srl_rl > rl on test, srlrl_rl > rl on test, srl_alt > alt on test,
             srlrl_alt > alt on test]
  - claim: "a fixed pre-trained representation is not competitive on the training track"
    expect: [rl > srl_fixed on train, rl > srlrl_fixed on train, alt > srlrl_fixed on train]

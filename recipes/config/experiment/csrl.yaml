# §V "Sensitivity to c_SRL": sim with c_SRL = 0.5 (fig3's sim run), 0.25 and 0.05.
name: csrl
figure: csrl
coefs: setting
variants:
  sim: {from: fig3}
  sim_csrl025: {recipe: sim_torcs, overrides: [srl.srl_coef=0.25]}
  sim_csrl005: {recipe: sim_torcs, overrides: [srl.srl_coef=0.05]}
compare: [[sim, sim_csrl025], [sim_csrl025, sim_csrl005]]

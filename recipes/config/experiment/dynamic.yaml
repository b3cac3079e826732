# Dynamic loss scaling (§V's future work): sim and alt with the c_i kept at the paper's rule
# while learning (srl.coefs=dynamic), against fig3's sim and alt with the once-chosen table.
name: dynamic
figure: dynamic
coefs: setting            # c_Qfix from the setting's table; the c_i start at the first update's
variants:
  sim_dynamic: {recipe: sim_torcs, overrides: [srl.coefs=dynamic]}
  alt_dynamic: {recipe: alt_torcs, overrides: [srl.coefs=dynamic]}
  sim: {from: fig3}
  alt: {from: fig3}
compare: [[sim_dynamic, sim], [alt_dynamic, alt]]
claims_by: ours            # not the paper's: §V leaves dynamic scaling to future work
claims:
  - claim: "dynamic scaling matches or beats the once-chosen table on the training tracks"
    expect: [sim_dynamic > sim on train, alt_dynamic > alt on train]
  - claim: "dynamic scaling matches or beats the once-chosen table on the test tracks"
    expect: [sim_dynamic > sim on test, alt_dynamic > alt on test]

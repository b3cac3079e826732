# Fig. 4 (§V "Experience reuse"): sample reuse K = 8, 16, 32 for rl and alt. K = 16 is the
# appendix value, i.e. fig3's runs, which this grid shares instead of running them again.
name: fig4
figure: fig4
coefs: setting
variants:
  rl_k8: {recipe: rl_torcs, overrides: [buffer.sample_reuse=8]}
  rl: {from: fig3}
  rl_k32: {recipe: rl_torcs, overrides: [buffer.sample_reuse=32]}
  alt_k8: {recipe: alt_torcs, overrides: [buffer.sample_reuse=8]}
  alt: {from: fig3}
  alt_k32: {recipe: alt_torcs, overrides: [buffer.sample_reuse=32]}
compare: [[rl_k32, rl], [rl, rl_k8], [alt_k32, alt], [alt, alt_k8], [alt_k32, rl_k32]]
# The paper's statements on Fig. 4 (§V "Experience reuse"); see fig3.yaml for the checks. A
# no-gain claim is contradicted by any check that holds, else consistent (no gain shown).
claims:
  - claim: "there is little to be gained from increasing the sample reuse beyond 16"
    expect_no_gain: [rl_k32 > rl on train, alt_k32 > alt on train,
                     rl_k32 > rl on test, alt_k32 > alt on test]

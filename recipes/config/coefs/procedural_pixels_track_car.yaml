# @package _global_
# c_i of eq. (9)/(10) and c_Qfix of eq. (10), chosen once for every run of a grid
# (§IV). Written by torchrl_srl.experiments.calibrate (its docstring: how), do not edit:
#   python -m torchrl_srl.experiments.calibrate --name procedural
# on 2026-12-17 (then named procedural; its c_Qfix measured on a 64-update phase's drift).
srl:
  coefs:
    autoencoding_pixels: 0.003852
    autoencoding_track: 0.2436
    diversity: 0.2636
    forward_dynamics: 0.1007
    inverse_dynamics: 0.6012
    reward_prediction: 2.722
    slowness: 1.158
  qfix_coef: 0.5569

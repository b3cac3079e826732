# @package _global_
# c_i of eq. (9)/(10) and c_Qfix of eq. (10), chosen once for every run of a grid
# (§IV). Written by torchrl_srl.experiments.calibrate (its docstring: how), do not edit:
#   python -m torchrl_srl.experiments.calibrate --tracks torcs --modalities pixels,track,car
# on 2026-12-22.
srl:
  coefs:
    autoencoding_pixels: 0.004388
    autoencoding_track: 0.2941
    diversity: 0.2458
    forward_dynamics: 0.1235
    inverse_dynamics: 0.5693
    reward_prediction: 4.586
    slowness: 1.616
  qfix_coef: 0.6047

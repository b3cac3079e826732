# @package _global_
# c_i of eq. (9)/(10) and c_Qfix of eq. (10), chosen once for every run of a grid
# (§IV). Written by torchrl_srl.experiments.calibrate (its docstring: how), do not edit:
#   python -m torchrl_srl.experiments.calibrate --tracks torcs --modalities track,car --seeds 2
# on 2026-12-21.
srl:
  coefs:
    autoencoding_track: 0.1068
    diversity: 0.09912
    forward_dynamics: 0.06112
    inverse_dynamics: 0.2507
    reward_prediction: 1.116
    slowness: 4.517
  qfix_coef: 0.4801

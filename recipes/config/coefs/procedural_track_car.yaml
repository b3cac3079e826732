# @package _global_
# c_i of eq. (9)/(10) and c_Qfix of eq. (10), chosen once for every run of a grid
# (§IV). Written by torchrl_srl.experiments.calibrate (its docstring: how), do not edit:
#   python -m torchrl_srl.experiments.calibrate --tracks procedural --modalities track,car --seeds 2
# on 2026-12-21.
srl:
  coefs:
    autoencoding_track: 0.1778
    diversity: 0.3156
    forward_dynamics: 0.166
    inverse_dynamics: 0.7165
    reward_prediction: 1.646
    slowness: 6.973
  qfix_coef: 1.403

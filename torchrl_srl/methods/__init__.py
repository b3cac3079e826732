"""The paper's integration methods (§III): the update schedule, the rl/sim/alt updates, Q-fix calibration."""

from torchrl_srl.methods.schedule import UpdateSchedule
from torchrl_srl.methods.updater import METHODS, Updater, calibrate_qfix_coef

__all__ = ["METHODS", "UpdateSchedule", "Updater", "calibrate_qfix_coef"]

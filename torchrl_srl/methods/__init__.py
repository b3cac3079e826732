"""The paper's integration methods (§III): the update schedule, the rl/sim/alt updates, Q-fix calibration."""

from torchrl_srl.methods.registry import METHODS, Method
from torchrl_srl.methods.schedule import UpdateSchedule
from torchrl_srl.methods.updater import Updater, calibrate_qfix_coef

__all__ = ["METHODS", "Method", "UpdateSchedule", "Updater", "calibrate_qfix_coef"]

"""The paper's integration methods (§III): the update schedule, the rl/sim/alt updates, Q-fix
calibration; and ``sac``, SAC plus the SRL terms on continuous actions (not in the paper)."""

from torchrl_srl.methods.registry import METHODS, Method
from torchrl_srl.methods.sac import SACUpdater
from torchrl_srl.methods.schedule import UpdateSchedule
from torchrl_srl.methods.updater import (
    AltUpdater,
    RLUpdater,
    SimUpdater,
    SRLUpdater,
    Updater,
    calibrate_qfix_coef,
)

__all__ = [
    "METHODS",
    "AltUpdater",
    "Method",
    "RLUpdater",
    "SACUpdater",
    "SRLUpdater",
    "SimUpdater",
    "UpdateSchedule",
    "Updater",
    "calibrate_qfix_coef",
]

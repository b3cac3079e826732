"""Environments: the procedural racing stand-in and TorcsEnv, over one shared core.

The shared core: :mod:`.constants` (shapes, keys, timing), :mod:`.actions` (the six actions),
:mod:`.rules` (reward eq. 12 and termination), :mod:`.specs` (spec builders) and
:mod:`.normalisation` (how readings are scaled for the network).
"""

from torchrl_srl.envs.actions import ACTION_TABLE, NUM_ACTIONS, decode_action, validate_action
from torchrl_srl.envs.procedural import ProceduralRacingEnv
from torchrl_srl.envs.rules import TerminationRules, reward
from torchrl_srl.envs.torcs import TorcsEnv

__all__ = [
    "ACTION_TABLE",
    "NUM_ACTIONS",
    "ProceduralRacingEnv",
    "TerminationRules",
    "TorcsEnv",
    "decode_action",
    "reward",
    "validate_action",
]

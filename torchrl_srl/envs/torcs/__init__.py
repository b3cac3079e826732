"""The real TORCS backend: installer, bridge robot (``bridge/``, GPL-2.0-or-later) and TorcsEnv."""

from torchrl_srl.envs.torcs.env import TorcsEnv, TorcsFaultError
from torchrl_srl.envs.torcs.paths import TorcsNotInstalledError
from torchrl_srl.envs.torcs.process import DisplayError

__all__ = ["DisplayError", "TorcsEnv", "TorcsFaultError", "TorcsNotInstalledError"]

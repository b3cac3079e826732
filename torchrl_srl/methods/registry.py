"""The integration methods by name (``method``, ``pretrain.objective``): the one place a method
is registered.

A method (:class:`~torchrl_srl.methods.base.Method`) is the updater class that takes its updates
(each class builds the losses it steps on), plus where it may be used: by the train loop
(``online``), as a pre-training objective on a fixed dataset (``pretraining``), or on-line after
pre-training (``after_pretraining``).
"""

from __future__ import annotations

from torchrl_srl.methods.base import METHODS, Method
from torchrl_srl.methods.sac import SACUpdater
from torchrl_srl.methods.updater import AltUpdater, RLUpdater, SimUpdater, SRLUpdater

__all__ = ["METHODS", "Method"]

METHODS.register(
    "rl", Method(RLUpdater, needs_srl_terms=False, online=True, after_pretraining=True)
)
METHODS.register("sim", Method(SimUpdater, needs_srl_terms=True, online=True))
METHODS.register(
    "alt", Method(AltUpdater, needs_srl_terms=True, online=True, after_pretraining=True)
)
# Pre-training on a fixed dataset (§V): the SRL terms alone, or eq. (9) with the RL term.
METHODS.register("srl", Method(SRLUpdater, needs_srl_terms=True, pretraining=True))
METHODS.register("srl_rl", Method(SimUpdater, needs_srl_terms=True, pretraining=True))
# Not in the paper: SAC (continuous actions) with the SRL terms as in sim.
METHODS.register("sac", Method(SACUpdater, needs_srl_terms=False, online=True))

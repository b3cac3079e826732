"""The integration methods by name (``method``, ``pretrain.objective``): the one place a method
is registered.

A method (:class:`~torchrl_srl.methods.base.Method`) is a ``run`` function over the losses of
the updater class it names, plus where it may be used: by the train loop (``online``), as a
pre-training objective on a fixed dataset (``pretraining``), or on-line after pre-training
(``after_pretraining``).
"""

from __future__ import annotations

from torchrl_srl.methods.alt import run_alt
from torchrl_srl.methods.base import METHODS, Method
from torchrl_srl.methods.per_batch import updates_on
from torchrl_srl.methods.sac import SACUpdater
from torchrl_srl.methods.updater import Updater

__all__ = ["METHODS", "Method"]

METHODS.register(
    "rl",
    Method(
        updates_on("rl_loss", refresh_target=True),
        Updater,
        needs_srl_terms=False,
        online=True,
        after_pretraining=True,
    ),
)
METHODS.register(
    "sim",
    Method(updates_on("sim_loss", refresh_target=True), Updater, needs_srl_terms=True, online=True),
)
METHODS.register(
    "alt", Method(run_alt, Updater, needs_srl_terms=True, online=True, after_pretraining=True)
)
# Pre-training on a fixed dataset (§V): the SRL terms alone, or eq. (9) with the RL term.
METHODS.register(
    "srl",
    Method(
        updates_on("srl_only_loss", refresh_target=False),
        Updater,
        needs_srl_terms=True,
        pretraining=True,
    ),
)
METHODS.register(
    "srl_rl",
    Method(
        updates_on("sim_loss", refresh_target=True), Updater, needs_srl_terms=True, pretraining=True
    ),
)
# Not in the paper: SAC (continuous actions) with the SRL terms as in sim, on SACUpdater's losses.
METHODS.register(
    "sac",
    Method(
        updates_on("sim_loss", refresh_target=True),
        SACUpdater,
        needs_srl_terms=False,
        online=True,
    ),
)

"""The integration methods by name (``method``, ``pretrain.objective``): the one place a method
is registered.

A method is a ``run`` function over the losses an :class:`~torchrl_srl.methods.Updater` holds,
plus where it may be used: by the train loop (``online``), as a pre-training objective on a
fixed dataset (``pretraining``), or on-line after pre-training (``after_pretraining``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from torchrl_srl.methods.alt import run_alt
from torchrl_srl.methods.per_batch import updates_on
from torchrl_srl.registry import Registry


@dataclass(frozen=True)
class Method:
    """``run(updater, replay_buffer, num_updates, batch_size, metrics)`` takes the updates and
    appends each logged loss entry to ``metrics[key]``; ``needs_srl_terms``: the Updater refuses
    the method without SRL terms."""

    run: Callable[..., None]
    needs_srl_terms: bool
    online: bool = False
    pretraining: bool = False
    after_pretraining: bool = False


METHODS: Registry[Method] = Registry("method")
METHODS.register(
    "rl",
    Method(
        updates_on("rl_loss", refresh_target=True),
        needs_srl_terms=False,
        online=True,
        after_pretraining=True,
    ),
)
METHODS.register(
    "sim", Method(updates_on("sim_loss", refresh_target=True), needs_srl_terms=True, online=True)
)
METHODS.register("alt", Method(run_alt, needs_srl_terms=True, online=True, after_pretraining=True))
# Pre-training on a fixed dataset (§V): the SRL terms alone, or eq. (9) with the RL term.
METHODS.register(
    "srl",
    Method(
        updates_on("srl_only_loss", refresh_target=False), needs_srl_terms=True, pretraining=True
    ),
)
METHODS.register(
    "srl_rl",
    Method(updates_on("sim_loss", refresh_target=True), needs_srl_terms=True, pretraining=True),
)
# Not in the paper: SAC (continuous actions) with the SRL terms as in sim; SACUpdater's losses.
METHODS.register(
    "sac", Method(updates_on("sim_loss", refresh_target=True), needs_srl_terms=False, online=True)
)

"""Methods that take one optimiser step per sampled batch on one of the Updater's losses.

``rl`` (eq. 2), ``sim`` (eq. 9) and the pre-training objectives ``srl`` and ``srl_rl`` differ
only in the loss they step on and in whether the target network follows the RL updates.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from torchrl_srl.methods.updater import Updater


def updates_on(loss: str, *, refresh_target: bool) -> Callable[..., None]:
    """A method's ``run``: ``num_updates`` steps on ``updater.<loss>``, each on a fresh batch of
    ``batch_size`` from replay, stepping the target updater after each when ``refresh_target``."""

    def run(updater: Updater, replay_buffer, num_updates: int, batch_size: int, metrics) -> None:
        loss_module = getattr(updater, loss)
        for _ in range(num_updates):
            updater.step(loss_module, updater.sample(replay_buffer, batch_size), metrics)
            if refresh_target:
                updater.target_updater.step()

    return run

"""``alt`` (§III-B): SRL phases with Q-fix (eq. 10) alternating with RL phases (eq. 2).

A phase pre-draws the experiences of its updates, snapshots their Q-values, runs one eq. (10)
update per batch of them and then one RL update per same batch. A phase holds at most
``updater.alt_phase_updates`` updates, so the pre-drawn experiences stay bounded in memory.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from torchrl_srl.methods.updater import Updater


def run_alt(updater: Updater, replay_buffer, num_updates: int, batch_size: int, metrics) -> None:
    """``num_updates`` SRL updates and as many RL updates, in phases."""
    remaining = num_updates
    while remaining > 0:
        phase = min(remaining, updater.alt_phase_updates)
        experiences = updater.sample(replay_buffer, phase * batch_size)
        batches = updater.srl_phase(experiences, batch_size, metrics)
        updater.rl_phase(batches, metrics)
        remaining -= phase

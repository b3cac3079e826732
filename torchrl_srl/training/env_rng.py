"""The envs' own random streams (where episodes start), kept in a run's checkpoint.

With them a resumed run's episodes start where an uninterrupted run's would: the training env's
next episode, the evaluation envs' next rollouts. The collector draws the next episode's start
as soon as an episode ends, before the loop sees the chunk, so what is kept for the training env
is its generator as it was *before* that draw, and a resumed collector's first reset draws the
same start again. Envs without such a generator (TORCS) are left out.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import torch
from torchrl.envs import EnvBase


def _generator(env: EnvBase) -> torch.Generator | None:
    return getattr(env, "episode_generator", None)


class EnvGenerators:
    """A checkpoint component for the training env's and the evaluation envs' generators.

    Call :meth:`collector_started` once the collector has made its first reset and
    :meth:`chunk_collected` for each chunk it yields (one car: one draw per chunk).
    """

    def __init__(self, train_env: EnvBase, eval_envs: Iterable[EnvBase]) -> None:
        self.train = _generator(train_env)
        self.evals = [_generator(env) for env in eval_envs]
        self._before_pending: torch.Tensor | None = None  # before the pending episode's draw
        self._latest: torch.Tensor | None = None

    def collector_started(self) -> None:
        self._latest = self.train.get_state() if self.train is not None else None

    def chunk_collected(self) -> None:
        current = self.train.get_state() if self.train is not None else None
        self._before_pending, self._latest = self._latest, current

    def state_dict(self) -> dict[str, Any]:
        return {
            "train": self._before_pending,
            "evals": [g.get_state() if g is not None else None for g in self.evals],
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore before the collector is made: its first reset then draws the pending start."""
        if self.train is not None and state["train"] is not None:
            self.train.set_state(state["train"])
        for generator, saved in zip(self.evals, state["evals"], strict=True):
            if generator is not None and saved is not None:
                generator.set_state(saved)

"""Slowness, eq. (5): L_slow = || s(o_t+1) - s(o_t) ||^2."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey

from torchrl_srl.envs.constants import EMBEDDING_KEY
from torchrl_srl.objectives.common import SRLLossBase, squared_norm


class SlownessLoss(SRLLossBase):
    """Consecutive states should have close embeddings (eq. 5).

    L_slow = || s(o_t+1) - s(o_t) ||^2 per transition, reduced over the batch. Its optimum alone
    is a constant embedding; :class:`~torchrl_srl.objectives.DiversityLoss` counters that.

    Keys: reads ``embedding`` and ``next_embedding``; writes ``loss_slowness``.

    Gradient: into the encoder through both embeddings (no head). ``probe=True``: none at all
    (a diagnostic).

    >>> import torch
    >>> from tensordict import TensorDict
    >>> batch = TensorDict(
    ...     {"embedding": torch.zeros(4, 30), ("next", "embedding"): torch.ones(4, 30)}, [4]
    ... )
    >>> SlownessLoss()(batch)["loss_slowness"]  # ||1 - 0||^2 over 30 dimensions
    tensor(30.)
    """

    @dataclass
    class _AcceptedKeys:
        embedding: NestedKey = EMBEDDING_KEY
        next_embedding: NestedKey = ("next", EMBEDDING_KEY)
        priority_weight: NestedKey = "priority_weight"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys: ClassVar[list[str]] = ["loss_slowness"]

    def __init__(self, *, probe: bool = False, reduction: str = "mean") -> None:
        super().__init__(probe=probe, reduction=reduction)

    def _per_sample(self, tensordict: TensorDictBase) -> torch.Tensor:
        embedding = self._get(tensordict, self.tensor_keys.embedding)
        following = self._get(tensordict, self.tensor_keys.next_embedding)
        return squared_norm(following - embedding, tensordict.batch_dims)

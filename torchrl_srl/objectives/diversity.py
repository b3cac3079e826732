"""Diversity, eq. (6): L_div = exp(-|| s(o_x) - s(o_y) ||) for non-consecutive o_x, o_y."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey

from torchrl_srl.envs.constants import EMBEDDING_KEY
from torchrl_srl.objectives.common import SRLLossBase


class DiversityLoss(SRLLossBase):
    """Non-consecutive states should have distinct embeddings (eq. 6).

    How pairs are drawn: every unordered pair {x, y}, x != y, of the mini-batch's root
    observations (B(B-1)/2 pairs for a batch of B uniformly sampled transitions). A pair is
    excluded when its replay-storage indices differ by at most 1, i.e. when it is the same
    stored transition sampled twice (identical) or two neighbouring entries of the buffer
    (consecutive time steps; the rare neighbours across an episode boundary are dropped too). The
    loss is the mean of exp(-||s_x - s_y||) (the Euclidean norm, not squared) over the kept pairs,
    0 when none is kept. ``reduction="sum"`` sums over them, ``"none"`` returns the (B, B) matrix
    (upper triangle, 0 where excluded). Priority weights do not apply to pairs.

    Keys: reads ``embedding`` and ``index`` (written by TorchRL replay buffers on ``sample``);
    writes ``loss_diversity``. With ``exclude_consecutive=False`` only x != y is required and
    ``index`` is not read.

    Gradient: into the encoder through ``embedding`` (no head). ``probe=True``: none at all.

    >>> import torch
    >>> from tensordict import TensorDict
    >>> embedding = torch.tensor([[0.0, 0.0], [3.0, 4.0], [0.0, 0.0]])
    >>> batch = TensorDict({"embedding": embedding, "index": torch.tensor([0, 1, 7])}, [3])
    >>> DiversityLoss()(batch)["loss_diversity"]  # pairs (0, 7), (1, 7): exp(-0) and exp(-5)
    tensor(0.5034)
    """

    @dataclass
    class _AcceptedKeys:
        embedding: NestedKey = EMBEDDING_KEY
        index: NestedKey = "index"
        priority_weight: NestedKey = "priority_weight"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys: ClassVar[list[str]] = ["loss_diversity"]

    def __init__(
        self, *, exclude_consecutive: bool = True, probe: bool = False, reduction: str = "mean"
    ) -> None:
        super().__init__(probe=probe, reduction=reduction)
        self.exclude_consecutive = exclude_consecutive

    def _read_keys(self):
        keys = super()._read_keys()
        return (
            keys if self.exclude_consecutive else [k for k in keys if k != self.tensor_keys.index]
        )

    def loss_value(self, tensordict: TensorDictBase) -> torch.Tensor:
        embedding = self._get(tensordict, self.tensor_keys.embedding)
        embedding = embedding.reshape(-1, embedding.shape[-1])
        n = embedding.shape[0]
        keep = torch.ones(n, n, dtype=torch.bool, device=embedding.device).triu_(1)
        if self.exclude_consecutive:
            index = tensordict.get(self.tensor_keys.index, default=None)
            if index is None:
                raise KeyError(
                    f"DiversityLoss reads replay indices at {self.tensor_keys.index!r} to exclude "
                    "identical and consecutive pairs; sample from a TorchRL replay buffer (it "
                    "writes 'index'), set_keys(index=...), or pass exclude_consecutive=False"
                )
            if index.numel() != n:
                raise ValueError(
                    f"DiversityLoss: {index.numel()} indices at {self.tensor_keys.index!r} for "
                    f"{n} embeddings (expected one storage index per transition)"
                )
            index = index.reshape(-1)
            keep &= (index[:, None] - index[None, :]).abs() > 1
        squared = (embedding[:, None, :] - embedding[None, :, :]).pow(2).sum(-1)
        # sqrt has an infinite slope at 0: excluded pairs get a dummy 1 and kept pairs at
        # (numerically) zero distance a floor of 1e-12, so no NaN reaches the gradient; at an
        # exact tie the gradient is 0, a valid subgradient of the norm.
        distance = torch.where(keep, squared, torch.ones_like(squared)).clamp_min(1e-12).sqrt()
        pairwise = torch.where(keep, torch.exp(-distance), torch.zeros_like(distance))
        if self.reduction == "none":
            loss = pairwise
        elif self.reduction == "sum":
            loss = pairwise.sum()
        else:
            loss = pairwise.sum() / keep.sum().clamp_min(1)
        return loss

"""Inverse dynamics, eq. (7): L_inv = -log P_hat(a_t | s(o_t), s(o_t+1))."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
import torch.nn.functional as F
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from torchrl_srl.objectives.common import SRLLossBase


class InverseDynamicsLoss(SRLLossBase):
    """Classify which action caused a transition (eq. 7), a cross-entropy.

    L_inv = -log softmax(logits(s_t, s_t+1))[a_t].

    Keys: reads the head's inputs (``embedding``, ``("next", "embedding")``) and ``action``
    (integer indices ``(*B,)`` / ``(*B, 1)`` or one-hot ``(*B, n)``); writes
    ``loss_inverse_dynamics``.

    Gradient: into the inverse-dynamics head and, through both embeddings, into the encoder.
    ``probe=True``: head only.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model
    >>> model = make_srl_model(("track", "car"))
    >>> batch = model.transition_encoder(random_transitions(8, ("track", "car")))
    >>> loss = InverseDynamicsLoss(model.inverse_head)(batch)["loss_inverse_dynamics"]
    >>> bool(loss > 0), loss.requires_grad
    (True, True)
    """

    @dataclass
    class _AcceptedKeys:
        action: NestedKey = "action"
        priority_weight: NestedKey = "priority_weight"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys: ClassVar[list[str]] = ["loss_inverse_dynamics"]
    _head_names = ("inverse_head",)

    def __init__(
        self, inverse_head: TensorDictModuleBase, *, probe: bool = False, reduction: str = "mean"
    ) -> None:
        super().__init__(probe=probe, reduction=reduction)
        self.inverse_head = inverse_head

    def _per_sample(self, tensordict: TensorDictBase) -> torch.Tensor:
        logits = self._run_head(self.inverse_head, tensordict)
        action = self._get(tensordict, self.tensor_keys.action)
        if action.dtype.is_floating_point:
            raise ValueError(
                f"InverseDynamicsLoss needs discrete actions (indices or one-hot), got dtype "
                f"{action.dtype} at {self.tensor_keys.action!r}"
            )
        if action.shape == logits.shape:  # one-hot
            action = action.argmax(-1)
        elif action.shape == (*logits.shape[:-1], 1):
            action = action.squeeze(-1)
        elif action.shape != logits.shape[:-1]:
            raise ValueError(
                f"InverseDynamicsLoss: action shape {tuple(action.shape)} fits neither indices "
                f"{tuple(logits.shape[:-1])} nor one-hot {tuple(logits.shape)}"
            )
        return F.cross_entropy(logits.flatten(0, -2), action.reshape(-1), reduction="none").view(
            action.shape
        )

"""Forward dynamics, eq. (8): L_fwd = || s_hat_t+1(s(o_t), a_t) - s(o_t+1) ||^2."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from torchrl_srl.envs.constants import EMBEDDING_KEY
from torchrl_srl.objectives.common import SRLLossBase, check_same_shape, squared_norm


class ForwardDynamicsLoss(SRLLossBase):
    """Predict the next embedding from the embedding and the action (eq. 8).

    L_fwd = || s_hat_t+1(s_t, a_t) - s(o_t+1) ||^2.

    Keys: reads the head's inputs (``embedding``, ``action``) and ``next_embedding``; writes
    ``loss_forward_dynamics``.

    Gradient: into the forward head, into the encoder through ``embedding`` and, as in the paper
    (which does not stop it), through the target ``next_embedding``. ``detach_target=True`` stops
    the gradient at the target (the encoder is then only moved through the prediction).
    ``probe=True``: head only.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model
    >>> model = make_srl_model(("track", "car"))
    >>> batch = model.transition_encoder(random_transitions(8, ("track", "car")))
    >>> term = ForwardDynamicsLoss(model.forward_head, detach_target=True)
    >>> term(batch)["loss_forward_dynamics"].shape
    torch.Size([])
    """

    @dataclass
    class _AcceptedKeys:
        next_embedding: NestedKey = ("next", EMBEDDING_KEY)
        priority_weight: NestedKey = "priority_weight"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys: ClassVar[list[str]] = ["loss_forward_dynamics"]
    _head_names = ("forward_head",)

    def __init__(
        self,
        forward_head: TensorDictModuleBase,
        *,
        detach_target: bool = False,
        probe: bool = False,
        reduction: str = "mean",
    ) -> None:
        super().__init__(probe=probe, reduction=reduction)
        self.forward_head = forward_head
        self.detach_target = detach_target

    def _per_sample(self, tensordict: TensorDictBase) -> torch.Tensor:
        prediction = self._run_head(self.forward_head, tensordict)
        target = self._get(tensordict, self.tensor_keys.next_embedding)
        if self.detach_target:
            target = target.detach()
        check_same_shape(self, "next embedding", prediction, target)
        return squared_norm(prediction - target, tensordict.batch_dims)

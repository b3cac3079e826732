"""Reward prediction, eq. (4): L_rew = ( r_hat(s(o_t), a_t, s(o_t+1)) - r_t+1 )^2."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey, unravel_key

from torchrl_srl.objectives.common import SRLLossBase, check_same_shape, squared_norm


class RewardPredictionLoss(SRLLossBase):
    """Predict the instantaneous reward of a transition (eq. 4).

    L_rew = ( r_hat(s_t, a_t, s_t+1) - r_t+1 )^2, with the reward read at ``("next", reward)``.

    Keys: reads the head's inputs (``embedding``, ``action``, ``("next", "embedding")``) and
    ``("next", reward)``; writes ``loss_reward_prediction``.

    Gradient: into the reward head and, through both embeddings, into the encoder.
    ``probe=True``: head only.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model
    >>> model = make_srl_model(("track", "car"))
    >>> batch = model.transition_encoder(random_transitions(8, ("track", "car")))
    >>> loss = RewardPredictionLoss(model.reward_head, probe=True)(batch)["loss_reward_prediction"]
    >>> loss.backward()  # probe: the head learns, the encoder does not
    >>> model.reward_head.module.weight.grad is not None, model.encoder.encoders["car"][0].weight.grad
    (True, None)
    """

    @dataclass
    class _AcceptedKeys:
        reward: NestedKey = "reward"
        priority_weight: NestedKey = "priority_weight"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys: ClassVar[list[str]] = ["loss_reward_prediction"]
    _head_names = ("reward_head",)
    _next_fields = frozenset({"reward"})

    def __init__(
        self, reward_head: TensorDictModuleBase, *, probe: bool = False, reduction: str = "mean"
    ) -> None:
        super().__init__(probe=probe, reduction=reduction)
        self.reward_head = reward_head

    def _per_sample(self, tensordict: TensorDictBase) -> torch.Tensor:
        prediction = self._run_head(self.reward_head, tensordict)
        target = self._get(tensordict, unravel_key(("next", self.tensor_keys.reward)))
        check_same_shape(self, "reward", prediction, target)
        return squared_norm(prediction - target, tensordict.batch_dims)

"""Inverse dynamics, eq. (7): L_inv = -log P_hat(a_t | s(o_t), s(o_t+1)); for continuous actions
its regression form, L_inv = || a_hat(s(o_t), s(o_t+1)) - a_t ||^2."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
import torch.nn.functional as F
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from torchrl_srl.modules.heads import ACTION_KINDS
from torchrl_srl.objectives.common import SRLLossBase, check_same_shape, squared_norm


class InverseDynamicsLoss(SRLLossBase):
    """Tell which action caused a transition (eq. 7).

    ``actions="discrete"`` (the paper): a cross-entropy,
    L_inv = -log softmax(logits(s_t, s_t+1))[a_t], ``action`` integer indices ``(*B,)`` /
    ``(*B, 1)`` or one-hot ``(*B, n)``.

    ``actions="continuous"``: the head predicts the action vector and
    L_inv = || a_hat(s_t, s_t+1) - a_t ||^2, summed over the action's entries, ``action`` float
    ``(*B, n)``. Squared error is the negative log-likelihood of a unit-variance Gaussian up to a
    constant, so it is eq. (7) for a real-valued action with nothing more to learn. A Gaussian
    with a learned variance was not taken: where the action is a near-deterministic function of
    the transition the variance collapses, the loss falls without bound and its gradient scale
    drifts, which breaks the c_i calibration's premise of comparable gradient norms (§III-A).

    Keys: reads the head's inputs (``embedding``, ``("next", "embedding")``) and ``action``;
    writes ``loss_inverse_dynamics``.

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
        self,
        inverse_head: TensorDictModuleBase,
        *,
        actions: str = "discrete",
        probe: bool = False,
        reduction: str = "mean",
    ) -> None:
        super().__init__(probe=probe, reduction=reduction)
        if actions not in ACTION_KINDS:
            raise ValueError(f"actions must be one of {ACTION_KINDS}, got {actions!r}")
        self.inverse_head = inverse_head
        self.actions = actions

    def _per_sample(self, tensordict: TensorDictBase) -> torch.Tensor:
        prediction = self._run_head(self.inverse_head, tensordict)
        action = self._get(tensordict, self.tensor_keys.action)
        if self.actions == "continuous":
            if not action.dtype.is_floating_point:
                raise ValueError(
                    f"InverseDynamicsLoss(actions='continuous') needs a float action vector at "
                    f"{self.tensor_keys.action!r}, got dtype {action.dtype}"
                )
            check_same_shape(self, "action", prediction, action)
            return squared_norm(prediction - action, tensordict.batch_dims)
        return _cross_entropy(self, prediction, action)


def _cross_entropy(loss: InverseDynamicsLoss, logits: torch.Tensor, action: torch.Tensor):
    if action.dtype.is_floating_point:
        raise ValueError(
            f"InverseDynamicsLoss needs discrete actions (indices or one-hot), got dtype "
            f"{action.dtype} at {loss.tensor_keys.action!r} (continuous actions: "
            "actions='continuous')"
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

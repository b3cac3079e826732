"""Q-fix, eq. (11): L_Qfix = ( Q(s(o), a) - Q^i(s(o), a) )^2, against a snapshot Q^i."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from torchrl_srl.envs.constants import EMBEDDING_KEY
from torchrl_srl.modules.heads import ACTION_VALUE_KEY
from torchrl_srl.modules.model import tensor_q_network
from torchrl_srl.objectives.common import SRLLossBase

#: Experiences per Q-network call of :meth:`QFixLoss.snapshot_`: a phase pre-draws up to
#: thousands, and one call on all of them is ~1.6x slower per experience on CPU (its
#: activations outgrow the caches). A phase holds a multiple of the batch size (16), so every
#: chunk does too; in such batches the CPU kernels gave bitwise the one call's values (not in
#: any batch size: rows of a batch of 7 or 1 differed by ~1e-7).
SNAPSHOT_CHUNK = 256


class QFixLoss(SRLLossBase):
    """Keep the Q-values of pre-drawn experiences close to their values at the start of an SRL
    phase (eq. 11, used by the ``alt`` method, eq. 10).

    The paper's literal form (§III-B): "First, we predetermine the experiences that will be
    sampled from the experience buffer. For these experiences, we determine the predicted
    Q-values with the current network parameters". :meth:`snapshot_` does exactly that for a
    batch of pre-drawn experiences: it evaluates the Q-network on them (from the observations,
    no gradient), keeps the result as the buffer ``q_snapshot`` (in ``state_dict``, never a
    parameter, never under a ``target_`` name, so no target updater touches it) and writes each
    experience's row number under ``snapshot_index``. :meth:`forward` then takes any sub-batch of
    those experiences (e.g. ``experiences.split(16)``) and compares the current Q-values with
    their snapshot rows.

    Eq. (11) writes ``Q(s(o), a)`` without saying which ``a``: every action, or the action the
    experience took. Both readings are here: L_Qfix = sum_a ( Q(s(o), a) - Q^i(s(o), a) )^2 per
    experience (all actions, the default: the motivation is that the ordering of the action
    values, i.e. the policy, should not change), or only a = the stored action with
    ``taken_action_only=True`` (``srl.qfix_actions=taken`` in a run's config); reduced over the
    batch.

    Keys: reads the Q-network's inputs (with the losses' Q-network,
    :func:`~torchrl_srl.modules.reading_embedding`, the ``embedding`` the batch holds),
    ``snapshot_index``, and ``action`` with
    ``taken_action_only``; writes ``loss_qfix``.

    Gradient: into the Q head and, through ``embedding``, into the encoder; none into the
    snapshot.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model, reading_embedding
    >>> model = make_srl_model(("track", "car"))
    >>> qfix = QFixLoss(reading_embedding(model.q_network))
    >>> experiences = random_transitions(32, ("track", "car"))
    >>> qfix.snapshot_(experiences)  # Q^i of the phase's experiences
    >>> first = experiences[:16]
    >>> qfix(first)["loss_qfix"]  # nothing has moved since the snapshot
    tensor(0., grad_fn=<MeanBackward0>)
    """

    @dataclass
    class _AcceptedKeys:
        action_value: NestedKey = ACTION_VALUE_KEY
        action: NestedKey = "action"
        embedding: NestedKey = EMBEDDING_KEY
        snapshot_index: NestedKey = "snapshot_index"
        priority_weight: NestedKey = "priority_weight"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys: ClassVar[list[str]] = ["loss_qfix"]

    def __init__(
        self,
        q_network: TensorDictModuleBase,
        *,
        taken_action_only: bool = False,
        reduction: str = "mean",
    ) -> None:
        super().__init__(reduction=reduction)
        self.q_network = q_network
        self.taken_action_only = taken_action_only
        self.register_buffer("q_snapshot", torch.zeros(0))
        self._set_tensor_q_network()

    def _set_tensor_q_network(self) -> None:
        # The Q-network's values on tensors where its layout allows (same numbers, less
        # overhead); not registered: the network itself is.
        self.__dict__["_tensor_q"] = tensor_q_network(self.q_network, self.tensor_keys.action_value)

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        super()._forward_value_estimator_keys(**kwargs)
        self._set_tensor_q_network()

    def _action_values(self, tensordict: TensorDictBase) -> torch.Tensor:
        if self._tensor_q is not None:
            return self._tensor_q.values(tensordict)
        return self.q_network(tensordict.copy()).get(self.tensor_keys.action_value)

    def _read_keys(self) -> list[NestedKey]:
        keys = [
            self.tensor_keys.embedding,
            *self.q_network.in_keys,
            self.tensor_keys.snapshot_index,
        ]
        return [*keys, self.tensor_keys.action] if self.taken_action_only else keys

    @torch.no_grad()
    def snapshot_(self, experiences: TensorDictBase) -> None:
        """Store Q^i for ``experiences`` (1-D batch) and write their ``snapshot_index`` in place.

        The Q-values are computed from the observations with the current parameters; any
        ``embedding`` already in ``experiences`` is ignored, since it may be stale.
        """
        if experiences.batch_dims != 1:
            raise ValueError(
                f"snapshot_ takes a flat batch of experiences, got batch size "
                f"{tuple(experiences.batch_size)}"
            )
        fresh = experiences.exclude(self.tensor_keys.embedding)
        self.q_snapshot = torch.cat(
            [self._action_values(chunk) for chunk in fresh.split(SNAPSHOT_CHUNK)]
        )
        experiences.set(
            self.tensor_keys.snapshot_index,
            torch.arange(experiences.shape[0], device=self.q_snapshot.device),
        )

    def _per_sample(self, tensordict: TensorDictBase) -> torch.Tensor:
        if self.q_snapshot.numel() == 0:
            raise RuntimeError("QFixLoss has no snapshot: call snapshot_(experiences) first")
        index = tensordict.get(self.tensor_keys.snapshot_index, default=None)
        if index is None:
            raise KeyError(
                f"QFixLoss reads {self.tensor_keys.snapshot_index!r}: pass sub-batches of the "
                "experiences given to snapshot_(), which wrote it"
            )
        q_values = self._action_values(tensordict)
        snapshot = self.q_snapshot[index]
        if self.taken_action_only:
            action = self._get(tensordict, self.tensor_keys.action)
            if action.shape == q_values.shape:  # one-hot
                action = action.argmax(-1)
            action = action.reshape(*q_values.shape[:-1], 1).long()
            q_values, snapshot = q_values.gather(-1, action), snapshot.gather(-1, action)
        return (q_values - snapshot).pow(2).sum(-1)

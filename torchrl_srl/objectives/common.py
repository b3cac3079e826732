"""Plumbing shared by the SRL LossModules: keys -> ``in_keys``, probe mode, reduction, errors.

Every SRL term reads the embeddings that :class:`~torchrl_srl.modules.TransitionEncoder` wrote
(``"embedding"``, ``("next", "embedding")``) and never runs the encoder itself. A head is a
``TensorDictModule``; the loss reads the head's ``in_keys`` from the tensordict and applies the
head's network to them (the prediction is its last out_key), without writing it back (the input
tensordict is not mutated). Keys the loss reads itself (targets, embeddings) are in its ``_AcceptedKeys`` and are
renamed with ``set_keys``; a head's inputs are renamed where the head is built
(``make_srl_model(embedding_key=..., action_key=...)``), as DQNLoss does for its value network.

Probe-only mode (``probe=True``): every input the term reads is detached, so its head (if any)
still trains while no gradient reaches the encoder; the term then measures what the
representation holds. A term without a head (slowness, diversity) becomes a pure diagnostic.
"""

from __future__ import annotations

import dataclasses

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from tensordict.utils import NestedKey, unravel_key
from torchrl.objectives import LossModule

REDUCTIONS = ("mean", "sum", "none")


class SRLLossBase(LossModule):
    """Base of the SRL terms and of Q-fix. Subclasses set ``_AcceptedKeys``, ``default_keys``,
    ``out_keys``, ``_head_names`` (attributes holding heads) and implement
    ``_per_sample(tensordict)`` (or :meth:`loss_value`, for a reduction of their own);
    ``_read_keys`` may be overridden to list what is read."""

    _head_names: tuple[str, ...] = ()
    #: ``_AcceptedKeys`` fields that are read with a ``("next", ...)`` prefix.
    _next_fields: frozenset[str] = frozenset()

    def __init__(
        self,
        *,
        probe: bool = False,
        reduction: str = "mean",
        use_prioritized_weights: str | bool = "auto",
    ) -> None:
        super().__init__()
        if reduction not in REDUCTIONS:
            raise ValueError(f"reduction must be one of {REDUCTIONS}, got {reduction!r}")
        self.probe = bool(probe)
        self.reduction = reduction
        self.use_prioritized_weights = use_prioritized_weights
        self._in_keys = None

    # -- keys ------------------------------------------------------------------------------
    def _read_keys(self) -> list[NestedKey]:
        keys = []
        for field in dataclasses.fields(self.tensor_keys):
            if field.name == "priority_weight":
                continue
            key = getattr(self.tensor_keys, field.name)
            keys.append(unravel_key(("next", key)) if field.name in self._next_fields else key)
        for name in self._head_names:
            keys.extend(getattr(self, name).in_keys)
        return keys

    def _set_in_keys(self) -> None:
        self._in_keys = list(dict.fromkeys(self._read_keys()))

    @property
    def in_keys(self) -> list[NestedKey]:
        if self._in_keys is None:
            self._set_in_keys()
        return self._in_keys

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        self._set_in_keys()

    # -- reading ---------------------------------------------------------------------------
    def _get(self, tensordict: TensorDictBase, key: NestedKey) -> torch.Tensor:
        value = tensordict.get(key, default=None)
        if value is None:
            raise KeyError(
                f"{type(self).__name__} reads {key!r}, which the tensordict lacks (it has "
                f"{sorted(map(str, tensordict.keys(True, True)))}). Embeddings come from "
                "TransitionEncoder; other names can be changed with set_keys(...)."
            )
        return value.detach() if self.probe else value

    def _run_head(self, head: TensorDictModuleBase, tensordict: TensorDictBase) -> torch.Tensor:
        if isinstance(head, TensorDictModule) and not isinstance(head, TensorDictSequential):
            return head.module(*(self._get(tensordict, k) for k in head.in_keys))
        inputs = tensordict.select(*head.in_keys, strict=True)
        return head(inputs.detach() if self.probe else inputs).get(head.out_keys[-1])

    # -- output ----------------------------------------------------------------------------
    def _per_sample(self, tensordict: TensorDictBase) -> torch.Tensor:
        raise NotImplementedError

    def loss_value(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The reduced loss as a tensor: what :meth:`forward` returns under ``out_keys[0]``.

        :class:`~torchrl_srl.objectives.SRLLoss` calls this inside its own forward (which holds
        TorchRL's loss context), sparing a module call and an output tensordict per term.
        """
        per_sample = self._per_sample(tensordict)
        return self._reduce_loss(
            per_sample, tensordict, weights=self._maybe_get_priority_weight(tensordict)
        )

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        return TensorDict({self.out_keys[0]: self.loss_value(tensordict)}, batch_size=[])


def check_same_shape(owner: object, what: str, prediction: torch.Tensor, target: torch.Tensor):
    if prediction.shape != target.shape:
        raise ValueError(
            f"{type(owner).__name__}: {what} prediction has shape {tuple(prediction.shape)} but "
            f"its target has shape {tuple(target.shape)}"
        )


def squared_norm(x: torch.Tensor, batch_dims: int) -> torch.Tensor:
    """||x||^2 over all dimensions after the first ``batch_dims``."""
    return x.pow(2).flatten(batch_dims).sum(-1)

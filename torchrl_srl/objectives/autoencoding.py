"""Auto-encoding, eq. (3): L_AE^m = || o_hat^m(s(o_t)) - o_t^m ||^2, one loss per modality m."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from torchrl_srl.modules.heads import RECONSTRUCTION_TARGETS
from torchrl_srl.objectives.common import SRLLossBase, check_same_shape, squared_norm


class AutoEncodingLoss(SRLLossBase):
    """Reconstruct one modality from the shared embedding (eq. 3).

    L_AE^m = || o_hat^m(s(o_t)) - target(o_t^m) ||^2, the squared 2-norm summed over the target's
    features, then reduced over the batch. ``target`` is the network's view of the reading: the
    normalised range finders for ``track``, the normalised image average-pooled to 3x32x32 for
    ``pixels`` (appendix: "downsized (32x32x3) RGB targets").

    Keys: reads the decoder's inputs (``embedding``) and ``observation`` (the raw reading);
    writes ``loss_autoencoding``.

    Gradient: into the decoder and, through ``embedding``, into the encoder of every modality
    (the embedding is their mean). None into the target. ``probe=True``: decoder only.

    Args:
        decoder: a TensorDict module ``embedding -> reconstruction`` (``SRLModel.decoders[m]``).
        modality: ``"pixels"`` or ``"track"``: sets the ``observation`` key and the target.
        target_transform: raw reading -> target; overrides the modality's default.

    >>> from torchrl_srl.envs.specs import random_transitions
    >>> from torchrl_srl.modules import make_srl_model
    >>> model = make_srl_model(("track", "car"))
    >>> batch = model.transition_encoder(random_transitions(8, ("track", "car")))
    >>> loss = AutoEncodingLoss(model.decoders["track"], modality="track")(batch)
    >>> loss["loss_autoencoding"].shape, loss["loss_autoencoding"].requires_grad
    (torch.Size([]), True)
    """

    @dataclass
    class _AcceptedKeys:
        observation: NestedKey = "pixels"
        priority_weight: NestedKey = "priority_weight"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys: ClassVar[list[str]] = ["loss_autoencoding"]
    _head_names = ("decoder",)

    def __init__(
        self,
        decoder: TensorDictModuleBase,
        *,
        modality: str | None = None,
        target_transform: Callable[[torch.Tensor], torch.Tensor] | None = None,
        probe: bool = False,
        reduction: str = "mean",
    ) -> None:
        super().__init__(probe=probe, reduction=reduction)
        self.decoder = decoder
        if modality is not None:
            if modality not in RECONSTRUCTION_TARGETS:
                raise ValueError(
                    f"no reconstruction target for modality {modality!r}: expected one of "
                    f"{tuple(RECONSTRUCTION_TARGETS)} or an explicit target_transform"
                )
            self.set_keys(observation=modality)
            target_transform = target_transform or RECONSTRUCTION_TARGETS[modality]
        if target_transform is None:
            raise ValueError("AutoEncodingLoss needs a modality or a target_transform")
        self.target_transform = target_transform

    def _per_sample(self, tensordict: TensorDictBase) -> torch.Tensor:
        prediction = self._run_head(self.decoder, tensordict)
        with torch.no_grad():
            target = self.target_transform(self._get(tensordict, self.tensor_keys.observation))
        check_same_shape(self, "reconstruction", prediction, target)
        return squared_norm(prediction - target, tensordict.batch_dims)

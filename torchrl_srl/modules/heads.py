"""Affine heads on the shared embedding (paper appendix: "an affine transformation of the state
embedding").

A head with several inputs is affine in their concatenation: y = W [x_1; ...; x_k] + b, with a
discrete action entering as its one-hot vector (so the action contributes a per-action offset
W_a onehot(a)). This keeps every decoder as shallow as the paper's single-input ones:

- Q-values Q(s, .) = W s + b (6 outputs).
- RGB reconstruction (3x32x32) and track reconstruction (19) from s.
- reward r(s_t, a_t, s_t+1), affine in [s_t; onehot(a_t); s_t+1].
- forward dynamics s_t+1(s_t, a_t), affine in [s_t; onehot(a_t)].
- inverse dynamics logits of P(a_t | s_t, s_t+1), affine in [s_t; s_t+1].

A continuous action (a TorchRL ``Bounded`` spec) enters the reward and forward heads as its
vector, and the inverse head regresses it instead of giving logits. :func:`make_srl_heads` builds
the SRL heads for any embedding size and any ``Categorical``, ``OneHot`` or ``Bounded`` action
spec; :func:`action_input` says how such a spec enters a head.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from tensordict.nn import TensorDictModule
from tensordict.utils import NestedKey
from torch import nn
from torchrl.data import (
    Bounded,
    Categorical,
    MultiCategorical,
    MultiOneHot,
    OneHot,
    TensorSpec,
)

from torchrl_srl.envs.constants import (
    IMAGE_CHANNELS,
    IMAGE_SIZE,
    NUM_TRACK_SENSORS,
    PIXELS_KEY,
    RECON_IMAGE_SIZE,
    TRACK_KEY,
)
from torchrl_srl.envs.normalisation import normalise_pixels, normalise_track

# Output keys of the heads.
ACTION_VALUE_KEY = "action_value"
RECONSTRUCTION_KEYS = {PIXELS_KEY: "pixels_reconstruction", TRACK_KEY: "track_reconstruction"}
REWARD_PREDICTION_KEY = "reward_prediction"
NEXT_EMBEDDING_PREDICTION_KEY = "next_embedding_prediction"
ACTION_LOGITS_KEY = "action_logits"
ACTION_PREDICTION_KEY = "action_prediction"
#: Action kinds a head can take: indices/one-hot of n classes, or a real vector of n entries.
ACTION_KINDS = ("discrete", "continuous")


class AffineHead(nn.Linear):
    """y = W [x_1; ...; x_k] + b, reshaped to ``out_shape`` (an ``nn.Linear`` on the concatenation).

    Args:
        in_features: size of each input; for the inputs listed in ``one_hot_inputs`` the number
            of classes of that discrete input.
        out_shape: output feature shape (an int or a tuple such as ``(3, 32, 32)``).
        one_hot_inputs: positions of discrete inputs. They may be integer indices of shape
            ``(*B,)`` or ``(*B, 1)`` (TorchRL ``Categorical``) or one-hot ``(*B, n)`` (``OneHot``).

    >>> import torch
    >>> head = AffineHead([30, 30], 6)  # e.g. inverse dynamics: [s_t; s_t+1] -> 6 logits
    >>> head(torch.zeros(4, 30), torch.zeros(4, 30)).shape
    torch.Size([4, 6])
    """

    def __init__(
        self,
        in_features: Sequence[int],
        out_shape: int | Sequence[int],
        *,
        one_hot_inputs: Sequence[int] = (),
    ) -> None:
        out_shape = (out_shape,) if isinstance(out_shape, int) else tuple(out_shape)
        out = 1
        for size in out_shape:
            out *= size
        super().__init__(sum(in_features), out)
        self.input_sizes = tuple(in_features)
        self.out_shape = out_shape
        self.one_hot_inputs = frozenset(one_hot_inputs)

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        if len(inputs) != len(self.input_sizes):
            raise ValueError(f"expected {len(self.input_sizes)} inputs, got {len(inputs)}")
        ndim = inputs[0].dim()
        parts = [
            _one_hot(x, n, ndim) if i in self.one_hot_inputs else x
            for i, (x, n) in enumerate(zip(inputs, self.input_sizes, strict=True))
        ]
        y = super().forward(torch.cat(parts, -1) if len(parts) > 1 else parts[0])
        return y.reshape(*y.shape[:-1], *self.out_shape)


def _one_hot(action: torch.Tensor, num_classes: int, ndim: int) -> torch.Tensor:
    if action.dtype.is_floating_point:
        raise ValueError(
            f"a discrete action input must hold integer indices or a one-hot/bool encoding, "
            f"got dtype {action.dtype}"
        )
    if action.dim() == ndim and action.shape[-1] == num_classes and num_classes > 1:
        return action.float()  # already one-hot (OneHot spec)
    if action.dim() == ndim and action.shape[-1] == 1:
        action = action.squeeze(-1)
    return F.one_hot(action.long(), num_classes).float()


def downsample_pixels(pixels: torch.Tensor) -> torch.Tensor:
    """The RGB auto-encoding target: normalised pixels average-pooled to 32x32 (appendix)."""
    batch_shape = pixels.shape[:-3]
    image = normalise_pixels(pixels.reshape(-1, *pixels.shape[-3:]))
    pooled = F.avg_pool2d(image, IMAGE_SIZE // RECON_IMAGE_SIZE)
    return pooled.reshape(*batch_shape, *pooled.shape[-3:])


#: Auto-encoding target per modality: what the decoder reconstructs from the embedding.
RECONSTRUCTION_TARGETS = {PIXELS_KEY: downsample_pixels, TRACK_KEY: normalise_track}


#: Decoder output shape per auto-encoded modality (appendix: 3x32x32 RGB, the 19 range finders).
RECONSTRUCTION_SHAPES = {
    PIXELS_KEY: (IMAGE_CHANNELS, RECON_IMAGE_SIZE, RECON_IMAGE_SIZE),
    TRACK_KEY: (NUM_TRACK_SENSORS,),
}


@dataclass(frozen=True)
class ActionInput:
    """How an action enters the heads: ``kind`` in :data:`ACTION_KINDS` and its ``size`` (the
    number of classes, or of entries of the action vector)."""

    kind: str
    size: int


def action_input(action_spec: TensorSpec) -> ActionInput:
    """The :class:`ActionInput` of a TorchRL action spec (its leading dims are batch dims).

    ``Categorical(n)`` and ``OneHot(n)``: discrete, ``n`` classes (n >= 2). ``Bounded`` with a
    floating dtype: continuous, as many entries as its last dim. Anything else raises, naming it.

    >>> from torchrl.data import Bounded, OneHot
    >>> action_input(OneHot(3)), action_input(Bounded(-1.0, 1.0, shape=(5, 2)))
    (ActionInput(kind='discrete', size=3), ActionInput(kind='continuous', size=2))
    """
    # MultiOneHot/MultiCategorical subclass these, but hold several actions: not one head input.
    single = not isinstance(action_spec, MultiOneHot | MultiCategorical)
    if isinstance(action_spec, Categorical | OneHot) and single:
        size = int(action_spec.space.n)
        if size < 2:
            raise ValueError(f"a discrete action spec needs >= 2 actions, got {action_spec}")
        return ActionInput("discrete", size)
    if isinstance(action_spec, Bounded) and action_spec.dtype.is_floating_point:
        if not action_spec.shape:
            raise ValueError(
                f"a continuous action spec needs a feature dim (shape (*B, n)), got {action_spec}"
            )
        return ActionInput("continuous", int(action_spec.shape[-1]))
    raise ValueError(
        f"cannot build heads for the action spec {type(action_spec).__name__} "
        f"(dtype {action_spec.dtype}, shape {tuple(action_spec.shape)}): expected Categorical, "
        "OneHot or a floating Bounded spec (e.g. env.action_spec)"
    )


def make_srl_heads(
    action: ActionInput,
    *,
    embedding_dim: int,
    embedding_key: NestedKey,
    action_key: NestedKey,
    reconstruct: Sequence[str] = (),
) -> dict[str, nn.Module]:
    """The SRL heads on an ``embedding_dim`` embedding: ``decoders`` (a ``ModuleDict``, one
    decoder per modality in ``reconstruct``), ``reward_head``, ``forward_head``, ``inverse_head``.

    Each is a ``TensorDictModule`` reading ``embedding_key``, its ``("next", ...)`` twin and
    ``action_key`` as it needs. The inverse head gives logits for discrete actions and the
    predicted action vector for continuous ones.
    """
    if action.kind not in ACTION_KINDS:
        raise ValueError(f"action kind must be one of {ACTION_KINDS}, got {action.kind!r}")
    unknown = [m for m in reconstruct if m not in RECONSTRUCTION_SHAPES]
    if unknown:
        raise ValueError(
            f"no decoder for modalities {unknown}: expected some of {tuple(RECONSTRUCTION_SHAPES)}"
        )
    emb = embedding_key
    next_emb = ("next", *((emb,) if isinstance(emb, str) else emb))
    dim = embedding_dim
    one_hot = [1] if action.kind == "discrete" else []
    return {
        "decoders": nn.ModuleDict(
            {
                m: TensorDictModule(
                    AffineHead([dim], RECONSTRUCTION_SHAPES[m]),
                    in_keys=[emb],
                    out_keys=[RECONSTRUCTION_KEYS[m]],
                )
                for m in reconstruct
            }
        ),
        "reward_head": TensorDictModule(
            AffineHead([dim, action.size, dim], 1, one_hot_inputs=one_hot),
            in_keys=[emb, action_key, next_emb],
            out_keys=[REWARD_PREDICTION_KEY],
        ),
        "forward_head": TensorDictModule(
            AffineHead([dim, action.size], dim, one_hot_inputs=one_hot),
            in_keys=[emb, action_key],
            out_keys=[NEXT_EMBEDDING_PREDICTION_KEY],
        ),
        "inverse_head": TensorDictModule(
            AffineHead([dim, dim], action.size),
            in_keys=[emb, next_emb],
            out_keys=[ACTION_LOGITS_KEY if action.kind == "discrete" else ACTION_PREDICTION_KEY],
        ),
    }


def add_srl_heads(owner: nn.Module, action: ActionInput, **kwargs) -> None:
    """Register :func:`make_srl_heads` ``(action, **kwargs)`` on ``owner`` under their names."""
    for name, head in make_srl_heads(action, **kwargs).items():
        owner.add_module(name, head)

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
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import nn

from torchrl_srl.envs.constants import IMAGE_SIZE, PIXELS_KEY, RECON_IMAGE_SIZE, TRACK_KEY
from torchrl_srl.envs.normalisation import normalise_pixels, normalise_track

# Output keys of the heads.
ACTION_VALUE_KEY = "action_value"
RECONSTRUCTION_KEYS = {PIXELS_KEY: "pixels_reconstruction", TRACK_KEY: "track_reconstruction"}
REWARD_PREDICTION_KEY = "reward_prediction"
NEXT_EMBEDDING_PREDICTION_KEY = "next_embedding_prediction"
ACTION_LOGITS_KEY = "action_logits"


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

"""Image augmentation for replay: DrQ's random shift, as a TorchRL transform.

Kostrikov et al. (DrQ, 2020) pad each image by ``pad`` pixels, repeating its border, and crop it
back to its size at a random offset: a shift of up to ``pad`` pixels in each direction, drawn per
image. Li et al. (2022) found that such augmentation alone often matches SRL auxiliary losses
given the same data, so it is the baseline an SRL claim should beat (``buffer.random_shift``,
``experiment=augment``). TorchRL has no image shift (its ``RandomCropTensorDict`` crops in time).

On a replay buffer, ``TensorDictReplayBuffer(..., transform=RandomShift(4))`` shifts the sampled
batches only; the stored frames, and anything read from the storage directly (the
representation diagnostics' sample), stay as collected.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from tensordict.utils import NestedKey
from torchrl.envs.transforms import Transform

from torchrl_srl.envs.constants import PIXELS_KEY


def random_shift(images: torch.Tensor, pad: int) -> torch.Tensor:
    """Each image of ``images`` (*B, C, H, W) padded by ``pad`` pixels (repeating its edge) and
    cropped back to H x W at its own random offset: shifted by up to ``pad`` pixels along H and
    W. Any dtype (uint8 frames stay uint8); the offsets use torch's global generator."""
    if pad == 0:
        return images
    *batch, channels, height, width = images.shape
    padded = F.pad(images.reshape(-1, channels, height, width), (pad,) * 4, mode="replicate")
    offsets = torch.randint(0, 2 * pad + 1, (padded.shape[0], 2)).tolist()
    # One slice per image: faster on CPU than a gather over index grids (0.2 against 0.9 ms for
    # 32 frames of 64x64 at one thread).
    crops = [padded[i, :, y : y + height, x : x + width] for i, (y, x) in enumerate(offsets)]
    return torch.stack(crops).reshape(*batch, channels, height, width)


class RandomShift(Transform):
    """:func:`random_shift` on ``in_keys`` (default the pixels and the next pixels, each drawn
    independently, as DrQ does).

    Args:
        pad: the largest shift in pixels (DrQ: 4 for 84x84 frames); 0 changes nothing.
        in_keys: the image entries, each (*B, C, H, W).
    """

    def __init__(
        self,
        pad: int = 4,
        in_keys: Sequence[NestedKey] = (PIXELS_KEY, ("next", PIXELS_KEY)),
    ) -> None:
        if isinstance(pad, bool) or not isinstance(pad, int) or pad < 0:
            raise ValueError(f"pad must be an int >= 0 (pixels), got {pad!r}")
        super().__init__(in_keys=list(in_keys), out_keys=list(in_keys))
        self.pad = pad

    def _apply_transform(self, images: torch.Tensor) -> torch.Tensor:
        return random_shift(images, self.pad)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(pad={self.pad}, in_keys={self.in_keys})"

"""One encoder per sensor modality (paper appendix, "Network architectures").

Each encoder is a plain ``nn.Module`` from the env's raw reading (uint8 pixels, metres, m/s) to a
30-dimensional vector; it normalises its input with :mod:`torchrl_srl.envs.normalisation`, the
one statement of how readings are scaled. :class:`~torchrl_srl.modules.embedding.MultimodalEncoder`
averages them into the shared embedding and gives them TensorDict keys.

Normalisation layers of the pixel encoder. The paper adds "normalization layers [31]" (batch
normalisation) to the Nature-DQN stack. Batch statistics are a poor fit for this model: the
observations and next observations of a batch are encoded in one call, so with batch norm a
state's embedding would depend on which other states share its batch (the slowness and
forward-dynamics targets would see it), and acting on a single observation needs running
statistics that drift away from the target network's. We use a per-sample normalisation instead:
``GroupNorm(1, C)`` after every convolution, i.e. layer normalisation over each sample's feature
map, with a learned per-channel affine. It normalises activations as the paper intends, behaves
identically in training and evaluation, and makes ``embedding(o)`` a function of ``o`` alone.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Iterator

import torch
import torch.nn.functional as F
from torch import nn

from torchrl_srl.envs.constants import CAR_DIM, IMAGE_CHANNELS, IMAGE_SIZE, NUM_TRACK_SENSORS
from torchrl_srl.envs.normalisation import normalise_car, normalise_pixels, normalise_track

#: Size of the shared state embedding (paper §IV: R^30).
EMBEDDING_DIM = 30

#: Nature-DQN convolutions (Mnih et al. 2015): (out channels, kernel, stride).
NATURE_CONVS: tuple[tuple[int, int, int], ...] = ((32, 8, 4), (64, 4, 2), (64, 3, 1))


_BF16_CONVOLUTIONS = contextvars.ContextVar("torchrl_srl_bf16_convolutions", default=False)


@contextlib.contextmanager
def bf16_convolutions() -> Iterator[None]:
    """Within this block :class:`PixelEncoder` runs its convolutions (with their GroupNorm and
    ReLU) under ``torch.autocast`` to bfloat16 and its final linear layer in fp32: other maths,
    for ``Updater(precision="bf16")``. Elsewhere (acting, evaluation) it computes in fp32."""
    token = _BF16_CONVOLUTIONS.set(True)
    try:
        yield
    finally:
        _BF16_CONVOLUTIONS.reset(token)


def _conv_out(size: int) -> int:
    for _, kernel, stride in NATURE_CONVS:
        size = (size - kernel) // stride + 1
    return size


class PixelEncoder(nn.Sequential):
    """o^RGB (uint8, (*B, 3, 64, 64)) -> (*B, 30): Nature-DQN convs with GroupNorm, then linear.

    No final fully connected layer of the DQN stack (appendix); the single linear layer to the
    embedding follows the flattened 64x4x4 feature map. (The encoders subclass ``nn.Sequential``
    rather than holding one: a flatter module tree makes TorchRL's parameter swapping cheaper.)

    >>> import torch
    >>> PixelEncoder()(torch.zeros(2, 3, 64, 64, dtype=torch.uint8)).shape
    torch.Size([2, 30])
    """

    def __init__(self, embedding_dim: int = EMBEDDING_DIM) -> None:
        layers: list[nn.Module] = []
        in_channels = IMAGE_CHANNELS
        for out_channels, kernel, stride in NATURE_CONVS:
            layers += [
                nn.Conv2d(in_channels, out_channels, kernel, stride),
                nn.GroupNorm(1, out_channels),
                nn.ReLU(),
            ]
            in_channels = out_channels
        side = _conv_out(IMAGE_SIZE)
        super().__init__(*layers, nn.Flatten(), nn.Linear(in_channels * side * side, embedding_dim))

    def forward(self, pixels: torch.Tensor) -> torch.Tensor:
        batch_shape = pixels.shape[:-3]
        image = normalise_pixels(pixels.reshape(-1, *pixels.shape[-3:]))
        if not _BF16_CONVOLUTIONS.get():
            return super().forward(image).reshape(*batch_shape, -1)
        *convolutions, flatten, linear = self
        with torch.autocast(image.device.type, dtype=torch.bfloat16):
            for layer in convolutions:
                image = layer(image)
        return linear(flatten(image).float()).reshape(*batch_shape, -1)


def run_layers(layers: nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """``layers``' forward with its ``Linear`` and ``ReLU`` layers run as their functions (the
    same kernels on the same tensors), without a module call per layer: at the vector encoders'
    sizes the calls cost a third of the encoding."""
    for layer in layers:
        if type(layer) is nn.Linear:
            x = F.linear(x, layer.weight, layer.bias)
        elif type(layer) is nn.ReLU and not layer.inplace:
            x = torch.relu(x)
        else:
            x = layer(x)
    return x


class TrackEncoder(nn.Sequential):
    """o^T (19 range finders, metres) -> 30: FC 50 - ReLU - FC 25 - ReLU - linear.

    >>> import torch
    >>> TrackEncoder()(torch.full((2, 19), 200.0)).shape
    torch.Size([2, 30])
    """

    def __init__(self, embedding_dim: int = EMBEDDING_DIM) -> None:
        super().__init__(
            nn.Linear(NUM_TRACK_SENSORS, 50),
            nn.ReLU(),
            nn.Linear(50, 25),
            nn.ReLU(),
            nn.Linear(25, embedding_dim),
        )

    def forward(self, track: torch.Tensor) -> torch.Tensor:
        return run_layers(self, normalise_track(track))


class CarEncoder(nn.Sequential):
    """o^C (speed, 4 wheel spins) -> 30: FC 25 - ReLU - linear.

    >>> import torch
    >>> CarEncoder()(torch.zeros(2, 5)).shape
    torch.Size([2, 30])
    """

    def __init__(self, embedding_dim: int = EMBEDDING_DIM) -> None:
        super().__init__(nn.Linear(CAR_DIM, 25), nn.ReLU(), nn.Linear(25, embedding_dim))

    def forward(self, car: torch.Tensor) -> torch.Tensor:
        return run_layers(self, normalise_car(car))

"""The true state each backend reports under ``"state"``, as named columns of one matrix."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from torchrl_srl.envs.constants import (
    ANGLE_KEY,
    CURVATURE_KEY,
    CURVATURE_LOOKAHEAD_M,
    DISTANCE_KEY,
    SPEED_KEY,
    TRACK_POS_KEY,
)

#: The column names, in order: one per scalar, one per curvature lookahead distance.
QUANTITIES: tuple[str, ...] = (
    "track_pos",
    "angle",
    "speed_mps",
    "distance_m",
    *(f"curvature_ahead_{d:g}m" for d in CURVATURE_LOOKAHEAD_M),
)
_KEYS = (TRACK_POS_KEY, ANGLE_KEY, SPEED_KEY, DISTANCE_KEY, CURVATURE_KEY)


def ground_truth(data: TensorDictBase) -> torch.Tensor:
    """(N, len(QUANTITIES)) float64: the ``("state", ...)`` entries of ``data``'s N states.

    ``data`` may have any batch shape; it is flattened in row-major order (N = data.numel()),
    the order :func:`torch.Tensor.reshape` gives every other entry of ``data``.
    """
    missing = [key for key in _KEYS if key not in data.keys(include_nested=True)]
    if missing:
        raise KeyError(
            f"no ground truth {missing} in the data (keys {sorted(map(str, data.keys()))}): "
            "expected the env's observations with their 'state' entries"
        )
    columns = [data.get(key).reshape(data.numel(), -1) for key in _KEYS]
    return torch.cat(columns, dim=1).double()

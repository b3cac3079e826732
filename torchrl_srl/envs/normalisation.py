"""How the raw sensor readings are scaled for the network: the one place this is stated.

Envs emit physical units (``track`` in metres with -1 off the track, ``car`` in m/s and rad/s,
``pixels`` as uint8) so that replay stays compact and the readings keep their meaning; the model's
encoders call these functions on their inputs.
"""

from __future__ import annotations

import torch

from torchrl_srl.envs.constants import TRACK_OFF_VALUE, TRACK_SENSOR_RANGE_M

#: Scale for the longitudinal speed: ~180 km/h maps to 1.
SPEED_SCALE_MPS = 50.0
#: Scale for wheel spin: a 0.33 m wheel at SPEED_SCALE_MPS turns at about 150 rad/s.
WHEEL_SPIN_SCALE_RADPS = 150.0


def normalise_track(track: torch.Tensor) -> torch.Tensor:
    """Range finders to [0, 1] (distance / 200 m); the off-track reading stays exactly -1.

    Dividing -1 by 200 would blur "off the track" into "edge very close"; keeping -1 keeps it a
    distinct, easily separable input.
    """
    return torch.where(track == TRACK_OFF_VALUE, track, track / TRACK_SENSOR_RANGE_M)


#: The divisors of :func:`normalise_car`, for float32 readings on the CPU (made once: building
#: the tensor per call costs as much as the division).
_CAR_SCALE = torch.tensor([SPEED_SCALE_MPS] + [WHEEL_SPIN_SCALE_RADPS] * 4)


def normalise_car(car: torch.Tensor) -> torch.Tensor:
    """Speed and wheel spin rates to O(1): speed / 50 m/s, spin / 150 rad/s."""
    if car.dtype == _CAR_SCALE.dtype and car.device == _CAR_SCALE.device:
        return car / _CAR_SCALE
    return car / car.new_tensor([SPEED_SCALE_MPS] + [WHEEL_SPIN_SCALE_RADPS] * 4)


def normalise_pixels(pixels: torch.Tensor) -> torch.Tensor:
    """uint8 [0, 255] to float [0, 1]."""
    return pixels.float().div_(255.0)

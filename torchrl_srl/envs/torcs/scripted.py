"""A scripted lane-keeping policy over the six actions, for tests, benchmarks and smoke runs.

It reads only the ground truth (``("state", "angle")``, ``("state", "track_pos")``,
``("state", "speed_mps")``), so it drives any backend that fills the shared state keys.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from torchrl_srl.envs.actions import ACTION_TABLE
from torchrl_srl.envs.constants import ANGLE_KEY, SPEED_KEY, STATE_KEY, TRACK_POS_KEY

_BRAKE = next(i for i, (steer, ab) in enumerate(ACTION_TABLE) if steer == 0.0 and ab < 0)
_STRAIGHT = next(i for i, (steer, ab) in enumerate(ACTION_TABLE) if steer == 0.0 and ab > 0)


def _closest(steer: float, min_accel: float) -> int:
    return min(
        (i for i, (s, ab) in enumerate(ACTION_TABLE) if ab >= min_accel and s * steer > 0),
        key=lambda i: abs(ACTION_TABLE[i][0] - steer),
    )


class LaneKeepingPolicy:
    """Steer back to the centre line; brake above ``max_speed_mps``.

    The wanted steering is ``-(angle + gain * track_pos)`` (positive steers left; ``angle`` is
    positive when the car points left of the track axis, ``track_pos`` when it is left of the
    centre); below ``dead_band`` the car goes straight, otherwise it takes the nearest steering
    action of the table. Batched tensordicts are handled element-wise.
    """

    def __init__(self, max_speed_mps: float = 20.0, gain: float = 0.5, dead_band: float = 0.05):
        self.max_speed_mps = max_speed_mps
        self.gain = gain
        self.dead_band = dead_band
        self._hard_left = _closest(1.0, 0.0)
        self._hard_right = _closest(-1.0, 0.0)
        self._soft_left = _closest(0.01, 0.3)
        self._soft_right = _closest(-0.01, 0.3)

    def choose(self, angle: float, track_pos: float, speed: float) -> int:
        steer = -(angle + self.gain * track_pos)
        if speed > self.max_speed_mps:
            return _BRAKE
        if abs(steer) < self.dead_band:
            return _STRAIGHT
        if abs(steer) > 0.35:
            return self._hard_left if steer > 0 else self._hard_right
        return self._soft_left if steer > 0 else self._soft_right

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        if not td.batch_size:  # one car (TorcsEnv): three scalars, no list round trips
            state = td.get(STATE_KEY)
            action = self.choose(
                state.get("angle").item(),
                state.get("track_pos").item(),
                state.get("speed_mps").item(),
            )
            td.set("action", torch.full((), action, dtype=torch.int64))
            return td
        angle = td.get(ANGLE_KEY).reshape(-1).tolist()
        track_pos = td.get(TRACK_POS_KEY).reshape(-1).tolist()
        speed = td.get(SPEED_KEY).reshape(-1).tolist()
        actions = [self.choose(a, p, v) for a, p, v in zip(angle, track_pos, speed, strict=True)]
        td.set("action", torch.tensor(actions, dtype=torch.int64).reshape(td.batch_size))
        return td

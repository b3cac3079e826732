"""The stand-in as a single-car gymnasium env with a dict observation.

``gymnasium.make(GYM_ID, track="track2")`` after ``import torchrl_srl.envs`` (which registers it).
Observation: ``{"pixels": uint8 (3, 64, 64), "track": float32 (19,), "car": float32 (5,)}``
(``pixels`` is left out with ``pixels=False``); the ground truth is in ``info["state"]``. Action:
``Discrete(6)`` into :data:`torchrl_srl.envs.actions.ACTION_TABLE`. ``render()`` returns the camera
frame as (64, 64, 3) uint8 (``render_mode="rgb_array"``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import numpy as np
import torch
from gymnasium import spaces
from tensordict import TensorDict

from torchrl_srl.envs.actions import NUM_ACTIONS
from torchrl_srl.envs.constants import (
    CAR_DIM,
    CAR_KEY,
    IMAGE_CHANNELS,
    IMAGE_SIZE,
    NUM_TRACK_SENSORS,
    PIXELS_KEY,
    STATE_KEY,
    TRACK_KEY,
    TRACK_OFF_VALUE,
    TRACK_SENSOR_RANGE_M,
)
from torchrl_srl.envs.procedural.env import ProceduralRacingEnv

GYM_ID = "torchrl_srl/ProceduralRacing-v0"


class ProceduralRacingGymEnv(gymnasium.Env):
    """One car of :class:`ProceduralRacingEnv` behind the gymnasium API (CPU)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        track: str = "track1",
        *,
        pixels: bool = True,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if render_mode == "rgb_array" and not pixels:
            raise ValueError("render_mode='rgb_array' needs pixels=True")
        self.render_mode = render_mode
        self._env = ProceduralRacingEnv(track, batch_size=1, pixels=pixels, **env_kwargs)
        entries: dict[str, spaces.Space] = {}
        if pixels:
            entries[PIXELS_KEY] = spaces.Box(
                0, 255, (IMAGE_CHANNELS, IMAGE_SIZE, IMAGE_SIZE), dtype=np.uint8
            )
        entries[TRACK_KEY] = spaces.Box(
            TRACK_OFF_VALUE, TRACK_SENSOR_RANGE_M, (NUM_TRACK_SENSORS,), dtype=np.float32
        )
        # Speed and wheel spin are never negative (no reverse gear); there is no hard maximum.
        entries[CAR_KEY] = spaces.Box(0.0, np.inf, (CAR_DIM,), dtype=np.float32)
        self.observation_space = spaces.Dict(entries)
        self.action_space = spaces.Discrete(NUM_ACTIONS)
        self._last: TensorDict | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._env.set_seed(seed)
        obs = self._env.reset()
        self._last = obs
        return self._observation(obs), self._info(obs)

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an int in [0, {NUM_ACTIONS}), got {action!r}")
        td = TensorDict(action=torch.tensor([int(action)]), batch_size=[1])
        nxt = self._env.step(td)["next"]
        self._last = nxt
        return (
            self._observation(nxt),
            float(nxt["reward"].item()),
            bool(nxt["terminated"].item()),
            bool(nxt["truncated"].item()),
            self._info(nxt),
        )

    def render(self):
        if self.render_mode != "rgb_array" or self._last is None:
            return None
        return self._last[PIXELS_KEY][0].permute(1, 2, 0).numpy().copy()

    def _observation(self, td: TensorDict) -> dict[str, np.ndarray]:
        return {key: td[key][0].numpy().copy() for key in self.observation_space.spaces}

    @staticmethod
    def _info(td: TensorDict) -> dict[str, Any]:
        state = td[STATE_KEY][0]
        return {"state": {key: value.numpy().copy() for key, value in state.items()}}


def register_gym() -> None:
    """Register :data:`GYM_ID` with gymnasium (idempotent)."""
    if GYM_ID not in gymnasium.registry:
        gymnasium.register(
            id=GYM_ID, entry_point="torchrl_srl.envs.procedural.gym_api:ProceduralRacingGymEnv"
        )

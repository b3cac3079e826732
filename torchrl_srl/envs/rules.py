"""Reward eq. (12) and the paper's termination rules (§IV), shared by every backend.

One implementation for the stand-in and for TorcsEnv: both call :func:`reward` and
:class:`TerminationRules` on the same ground-truth quantities. Each rule takes tensors (any batch
shape: the stand-in's B cars) or plain Python numbers (one car: TorcsEnv reads its step's values
from the datagram as floats, and a dozen torch ops on 1-element tensors would cost more than the
whole TORCS round trip); the same expression serves both, only cos/sin come from ``torch`` or
``math``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeVar

import torch

Value = TypeVar("Value", torch.Tensor, float)


def _trig(x: torch.Tensor | float):
    """The module whose cos/sin apply to ``x``: torch for tensors, math for Python numbers."""
    return torch if isinstance(x, torch.Tensor) else math


def reward(speed_mps: Value, angle_rad: Value, track_pos: Value) -> Value:
    """Eq. (12): r_{t+1} = v_{t+1} (cos(alpha_{t+1}) - |sin(alpha_{t+1})| - |d_c_{t+1}|).

    ``speed_mps`` is the car's longitudinal speed v, ``angle_rad`` the angle alpha between the car
    and the track axis, ``track_pos`` the distance d_c from the centre line, normalised so that
    |d_c| = 1 at the track edge (|d_c| > 1 off the track, which the reward keeps penalising).
    """
    trig = _trig(angle_rad)
    return speed_mps * (trig.cos(angle_rad) - abs(trig.sin(angle_rad)) - abs(track_pos))


@dataclass(frozen=True)
class TerminationRules:
    """When an episode ends (§IV), with the thresholds the paper leaves open made explicit.

    ``terminated`` (no bootstrapping, T = 0 in eq. 2) when the car points the wrong way
    (cos(alpha) < 0), when it has stopped (speed below ``stop_speed_mps``) after the initial
    ``grace_period_s`` of simulated time, or when a lap is complete. ``truncated`` (bootstrapping
    allowed) when the episode reaches ``max_episode_steps`` env steps; ``None`` disables it.
    Both take tensors (bool tensors out) or Python numbers (bools out), like :func:`reward`.
    """

    grace_period_s: float = 5.0
    stop_speed_mps: float = 0.5
    max_episode_steps: int | None = 2000

    def __post_init__(self) -> None:
        if not self.grace_period_s >= 0:
            raise ValueError(f"grace_period_s must be >= 0 s, got {self.grace_period_s!r}")
        if not self.stop_speed_mps >= 0:
            raise ValueError(f"stop_speed_mps must be >= 0 m/s, got {self.stop_speed_mps!r}")
        if self.max_episode_steps is not None and (
            isinstance(self.max_episode_steps, bool)
            or not isinstance(self.max_episode_steps, int)
            or self.max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps must be a positive int or None, got {self.max_episode_steps!r}"
            )

    def terminated(
        self,
        angle_rad: torch.Tensor | float,
        speed_mps: torch.Tensor | float,
        elapsed_s: torch.Tensor | float,
        lap_complete: torch.Tensor | bool,
    ) -> torch.Tensor | bool:
        wrong_way = _trig(angle_rad).cos(angle_rad) < 0
        stopped = (elapsed_s > self.grace_period_s) & (speed_mps < self.stop_speed_mps)
        return wrong_way | stopped | lap_complete

    def truncated(self, step_count: torch.Tensor | int) -> torch.Tensor | bool:
        if self.max_episode_steps is None:
            if not isinstance(step_count, torch.Tensor):
                return False
            return torch.zeros_like(step_count, dtype=torch.bool)
        return step_count >= self.max_episode_steps

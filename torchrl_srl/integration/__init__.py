"""Integration methods (§III): update schedules, rl/sim/alt updates, evaluation protocol."""

from torchrl_srl.integration.performance import TrackScale, normalised_performance, track_scales
from torchrl_srl.integration.schedule import UpdateSchedule

__all__ = ["TrackScale", "UpdateSchedule", "normalised_performance", "track_scales"]

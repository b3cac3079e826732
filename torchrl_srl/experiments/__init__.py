"""Experiment analysis: the paper's normalised performance (§IV) over runs' records."""

from torchrl_srl.experiments.performance import TrackScale, normalised_performance, track_scales

__all__ = ["TrackScale", "normalised_performance", "track_scales"]

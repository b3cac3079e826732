"""The paper's normalised performance (§IV), computed when runs are aggregated.

Performance is the mean reward observed during an episode, normalised per track between 0 and 1:
0 is the mean reward during the first episode of the trials on that track (controllers untrained),
1 is the best mean reward observed for any single episode over all experiments on that track.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class TrackScale:
    zero: float  # mean over runs of the first training episode's mean reward
    one: float  # best single-episode mean reward over all experiments on the track

    def normalise(self, mean_reward: float) -> float:
        span = self.one - self.zero
        if span <= 0:
            raise ValueError(
                f"cannot normalise: the best episode ({self.one}) is not above the first-episode "
                f"level ({self.zero}) on this track"
            )
        return (mean_reward - self.zero) / span


def track_scales(episodes: Iterable[Mapping[str, object]]) -> dict[str, TrackScale]:
    """Per-track scales from episode records.

    Each record is a mapping with ``track`` (str), ``run`` (hashable run id), ``episode`` (int,
    0 for a run's first training episode on that track; evaluation episodes may use any index
    >= 1) and ``mean_reward`` (float). Records of every method on a track must be passed together:
    the scale is shared by all experiments on the same track.
    """
    first: dict[str, list[float]] = defaultdict(list)
    best: dict[str, float] = {}
    for record in episodes:
        try:
            track, episode = str(record["track"]), int(record["episode"])
            mean_reward = float(record["mean_reward"])
        except KeyError as missing:
            raise ValueError(
                f"episode record {dict(record)!r} lacks {missing}; expected keys "
                "track, run, episode, mean_reward"
            ) from None
        if episode == 0:
            first[track].append(mean_reward)
        best[track] = max(best.get(track, mean_reward), mean_reward)
    missing_first = sorted(set(best) - set(first))
    if missing_first:
        raise ValueError(f"no first episode (episode == 0) recorded on tracks {missing_first}")
    return {
        track: TrackScale(zero=sum(first[track]) / len(first[track]), one=best[track])
        for track in best
    }


def normalised_performance(
    mean_reward: float, track: str, scales: Mapping[str, TrackScale]
) -> float:
    """``mean_reward`` observed on ``track`` on the paper's 0-1 scale."""
    if track not in scales:
        raise ValueError(f"no scale for track {track!r}; known tracks: {sorted(scales)}")
    return scales[track].normalise(mean_reward)

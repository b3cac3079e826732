"""Each run's training and test curves on the paper's normalised scale (§IV, Fig. 3).

The scale of a track comes from the training episodes of every run in the folder on that track
(:func:`~torchrl_srl.experiments.performance.track_scales`). Curves are read at the runs'
evaluation points. A run evaluates at the first episode end past each multiple of
``eval.interval_steps`` and at its last step, so its points are named by that nominal step
(the multiple, or ``total_steps``), which all runs of a budget share.

- training performance at a point: the mean normalised reward of the training episodes that
  ended since the previous evaluation (the earlier value while one long episode runs);
- test performance at a point: each test track's evaluation of the best parameters so far,
  normalised with that track's scale; one value per (train track, test track) pair.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from torchrl_srl.experiments.performance import TrackScale, track_scales
from torchrl_srl.experiments.records import RunRecords


@dataclass(frozen=True)
class RunCurves:
    steps: tuple[int, ...]
    train: tuple[float, ...]
    test: Mapping[str, tuple[float, ...]]  # test track -> performance at each step


def folder_scales(runs: list[RunRecords]) -> dict[str, TrackScale]:
    """Each track's scale; refuses a test track no run of the folder trained on."""
    scales = track_scales(
        {**episode, "track": run.train_track, "run": run.name}
        for run in runs
        for episode in run.episodes
    )
    unscaled = sorted({t for run in runs for t in run.test_tracks} - set(scales))
    if unscaled:
        raise ValueError(
            f"no run of this folder trained on the test tracks {unscaled}, so their scale "
            "(§IV) is unknown: a report needs every track of the pool trained on"
        )
    return scales


def nominal_step(env_steps: int, interval: int, total_steps: int) -> int:
    return total_steps if env_steps >= total_steps else env_steps // interval * interval


def run_curves(run: RunRecords, scales: Mapping[str, TrackScale]) -> RunCurves:
    interval, total = run.eval_interval_steps, run.total_steps
    test: dict[str, dict[int, float]] = {track: {} for track in run.test_tracks}
    actual: dict[int, int] = {}  # nominal step -> the env steps the evaluation ran at
    for record in run.evaluations:
        step = nominal_step(record["env_steps"], interval, total)
        actual[step] = record["env_steps"]
        test[record["track"]][step] = scales[record["track"]].normalise(record["mean_reward"])
    steps = sorted(actual)
    episodes = sorted(run.episodes, key=lambda e: e["env_steps"])
    train, previous, last = [], 0, None
    for step in steps:
        ended = [e["mean_reward"] for e in episodes if previous < e["env_steps"] <= actual[step]]
        if ended:
            last = scales[run.train_track].normalise(sum(ended) / len(ended))
        elif last is None:  # no episode ended yet: the first one's level
            last = scales[run.train_track].normalise(episodes[0]["mean_reward"])
        train.append(last)
        previous = actual[step]
    return RunCurves(
        steps=tuple(steps),
        train=tuple(train),
        test={track: tuple(per_step[s] for s in steps) for track, per_step in test.items()},
    )

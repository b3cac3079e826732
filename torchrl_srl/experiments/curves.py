"""Each run's training and test curves on the paper's normalised scale (§IV, Fig. 3).

The scale of a track comes from the training episodes of every run in the folder on that track
(:func:`~torchrl_srl.experiments.performance.track_scales`). Curves are read at the points all
runs of a budget share, each multiple of ``eval.interval_steps`` and ``total_steps``; a run
evaluates at the first episode end at or past each point, and at its last step.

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


def evaluation_points(interval: int, total_steps: int) -> tuple[int, ...]:
    """The nominal points every run of a budget is read at: each multiple of the interval
    below ``total_steps``, then ``total_steps``."""
    return (*range(interval, total_steps, interval), total_steps)


def run_curves(run: RunRecords, scales: Mapping[str, TrackScale]) -> RunCurves:
    steps = evaluation_points(run.eval_interval_steps, run.total_steps)
    evaluated = sorted({record["env_steps"] for record in run.evaluations})
    # A point's evaluation is the first at or after it (it runs at the next episode end, and
    # one long episode can carry two points to the same evaluation).
    actual = {step: next(a for a in evaluated if a >= step) for step in steps[:-1]}
    actual[steps[-1]] = evaluated[-1]
    test = {track: [] for track in run.test_tracks}
    by_step_track = {(r["env_steps"], r["track"]): r["mean_reward"] for r in run.evaluations}
    for step in steps:
        for track in run.test_tracks:
            reward = by_step_track[(actual[step], track)]
            test[track].append(scales[track].normalise(reward))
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
        steps=steps,
        train=tuple(train),
        test={track: tuple(values) for track, values in test.items()},
    )

"""The statistics of a report: the paper's and the field's current standard.

- the paper's: mean ± half a standard deviation over runs (Figs. 3-6);
- rliable's (Agarwal et al., NeurIPS 2021): the interquartile mean (IQM) and the probability of
  improvement, with stratified-bootstrap 95% percentile confidence intervals (runs resampled
  with replacement within each task, a task being a train track or a (train, test) pair).

Point estimates are rliable's own functions. The bootstrap is rliable's stratified bootstrap
written with array operations: rliable draws its resamples one at a time in Python through
``arch``, which took ~10 s per IQM interval and ~60 s per probability of improvement on this
project's 2-core machines at 2000 resamples; this takes milliseconds, and
``tests/experiments/test_statistics.py`` checks it against rliable's intervals. Every bootstrap
draws from ``numpy.random.default_rng(BOOTSTRAP_SEED)``, so the same scores give the same
intervals, bit for bit. With one run a task there is nothing to resample (every resample is the
matrix itself): the interval is undefined, NaN, not the zero-width one a bootstrap would give.
"""

from __future__ import annotations

import numpy as np
import scipy.stats
from rliable import metrics

BOOTSTRAP_SEED = 0
BOOTSTRAP_REPS = 2000
CONFIDENCE = 0.95
NO_INTERVAL = float("nan")  # either bound of an interval that one run a task cannot give


def mean_half_std(values) -> tuple[float, float]:
    values = np.asarray(values, dtype=float)
    return float(values.mean()), float(values.std() / 2)


def stratified_resamples(scores: np.ndarray, rng: np.random.Generator, reps: int) -> np.ndarray:
    """``reps`` resamples of a (runs x tasks) matrix, runs drawn within each task: (reps, runs,
    tasks)."""
    runs, tasks = scores.shape
    rows = rng.integers(0, runs, size=(reps, runs, tasks))
    return scores[rows, np.arange(tasks)]


def _percentile_interval(samples: np.ndarray) -> tuple[float, float]:
    tail = (1 - CONFIDENCE) / 2 * 100
    low, high = np.percentile(samples, [tail, 100 - tail])
    return float(low), float(high)


def _one_run_a_task(*matrices: np.ndarray) -> bool:
    return any(matrix.shape[0] < 2 for matrix in matrices)


def iqm_with_ci(scores) -> tuple[float, float, float]:
    """IQM of a (runs x tasks) score matrix and its stratified-bootstrap 95% CI."""
    scores = np.asarray(scores, dtype=float)
    if _one_run_a_task(scores):
        return float(metrics.aggregate_iqm(scores)), NO_INTERVAL, NO_INTERVAL
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    samples = stratified_resamples(scores, rng, BOOTSTRAP_REPS).reshape(BOOTSTRAP_REPS, -1)
    iqms = scipy.stats.trim_mean(samples, proportiontocut=0.25, axis=1)
    return (float(metrics.aggregate_iqm(scores)), *_percentile_interval(iqms))


def mean_with_ci(scores) -> tuple[float, float, float]:
    """Mean of a (runs x tasks) score matrix and its stratified-bootstrap 95% CI."""
    scores = np.asarray(scores, dtype=float)
    if _one_run_a_task(scores):
        return float(scores.mean()), NO_INTERVAL, NO_INTERVAL
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    means = stratified_resamples(scores, rng, BOOTSTRAP_REPS).mean(axis=(1, 2))
    return (float(scores.mean()), *_percentile_interval(means))


def probability_of_improvement(scores_x, scores_y) -> tuple[float, float, float]:
    """P(X > Y), the Mann-Whitney probability averaged over tasks, of two (runs x tasks) score
    matrices, with its stratified-bootstrap 95% CI (both resampled, independently)."""
    scores_x, scores_y = np.asarray(scores_x, dtype=float), np.asarray(scores_y, dtype=float)
    point = float(metrics.probability_of_improvement(scores_x, scores_y))
    if _one_run_a_task(scores_x, scores_y):
        return point, NO_INTERVAL, NO_INTERVAL
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    x = stratified_resamples(scores_x, rng, BOOTSTRAP_REPS)[:, :, None, :]
    y = stratified_resamples(scores_y, rng, BOOTSTRAP_REPS)[:, None, :, :]
    # Ties count one half, as in the Mann-Whitney U statistic rliable uses.
    wins = (x > y).mean(axis=(1, 2)) + 0.5 * (x == y).mean(axis=(1, 2))
    return (point, *_percentile_interval(wins.mean(axis=1)))

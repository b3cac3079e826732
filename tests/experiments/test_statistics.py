import warnings

import numpy as np
import pytest
from rliable import library, metrics

from torchrl_srl.experiments.statistics import (
    iqm_with_ci,
    mean_half_std,
    mean_with_ci,
    probability_of_improvement,
)

SCORES = np.random.default_rng(3).normal(size=(4, 6))


def _rliable_interval(scores, func, reps=400):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        _, interval = library.get_interval_estimates(
            scores, func, reps=reps, random_state=np.random.RandomState(0)
        )
    return np.ravel(next(iter(interval.values())))


def test_iqm_interval_matches_rliables_stratified_bootstrap():
    point, low, high = iqm_with_ci(SCORES)
    assert point == pytest.approx(metrics.aggregate_iqm(SCORES))
    theirs = _rliable_interval({"x": SCORES}, lambda x: np.array([metrics.aggregate_iqm(x)]))
    assert [low, high] == pytest.approx(list(theirs), abs=0.06)


@pytest.mark.slow
def test_probability_of_improvement_interval_matches_rliable():
    better = SCORES + 0.8
    point, low, high = probability_of_improvement(better, SCORES)
    assert point == pytest.approx(metrics.probability_of_improvement(better, SCORES))
    theirs = _rliable_interval({"x,y": (better, SCORES)}, metrics.probability_of_improvement, 200)
    assert [low, high] == pytest.approx(list(theirs), abs=0.06)


def test_intervals_are_deterministic_and_contain_the_point():
    assert mean_with_ci(SCORES) == mean_with_ci(SCORES.copy())
    point, low, high = mean_with_ci(SCORES)
    assert low < point < high
    assert probability_of_improvement(SCORES, SCORES)[0] == 0.5


def test_mean_half_std_is_the_papers_statistic():
    assert mean_half_std([1.0, 3.0]) == (2.0, 0.5)


def test_one_run_a_task_gives_the_point_and_no_interval():
    # Every stratified resample of one run a task is the matrix itself: a zero-width interval
    # would read as certainty.
    one = SCORES[:1]
    for point, low, high in (
        iqm_with_ci(one),
        mean_with_ci(one),
        probability_of_improvement(one + 0.5, one),
        probability_of_improvement(SCORES, one),
    ):
        assert np.isfinite(point) and np.isnan(low) and np.isnan(high)
    assert iqm_with_ci(one)[0] == pytest.approx(metrics.aggregate_iqm(one))

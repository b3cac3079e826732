"""The run's progress bar: env steps plus the evaluations still to come, and recent rewards.

Its unit is the env step, training and evaluation alike: each evaluation counts as the
``eval.steps`` x test tracks env steps it runs, so the ETA includes the evaluations ahead.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable

from tqdm import tqdm

#: Training episodes the bar's reward averages over.
RECENT_EPISODES = 20


class Progress:
    """``tqdm`` over ``total_steps`` training steps and the evaluations every ``eval_interval``."""

    def __init__(
        self,
        *,
        total_steps: int,
        done_steps: int,
        eval_interval: int,
        steps_per_eval: int,
        enabled: bool,
    ) -> None:
        self.steps_per_eval = steps_per_eval
        # One evaluation each time a multiple of the interval is passed, and one at the end.
        evals = math.ceil(total_steps / eval_interval)
        evals_done = min(done_steps // eval_interval, evals)
        self.recent_rewards: deque[float] = deque(maxlen=RECENT_EPISODES)
        self.bar = tqdm(
            total=total_steps + evals * steps_per_eval,
            initial=done_steps + evals_done * steps_per_eval,
            unit="step",
            disable=not enabled,
            dynamic_ncols=True,
        )

    def collected(self, steps: int, episode_mean_rewards: Iterable[float]) -> None:
        self.recent_rewards.extend(episode_mean_rewards)
        if self.recent_rewards:
            mean = sum(self.recent_rewards) / len(self.recent_rewards)
            self.bar.set_postfix(reward=f"{mean:.3f}", refresh=False)
        self.bar.update(steps)

    def evaluated(self) -> None:
        self.bar.update(self.steps_per_eval)

    def close(self) -> None:
        self.bar.close()

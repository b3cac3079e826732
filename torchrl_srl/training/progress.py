"""The run's progress bar: training steps, the evaluations apart, recent rewards and an ETA.

The bar counts the run's ``total_steps`` training env steps; the evaluations are shown apart
(``evals=1/4``). The ETA is the remaining training steps at the recent cost of a training step
(collection and updates, averaged over about :data:`RATE_WINDOW_STEPS` steps, so that the cheap
steps before updates start do not linger) plus the evaluations still to come at the cost of the
last one (before the first, each is counted as ``steps_per_eval`` training steps).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Iterable

from tqdm import tqdm

#: Training episodes the bar's reward averages over.
RECENT_EPISODES = 20
#: Training steps the per-step cost of the ETA averages over (an exponential window).
RATE_WINDOW_STEPS = 2000


class Progress:
    """``tqdm`` over ``total_steps`` training steps, with the evaluations every
    ``eval_interval`` steps (and one at the end) counted apart and in the ETA.

    The loop calls :meth:`collected` after each chunk, :meth:`evaluating` and :meth:`evaluated`
    around each evaluation. ``clock`` is for tests.
    """

    def __init__(
        self,
        *,
        total_steps: int,
        done_steps: int,
        eval_interval: int,
        steps_per_eval: int,
        enabled: bool,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.total_steps = total_steps
        self.done_steps = done_steps  # counted here too: a disabled tqdm counts nothing
        self.steps_per_eval = steps_per_eval
        # One evaluation each time a multiple of the interval is passed, and one at the end.
        self.evals_total = math.ceil(total_steps / eval_interval)
        self.evals_done = min(done_steps // eval_interval, self.evals_total)
        self.recent_rewards: deque[float] = deque(maxlen=RECENT_EPISODES)
        self.clock = clock
        self.step_seconds: float | None = None  # recent cost of one training step
        self.eval_seconds: float | None = None  # cost of the last evaluation
        self._since = clock()  # start of the training time not yet accounted for
        self._eval_start: float | None = None
        self.bar = tqdm(
            total=total_steps,
            initial=done_steps,
            unit="step",
            disable=not enabled,
            dynamic_ncols=True,
            # tqdm's own remaining time assumes a constant rate and no evaluations: ours instead.
            bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]",
        )
        self._show()

    def collected(self, steps: int, episode_mean_rewards: Iterable[float]) -> None:
        now = self.clock()
        if steps > 0:
            per_step = (now - self._since) / steps
            weight = min(1.0, steps / RATE_WINDOW_STEPS)
            self.step_seconds = (
                per_step
                if self.step_seconds is None
                else (1 - weight) * self.step_seconds + weight * per_step
            )
        self._since = now
        self.recent_rewards.extend(episode_mean_rewards)
        self.done_steps += steps
        self.bar.update(steps)
        self._show()

    def evaluating(self) -> None:
        self._eval_start = self.clock()

    def evaluated(self) -> None:
        now = self.clock()
        if self._eval_start is not None:
            self.eval_seconds = now - self._eval_start
            # The evaluation is not training time: the next chunk's cost starts after it.
            self._since += self.eval_seconds
            self._eval_start = None
        self.evals_done = min(self.evals_done + 1, self.evals_total)
        self._show()

    def eta_seconds(self) -> float | None:
        """Seconds until the run ends: remaining training steps and evaluations."""
        if self.step_seconds is None:
            return None
        evals_left = self.evals_total - self.evals_done
        eval_cost = (
            self.eval_seconds
            if self.eval_seconds is not None
            else self.steps_per_eval * self.step_seconds
        )
        return (self.total_steps - self.done_steps) * self.step_seconds + evals_left * eval_cost

    def _show(self) -> None:
        postfix = {"evals": f"{self.evals_done}/{self.evals_total}"}
        if self.recent_rewards:
            postfix["reward"] = f"{sum(self.recent_rewards) / len(self.recent_rewards):.3f}"
        eta = self.eta_seconds()
        if eta is not None:
            postfix["eta"] = tqdm.format_interval(eta)
        self.bar.set_postfix(postfix, refresh=False)

    def close(self) -> None:
        self.bar.close()

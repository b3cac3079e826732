"""How many updates follow a batch of new experience (§V "Experience reuse", appendix).

After each episode its N_new transitions enter the replay buffer and K * N_new / k updates follow,
so that every experience is sampled K times in expectation as part of a mini-batch of size k
(K = 16 sample reuse, k = 16 batch size in the paper). K * N_new / k is rarely an integer; the
fractional part is carried to the next call, so the long-run update-to-data ratio is exactly K / k
instead of drifting by a rounding per episode.
"""

from __future__ import annotations

import math


class UpdateSchedule:
    """Number of updates owed for each chunk of newly stored transitions.

    With a batched env (B cars), call it with the transitions of every finished chunk, whatever its
    size: the update-to-data ratio K / k is the same as the per-episode schedule of the paper,
    only the granularity at which updates are interleaved with collection changes.

    >>> schedule = UpdateSchedule(sample_reuse=16, batch_size=16)  # K = k = 16
    >>> schedule.updates_for(100), schedule.updates_for(1)
    (100, 1)
    >>> half = UpdateSchedule(sample_reuse=8, batch_size=16)
    >>> [half.updates_for(3) for _ in range(2)]  # the fraction is carried to the next chunk
    [1, 2]
    """

    def __init__(self, sample_reuse: float = 16, batch_size: int = 16) -> None:
        if isinstance(sample_reuse, bool) or not (
            isinstance(sample_reuse, int | float)
            and math.isfinite(sample_reuse)
            and sample_reuse > 0
        ):
            raise ValueError(f"sample_reuse must be a positive number, got {sample_reuse!r}")
        if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
            raise ValueError(f"batch_size must be a positive int, got {batch_size!r}")
        self.sample_reuse = sample_reuse
        self.batch_size = batch_size
        self._owed = 0.0  # updates owed but not yet handed out (always in [0, 1))

    def updates_for(self, num_new_transitions: int) -> int:
        """Updates to run now for ``num_new_transitions`` freshly stored transitions."""
        if num_new_transitions < 0:
            raise ValueError(f"num_new_transitions must be >= 0, got {num_new_transitions!r}")
        self._owed += self.sample_reuse * num_new_transitions / self.batch_size
        due = math.floor(self._owed + 1e-9)
        self._owed = max(self._owed - due, 0.0)
        return due

    def state_dict(self) -> dict[str, float]:
        return {"owed": self._owed}

    def load_state_dict(self, state: dict[str, float]) -> None:
        self._owed = float(state["owed"])

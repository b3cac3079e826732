from torchrl_srl.training.progress import Progress


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_the_bar_counts_training_steps_and_the_evaluations_apart():
    # 25k steps, an evaluation at 10k, 20k and the end, each 3 tracks x 2000 steps.
    progress = Progress(
        total_steps=25000, done_steps=12000, eval_interval=10000, steps_per_eval=6000, enabled=True
    )
    assert progress.bar.total == 25000 and progress.bar.n == 12000  # resumed after the first
    assert progress.evals_done == 1 and progress.evals_total == 3
    progress.collected(500, [1.0, 3.0])
    progress.evaluating()
    progress.evaluated()
    assert progress.bar.n == 12500 and progress.evals_done == 2
    assert "evals=2/3" in progress.bar.postfix and "reward=2.000" in progress.bar.postfix
    progress.close()


def _simulate(progress, clock, *, total, chunk, cheap_until, cheap_s, step_s, interval, eval_s):
    """A run: steps cost ``cheap_s`` until ``cheap_until`` (no updates yet), then ``step_s``;
    every ``interval`` steps an evaluation of ``eval_s``. Yields (ETA, true remaining time)
    after each evaluation but the last."""
    steps, etas = 0, []
    while steps < total:
        cost = cheap_s if steps < cheap_until else step_s
        clock.now += chunk * cost
        steps += chunk
        progress.collected(chunk, [1.0])
        if steps % interval == 0:
            progress.evaluating()
            clock.now += eval_s
            progress.evaluated()
            etas.append((steps, clock.now, progress.eta_seconds()))
    end = clock.now
    return [(steps, eta, end - at) for steps, at, eta in etas if steps < total]


def test_after_the_first_evaluation_the_eta_is_within_a_quarter_of_the_remaining_time():
    clock = Clock()
    progress = Progress(
        total_steps=300_000,
        done_steps=0,
        eval_interval=10_000,
        steps_per_eval=6000,
        enabled=False,
        clock=clock,
    )
    # Random actions and no updates for the first 2000 steps (30x cheaper), then updates;
    # an evaluation costs as much as 2500 training steps.
    checks = _simulate(
        progress,
        clock,
        total=300_000,
        chunk=500,
        cheap_until=2000,
        cheap_s=0.0002,
        step_s=0.006,
        interval=10_000,
        eval_s=15.0,
    )
    assert len(checks) == 29
    for steps, eta, remaining in checks:
        assert abs(eta - remaining) <= 0.25 * remaining, (steps, eta, remaining)

from torchrl_srl.training.progress import Progress


def test_the_bar_counts_the_evaluations_ahead_and_the_recent_reward():
    # 25k steps, an evaluation at 10k, 20k and the end, each 3 tracks x 2000 steps.
    progress = Progress(
        total_steps=25000, done_steps=12000, eval_interval=10000, steps_per_eval=6000, enabled=True
    )
    assert progress.bar.total == 25000 + 3 * 6000
    assert progress.bar.n == 12000 + 6000  # resumed after the first evaluation
    progress.collected(500, [1.0, 3.0])
    progress.evaluated()
    assert progress.bar.n == 12000 + 500 + 2 * 6000
    assert progress.bar.postfix == "reward=2.000"
    progress.close()

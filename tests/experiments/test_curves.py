from torchrl_srl.experiments.curves import evaluation_points, run_curves
from torchrl_srl.experiments.performance import TrackScale
from torchrl_srl.experiments.records import RunRecords

SCALES = {t: TrackScale(zero=0.0, one=10.0) for t in ("track1", "track2")}


def _run(evaluations, episodes):
    return RunRecords(
        variant="alt",
        train_track="track1",
        seed=0,
        name="alt/track1/seed0",
        total_steps=600,
        eval_interval_steps=250,
        test_tracks=("track2",),
        episodes=tuple(episodes),
        evaluations=tuple({"track": "track2", **e} for e in evaluations),
    )


def test_every_run_is_read_at_the_budgets_points():
    assert evaluation_points(250, 600) == (250, 500, 600)


def test_a_point_an_episode_spanned_takes_the_next_evaluation():
    # One episode ran from 240 to 600 steps: the evaluations due at 500 and 600 both ran at 600.
    run = _run(
        [{"env_steps": 251, "mean_reward": 2.0}, {"env_steps": 600, "mean_reward": 6.0}],
        [
            {"env_steps": 100, "episode": 0, "mean_reward": 1.0},
            {"env_steps": 251, "episode": 1, "mean_reward": 3.0},
            {"env_steps": 600, "episode": 2, "mean_reward": 5.0},
        ],
    )
    curves = run_curves(run, SCALES)
    assert curves.steps == (250, 500, 600)
    assert curves.test["track2"] == (0.2, 0.6, 0.6)
    assert curves.train == (0.2, 0.5, 0.5)

import pytest

from torchrl_srl.experiments import normalised_performance, track_scales


def _records():
    return [
        {"track": "track1", "run": "rl-0", "episode": 0, "mean_reward": 1.0},
        {"track": "track1", "run": "rl-1", "episode": 0, "mean_reward": 3.0},
        {"track": "track1", "run": "rl-0", "episode": 5, "mean_reward": 12.0},
        {"track": "track1", "run": "alt-0", "episode": 0, "mean_reward": 2.0},
        {"track": "track1", "run": "alt-0", "episode": 9, "mean_reward": 22.0},
        {"track": "track2", "run": "rl-0", "episode": 0, "mean_reward": -4.0},
        {"track": "track2", "run": "rl-0", "episode": 1, "mean_reward": 6.0},
    ]


def test_zero_is_mean_first_episode_and_one_is_best_episode_per_track():
    scales = track_scales(_records())
    assert scales["track1"].zero == pytest.approx(2.0)
    assert scales["track1"].one == pytest.approx(22.0)
    assert normalised_performance(12.0, "track1", scales) == pytest.approx(0.5)
    assert normalised_performance(-4.0, "track2", scales) == pytest.approx(0.0)
    assert normalised_performance(6.0, "track2", scales) == pytest.approx(1.0)


def test_unknown_track_and_missing_fields_are_named():
    scales = track_scales(_records())
    with pytest.raises(ValueError, match="track9"):
        normalised_performance(1.0, "track9", scales)
    with pytest.raises(ValueError, match="mean_reward"):
        track_scales([{"track": "t", "run": 0, "episode": 0}])
    with pytest.raises(ValueError, match="first episode"):
        track_scales([{"track": "t", "run": 0, "episode": 3, "mean_reward": 1.0}])

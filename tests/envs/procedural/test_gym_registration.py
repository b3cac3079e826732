"""The single-car gymnasium face."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import torchrl_srl.envs  # noqa: F401 - registers the gymnasium id
from torchrl_srl.envs.procedural import GYM_ID


def test_gymnasium_env_checker_passes():
    env = gymnasium.make(GYM_ID, track="track2", render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The only expected warning: speed and wheel spin have no hard upper bound.
        warnings.filterwarnings("ignore", message=".*maximum value is infinity.*")
        check_env(env.unwrapped)
    env.close()


def test_gymnasium_env_steps_with_dict_observations():
    env = gymnasium.make(GYM_ID, track="track1", render_mode="rgb_array")
    obs, info = env.reset(seed=3)
    assert set(obs) == {"pixels", "track", "car"}
    assert obs["pixels"].shape == (3, 64, 64) and obs["pixels"].dtype == np.uint8
    assert "track_pos" in info["state"]
    obs, reward, terminated, truncated, info = env.step(4)
    assert env.observation_space.contains(obs)
    assert isinstance(reward, float) and not terminated and not truncated
    assert env.render().shape == (64, 64, 3)


def test_gymnasium_env_rejects_bad_actions():
    env = gymnasium.make(GYM_ID, pixels=False).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be an int in \[0, 6\), got 7"):
        env.step(7)

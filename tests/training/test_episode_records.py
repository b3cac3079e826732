"""The training-episode records of a collected chunk (what BestParameters and the figures see)."""

import pytest
import torch
from tensordict import TensorDict

from torchrl_srl.training.run import episode_records


def chunk(traj_ids, rewards, done):
    n = len(traj_ids)
    return TensorDict(
        {
            ("collector", "traj_ids"): torch.tensor(traj_ids),
            ("next", "reward"): torch.tensor(rewards).reshape(n, 1),
            ("next", "done"): torch.tensor(done).reshape(n, 1),
        },
        batch_size=[n],
    )


def test_each_complete_episode_gives_its_length_mean_and_total_reward():
    batch = chunk(
        traj_ids=[7, 7, 7, 8, 8, 9, 9],
        rewards=[1.0, 2.0, 6.0, -1.0, 0.5, 4.0, 4.0],
        done=[False, False, True, False, True, False, False],
    )
    records = episode_records(batch, env_steps=120)
    assert records == [
        {"env_steps": 120, "length": 3, "mean_reward": 3.0, "total_reward": 9.0},
        {"env_steps": 120, "length": 2, "mean_reward": -0.25, "total_reward": -0.5},
    ]  # trajectory 9, cut by the end of the budget, is no training episode


def test_episodes_of_several_cars_are_told_apart_by_their_trajectory_ids():
    # Two cars' episodes in one chunk, in the collector's "cat" layout (each contiguous).
    batch = chunk(
        traj_ids=[3, 3, 1, 1, 1],
        rewards=[2.0, 2.0, 1.0, 2.0, 3.0],
        done=[False, True, False, False, True],
    )
    records = episode_records(batch, env_steps=5)
    assert [(r["length"], r["mean_reward"]) for r in records] == [(3, 2.0), (2, 2.0)]
    assert sum(r["total_reward"] for r in records) == pytest.approx(10.0)

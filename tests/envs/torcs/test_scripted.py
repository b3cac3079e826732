"""The scripted lane keeper: one car (the scalar path) and a batch choose the same actions."""

import torch
from tensordict import TensorDict

from torchrl_srl.envs.constants import ANGLE_KEY, SPEED_KEY, TRACK_POS_KEY
from torchrl_srl.envs.torcs.scripted import LaneKeepingPolicy


def test_one_car_and_a_batch_choose_the_same_actions():
    generator = torch.Generator().manual_seed(0)
    n = 256
    state = {
        ANGLE_KEY: torch.rand(n, 1, generator=generator) - 0.5,
        TRACK_POS_KEY: 2 * torch.rand(n, 1, generator=generator) - 1,
        SPEED_KEY: 30 * torch.rand(n, 1, generator=generator),
    }
    policy = LaneKeepingPolicy()
    batch = TensorDict({}, batch_size=[n])
    for key, value in state.items():
        batch.set(key, value)
    batched = policy(batch)["action"]
    assert batched.shape == (n,) and batched.dtype == torch.int64
    assert len(set(batched.tolist())) > 3  # the draws reach several branches
    for i in range(n):
        car = TensorDict({}, batch_size=[])
        for key, value in state.items():
            car.set(key, value[i])
        action = policy(car)["action"]
        assert action.shape == () and action.dtype == torch.int64
        assert action.item() == batched[i].item(), i

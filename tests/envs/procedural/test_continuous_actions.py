"""ProceduralRacingEnv(actions="continuous"): TORCS's controls as the action."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded
from torchrl.envs.utils import check_env_specs

from torchrl_srl.envs import ACTION_TABLE, ProceduralRacingEnv


@pytest.mark.parametrize("batch_size", [1, 3])
def test_continuous_specs_pass_check_env_specs(batch_size):
    env = ProceduralRacingEnv("track2", batch_size=batch_size, pixels=False, actions="continuous")
    check_env_specs(env, seed=0)
    spec = env.action_spec
    assert isinstance(spec, Bounded) and spec.shape == (batch_size, 2)
    assert spec.dtype == torch.float32
    assert (spec.space.low == -1).all() and (spec.space.high == 1).all()


def test_a_table_row_as_controls_drives_exactly_as_its_discrete_action():
    """The continuous path computes the inputs the discrete table holds: bitwise the same drive."""
    discrete, continuous = (
        ProceduralRacingEnv("track1", batch_size=len(ACTION_TABLE), pixels=False, actions=mode)
        for mode in ("discrete", "continuous")
    )
    for env in (discrete, continuous):
        env.set_seed(3)
    td_d, td_c = discrete.reset(), continuous.reset()
    index = torch.arange(len(ACTION_TABLE))
    controls = torch.tensor(ACTION_TABLE, dtype=torch.float32)
    for _ in range(30):
        td_d = discrete.step(td_d.set("action", index))
        td_c = continuous.step(td_c.set("action", controls))
        for key in td_d["next"].keys(True, True):
            assert torch.equal(td_d["next", key], td_c["next", key]), key
        td_d, td_c = td_d["next"].clone(), td_c["next"].clone()


def test_intermediate_controls_give_intermediate_behaviour():
    env = ProceduralRacingEnv("track1", batch_size=3, pixels=False, actions="continuous")
    env.set_seed(0)
    td = env.reset()
    throttle = torch.tensor([[0.0, 0.2], [0.0, 0.5], [0.0, 1.0]])
    for _ in range(20):
        td = env.step(td.set("action", throttle))["next"].clone()
    speed = td["state", "speed_mps"].squeeze(-1)
    assert speed[0] < speed[1] < speed[2]


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (torch.tensor([[0.0, 1.5], [0.0, 0.0]]), r"out of \[-1.0, 1.0\]: \[1.5\]"),
        (torch.tensor([[float("nan"), 0.0], [0.0, 0.0]]), r"out of \[-1.0, 1.0\]: \[nan\]"),
        (torch.tensor([[0, 1], [0, 0]]), "must be a float tensor"),
        (torch.tensor([0.0, 0.0]), r"shape \(2, 2\)"),
    ],
)
def test_bad_continuous_actions_are_rejected_with_the_value(action, message):
    env = ProceduralRacingEnv("track1", batch_size=2, pixels=False, actions="continuous")
    env.reset()
    with pytest.raises(ValueError, match=message):
        env._step(TensorDict(action=action, batch_size=[]))


def test_an_unknown_action_mode_is_named():
    with pytest.raises(ValueError, match=r"actions must be one of \('discrete', 'continuous'\)"):
        ProceduralRacingEnv("track1", actions="box")

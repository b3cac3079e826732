"""The acting policy sees each step's own observation (never an embedding carried over a step),
and acts on tensors as the TorchRL sequence it replaces does."""

import pytest
import torch
from tensordict.nn import TensorDictSequential
from torchrl.collectors import Collector
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import EGreedyModule

from torchrl_srl.envs import ProceduralRacingEnv
from torchrl_srl.modules import make_srl_model
from torchrl_srl.training.factory import EpsilonGreedyPolicy, make_exploration_policy


def _greedy_on_fresh_observations(model, batch):
    """Embedding and argmax-Q action of every step, encoded from that step's observations."""
    with torch.no_grad():
        fresh = model.encoder(batch.exclude("embedding", "action_value", "action").clone())
        return fresh["embedding"], model.q_head(fresh)["action_value"].argmax(-1)


@pytest.mark.parametrize("driver", ["collector", "rollout"])
def test_greedy_policy_acts_on_each_steps_own_observation(driver):
    torch.manual_seed(0)
    env = ProceduralRacingEnv("track1", batch_size=1, pixels=False, start_noise=False)
    env.set_seed(0)
    model = make_srl_model(("track", "car"))
    with torch.no_grad():  # greedy: full throttle (the car moves, observations change)
        model.q_head.module.bias.copy_(torch.tensor([0.0, 0.0, 0.0, 0.0, 5.0, 0.0]))
    policy = make_exploration_policy(model.q_network, env.action_spec, epsilon=0.0)
    if driver == "collector":
        collector = Collector(
            env,
            policy,
            frames_per_batch=40,
            total_frames=40,
            auto_register_policy_transforms=False,
        )
        batch = next(iter(collector))
        collector.shutdown()
    else:
        batch = env.rollout(40, policy, auto_reset=False, tensordict=env.reset())
    batch = batch.reshape(-1)
    embedding, action = _greedy_on_fresh_observations(model, batch)
    with torch.no_grad():
        action_value = model.q_head(batch.select("embedding").clone())["action_value"]
    torch.testing.assert_close(batch["action_value"].detach(), action_value)
    assert torch.unique(batch["car"], dim=0).shape[0] > 10  # the car moved: inputs changed
    torch.testing.assert_close(batch["embedding"].detach(), embedding)
    assert torch.equal(batch["action"].reshape(action.shape), action)


def test_epsilon_greedy_policy_acts_as_the_tensordict_sequence_with_the_same_draws():
    torch.manual_seed(0)
    model = make_srl_model(("track", "car"))
    rollouts = []
    for policy_class in (EpsilonGreedyPolicy, TensorDictSequential):
        env = ProceduralRacingEnv("track1", batch_size=1, pixels=False)
        env.set_seed(0)
        torch.manual_seed(1)
        greedy = EGreedyModule(env.action_spec, eps_init=0.5, eps_end=0.5, annealing_num_steps=1)
        policy = policy_class(model.q_network, greedy)
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            rollouts.append((env.rollout(60, policy, break_when_any_done=False), torch.rand(1)))
    assert isinstance(
        make_exploration_policy(model.q_network, env.action_spec, 0.1), EpsilonGreedyPolicy
    )
    (got, draw), (expected, expected_draw) = rollouts
    assert set(got.keys(True, True)) == set(expected.keys(True, True))
    assert all(torch.equal(got[k], expected[k]) for k in expected.keys(True, True))
    assert torch.equal(draw, expected_draw)  # the same draws from the global generator

"""The evaluation protocol's pieces: the best-so-far parameters and the evaluator that runs them."""

import pytest
import torch

from tests.methods.agents import MODALITIES
from torchrl_srl.envs.rules import TerminationRules
from torchrl_srl.modules import make_srl_model
from torchrl_srl.training.evaluation import BestParameters, Evaluator
from torchrl_srl.training.factory import make_env

DRIVE, BRAKE = 4, 5  # straight ahead at 0.6 throttle; full brake (envs.actions.ACTION_TABLE)


def always(action: int, seed: int = 0):
    """A model whose greedy policy always takes ``action``: constant Q-values, argmax there."""
    torch.manual_seed(seed)
    model = make_srl_model(MODALITIES)
    with torch.no_grad():
        model.q_head.module.weight.zero_()
        model.q_head.module.bias.copy_(torch.nn.functional.one_hot(torch.tensor(action), 6))
    return model


def equal_states(a, b) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_best_parameters_keep_a_copy_of_the_best_episodes_model():
    model, best = always(DRIVE), BestParameters()
    assert best.state is None and best.best_mean_reward == float("-inf")
    assert best.offer(model, 0.5)
    kept = {k: v.clone() for k, v in model.state_dict().items()}
    with torch.no_grad():
        for parameter in model.parameters():  # training goes on in place
            parameter.add_(1.0)
    assert equal_states(best.state, kept)
    assert not best.offer(model, 0.5)  # a tie keeps the earlier episode's parameters
    assert not best.offer(model, 0.1)
    assert equal_states(best.state, kept) and best.best_mean_reward == 0.5
    assert best.offer(model, 0.75)
    assert equal_states(best.state, model.state_dict()) and best.best_mean_reward == 0.75


def test_best_parameters_round_trip_through_their_state_dict():
    best = BestParameters()
    best.offer(always(DRIVE), 1.5)
    restored = BestParameters()
    restored.load_state_dict(best.state_dict())
    assert restored.best_mean_reward == 1.5 and equal_states(restored.state, best.state)


def one_car(track):
    return make_env(
        "procedural",
        track,
        modalities=MODALITIES,
        frame_skip=5,
        rules=TerminationRules(max_episode_steps=None),
        seed=0,
    )


@pytest.fixture
def evaluator():
    built = Evaluator(always(BRAKE, seed=1), one_car, ["track2", "track3"], steps=30, epsilon=0.0)
    yield built
    built.close()


def test_evaluator_runs_the_state_it_is_given_not_the_live_model(evaluator):
    driver, braker = always(DRIVE), always(BRAKE, seed=1)
    live = {k: v.clone() for k, v in braker.state_dict().items()}
    results = evaluator(driver.state_dict(), braker).mean_reward
    assert set(results) == {"track2", "track3"}
    assert all(r > 0 for r in results.values()), results  # the driver's policy moved the car
    assert equal_states(evaluator.model.state_dict(), driver.state_dict())
    assert equal_states(braker.state_dict(), live)  # evaluation leaves the live model alone
    # Braking from the standing start never moves the car: eq. (12) is exactly 0 every step.
    assert evaluator(braker.state_dict(), driver).mean_reward == {"track2": 0.0, "track3": 0.0}


def test_evaluator_without_best_parameters_runs_the_live_model(evaluator):
    driver = always(DRIVE)
    results = evaluator(None, driver).mean_reward
    # The figure is the mean reward per step over ``steps`` steps of the greedy policy.
    for track, result in results.items():
        rollout = one_car(track).rollout(30, driver.q_network, break_when_any_done=False)
        assert result == pytest.approx(rollout["next", "reward"].mean().item())
        assert result > 0


def test_evaluator_rejects_a_run_of_no_steps():
    with pytest.raises(ValueError, match="eval steps must be >= 1, got 0"):
        Evaluator(always(DRIVE), lambda track: None, [], steps=0)


def test_close_closes_every_test_track_env(evaluator, monkeypatch):
    # A single env (TorcsEnv, the stand-in) reads ``is_closed`` True from construction on, so
    # the flag cannot tell whether it still holds a simulator: each one must be closed.
    closed = []
    for track, env in evaluator.envs.items():
        monkeypatch.setattr(env, "close", lambda *_, track=track, **__: closed.append(track))
    evaluator.close()
    assert sorted(closed) == ["track2", "track3"]

"""The target network is a hard copy of the online network, refreshed every
``target_update_interval`` RL updates, whatever else the method updates in between."""

import pytest
import torch

from tests.methods.agents import make_updater

INTERVAL = 2


def target_equals_online(updater) -> bool:
    online = updater.dqn.value_network_params.flatten_keys()
    target = updater.dqn.target_value_network_params.flatten_keys()
    assert set(online.keys()) == set(target.keys())
    return all(torch.equal(online[key], target[key]) for key in online.keys())


@pytest.mark.parametrize("method", ["rl", "sim", "alt", "srl_rl"])
def test_target_equals_the_online_network_exactly_every_interval_rl_updates(method, replay):
    updater = make_updater(method, target_update_interval=INTERVAL)
    assert target_equals_online(updater)  # built as a copy
    seen = []
    # One call is one RL update (alt: one SRL update, then one RL update on the same batch), so
    # alt counting its SRL updates towards the interval would refresh after every call.
    for _ in range(3 * INTERVAL):
        updater.run(replay, num_updates=1, batch_size=16)
        seen.append(target_equals_online(updater))
    assert seen == [False, True] * 3, seen
    assert updater.target_updater.counter == 0  # reset by the last refresh


def test_srl_pretraining_never_refreshes_the_target(replay):
    updater = make_updater("srl", target_update_interval=1)
    initial = updater.dqn.target_value_network_params.clone()
    updater.run(replay, num_updates=3, batch_size=16)
    assert not target_equals_online(updater)  # the encoder learned, the target kept its copy
    assert (updater.dqn.target_value_network_params == initial).all()

"""Both backends: a step without an action, and use after close(), are named errors."""

import pytest
import torch

from torchrl_srl.envs import TorcsEnv
from torchrl_srl.envs.closing import EnvClosedError
from torchrl_srl.envs.procedural import ProceduralRacingEnv

BACKENDS = [
    pytest.param(lambda: ProceduralRacingEnv(track="track1"), id="procedural"),
    pytest.param(lambda: TorcsEnv("g-track-1"), id="torcs", marks=pytest.mark.torcs),
]


@pytest.fixture(params=BACKENDS)
def env(request):
    env = request.param()
    yield env
    env.close(raise_if_closed=False)


def test_a_step_without_an_action_names_the_missing_entry(env):
    td = env.reset()
    with pytest.raises(ValueError, match="a step needs an 'action' entry"):
        env.step(td.exclude("action"))


def test_reset_and_step_after_close_say_the_env_is_closed(env):
    td = env.reset()
    td.set("action", torch.zeros(env.batch_size, dtype=torch.long))
    env.close()
    with pytest.raises(EnvClosedError, match="is closed"):
        env.step(td)
    with pytest.raises(EnvClosedError, match="is closed"):
        env.reset()

import pytest
import torch

from torchrl_srl.envs.actions import NUM_ACTIONS
from torchrl_srl.envs.constants import OBSERVATION_KEYS
from torchrl_srl.envs.specs import make_observation_spec


def make_transitions(batch=8, modalities=OBSERVATION_KEYS, seed=0):
    """A replay-like batch shaped by the env specs: obs, next obs, action, reward, flags, index."""
    generator = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    flags = {m: m in modalities for m in OBSERVATION_KEYS}
    spec = make_observation_spec((batch,), state=False, **flags)
    td = spec.rand()
    td["next"] = spec.rand()
    td["action"] = torch.randint(0, NUM_ACTIONS, (batch,), generator=generator)
    td["next", "reward"] = torch.randn(batch, 1, generator=generator)
    td["next", "done"] = torch.zeros(batch, 1, dtype=torch.bool)
    td["next", "terminated"] = torch.rand(batch, 1, generator=generator) < 0.2
    td["index"] = torch.randperm(1000, generator=generator)[:batch]
    return td


@pytest.fixture
def transitions():
    return make_transitions

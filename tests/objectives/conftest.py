import pytest

from torchrl_srl.envs.specs import random_transitions


@pytest.fixture
def transitions():
    return random_transitions

import pytest
import torch

from tests.methods.agents import FixedBatches


@pytest.fixture
def fixed_batches(replay):
    """256 experiences drawn once from ``replay``, handed out in order."""
    torch.manual_seed(0)
    return FixedBatches(replay.sample(16 * 16))

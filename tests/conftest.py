import os

import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from tests.methods.agents import FixedBatches
from torchrl_srl.envs.procedural import ProceduralRacingEnv
from torchrl_srl.envs.torcs.paths import TorcsNotInstalledError, load_install

# Small ops stall on these 2-vCPU VMs with 2 intra-op threads (see docs); tests run with one
# thread unless TORCHRL_SRL_TEST_THREADS says otherwise. Library code never sets this itself.
torch.set_num_threads(int(os.environ.get("TORCHRL_SRL_TEST_THREADS", "1")))


def pytest_runtest_setup(item: pytest.Item) -> None:
    """``torcs``-marked tests need the real simulator and the bridge robot.

    Where they are missing the tests skip and say how to install them, except under CI (the
    ``CI`` environment variable set): there a missing TORCS fails the run, so that CI cannot pass
    without having driven the real simulator.
    """
    if item.get_closest_marker("torcs") is None:
        return
    try:
        load_install()
    except TorcsNotInstalledError as err:
        if os.environ.get("CI"):
            pytest.fail(f"CI is set, so the real TORCS must be installed: {err}", pytrace=False)
        pytest.skip(str(err))


@pytest.fixture(scope="session")
def replay():
    """400 transitions of random driving on the stand-in (vector observations, 4 cars)."""
    env = ProceduralRacingEnv("track1", batch_size=4, pixels=False)
    env.set_seed(0)
    rollout = env.rollout(100, break_when_any_done=False)
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(1000))
    buffer.extend(rollout.reshape(-1))
    return buffer


@pytest.fixture
def fixed_batches(replay):
    """256 experiences drawn once from ``replay``, handed out in order (``FixedBatches``)."""
    torch.manual_seed(0)
    return FixedBatches(replay.sample(16 * 16))

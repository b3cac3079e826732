import random

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.methods import UpdateSchedule
from torchrl_srl.training.checkpoint import Checkpointer


def _run_parts():
    torch.manual_seed(0)
    net = torch.nn.Linear(3, 2)
    optim = torch.optim.Adam(net.parameters(), lr=1e-3)
    rb = TensorDictReplayBuffer(storage=LazyTensorStorage(50))
    return net, optim, rb, UpdateSchedule(16, 16)


def test_checkpoint_restores_weights_optimiser_counters_rng_and_replay(tmp_path):
    net, optim, rb, schedule = _run_parts()
    net(torch.randn(4, 3)).sum().backward()
    optim.step()
    rb.extend(TensorDict({"obs": torch.arange(7.0)}, [7]))
    schedule.updates_for(3)
    parts = {"net": net, "optim": optim, "schedule": schedule}
    Checkpointer(tmp_path, parts, replay_buffer=rb).save(123, {"env_steps": 123})
    after_save = (random.random(), np.random.rand(), torch.rand(1).item())

    net2, optim2, rb2, schedule2 = _run_parts()
    parts2 = {"net": net2, "optim": optim2, "schedule": schedule2}
    counters = Checkpointer(tmp_path, parts2, replay_buffer=rb2).load()
    assert counters == {"env_steps": 123}
    assert torch.equal(net2.weight, net.weight)
    assert optim2.state_dict()["state"][0]["step"] == 1
    assert schedule2.state_dict() == schedule.state_dict()
    assert len(rb2) == 7 and rb2.storage[:7]["obs"].tolist() == list(range(7))
    assert (random.random(), np.random.rand(), torch.rand(1).item()) == after_save


def test_only_complete_checkpoints_are_trusted(tmp_path):
    net, *_ = _run_parts()
    ckpt = Checkpointer(tmp_path, {"net": net}, keep=0)
    ckpt.save(1, {"env_steps": 1})
    # A run killed mid-save leaves a partial directory; resume must ignore it.
    (tmp_path / "checkpoints" / ".partial_step_000000000002").mkdir()
    assert ckpt.latest().name == "step_000000000001"
    ckpt.save(3, {"env_steps": 3})
    assert [p.name for p in (tmp_path / "checkpoints").glob("step_*")] == ["step_000000000003"]


def test_resume_without_checkpoint_names_the_directory(tmp_path):
    net, *_ = _run_parts()
    with pytest.raises(FileNotFoundError, match=str(tmp_path)) as error:
        Checkpointer(tmp_path, {"net": net}).load()
    assert "latest pointing at a step_<N> directory with state.pt" in str(error.value)


def test_load_restores_the_checkpoint_it_is_given_instead_of_the_latest(tmp_path):
    net, *_ = _run_parts()
    ckpt = Checkpointer(tmp_path, {"net": net}, keep=1)
    first = ckpt.save(1, {"env_steps": 1})
    ckpt.save(2, {"env_steps": 2})
    assert ckpt.load(first) == {"env_steps": 1}
    assert ckpt.load() == {"env_steps": 2}


def test_a_checkpoint_without_a_components_state_names_it(tmp_path):
    net, optim, *_ = _run_parts()
    Checkpointer(tmp_path, {"net": net}).save(1, {})
    with pytest.raises(KeyError, match=r"has no state for components \['optim'\]"):
        Checkpointer(tmp_path, {"net": net, "optim": optim}).load()

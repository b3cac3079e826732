import logging
import random
import zipfile

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_srl.methods import UpdateSchedule
from torchrl_srl.training.checkpoint import MANIFEST, Checkpointer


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
    assert "a step_<N> directory whose manifest.json verifies" in str(error.value)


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


def _cut_short(path, size=100):
    path.write_bytes(path.read_bytes()[:size])


def _flip_a_byte(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


def _replay_file(checkpoint):
    return max((checkpoint / "replay_buffer").rglob("*.memmap"), key=lambda p: p.stat().st_size)


# What a long campaign's faults do to the newest checkpoint, and what the skip says.
DAMAGES = {
    "state.pt cut short": (lambda c: _cut_short(c / "state.pt"), "state.pt has 100 bytes"),
    "state.pt deleted": (lambda c: (c / "state.pt").unlink(), "state.pt is missing"),
    "replay memmap cut short": (lambda c: _cut_short(_replay_file(c)), ".memmap has 100 bytes"),
    "a replay byte changed": (lambda c: _flip_a_byte(_replay_file(c)), "SHA-256"),
    "manifest garbled": (lambda c: (c / MANIFEST).write_text("{"), "manifest.json is unreadable"),
}


@pytest.mark.parametrize("damage", DAMAGES)
def test_resume_takes_the_newest_checkpoint_that_verifies_naming_the_one_it_skips(
    tmp_path, caplog, damage
):
    net, _, rb, _ = _run_parts()
    rb.extend(TensorDict({"obs": torch.arange(4000.0)}, [4000]))
    ckpt = Checkpointer(tmp_path, {"net": net}, replay_buffer=rb)
    older = ckpt.save(1, {"env_steps": 1})
    newest = ckpt.save(2, {"env_steps": 2})
    harm, reason = DAMAGES[damage]
    harm(newest)
    # The pointer is not trusted either: garbage in it changes nothing.
    (tmp_path / "checkpoints" / "latest").write_text("\x00garbage")
    with caplog.at_level(logging.WARNING):
        assert ckpt.latest() == older
        assert ckpt.load() == {"env_steps": 1}
    assert f"skipping checkpoint {newest}" in caplog.text and reason in caplog.text
    with pytest.raises(ValueError, match=f"checkpoint {newest} is damaged"):
        ckpt.load(newest)


def test_without_a_checkpoint_that_verifies_there_is_none(tmp_path):
    net, *_ = _run_parts()
    ckpt = Checkpointer(tmp_path, {"net": net})
    _cut_short(ckpt.save(1, {"env_steps": 1}) / "state.pt")
    assert ckpt.latest() is None
    with pytest.raises(FileNotFoundError, match="no complete checkpoint"):
        ckpt.load()


def test_the_damaged_checkpoints_after_the_one_resumed_from_are_removed(tmp_path):
    net, *_ = _run_parts()
    ckpt = Checkpointer(tmp_path, {"net": net}, keep=2)
    older, _, newest = (ckpt.save(step, {"env_steps": step}) for step in (1, 2, 3))
    ckpt.discard_newer(older)
    assert ckpt.checkpoints() == [older]
    ckpt.discard_newer(None)
    assert ckpt.checkpoints() == [] and not newest.exists()


def test_a_checkpoint_written_before_manifests_is_trusted_while_its_state_is_intact(tmp_path):
    net, *_ = _run_parts()
    ckpt = Checkpointer(tmp_path, {"net": net})
    legacy = ckpt.save(1, {"env_steps": 1})
    (legacy / MANIFEST).unlink()
    assert ckpt.latest() == legacy and ckpt.load() == {"env_steps": 1}
    with zipfile.ZipFile(legacy / "state.pt") as archive:
        assert archive.testzip() is None
    _cut_short(legacy / "state.pt", size=(legacy / "state.pt").stat().st_size - 10)
    assert ckpt.latest() is None

"""The training loop's speed-ups (Adam over all parameters at once, the Q-fix snapshot in
chunks, EpisodeCollector for TorchRL's Collector, the Q-network on tensors in acting, double
DQN and Q-fix, replay sampling without the buffer's own ``sample``) change no result: a fixed-seed ``alt`` run with them and one with each undone give
the same episode and evaluation records and bitwise the same final parameters."""

import pytest
import torch

from tests.training.spies import run_records
from torchrl_srl.methods import sampling
from torchrl_srl.objectives import dqn, qfix
from torchrl_srl.training import factory, run
from torchrl_srl.training.collection import torchrl_collector
from torchrl_srl.training.loop import train

#: A short run with enough updates (34 of each phase) for both speed-ups to act.
SHORT_RUN = ("total_steps=200", "buffer.sample_reuse=4", "env.max_episode_steps=60")


def _without_speedups(monkeypatch) -> None:
    adam = torch.optim.Adam
    monkeypatch.setattr(
        torch.optim, "Adam", lambda params, foreach=None, **kw: adam(params, foreach=False, **kw)
    )
    monkeypatch.setattr(qfix, "SNAPSHOT_CHUNK", 10**9)  # one Q-network call on all
    monkeypatch.setattr(  # before EpisodeCollector
        run,
        "make_collector",
        lambda *args, torchrl_fast_paths, **kw: torchrl_collector(*args, **kw),
    )
    for module in (dqn, qfix, factory):  # the networks' own modules
        monkeypatch.setattr(module, "tensor_q_network", lambda *args, **kwargs: None)
    monkeypatch.setattr(sampling, "is_plain_uniform", lambda replay_buffer: False)


@pytest.mark.parametrize(
    "modalities", ["[pixels,track,car]", "[track,car]"], ids=["pixels", "vector"]
)
def test_the_speedups_leave_records_and_parameters_bitwise_as_they_were(
    smoke_config, tmp_path, monkeypatch, modalities
):
    cfg = smoke_config("alt_torcs", *SHORT_RUN, f"env.modalities={modalities}")
    with monkeypatch.context() as patch:
        # Several chunks and a shorter last one, multiples of the batch size (16) as the
        # default's are: oneDNN/BLAS round a row alike in such batches, but not in any batch.
        patch.setattr(qfix, "SNAPSHOT_CHUNK", 64)
        train(cfg, run_dir=tmp_path / "fast")
    with monkeypatch.context() as patch:
        _without_speedups(patch)
        train(cfg, run_dir=tmp_path / "plain")
    assert run_records(tmp_path / "fast") == run_records(tmp_path / "plain")
    fast = torch.load(tmp_path / "fast" / "model.pt")
    plain = torch.load(tmp_path / "plain" / "model.pt")
    assert fast.keys() == plain.keys()
    assert all(torch.equal(fast[name], plain[name]) for name in plain)

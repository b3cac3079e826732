"""The updates' replay sampling draws what ``TensorDictReplayBuffer.sample`` draws."""

import pytest
import torch
from tensordict import assert_close
from torchrl.data import LazyTensorStorage, ListStorage, TensorDictReplayBuffer

from torchrl_srl.envs.augmentation import RandomShift
from torchrl_srl.envs.specs import random_transitions
from torchrl_srl.methods import sampling


def _buffer(storage=None, **kwargs) -> TensorDictReplayBuffer:
    storage = LazyTensorStorage(100) if storage is None else storage
    replay = TensorDictReplayBuffer(storage=storage, **kwargs)
    replay.extend(random_transitions(40, ("track", "car")).exclude("index"))
    return replay


def _draws(draw, replay, batches=3):
    torch.manual_seed(7)
    out = [draw(replay, 16) for _ in range(batches)]
    return out, torch.get_rng_state(), replay.state_dict()


@pytest.mark.parametrize("filled", [40, 100], ids=["filling", "full"])
def test_sample_gives_the_buffers_own_rows_index_draws_and_counters(filled):
    fast, plain = _buffer(), _buffer()
    if filled > 40:
        more = random_transitions(filled - 40, ("track", "car"), seed=1).exclude("index")
        fast.extend(more)
        plain.extend(more)
    assert sampling.is_plain_uniform(fast)
    got, rng, state = _draws(sampling.sample, fast)
    expected, rng_expected, state_expected = _draws(lambda r, n: r.sample(n), plain)
    for batch, reference in zip(got, expected, strict=True):
        assert set(batch.keys(True, True)) == set(reference.keys(True, True))
        assert_close(batch, reference, rtol=0, atol=0)
    assert torch.equal(rng, rng_expected)
    assert state["_sample_calls"] == state_expected["_sample_calls"] == 3
    assert state["_sampled_items"] == state_expected["_sampled_items"] == 48


@pytest.mark.parametrize(
    "kwargs",
    [{"transform": RandomShift(4)}, {"storage": ListStorage(100)}],
    ids=["transform", "list-storage"],
)
def test_sample_leaves_other_buffers_to_their_own_sample(kwargs):
    replay = _buffer(**kwargs)
    assert not sampling.is_plain_uniform(replay)
    calls = []
    replay.sample = lambda n: calls.append(n) or "sampled"
    assert sampling.sample(replay, 16) == "sampled" and calls == [16]


def test_a_buffer_without_the_internals_it_reads_samples_itself():
    replay = _buffer()
    del replay._sample_unit  # e.g. a TorchRL version without it
    assert not sampling.is_plain_uniform(replay)

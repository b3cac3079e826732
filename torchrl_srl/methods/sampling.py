"""A replay batch for the updates: what ``TensorDictReplayBuffer.sample`` returns, for less.

A TorchRL replay buffer's ``sample`` goes through its locks, prefetch queue, sample units,
collate function, the storage's slice of its filled part and the info entries, ~0.4 ms per
batch of 16 on the 2-core VM: as much as the vector-only model's forward pass. For the buffer
the training loop builds (a ``LazyTensorStorage`` of one dimension, uniform ``RandomSampler``,
no transform) :func:`sample` takes the same steps directly: the same index draw (the storage's
``torch.randint`` on the same generator), the same rows (indexing the whole storage: the rows
below its length are the filled part's), ``"index"`` written as the buffer writes it, and the
buffer's sample counters advanced (they are in its ``state_dict``). Any other buffer (a
transform such as ``RandomShift``, another sampler or storage) is sampled by its own
``sample``. ``tests/methods/test_sampling.py`` compares the two.
"""

from __future__ import annotations

from tensordict import TensorDictBase
from torchrl.data import LazyTensorStorage, RandomSampler, TensorDictReplayBuffer

from torchrl_srl._torchrl_private import _collate_id


def is_plain_uniform(replay_buffer) -> bool:
    """Whether :func:`sample` can draw from ``replay_buffer`` directly (a buffer whose internals
    are not those it reads, e.g. of another TorchRL version, samples itself)."""
    if type(replay_buffer) is not TensorDictReplayBuffer:
        return False
    try:
        return _plain_uniform(replay_buffer)
    except AttributeError:
        return False


def _plain_uniform(replay_buffer: TensorDictReplayBuffer) -> bool:
    storage = replay_buffer._storage
    return (
        type(replay_buffer._sampler) is RandomSampler
        and type(storage) is LazyTensorStorage
        and storage.initialized
        and storage.ndim == 1
        and isinstance(storage._storage, TensorDictBase)
        and not len(replay_buffer._transform)
        and replay_buffer._sample_unit is None
        and replay_buffer._collate_fn is _collate_id
        and not replay_buffer._prefetch
        and not getattr(replay_buffer, "_pin_memory", False)
        and replay_buffer._consume_after_n_samples is None
        and not replay_buffer._writer.tracks_generations
        and replay_buffer._sample_dependency is None
    )


def sample(replay_buffer, batch_size: int) -> TensorDictBase:
    """``replay_buffer.sample(batch_size)``: the same rows, ``"index"`` and RNG draws."""
    if not is_plain_uniform(replay_buffer):
        return replay_buffer.sample(batch_size)
    storage = replay_buffer._storage
    index = storage._rand_given_ndim(batch_size)
    batch = storage._storage[index]
    batch.set("index", index)
    replay_buffer._increment_counter("_sample_call_count_value", 1)
    replay_buffer._increment_counter("_sampled_item_count_value", index.numel())
    return batch

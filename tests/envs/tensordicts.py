"""Assertions on tensordicts shared by the env tests."""

from tensordict import is_tensor_collection


def same_entries(a, b):
    """The same keys, every leaf the very same tensor, nested tensordicts of the same type but
    not shared, and the same batch size, device and names."""
    assert set(a.keys(True, True)) == set(b.keys(True, True))
    for key in a.keys(True, True):
        assert a.get(key) is b.get(key), key
    for key in a.keys(True):
        if is_tensor_collection(a.get(key)):
            assert type(a.get(key)) is type(b.get(key)), key
            assert a.get(key) is not b.get(key), key
    assert (a.batch_size, a.device, a.names) == (b.batch_size, b.device, b.names)

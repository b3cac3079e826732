from dataclasses import dataclass

import pytest

from torchrl_srl.registry import Registry


@dataclass(frozen=True)
class Entry:
    value: int
    online: bool


def _registry():
    registry = Registry("widget")
    registry.register("a", Entry(1, online=True))
    registry.register("b", Entry(2, online=False))
    return registry


def test_entries_come_back_by_name_in_registration_order():
    registry = _registry()
    assert registry.get("b").value == 2
    assert list(registry) == ["a", "b"] and len(registry) == 2 and "a" in registry


def test_unknown_name_is_an_error_listing_the_registered_names():
    with pytest.raises(ValueError, match=r"unknown widget 'c': expected one of \('a', 'b'\)"):
        _registry().get("c")


def test_a_filter_narrows_what_is_accepted_and_listed():
    registry = _registry()
    assert registry.names(online=True) == ("a",)
    with pytest.raises(ValueError, match=r"unknown widget.option 'b': expected one of \('a',\)"):
        registry.get("b", what="widget.option", online=True)


def test_a_name_is_registered_once_and_must_be_an_identifier():
    registry = _registry()
    with pytest.raises(ValueError, match="widget 'a' is already registered"):
        registry.register("a", Entry(3, online=True))
    with pytest.raises(ValueError, match="must be an identifier, got 'a b'"):
        registry.register("a b", Entry(3, online=True))

"""Named registries, one per extension kind: SRL terms, env backends, integration methods.

A config names an entry (``srl.terms``, ``env.backend``, ``method``); the registry is the one
place that maps the name to code, so a new entry is its own file plus one :meth:`Registry.register`
call, and an unknown name fails with the list of registered ones.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, Generic, TypeVar

T = TypeVar("T")


class Registry(Generic[T]):
    """Names -> entries of one ``kind``, in registration order.

    :meth:`names` and :meth:`get` can filter on the entries' attributes (``where``), so one
    registry serves callers that accept only some entries (e.g. methods the train loop runs).

    >>> colours = Registry("colour")
    >>> colours.register("red", "#f00")
    '#f00'
    >>> colours.get("red")
    '#f00'
    >>> colours.get("blue")
    Traceback (most recent call last):
    ...
    ValueError: unknown colour 'blue': expected one of ('red',)
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, T] = {}

    def register(self, name: str, entry: T) -> T:
        """Add ``entry`` under ``name`` (an identifier, not yet taken); returns ``entry``."""
        if not isinstance(name, str) or not name.isidentifier():
            raise ValueError(f"a {self.kind} name must be an identifier, got {name!r}")
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def names(self, **where: Any) -> tuple[str, ...]:
        """Registered names whose entry has every attribute value in ``where``."""
        return tuple(
            name
            for name, entry in self._entries.items()
            if all(getattr(entry, attr) == value for attr, value in where.items())
        )

    def get(self, name: str, *, what: str | None = None, **where: Any) -> T:
        """The entry under ``name`` among :meth:`names` ``(**where)``.

        An unknown name raises ``ValueError`` naming it, ``what`` it is (default: the kind, e.g.
        a config key) and the accepted names.
        """
        accepted = self.names(**where)
        if name not in accepted:
            raise ValueError(f"unknown {what or self.kind} {name!r}: expected one of {accepted}")
        return self._entries[name]

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

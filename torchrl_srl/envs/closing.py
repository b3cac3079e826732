"""The error both backends raise when used after ``close()``."""

from __future__ import annotations


class EnvClosedError(RuntimeError):
    """A reset or step of an env after its ``close()``: its simulator or state is gone."""

    def __init__(self, env: object) -> None:
        super().__init__(f"{type(env).__name__} is closed: make a new env to reset or step again")

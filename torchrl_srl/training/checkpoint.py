"""Checkpoints that survive SIGKILL: networks, targets, optimiser, counters, RNG states, replay.

A checkpoint is a directory ``<run_dir>/checkpoints/step_<N>/`` written under a temporary name and
renamed into place only when complete, then ``<run_dir>/checkpoints/latest`` is replaced
atomically. A run killed at any instant therefore leaves either the previous complete checkpoint
or the new one, never a half-written one that resume would trust.
"""

from __future__ import annotations

import os
import random
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch


class Stateful(Protocol):
    def state_dict(self) -> Mapping[str, Any]: ...

    def load_state_dict(self, state: Mapping[str, Any]) -> Any: ...


def rng_state() -> dict[str, Any]:
    return {
        "python": random.getstate(),
        "numpy": np.random.get_state(),
        "torch": torch.get_rng_state(),
    }


def set_rng_state(state: Mapping[str, Any]) -> None:
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])


class Checkpointer:
    """Save and restore named components of a run.

    ``components`` maps names to objects with ``state_dict``/``load_state_dict`` (modules, loss
    modules with their target parameters, optimisers, schedules, env wrappers). ``replay_buffer``
    is saved with its own ``dumps``/``loads`` when ``include_replay_buffer`` is set. ``keep`` old
    checkpoints are kept besides the latest.
    """

    def __init__(
        self,
        run_dir: str | os.PathLike,
        components: Mapping[str, Stateful],
        *,
        replay_buffer: Any = None,
        include_replay_buffer: bool = True,
        keep: int = 1,
    ) -> None:
        if keep < 0:
            raise ValueError(f"keep must be >= 0 old checkpoints, got {keep!r}")
        self.root = Path(run_dir) / "checkpoints"
        self.components = dict(components)
        self.replay_buffer = replay_buffer
        self.include_replay_buffer = include_replay_buffer and replay_buffer is not None
        self.keep = keep

    def save(self, step: int, counters: Mapping[str, Any]) -> Path:
        """Write checkpoint ``step`` with ``counters`` (plain data) and make it the latest."""
        self.root.mkdir(parents=True, exist_ok=True)
        final = self.root / f"step_{step:012d}"
        partial = self.root / f".partial_step_{step:012d}"
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir()
        state = {name: obj.state_dict() for name, obj in self.components.items()}
        state["counters"] = dict(counters)
        state["rng"] = rng_state()
        _atomic_torch_save(state, partial / "state.pt")
        if self.include_replay_buffer:
            self.replay_buffer.dumps(partial / "replay_buffer")
        _fsync_dir(partial)
        shutil.rmtree(final, ignore_errors=True)
        os.replace(partial, final)
        atomic_write_text(self.root / "latest", final.name)
        self._prune(keep_name=final.name)
        return final

    def latest(self) -> Path | None:
        pointer = self.root / "latest"
        if not pointer.exists():
            return None
        path = self.root / pointer.read_text().strip()
        return path if (path / "state.pt").exists() else None

    def load(self, path: str | os.PathLike | None = None) -> dict[str, Any]:
        """Restore every component (and RNG states, replay) from ``path`` or the latest checkpoint.

        Returns the saved counters. Raises ``FileNotFoundError`` naming the run directory when it
        holds no complete checkpoint.
        """
        path = Path(path) if path is not None else self.latest()
        if path is None or not (path / "state.pt").exists():
            raise FileNotFoundError(
                f"no complete checkpoint under {self.root} (expected {self.root}/latest pointing at "
                "a step_<N> directory with state.pt)"
            )
        state = torch.load(path / "state.pt", weights_only=False)
        missing = sorted(set(self.components) - set(state))
        if missing:
            raise KeyError(f"checkpoint {path} has no state for components {missing}")
        for name, obj in self.components.items():
            obj.load_state_dict(state[name])
        set_rng_state(state["rng"])
        if self.include_replay_buffer:
            self.replay_buffer.loads(path / "replay_buffer")
        return state["counters"]

    def _prune(self, keep_name: str) -> None:
        done = sorted(p for p in self.root.glob("step_*") if p.name != keep_name)
        for old in done[: max(len(done) - self.keep, 0)]:
            shutil.rmtree(old, ignore_errors=True)


def _atomic_torch_save(obj: Any, path: Path) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "wb") as f:
        torch.save(obj, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)

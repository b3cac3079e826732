"""Checkpoints that survive SIGKILL: networks, targets, optimiser, counters, RNG states, replay.

A checkpoint is a directory ``<run_dir>/checkpoints/step_<N>/`` written under a temporary name and
renamed into place only when complete, then ``<run_dir>/checkpoints/latest`` is replaced
atomically. Its last file is ``manifest.json``: every other file's size and SHA-256. A checkpoint
counts only while its manifest verifies (:func:`verify`), so a run killed at any instant, or a
file damaged later (cut short, overwritten, deleted), never leaves one that resume would trust:
:meth:`Checkpointer.latest` is the newest that verifies, and it names each newer one it skipped.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import random
import re
import shutil
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch

log = logging.getLogger(__name__)

#: Written last into a checkpoint: each of its other files' size and SHA-256.
MANIFEST = "manifest.json"
_STEP_DIR = re.compile(r"step_(\d+)")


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
        write_manifest(partial)
        _fsync_dir(partial)
        shutil.rmtree(final, ignore_errors=True)
        os.replace(partial, final)
        atomic_write_text(self.root / "latest", final.name)
        self._prune(keep_name=final.name)
        return final

    def checkpoints(self) -> list[Path]:
        """Every ``step_<N>`` directory, newest first, verified or not."""
        found = [p for p in self.root.glob("step_*") if _STEP_DIR.fullmatch(p.name)]
        return sorted(found, key=_step, reverse=True)

    def latest(self) -> Path | None:
        """The newest checkpoint that verifies (None: none does); logs each newer one it skips
        and why. The ``latest`` pointer is not trusted: a damaged one changes nothing."""
        for path in self.checkpoints():
            problem = verify(path)
            if problem is None:
                return path
            log.warning("skipping checkpoint %s: %s", path, problem)
        return None

    def load(self, path: str | os.PathLike | None = None) -> dict[str, Any]:
        """Restore every component (and RNG states, replay) from ``path`` or the latest checkpoint.

        Returns the saved counters. Raises ``FileNotFoundError`` naming the run directory when it
        holds no checkpoint that verifies, ``ValueError`` naming the checkpoint when ``path``
        does not verify.
        """
        if path is None:
            path = self.latest()
            if path is None:
                raise FileNotFoundError(
                    f"no complete checkpoint under {self.root} (expected a step_<N> directory "
                    f"whose {MANIFEST} verifies)"
                )
        path = Path(path)
        problem = verify(path)
        if problem is not None:
            raise ValueError(f"checkpoint {path} is damaged: {problem}")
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

    def discard_newer(self, than: Path | None) -> None:
        """Remove the checkpoints newer than ``than`` (None: all of them): ones that did not
        verify, of a part of the run that is collected again."""
        for path in self.checkpoints():
            if than is not None and _step(path) <= _step(than):
                break
            log.warning("removing checkpoint %s: it does not verify", path)
            shutil.rmtree(path, ignore_errors=True)

    def _prune(self, keep_name: str) -> None:
        done = sorted(p for p in self.root.glob("step_*") if p.name != keep_name)
        for old in done[: max(len(done) - self.keep, 0)]:
            shutil.rmtree(old, ignore_errors=True)


def _step(checkpoint: Path) -> int:
    return int(checkpoint.name.removeprefix("step_"))


def write_manifest(directory: Path) -> None:
    """Record each file under ``directory`` with its size and SHA-256 in its ``manifest.json``."""
    files = {
        path.relative_to(directory).as_posix(): {
            "bytes": path.stat().st_size,
            "sha256": _sha256(path),
        }
        for path in sorted(directory.rglob("*"))
        if path.is_file() and path.name != MANIFEST
    }
    _atomic_write_bytes(directory / MANIFEST, json.dumps({"files": files}, indent=1).encode())


def verify(directory: Path) -> str | None:
    """Why checkpoint ``directory`` cannot be trusted, or None when it can.

    It can when every file its manifest lists has the listed size and SHA-256. One written before
    manifests existed is trusted when its ``state.pt`` is an intact zip archive (torch's format,
    with a CRC per entry); its replay buffer cannot be checked.
    """
    manifest = directory / MANIFEST
    if not manifest.exists():
        state = directory / "state.pt"
        if not state.exists():
            return f"no {MANIFEST} and no state.pt"
        try:
            with zipfile.ZipFile(state) as archive:
                bad = archive.testzip()
        except (OSError, zipfile.BadZipFile) as err:
            return f"state.pt is not a complete torch file ({err})"
        return None if bad is None else f"state.pt's entry {bad} fails its CRC"
    try:
        files = json.loads(manifest.read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError) as err:
        return f"{MANIFEST} is unreadable ({err})"
    for name, expected in files.items():
        path = directory / name
        if not path.is_file():
            return f"{name} is missing"
        size = path.stat().st_size
        if size != expected["bytes"]:
            return f"{name} has {size} bytes, its manifest {expected['bytes']}"
        if _sha256(path) != expected["sha256"]:
            return f"{name} does not match its manifest's SHA-256"
    return None


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _atomic_torch_save(obj: Any, path: Path) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "wb") as f:
        torch.save(obj, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str) -> None:
    _atomic_write_bytes(path, text.encode())


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)

"""One trainer per run directory: a lock held for the trainer's whole life.

The lock is ``<run_dir>/trainer.lock``, an exclusive ``flock`` on that file, which records the
holder's pid, host and start time. The kernel releases it when the holder exits however it ends
(a SIGKILL included), so the lock of a dead process is simply taken over; the file stays (it is
never removed, so that two processes can never lock two different files of one name) and is
emptied on release. A second trainer, or a launcher, finds the lock held and skips the run,
naming who holds it.
"""

from __future__ import annotations

import datetime
import fcntl
import json
import logging
import os
import shutil
import socket
import time
from pathlib import Path

log = logging.getLogger(__name__)

LOCK_FILE = "trainer.lock"
_LOCK_TRIES = 10

#: The locks this process holds (resolved run directory -> how many nested holds).
_held: dict[Path, int] = {}


class RunLocked(RuntimeError):
    """The run directory is held by another live trainer; the message names it."""


class RunLock:
    """``with RunLock(run_dir):`` holds ``run_dir``'s lock, or raises :class:`RunLocked`.

    The run directory is made if need be (and removed again if the block fails leaving nothing
    but the lock in it). Nested holds by one process are one lock: a launcher's job holds its
    run while the trainer it calls holds it again.
    """

    def __init__(self, run_dir: str | os.PathLike) -> None:
        self.run_dir = Path(run_dir)
        self._fd: int | None = None
        self._made_dir = False

    def __enter__(self) -> RunLock:
        key = self.run_dir.resolve()
        if key in _held:
            _held[key] += 1
            return self
        self._made_dir = not self.run_dir.exists()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.run_dir / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
        if not _try_lock(fd):
            holder = _read(fd)
            os.close(fd)
            raise RunLocked(f"{self.run_dir} is being trained by {describe(holder)}") from None
        previous = _read(fd)
        if previous:  # its holder died without releasing: the kernel released it for it
            log.warning(
                "%s: taking over the lock of %s (no longer running)",
                self.run_dir,
                describe(previous),
            )
        holder = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "since": datetime.datetime.now().isoformat(timespec="seconds"),
        }
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(holder).encode(), 0)
        self._fd = fd
        _held[key] = 1
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        key = self.run_dir.resolve()
        _held[key] -= 1
        if _held[key]:
            return
        del _held[key]
        os.ftruncate(self._fd, 0)
        os.close(self._fd)  # releases the flock
        self._fd = None
        # A run that failed before writing anything leaves no directory behind.
        left = [p.name for p in self.run_dir.iterdir()]
        if exc_type is not None and self._made_dir and left == [LOCK_FILE]:
            shutil.rmtree(self.run_dir, ignore_errors=True)


def holder_of(run_dir: str | os.PathLike) -> dict | None:
    """Who holds ``run_dir``'s lock now (pid, host, since), or None when nobody does."""
    path = Path(run_dir) / LOCK_FILE
    if not path.exists() or Path(run_dir).resolve() in _held:
        return None
    fd = os.open(path, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _read(fd) or {}
        return None
    finally:
        os.close(fd)  # releases a shared lock taken only to look


def describe(holder: dict | None) -> str:
    if not holder:
        return "another process (it has not recorded itself yet)"
    return f"pid {holder['pid']} on {holder['host']} (since {holder['since']})"


def _try_lock(fd: int) -> bool:
    # A few tries: a launcher's look (holder_of) holds a shared lock for an instant.
    for attempt in range(_LOCK_TRIES):
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if attempt + 1 < _LOCK_TRIES:
                time.sleep(0.05)
    return False


def _read(fd: int) -> dict | None:
    data = os.pread(fd, 4096, 0)
    try:
        return json.loads(data) if data.strip() else None
    except ValueError:
        return None

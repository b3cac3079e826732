"""A launcher's jobs die with it: no orphan trains on, none starts a queued run.

The launching process records itself (host and pid) in the environment its workers inherit
(:func:`mark_launcher`); a job on that host watches it (:class:`LauncherWatch`). A job whose
launcher is already gone does not start; one whose launcher dies while it runs stops as a
SIGTERM stops a run (after the current episode, with a checkpoint), and its worker process then
exits instead of taking another job. Jobs on other hosts (a cluster's) are not watched.
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import threading
import time

log = logging.getLogger(__name__)

LAUNCHER_ENV = "TORCHRL_SRL_LAUNCHER"


def mark_launcher() -> None:
    """Record this process as the launcher of the jobs it starts from now on."""
    os.environ[LAUNCHER_ENV] = f"{socket.gethostname()}:{os.getpid()}"


class LauncherWatch:
    """``with LauncherWatch():`` around a job: the launcher's death stops the job and its worker.

    :attr:`launcher` is the launcher's pid, or None when the job is not watched (no launcher
    recorded, another host's, or the job runs in the launcher's own process). The first job of
    a worker process starts a thread that watches for the rest of the process's life: a worker
    idle between jobs when the launcher dies exits at once.
    """

    def __init__(self, poll_s: float = 1.0) -> None:
        self.launcher = _recorded_launcher()
        self.poll_s = poll_s

    def launcher_gone(self) -> bool:
        return self.launcher is not None and _watchdog(self.launcher, self.poll_s).launcher_gone()

    def __enter__(self) -> LauncherWatch:
        if self.launcher is not None:
            _watchdog(self.launcher, self.poll_s).job_started()
        return self

    def __exit__(self, *exc_info: object) -> None:
        if self.launcher is not None:
            _watchdog(self.launcher, self.poll_s).job_ended()


class _Watchdog:
    """The thread that watches this worker process's launcher, from its first job on."""

    def __init__(self, launcher: int, poll_s: float) -> None:
        self.launcher = launcher
        self.poll_s = poll_s
        # Orphaned, a worker gets a new parent at once, even while the launcher is a zombie.
        self._was_parent = os.getppid() == launcher
        self._lock = threading.Lock()
        self._job_running = False
        self._gone = False
        self._thread: threading.Thread | None = None

    def launcher_gone(self) -> bool:
        if self._was_parent:
            return os.getppid() != self.launcher
        try:
            os.kill(self.launcher, 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            pass
        return False

    def job_started(self) -> None:
        with self._lock:
            self._job_running = True
        if self._thread is None:
            self._thread = threading.Thread(target=self._watch, name="launcher-watch", daemon=True)
            self._thread.start()

    def job_ended(self) -> None:
        with self._lock:
            self._job_running = False
            if self._gone:  # nobody takes this result: end before taking another job
                _exit()

    def _watch(self) -> None:
        while not self.launcher_gone():
            time.sleep(self.poll_s)
        with self._lock:
            self._gone = True
            if not self._job_running:
                _exit()
            log.error("launcher pid %d is gone: stopping this run", self.launcher)
            # The run stops as on SIGTERM: after the current episode, with a checkpoint.
            os.kill(os.getpid(), signal.SIGTERM)


_watchdogs: dict[int, _Watchdog] = {}


def _watchdog(launcher: int, poll_s: float) -> _Watchdog:
    if launcher not in _watchdogs:
        _watchdogs[launcher] = _Watchdog(launcher, poll_s)
    return _watchdogs[launcher]


def _exit() -> None:
    logging.shutdown()
    os._exit(128 + signal.SIGTERM)


def _recorded_launcher() -> int | None:
    host, _, pid = os.environ.get(LAUNCHER_ENV, "").rpartition(":")
    if not pid.isdigit() or host != socket.gethostname() or int(pid) == os.getpid():
        return None
    return int(pid)

"""Ctrl-C and SIGTERM as requests to stop at the next safe point instead of losing the work.

The training loop checks :attr:`StopRequest.signal` after each collected chunk (whole episodes,
their updates and any evaluation): there it writes a checkpoint and stops, so that
``resume=<run dir>`` continues exactly there. A second signal stops at once, as Python would
without the handler.
"""

from __future__ import annotations

import logging
import signal
import threading
from types import FrameType

log = logging.getLogger(__name__)

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """While entered, the first SIGINT/SIGTERM is recorded in :attr:`signal`; a second one raises
    ``KeyboardInterrupt``. Signals can only be caught in the main thread: elsewhere this records
    nothing and the signals keep their handlers."""

    def __init__(self) -> None:
        self.signal: signal.Signals | None = None
        self._previous: dict[int, object] = {}

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc_info: object) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signal is not None:
            raise KeyboardInterrupt
        self.signal = signal.Signals(signum)
        log.warning(
            "%s: stopping after the current episode with a checkpoint (again to stop now)",
            self.signal.name,
        )

    @property
    def exit_code(self) -> int:
        """The shell's code for a process ended by the recorded signal (128 + its number)."""
        return 128 + int(self.signal) if self.signal is not None else 0

"""SIGINT and SIGTERM as a request to stop a study between chunks, keeping what is finished."""

from __future__ import annotations

import signal
import threading


class StudyStopped(Exception):
    """A study stopped on a signal once its running chunks were finished and kept.

    Attributes:
      signal_number: the signal received (``signal.SIGINT``, ``signal.SIGTERM``).
    """

    def __init__(self, signal_number: int):
        super().__init__(f"stopped by {signal.Signals(signal_number).name}")
        self.signal_number = signal_number


class StopOnSignals:
    """Context manager: while inside, SIGINT and SIGTERM set :attr:`received` instead of
    killing the process, so that the study stops between chunks; a second SIGINT interrupts at
    once. Outside the main thread (where handlers cannot be set) it does nothing.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.received: int | None = None
        self._previous = {}

    def __call__(self) -> bool:
        """True once a signal was received: the ``stop`` of the chunk loops."""
        return self.received is not None

    def _handle(self, number, frame) -> None:
        if self.received == signal.SIGINT and number == signal.SIGINT:
            raise KeyboardInterrupt
        self.received = number

    def __enter__(self) -> StopOnSignals:
        if threading.current_thread() is threading.main_thread():
            for number in self.SIGNALS:
                self._previous[number] = signal.signal(number, self._handle)
        return self

    def __exit__(self, *error) -> None:
        for number, handler in self._previous.items():
            signal.signal(number, handler)
        self._previous.clear()

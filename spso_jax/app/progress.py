"""An experiment's progress lines and its compile and run timing."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass
class Timing:
    """Seconds spent compiling and running, and the cost evaluations done, over all algorithms."""

    compile_s: float = 0.0
    run_s: float = 0.0
    evaluations: int = 0

    def as_dict(self) -> dict:
        """Seconds (to the ms), evaluations and evaluations a second, as JSON-ready numbers."""
        rate = self.evaluations / self.run_s if self.run_s > 0 else 0.0
        return dict(
            compile_s=round(self.compile_s, 3),
            run_s=round(self.run_s, 3),
            evaluations=self.evaluations,
            evaluations_per_s=round(rate, 1),
        )


class CheckpointProgress:
    """Host callback of a batch of flights: reports each checkpoint once, when its plans start."""

    def __init__(self, say: Callable[[str], None], label: str, checkpoints: int):
        self.say, self.label, self.checkpoints = say, label, checkpoints
        self.started = time.perf_counter()
        self.reported: set[int] = set()
        self.lock = threading.Lock()  # each device calls from its own thread

    def __call__(self, checkpoint) -> None:
        checkpoint = int(checkpoint)
        with self.lock:
            if checkpoint in self.reported:  # a batch sharded over devices calls once per device
                return
            self.reported.add(checkpoint)
            self.say(
                f"{self.label}: planning checkpoint {checkpoint}/{self.checkpoints} "
                f"({time.perf_counter() - self.started:.1f} s)"
            )


class ChunkProgress:
    """Progress of one program's chunks: a line before the first, then the runs done of all,
    the evaluation rate, the time elapsed and the time left, at most one line every
    ``interval`` seconds (the first and last chunk always).

    Args:
      say: called with each line.
      label: the program's name in the lines (e.g. ``"spso"``).
      what: the members' name (``"flights"``, ``"plans"``).
      total: the members of the program, resumed ones included.
      done: members already finished (resumed from disk).
      interval: seconds between lines, >= 0.
    """

    def __init__(self, say, label: str, what: str, total: int, done: int = 0, interval=5.0):
        self.say, self.label, self.what = say, label, what
        self.total, self.done, self.interval = total, done, interval
        self.run = 0  # members run by this process
        self.evaluations = 0
        self.started = self.last_line = None

    def begin(self, chunks: int, chunk_size: int, evaluations: float, chunk_bytes) -> None:
        """The line before the first chunk: the work, the chunking and the memory a chunk holds
        (``chunk_bytes``: None if unknown)."""
        resumed = f" ({self.done} done before)" if self.done else ""
        memory = "" if chunk_bytes is None else f", {chunk_bytes / 2**20:.0f} MiB a chunk"
        self.say(
            f"{self.label}: {self.total} {self.what}{resumed}, {chunks} chunks of {chunk_size} to "
            f"run: about {evaluations:.3g} evaluations{memory}"
        )
        self.started = time.perf_counter()

    def chunk_done(self, members: int, evaluations: int) -> None:
        """Counts a finished chunk of ``members`` and ``evaluations``; may print a line."""
        self.run += members
        self.done += members
        self.evaluations += evaluations
        now = time.perf_counter()
        last = self.done >= self.total
        if not (last or self.last_line is None or now - self.last_line >= self.interval):
            return
        self.last_line = now
        elapsed = now - self.started
        left = elapsed / self.run * (self.total - self.done) if self.run else 0.0
        rate = self.evaluations / elapsed if elapsed > 0 else 0.0
        self.say(
            f"{self.label}: {self.done}/{self.total} {self.what} "
            f"({self.done / self.total:.0%}), {rate / 1e6:.2f}M evaluations/s, "
            f"{_duration(elapsed)} elapsed, {'done' if last else f'about {_duration(left)} left'}"
        )


def _duration(seconds: float) -> str:
    """``"42 s"``, ``"3 min 05 s"`` or ``"2 h 07 min"``."""
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds // 60 % 60:02d} min"

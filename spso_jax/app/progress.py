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

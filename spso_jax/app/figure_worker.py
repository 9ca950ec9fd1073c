"""A second process that draws about half of an experiment's figures, started before the flights."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path


def _ready() -> bool:
    """Imports the drawing code, so that the worker is ready when the figures are."""
    from . import figures  # noqa: F401  (matplotlib, the package and JAX with it)

    return True


def _draw(jobs, directory: Path) -> list[list[Path]]:
    return [job.draw(*job.arguments, directory) for job in jobs]


class FigureWorker:
    """A spawned process that imports matplotlib while the experiment runs, then draws figures.

    Matplotlib draws on one core; the experiment's figures are independent jobs, so two processes
    share them, each drawing its part at the same time as the other. The worker is spawned (not
    forked: JAX's threads are running), which takes seconds of imports; started at the beginning
    of a run, they overlap the tracing and the flights. Use as a context manager; a worker that
    died leaves its jobs to this process.
    """

    def __init__(self):
        self._pool = ProcessPoolExecutor(
            max_workers=1, mp_context=multiprocessing.get_context("spawn")
        )
        self._ready: Future = self._pool.submit(_ready)

    def draw(self, jobs, directory: Path) -> list[Path]:
        """Draws the :class:`~spso_jax.app.figures.FigureJob` list into ``directory``, about half
        of it (by cost) in the worker.

        Returns:
          The files written, in the jobs' order.
        """
        mine, theirs = _split(jobs)
        try:
            drawn = self._pool.submit(_draw, [jobs[i] for i in theirs], directory)
        except (BrokenProcessPool, RuntimeError):
            mine, theirs = list(range(len(jobs))), []
        files = {i: jobs[i].draw(*jobs[i].arguments, directory) for i in mine}
        if theirs:
            try:
                files.update(zip(theirs, drawn.result(), strict=True))
            except BrokenProcessPool:
                files.update((i, jobs[i].draw(*jobs[i].arguments, directory)) for i in theirs)
        return [path for i in range(len(jobs)) for path in files[i]]

    def close(self, *, stop: bool = False) -> None:
        """Lets the worker exit once idle; ``stop``: at once, whatever it is doing (a failed run
        would otherwise wait at exit for its imports)."""
        processes = list(
            (getattr(self._pool, "_processes", None) or {}).values()
        )  # before shutdown forgets them
        self._pool.shutdown(wait=False, cancel_futures=True)
        if stop:
            for process in processes:
                process.terminate()

    def __enter__(self) -> FigureWorker:
        return self

    def __exit__(self, error_type, error, traceback) -> None:
        self.close(stop=error_type is not None)


def _split(jobs) -> tuple[list[int], list[int]]:
    """Indices of the jobs this process draws and of those the worker draws: the costliest first,
    each to the side with less so far."""
    sides, loads = ([], []), [0.0, 0.0]
    for index in sorted(range(len(jobs)), key=lambda i: -jobs[i].cost):
        side = 0 if loads[0] <= loads[1] else 1
        sides[side].append(index)
        loads[side] += jobs[index].cost
    return sorted(sides[0]), sorted(sides[1])

"""The figures' worker process: its share drawn byte for byte as this process draws it, and a dead
worker's share drawn here."""

import os
import signal

import numpy as np

from spso_jax.app import figures
from spso_jax.app.figure_worker import FigureWorker, _split


def _jobs():
    histories = {
        "spso": np.linspace(30.0, 10.0, 12).reshape(2, 6),
        "pso": np.linspace(40.0, 20.0, 12).reshape(2, 6),
    }
    return [
        figures.FigureJob(figures._convergence, (histories, f"test{i}"), cost)
        for i, cost in enumerate((1, 2, 1))
    ]


def test_the_worker_draws_its_share_as_this_process_would(tmp_path):
    jobs = _jobs()
    mine, theirs = _split(jobs)
    assert mine and theirs and sorted(mine + theirs) == [0, 1, 2]  # both draw
    alone = [path for job in jobs for path in job.draw(*job.arguments, tmp_path / "alone")]
    with FigureWorker() as worker:
        shared = worker.draw(jobs, tmp_path / "shared")
    assert (
        [path.name for path in shared]
        == [path.name for path in alone]
        == [f"convergence_test{i}.png" for i in range(3)]
    )
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(alone, shared, strict=True))


def test_a_dead_workers_share_is_drawn_here(tmp_path):
    jobs = _jobs()
    with FigureWorker() as worker:
        assert worker._ready.result(timeout=300)
        for process in list(worker._pool._processes.values()):
            os.kill(process.pid, signal.SIGKILL)
        process.join(timeout=60)
        files = worker.draw(jobs, tmp_path)
    assert [path.name for path in files] == [f"convergence_test{i}.png" for i in range(3)]
    assert all(path.stat().st_size > 1000 for path in files)

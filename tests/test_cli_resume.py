"""A 2 000-flight study from the command line, killed part way (SIGKILL, then SIGTERM) and
resumed: the same records as an uninterrupted run, progress lines with the time left."""

import os
import signal
import subprocess
import sys
import time

import pytest

from spso_jax.app.results_file import read_results

STUDY = (
    "experiment=dynamic",
    "runs=2000",
    "population=100",
    "iterations=20",
    "n_waypoints=5",
    "terrain=synthetic",
    "plots=false",
    "chunk_size=20",
)
OFFLINE = {"HTTPS_PROXY": "http://127.0.0.1:9", "HTTP_PROXY": "http://127.0.0.1:9", "NO_PROXY": ""}


def _command(run_dir, *extra):
    return [sys.executable, "-m", "spso_jax", *STUDY, *extra, f"hydra.run.dir={run_dir}"]


def _start(run_dir, environment, *extra):
    return subprocess.Popen(
        _command(run_dir, *extra),
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _kill_after_chunks(process, run_dir, chunks: int, signal_number) -> None:
    """Sends ``signal_number`` once ``chunks`` chunk files are in the run directory."""
    folder = run_dir / "chunks"
    deadline = time.monotonic() + 600
    while len(list(folder.glob("phase*.npz"))) < chunks:
        assert process.poll() is None, process.communicate()[1][-2000:]
        assert time.monotonic() < deadline
        time.sleep(0.02)
    process.send_signal(signal_number)


@pytest.mark.slow
def test_a_killed_study_resumes_to_the_records_of_an_uninterrupted_one(tmp_path_factory):
    environment = {
        **os.environ,
        **OFFLINE,
        "JAX_PLATFORMS": "cpu",
        "SPSO_JAX_CACHE": str(tmp_path_factory.mktemp("cache")),
    }
    whole_dir, run_dir = tmp_path_factory.mktemp("whole"), tmp_path_factory.mktemp("stopped")
    whole = subprocess.run(_command(whole_dir), env=environment, capture_output=True, text=True)
    assert whole.returncode == 0, whole.stderr[-2000:]
    assert "done" in whole.stderr and "left" in whole.stderr  # progress lines with the time left
    assert not (whole_dir / "chunks").exists()  # removed once results.json is written

    killed = _start(run_dir, environment)
    _kill_after_chunks(killed, run_dir, 3, signal.SIGKILL)
    killed.wait(timeout=60)
    assert killed.returncode == -signal.SIGKILL
    assert not (run_dir / "results.json").exists()
    kept = len(list((run_dir / "chunks").glob("phase*.npz")))
    assert kept >= 3

    again = _start(run_dir, environment)  # resume=false: the chunks are not overwritten
    _, error = again.communicate(timeout=300)
    assert again.returncode == 2 and "add resume=true" in error

    stopped = _start(run_dir, environment, "resume=true")
    _kill_after_chunks(stopped, run_dir, kept + 2, signal.SIGTERM)
    _, error = stopped.communicate(timeout=300)
    assert stopped.returncode == 128 + signal.SIGTERM, error[-2000:]
    assert "stopped by SIGTERM" in error and f"resume=true hydra.run.dir={run_dir}" in error
    assert f"({kept * 20} done before)" in error

    other = subprocess.run(
        _command(run_dir, "resume=true", "seed=1"), env=environment, capture_output=True, text=True
    )
    assert other.returncode == 2 and "other settings: config.seed: 0 there, 1 here" in other.stderr

    resumed = subprocess.run(
        _command(run_dir, "resume=true"), env=environment, capture_output=True, text=True
    )
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert "resuming" in resumed.stderr
    records = read_results(run_dir / "results.json")["runs"]
    assert len(records) == 2000
    assert records == read_results(whole_dir / "results.json")["runs"]

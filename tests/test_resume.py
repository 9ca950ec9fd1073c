"""Stopped studies: finished chunks kept on disk, a resumed run giving the records of an
uninterrupted one, settings checked on resume, progress lines with the time left."""

import math

import pytest

from spso_jax import paper_scenario, synthetic_terrain
from spso_jax.app.chunk_store import ChunkStore
from spso_jax.app.experiment import ExperimentTest, run_experiment
from spso_jax.app.interrupts import StopOnSignals, StudyStopped
from spso_jax.app.progress import ChunkProgress

FINGERPRINT = dict(config=dict(runs=7, population=12, seed=0), library="abc")
PLANS = dict(population=12, iterations=3)


def test_a_saved_chunk_reads_back_exactly(tmp_path):
    store = ChunkStore(tmp_path, FINGERPRINT, resume=False)
    records = [dict(cost=0.1 + 0.2, costs=[math.inf, 1e-300], feasible=False, fallbacks=[0, 3])]
    example = {4: dict(best_cost=__import__("numpy").float32(1.5))}
    assert store.load(0, 2, (4, 6)) is None and not store.has(0, 2)
    store.save(0, 2, (4, 6), records, example)
    assert store.has(0, 2)
    loaded_records, loaded_examples = store.load(0, 2, (4, 6))
    assert loaded_records == records
    assert loaded_examples[4]["best_cost"] == example[4]["best_cost"]
    assert loaded_examples[4]["best_cost"].dtype == example[4]["best_cost"].dtype
    with pytest.raises(ValueError, match="chunk_size: .* resume with chunk_size=2"):
        store.load(0, 2, (4, 7))


def test_chunks_are_refused_without_resume_and_with_other_settings(tmp_path):
    ChunkStore(tmp_path, FINGERPRINT, resume=False)
    with pytest.raises(ValueError, match="add resume=true to go on"):
        ChunkStore(tmp_path, FINGERPRINT, resume=False)
    changed = dict(FINGERPRINT, config=dict(FINGERPRINT["config"], runs=8))
    with pytest.raises(ValueError, match="other settings: config.runs: 7 there, 8 here"):
        ChunkStore(tmp_path, changed, resume=True)
    assert ChunkStore(tmp_path, FINGERPRINT, resume=True).resumed
    store = ChunkStore(tmp_path / "new", FINGERPRINT, resume=True)  # nothing to resume: a start
    assert not store.resumed
    store.remove()
    assert not store.folder.exists()


def test_progress_lines_count_the_runs_and_estimate_the_time_left(monkeypatch):
    clock = iter([100.0, 110.0, 130.0])
    monkeypatch.setattr("spso_jax.app.progress.time.perf_counter", lambda: next(clock))
    lines = []
    progress = ChunkProgress(lines.append, "spso", "flights", total=40, done=10, interval=0.0)
    progress.begin(chunks=3, chunk_size=10, evaluations=3e6, chunk_bytes=50 * 2**20)
    progress.chunk_done(10, 1_000_000)  # 10 s for 10 runs: 20 runs left, about 20 s
    progress.chunk_done(10, 1_000_000)
    assert lines == [
        "spso: 40 flights (10 done before), 3 chunks of 10 to run: about 3e+06 evaluations, "
        "50 MiB a chunk",
        "spso: 20/40 flights (50%), 0.10M evaluations/s, 10 s elapsed, about 20 s left",
        "spso: 30/40 flights (75%), 0.07M evaluations/s, 30 s elapsed, about 15 s left",
    ]


def _plan_study(directory, *, resume, stop=None):
    scenario = paper_scenario(synthetic_terrain(), "base")
    test = ExperimentTest("plans", "plan", (("base", tuple(scenario.weights.tolist())),), (), 7)
    store = ChunkStore(directory, FINGERPRINT, resume=resume)
    return run_experiment(
        scenario,
        [test],
        {"spso": dict(PLANS)},
        n_nodes=4,
        progress=None,
        chunk_size=3,
        store=store,
        stop=stop,
    )


def test_a_stopped_study_resumes_to_the_records_of_an_uninterrupted_one(tmp_path):
    whole = _plan_study(tmp_path / "whole", resume=False)
    asked = []

    def stop_after_one_chunk():
        asked.append(1)
        return len(asked) > 1  # the first chunk is dispatched, then no other

    with pytest.raises(StudyStopped):
        _plan_study(tmp_path / "stopped", resume=False, stop=stop_after_one_chunk)
    kept = sorted(path.name for path in (tmp_path / "stopped" / "chunks").glob("*.npz"))
    assert kept == ["phase00-chunk000000.npz"]
    resumed = _plan_study(tmp_path / "stopped", resume=True)
    assert resumed.records == whole.records
    assert resumed.timing.evaluations < whole.timing.evaluations  # chunk 0 was not run again
    assert [r["run"] for r in resumed.records] == list(range(7))


def test_a_signal_asks_the_study_to_stop_and_a_second_sigint_interrupts():
    import os
    import signal

    with StopOnSignals() as stop:
        assert not stop()
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop() and stop.received == signal.SIGTERM
    with StopOnSignals() as stop:
        os.kill(os.getpid(), signal.SIGINT)
        assert stop.received == signal.SIGINT
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler

"""The experiment's programs: each runs as soon as it is compiled, while the later ones compile."""

import threading
from typing import NamedTuple

import numpy as np
from hydra import compose, initialize_config_module

from spso_jax.app import experiment
from spso_jax.app.cli import experiment_algorithms, experiment_tests


class Outcome(NamedTuple):  # a chunk's result, as far as the run loop looks
    evaluations: np.ndarray


def _one_chunk(phase, batch):
    """A phase whose jobs are one chunk, run by ``batch``'s program."""
    jobs = len(phase.jobs)
    return experiment.Lowered(phase, batch, (np.zeros(jobs),), jobs, None)


def _evaluations(member, count):
    """A chunk's evaluations: ``count`` in all."""
    return Outcome(np.where(np.arange(len(member)) == 0, count, 0))


def _no_records(monkeypatch):
    monkeypatch.setattr(
        experiment,
        "_job_records",
        lambda phase, outcome, scenario: [{}] * len(outcome.evaluations),
    )
    monkeypatch.setattr(experiment, "_records", lambda phase, records, examples: ([], {}))


def test_each_program_runs_as_soon_as_it_is_compiled_while_the_next_compiles(monkeypatch):
    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        config = compose(config_name="config")
    events, first_ran = [], threading.Event()

    class Batch:  # stands for a traced phase: compiling phase 2 and later waits for phase 1's run
        def __init__(self, index):
            self.index, self.shared, self.program, self.lowered = index, (), index, self

        def compile(self):
            if self.index > 0:
                first_ran.wait(timeout=60)  # never set if the runs waited for every compile
                events.append(("compiled", self.index, first_ran.is_set()))

            def program(member):
                events.append(("ran", self.index))
                first_ran.set()
                return _evaluations(member, 7)

            return program

    lowered = []
    monkeypatch.setattr(
        experiment,
        "_lower",
        lambda phase, *a, **k: lowered.append(phase) or _one_chunk(phase, Batch(len(lowered) - 1)),
    )
    _no_records(monkeypatch)
    outcome = experiment.run_experiment(
        None,
        experiment_tests(config),
        experiment_algorithms(config),
        progress=None,
        compile_threads=2,
    )
    assert len(lowered) == 3  # SPSO, PSO and the GA flights
    assert events[0] == ("ran", 0)
    assert ("compiled", 1, True) in events and ("compiled", 2, True) in events
    assert [e for e in events if e[0] == "ran"] == [("ran", 0), ("ran", 1), ("ran", 2)]
    assert outcome.timing.evaluations == 21 and outcome.timing.compile_s > 0


def test_batches_of_one_program_compile_it_once_and_each_runs_its_own_arguments(monkeypatch):
    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        config = compose(config_name="config")
    compiles, runs = [], []

    class Batch:  # SPSO's and PSO's flights stand for one program, the GA's for another
        def __init__(self, phase):
            self.shared = (phase.algorithm,)  # each batch runs with its own arguments
            self.program = "swarm" if phase.algorithm in ("spso", "pso") else phase.algorithm
            self.lowered = self

        def compile(self):
            compiles.append(self.program)
            return lambda member, name: runs.append((self.program, name)) or _evaluations(member, 1)

    monkeypatch.setattr(
        experiment, "_lower", lambda phase, *a, **k: _one_chunk(phase, Batch(phase))
    )
    _no_records(monkeypatch)
    lines = []
    experiment.run_experiment(
        None,
        experiment_tests(config),
        experiment_algorithms(config),
        progress=lines.append,
        compile_threads=2,
    )
    assert sorted(compiles) == ["ga", "swarm"]
    assert runs == [("swarm", "spso"), ("swarm", "pso"), ("ga", "ga")]
    assert "pso: the program of spso" in lines

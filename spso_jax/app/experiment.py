"""Experiments: tests of flights or plans, run once per algorithm, as JSON-ready run records.

The named steps of :func:`run_experiment` (phases, lowering, compiling, running, records) and the
types they pass between them.
"""

from __future__ import annotations

import itertools
import operator
import os
import signal
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..batching.chunks import Chunk, chunk_bounds, chunk_members, run_chunks
from ..batching.study import (
    LoweredBatch,
    flight_chunk_size,
    flight_members,
    lower_flights,
    lower_plans,
    plan_chunk_size,
    plan_members,
)
from ..flight.dynamic import DynamicResult
from ..optimizers.result import PlanResult
from ..problem.scenario import Scenario
from .chunk_store import ChunkStore
from .interrupts import StudyStopped
from .progress import CheckpointProgress, ChunkProgress, Timing
from .run_records import flight_records, plan_records

KINDS = ("plan", "dynamic")
# Offset of the default motion seed from the optimiser seed, so the two streams never share a key.
MOTION_SEED_OFFSET = 100_000


@dataclass(frozen=True)
class ExperimentTest:
    """One test of an experiment: every case x motion radius x run, flown (or planned) once.

    Attributes:
      name: the test's name in the results (``fixed_motion``, ``radius_sweep``, ...).
      kind: ``"dynamic"`` (SPSO-DPP flights) or ``"plan"`` (one static plan per run).
      cases: (name, (b1, b2, b3, b4)) pairs.
      motion_radii: grid units, >= 0 (ignored by static plans).
      runs: runs per case and radius; run r uses seed ``seed + r`` and motion seed
        ``motion_seed + r``.
      planner: ``"reactive"`` or ``"predictive"`` (see :func:`~spso_jax.plan_dynamic`).
      motion_model: the threats' motion; None: the experiment's.
    """

    name: str
    kind: str
    cases: tuple[tuple[str, tuple[float, ...]], ...]
    motion_radii: tuple[float, ...]
    runs: int
    planner: str = "reactive"
    motion_model: str | None = None


class ExperimentOutcome(NamedTuple):
    """What :func:`run_experiment` returns.

    Attributes:
      records: one JSON-ready dict per run (see :mod:`spso_jax.app.results_file`).
      timing: compile and run seconds and evaluations, over all algorithms.
      examples: (test, algorithm) -> the full outcome (a one-flight
        :class:`~spso_jax.DynamicResult` or one :class:`~spso_jax.PlanResult`, NumPy leaves) of
        the test's first run, with its case weights: what the figures draw.
    """

    records: list[dict]
    timing: Timing
    examples: dict


class RunEntry(NamedTuple):
    """One run of a test: its place in the results and the inputs that determine its outcome."""

    test: str
    case: str
    weights: tuple[float, ...]
    radius: float | None  # None for a static plan
    run: int
    seed: int
    motion_seed: int | None  # None for a static plan

    @property
    def job(self) -> tuple:
        """What makes the outcome: runs with the same job are computed once."""
        return self.weights, self.radius, self.seed, self.motion_seed


class Variant(NamedTuple):
    """What is static in a program: static plans, or flights of one planner and motion model."""

    kind: str
    planner: str | None
    model: str | None


class Phase(NamedTuple):
    """One compiled program of an experiment: an algorithm's runs of one variant.

    Attributes:
      algorithm: the optimiser's name.
      variant: the program's static kind, planner and motion model.
      label: the name in progress lines.
      entries: every run of every test that this program computes.
      jobs: the distinct jobs of ``entries``, in the batch's order; ``index[entry.job]`` is the
        entry's member of the batch.
    """

    algorithm: str
    variant: Variant
    label: str
    entries: tuple[RunEntry, ...]
    jobs: tuple[tuple, ...]
    index: dict

    @property
    def what(self) -> str:
        """What the phase runs, for the progress lines: e.g. ``"30 flights"``."""
        return f"{len(self.jobs)} {'flights' if self.variant.kind == 'dynamic' else 'plans'}"


class Lowered(NamedTuple):
    """A phase's first chunk traced and lowered, with what runs its other chunks.

    Attributes:
      phase: the phase.
      batch: its first chunk, lowered (the program every chunk runs).
      members: the per-member inputs of all the phase's jobs (keys, radii, weights).
      chunk_size: members a chunk.
      report: the checkpoint progress callback its flights report to, or None.
    """

    phase: Phase
    batch: LoweredBatch
    members: tuple
    chunk_size: int
    report: CheckpointProgress | None


def _test_variant(test: ExperimentTest, motion_model: str) -> Variant:
    if test.kind == "plan":
        return Variant("plan", None, None)
    return Variant("dynamic", test.planner, test.motion_model or motion_model)


def _run_entries(test: ExperimentTest, seed: int, motion_seed: int):
    """Every run of ``test``: cases x radii x runs.

    Run r has the optimiser seed ``seed + r`` and the motion seed ``motion_seed + r``.
    """
    radii = (None,) if test.kind == "plan" else test.motion_radii
    for case, weights in test.cases:
        for radius in radii:
            for run in range(test.runs):
                yield RunEntry(
                    test.name,
                    case,
                    tuple(weights),
                    radius,
                    run,
                    seed + run,
                    None if radius is None else motion_seed + run,
                )


def experiment_phases(
    tests, algorithms, *, seed: int, motion_seed: int, motion_model: str
) -> list[Phase]:
    """The experiment's programs: one per algorithm and variant, plans first, runs deduplicated."""
    ordered = sorted(tests, key=lambda test: KINDS.index(test.kind))
    variants = list(dict.fromkeys(_test_variant(test, motion_model) for test in ordered))
    several_flight_variants = sum(variant.kind == "dynamic" for variant in variants) > 1
    phases = []
    for algorithm, variant in itertools.product(algorithms, variants):
        entries = tuple(
            entry
            for test in tests
            if _test_variant(test, motion_model) == variant
            for entry in _run_entries(test, seed, motion_seed)
        )
        index = {}
        for entry in entries:
            index.setdefault(entry.job, len(index))
        named = variant.kind == "dynamic" and several_flight_variants
        label = f"{algorithm} {variant.planner} {variant.model}" if named else algorithm
        phases.append(Phase(algorithm, variant, label, entries, tuple(index), index))
    return phases


def _lower(
    phase: Phase,
    scenario,
    settings: dict,
    say,
    *,
    progress: bool,
    n_nodes: int,
    n_waypoints: int,
    program_cache,
    chunk_size: int,
    **protocol,
) -> Lowered:
    """Checks a phase's inputs (keys, radii and weights of its jobs), then traces and lowers the
    program of its first chunk.

    The traced program is read from ``program_cache`` where it holds it.
    """
    weights, radii, seeds, motion_seeds = (list(column) for column in zip(*phase.jobs, strict=True))
    keys = jax.vmap(jax.random.key)(jnp.asarray(seeds))
    count = len(phase.jobs)
    if phase.variant.kind == "plan":
        members = plan_members(keys, np.asarray(weights), scenario)
        size = chunk_size
        batch = lower_plans(
            *chunk_members(members, Chunk(0, 0, min(size, count)), size),
            scenario,
            optimizer=phase.algorithm,
            n_nodes=n_nodes,
            program_cache=program_cache,
            **settings,
        )
        return Lowered(phase, batch, members, size, None)
    report = CheckpointProgress(say, phase.label, n_waypoints - 2) if progress else None
    members = flight_members(
        keys,
        jax.vmap(jax.random.key)(jnp.asarray(motion_seeds)),
        np.asarray(radii),
        np.asarray(weights),
        scenario,
    )
    size = chunk_size
    batch = lower_flights(
        *chunk_members(members, Chunk(0, 0, min(size, count)), size),
        scenario,
        optimizer=phase.algorithm,
        n_waypoints=n_waypoints,
        motion_model=phase.variant.model,
        planner=phase.variant.planner,
        on_checkpoint=report,
        program_cache=program_cache,
        **protocol,
        **settings,
    )
    return Lowered(phase, batch, members, size, report)


def _phase_chunk_size(phase: Phase, chunk_size, settings: dict, n_nodes: int, n_waypoints: int):
    """The jobs a chunk of ``phase`` (:func:`~spso_jax.batching.chunks.resolve_chunk_size`)."""
    if phase.variant.kind == "plan":
        return plan_chunk_size(chunk_size, len(phase.jobs), dict(settings, n_nodes=n_nodes))
    return flight_chunk_size(chunk_size, len(phase.jobs), n_waypoints, settings)


def _job_records(phase: Phase, outcome, scenario) -> list[dict]:
    """One JSON-ready outcome record per member of a chunk's ``outcome`` (NumPy leaves)."""
    members = range(len(outcome.evaluations))
    if phase.variant.kind == "dynamic":
        return flight_records(outcome, members)
    return plan_records(outcome, scenario, members)


def _example_jobs(phase: Phase) -> set[int]:
    """The jobs of each test's first run: the runs the figures draw in full."""
    first = {}
    for entry in phase.entries:
        first.setdefault(entry.test, phase.index[entry.job])
    return set(first.values())


def _records(phase: Phase, job_records: list[dict], examples: dict) -> tuple[list[dict], dict]:
    """The phase's run records, from the records of its jobs, and the full outcome of each test's
    first run (``examples``: job -> outcome) keyed by (test, algorithm)."""
    records, drawn = [], {}
    for entry in phase.entries:
        index = phase.index[entry.job]
        if (entry.test, phase.algorithm) not in drawn:
            drawn[(entry.test, phase.algorithm)] = (np.asarray(entry.weights), examples[index])
        records.append(
            dict(
                test=entry.test,
                algorithm=phase.algorithm,
                case=entry.case,
                weights=list(entry.weights),
                motion_radius=entry.radius,
                motion_model=phase.variant.model,
                planner=phase.variant.planner,
                run=entry.run,
                seed=entry.seed,
                motion_seed=entry.motion_seed,
                **job_records[index],
            )
        )
    return records, drawn


def _nominal_evaluations(phase: Phase, settings: dict, n_waypoints: int) -> float:
    """The cost evaluations of a phase's jobs without fallback searches or redraws."""
    population, iterations = settings.get("population", 1), settings.get("iterations", 1)
    plans = n_waypoints - 2 if phase.variant.kind == "dynamic" else 1
    return float(len(phase.jobs)) * plans * population * (iterations + 1)


def _chunk_bytes(compiled) -> int | None:
    """The bytes a run of ``compiled`` holds (XLA's memory analysis), if the backend says."""
    try:
        analysis = compiled.memory_analysis()
        return int(
            analysis.temp_size_in_bytes
            + analysis.argument_size_in_bytes
            + analysis.output_size_in_bytes
        )
    except Exception:  # some backends have no analysis
        return None


def _finished(store: ChunkStore, phase_number: int, phase: Lowered) -> bool:
    """Whether every chunk of the phase is in ``store``."""
    chunks = chunk_bounds(len(phase.phase.jobs), phase.chunk_size)
    return all(store.has(phase_number, chunk.index) for chunk in chunks)


def _run_phase(
    phase_number: int,
    lowered: Lowered,
    compiled,
    scenario,
    say,
    timing: Timing,
    *,
    store: ChunkStore | None,
    stop,
    evaluations: float,
) -> tuple[list[dict], dict]:
    """Runs (or takes from ``store``) every chunk of a phase; its records and examples."""
    phase, size = lowered.phase, lowered.chunk_size
    chunks = chunk_bounds(len(phase.jobs), size)
    wanted = _example_jobs(phase)
    job_records: list[dict | None] = [None] * len(phase.jobs)
    examples: dict[int, object] = {}
    result_type = DynamicResult if phase.variant.kind == "dynamic" else PlanResult
    todo = []
    for chunk in chunks:
        saved = store.load(phase_number, chunk.index, (chunk.start, chunk.stop)) if store else None
        if saved is None:
            todo.append(chunk)
            continue
        job_records[chunk.start : chunk.stop] = saved[0]
        for job, fields in saved[1].items():
            examples[job] = result_type(**fields)
    done = len(phase.jobs) - sum(chunk.stop - chunk.start for chunk in todo)
    what = "flights" if phase.variant.kind == "dynamic" else "plans"
    report = ChunkProgress(say, phase.label, what, len(phase.jobs), done)
    if todo:
        program = compiled.result()  # re-raises a compile error here
        report.begin(
            len(todo),
            size,
            evaluations * (len(phase.jobs) - done) / len(phase.jobs),
            _chunk_bytes(program),
        )
        if lowered.report is not None:
            lowered.report.started = time.perf_counter()
        run_started, finished = time.perf_counter(), 0
        for chunk, outcome in run_chunks(
            program, lowered.batch.shared, lowered.members, size, todo, stop
        ):
            outcome = jax.tree.map(np.asarray, outcome)
            records = _job_records(phase, outcome, scenario)
            mine = {
                job: jax.tree.map(operator.itemgetter(job - chunk.start), outcome)
                for job in wanted
                if chunk.start <= job < chunk.stop
            }
            if store is not None:
                store.save(
                    phase_number,
                    chunk.index,
                    (chunk.start, chunk.stop),
                    records,
                    {job: one._asdict() for job, one in mine.items()},
                )
            job_records[chunk.start : chunk.stop] = records
            examples.update(mine)
            chunk_evaluations = int(np.sum(outcome.evaluations, dtype=np.int64))
            timing.evaluations += chunk_evaluations
            report.chunk_done(chunk.stop - chunk.start, chunk_evaluations)
            finished += 1
        timing.run_s += time.perf_counter() - run_started
        if finished < len(todo):  # stopped before the phase's last chunk
            raise StudyStopped(getattr(stop, "received", None) or signal.SIGINT)
    return _records(phase, job_records, examples)


def run_experiment(
    scenario: Scenario,
    tests: list[ExperimentTest],
    algorithms: dict[str, dict],
    *,
    seed: int = 0,
    motion_seed: int | None = None,
    n_nodes: int = 10,
    n_waypoints: int = 10,
    motion_model: str = "random_walk",
    prediction_window: int = 2,
    motion_at_start: bool = True,
    warm_start: bool = True,
    progress: Callable[[str], None] | None = print,
    checkpoint_progress: bool = False,
    compile_threads: int | None = None,
    program_cache: str | os.PathLike | None = None,
    chunk_size: int | None = None,
    store: ChunkStore | None = None,
    stop: Callable[[], bool] | None = None,
) -> ExperimentOutcome:
    """Runs every test with every algorithm; each algorithm's flights are one compiled program,
    run in chunks.

    Runs that several tests share (same kind, planner, motion model, seeds, radius and weights)
    are computed once. For each algorithm there is one program for the static plans and one for
    the dynamic flights of each planner and motion model (:func:`experiment_phases`); SPSO's and
    PSO's batches of the same sizes are one program (:mod:`~spso_jax.optimizers.shared_swarm`),
    compiled once. Each program starts compiling in a thread as soon as it is traced, while the
    next one is traced; once all are traced, they run one after another, each as soon as it is
    compiled, while the later ones compile (the last compile alone leaves a core idle). The
    timing's ``compile_s`` runs until the last program is compiled, ``run_s`` sums the programs'
    runs: with an empty compilation cache the two overlap. Each program runs its jobs
    ``chunk_size`` at a time (:mod:`~spso_jax.batching.chunks`), with a progress line per chunk
    (at most one every few seconds) and, with a ``store``, each finished chunk kept on disk.

    Args:
      scenario: the problem; each case replaces its weights.
      tests: the tests.
      algorithms: algorithm name -> its settings (``population``, ``iterations``, ...).
      seed: optimiser seed of run 0.
      motion_seed: motion seed of run 0; default ``seed + MOTION_SEED_OFFSET``.
      n_nodes: free nodes of a static plan.
      n_waypoints: way-points of a dynamic flight.
      motion_model: the threats' motion (see :func:`~spso_jax.plan_dynamic`), for the tests
        that name none.
      prediction_window: observations of the predictive planner's velocity estimate.
      motion_at_start, warm_start: the dynamic protocol (see :func:`~spso_jax.plan_dynamic`).
      progress: called with one line per phase (tracing, compiling, running); ``None`` for
        silence.
      checkpoint_progress: also a line per checkpoint of the flights, through ``progress``. Those
        reports are host callbacks inside the flights' programs, which keep the programs out of
        JAX's persistent compilation cache: off by default, so that a second run loads them.
      compile_threads: programs compiled at once (XLA releases Python's lock while it
        compiles); default one a CPU.
      program_cache: None, or a folder that keeps each phase's traced program
        (:mod:`spso_jax.batching.program_cache`): a later run with the same shapes and settings
        skips tracing. Programs with checkpoint reports are traced every time.
      chunk_size: jobs a chunk, >= 1; None: the machine's default
        (:func:`~spso_jax.batching.chunks.resolve_chunk_size`).
      store: None, or where finished chunks are kept, and those already there are taken
        instead of run (:class:`~spso_jax.app.chunk_store.ChunkStore`).
      stop: None, or a callable asked before each chunk; once it is true the chunks running
        are finished and kept, and :class:`~spso_jax.app.interrupts.StudyStopped` is raised.

    Returns:
      An :class:`ExperimentOutcome`; each record holds test, algorithm, case, weights,
      motion_radius, motion_model and planner (None for static plans), run, seed, motion_seed
      and the run's outcome.
    """
    say = progress or (lambda line: None)
    motion_seed = seed + MOTION_SEED_OFFSET if motion_seed is None else motion_seed
    phases = experiment_phases(
        tests, algorithms, seed=seed, motion_seed=motion_seed, motion_model=motion_model
    )
    protocol = dict(
        prediction_window=prediction_window, motion_at_start=motion_at_start, warm_start=warm_start
    )
    # every program's chunk checked against the memory before anything is traced
    sizes = [
        _phase_chunk_size(phase, chunk_size, algorithms[phase.algorithm], n_nodes, n_waypoints)
        for phase in phases
    ]
    timing = Timing()
    started = time.perf_counter()

    compiled_at = []  # seconds from the start at which each program was compiled

    def compile_program(lowered: Lowered):
        compiled = lowered.batch.lowered.compile()
        compiled_at.append(time.perf_counter() - started)
        say(f"{lowered.phase.label}: compiled ({compiled_at[-1]:.1f} s)")
        return compiled

    report_checkpoints = checkpoint_progress and progress is not None
    # programs: a batch's program -> (its first phase, its compile)
    lowered, compiling, programs = [], [], {}
    records, examples = [], {}
    with ThreadPoolExecutor(max_workers=compile_threads or os.cpu_count() or 1) as pool:
        for phase, size in zip(phases, sizes, strict=True):
            say(f"{phase.label}: tracing {phase.what} ...")
            lowered.append(
                _lower(
                    phase,
                    scenario,
                    algorithms[phase.algorithm],
                    say,
                    progress=report_checkpoints,
                    n_nodes=n_nodes,
                    n_waypoints=n_waypoints,
                    program_cache=program_cache,
                    chunk_size=size,
                    **protocol,
                )
            )
            program = lowered[-1].batch.program
            # SPSO's and PSO's flights, for example, share one (spso_jax.optimizers.shared_swarm)
            if store is not None and _finished(store, len(lowered) - 1, lowered[-1]):
                say(f"{phase.label}: every chunk finished before")
                compiling.append(None)
                continue
            if program in programs:
                say(f"{phase.label}: the program of {programs[program][0].label}")
            else:
                say(f"{phase.label}: compiling ...")
                programs[program] = (phase, pool.submit(compile_program, lowered[-1]))
            compiling.append(programs[program][1])
        for phase_number, (phase_lowered, compiled) in enumerate(
            zip(lowered, compiling, strict=True)
        ):
            phase_records, phase_examples = _run_phase(
                phase_number,
                phase_lowered,
                compiled,
                scenario,
                say,
                timing,
                store=store,
                stop=stop,
                evaluations=_nominal_evaluations(
                    phase_lowered.phase, algorithms[phase_lowered.phase.algorithm], n_waypoints
                ),
            )
            records += phase_records
            for test_algorithm, example in phase_examples.items():
                examples.setdefault(test_algorithm, example)  # the first phase's: figures' order
    timing.compile_s = max(compiled_at, default=0.0)
    return ExperimentOutcome(records, timing, examples)

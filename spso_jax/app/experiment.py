"""Experiments: tests of flights or plans, run once per algorithm, as JSON-ready run records.

The named steps of :func:`run_experiment` (phases, lowering, compiling, running, records) and the
types they pass between them.
"""

from __future__ import annotations

import itertools
import operator
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..batching.study import LoweredBatch, lower_flights, lower_plans
from ..problem.scenario import Scenario
from .progress import CheckpointProgress, Timing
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
    """A phase traced and lowered, with the progress callback its flights report to."""

    phase: Phase
    batch: LoweredBatch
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
    **protocol,
) -> Lowered:
    """Traces and lowers a phase's batch (keys, radii and weights of its jobs).

    The traced program is read from ``program_cache`` where it holds it.
    """
    weights, radii, seeds, motion_seeds = (list(column) for column in zip(*phase.jobs, strict=True))
    keys = jax.vmap(jax.random.key)(jnp.asarray(seeds))
    if phase.variant.kind == "plan":
        batch = lower_plans(
            keys,
            np.asarray(weights),
            scenario,
            optimizer=phase.algorithm,
            n_nodes=n_nodes,
            program_cache=program_cache,
            **settings,
        )
        return Lowered(phase, batch, None)
    report = CheckpointProgress(say, phase.label, n_waypoints - 2) if progress else None
    batch = lower_flights(
        keys,
        jax.vmap(jax.random.key)(jnp.asarray(motion_seeds)),
        np.asarray(radii),
        np.asarray(weights),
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
    return Lowered(phase, batch, report)


def _records(phase: Phase, outcome, scenario) -> tuple[list[dict], dict]:
    """The phase's run records, and the full outcome of each test's first run (for the figures)."""
    indices = [phase.index[entry.job] for entry in phase.entries]
    if phase.variant.kind == "dynamic":
        outcomes = flight_records(outcome, indices)
    else:
        outcomes = plan_records(outcome, scenario, indices)
    records, examples = [], {}
    for entry, index, result in zip(phase.entries, indices, outcomes, strict=True):
        if (entry.test, phase.algorithm) not in examples:
            one = jax.tree_util.tree_map(operator.itemgetter(index), outcome)
            examples[(entry.test, phase.algorithm)] = (np.asarray(entry.weights), one)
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
                **result,
            )
        )
    return records, examples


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
) -> ExperimentOutcome:
    """Runs every test with every algorithm; each algorithm's flights are one compiled call.

    Runs that several tests share (same kind, planner, motion model, seeds, radius and weights)
    are computed once. For each algorithm there is one program for the static plans and one for
    the dynamic flights of each planner and motion model (:func:`experiment_phases`); SPSO's and
    PSO's batches of the same sizes are one program (:mod:`~spso_jax.optimizers.shared_swarm`),
    compiled once. Each program starts compiling in a thread as soon as it is traced, while the
    next one is traced; once all are traced, they run one after another, each as soon as it is
    compiled, while the later ones compile (the last compile alone leaves a core idle). The
    timing's ``compile_s`` runs until the last program is compiled, ``run_s`` sums the programs'
    runs: with an empty compilation cache the two overlap.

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
        for phase in phases:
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
                    **protocol,
                )
            )
            program = lowered[-1].batch.program
            # SPSO's and PSO's flights, for example, share one (spso_jax.optimizers.shared_swarm)
            if program in programs:
                say(f"{phase.label}: the program of {programs[program][0].label}")
            else:
                say(f"{phase.label}: compiling ...")
                programs[program] = (phase, pool.submit(compile_program, lowered[-1]))
            compiling.append(programs[program][1])
        for (phase, batch, report), compiled in zip(lowered, compiling, strict=True):
            program = batch.runner(compiled.result())  # re-raises a compile error here
            say(f"{phase.label}: running {phase.what} ...")
            run_started = time.perf_counter()
            if report is not None:
                report.started = run_started  # checkpoint times count from the start of the run
            outcome = jax.block_until_ready(program(*batch.arguments))
            seconds = time.perf_counter() - run_started
            evaluations = int(np.sum(np.asarray(outcome.evaluations, np.int64)))
            timing.run_s += seconds
            timing.evaluations += evaluations
            say(
                f"{phase.label}: {phase.what} in {seconds:.1f} s "
                f"({evaluations / max(seconds, 1e-9) / 1e6:.2f}M evaluations/s)"
            )
            phase_records, phase_examples = _records(
                phase, jax.tree_util.tree_map(np.asarray, outcome), scenario
            )
            records += phase_records
            for (
                test_algorithm,
                example,
            ) in phase_examples.items():  # the first phase's stays: figures follow its order
                examples.setdefault(test_algorithm, example)
    timing.compile_s = max(compiled_at, default=0.0)
    return ExperimentOutcome(records, timing, examples)

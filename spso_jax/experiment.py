"""Experiments: tests of flights or plans, run once per algorithm, as JSON-ready run records."""

from __future__ import annotations

import itertools
import math
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .geometry import segment_clearance
from .scenario import Scenario
from .study import LoweredBatch, lower_flights, lower_plans

KINDS = ("plan", "dynamic")
# Offset of the default motion seed from the optimiser seed, so the two streams never share a key.
MOTION_SEED_OFFSET = 100_000


@dataclass(frozen=True)
class Test:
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


@dataclass
class Timing:
    """Seconds spent compiling and running, and the cost evaluations done, over all algorithms."""

    compile_s: float = 0.0
    run_s: float = 0.0
    evaluations: int = 0

    def as_dict(self) -> dict:
        rate = self.evaluations / self.run_s if self.run_s > 0 else 0.0
        return dict(compile_s=round(self.compile_s, 3), run_s=round(self.run_s, 3), evaluations=self.evaluations,
                    evaluations_per_s=round(rate, 1))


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
            self.say(f"{self.label}: planning checkpoint {checkpoint}/{self.checkpoints} "
                     f"({time.perf_counter() - self.started:.1f} s)")


class ExperimentOutcome(NamedTuple):
    """What :func:`run_experiment` returns.

    Attributes:
      records: one JSON-ready dict per run (see :mod:`spso_jax.results`).
      timing: compile and run seconds and evaluations, over all algorithms.
      examples: (test, algorithm) -> the full outcome (a one-flight
        :class:`~spso_jax.DynamicResult` or one :class:`~spso_jax.PlanResult`, NumPy leaves) of
        the test's first run, with its case weights: what the figures draw.
    """

    records: list[dict]
    timing: Timing
    examples: dict


def _float(value) -> float:
    """A finite float, or +inf for any non-finite value (NaN never reaches a result)."""
    value = float(value)
    return value if math.isfinite(value) else math.inf


def _floats(array) -> list:
    return [_float(v) if np.ndim(v) == 0 else _floats(v) for v in np.asarray(array)]


def _entries(test: Test, seed: int, motion_seed: int):
    """The (case, weights, radius, run, seed, motion seed) of every run of ``test``."""
    radii = (None,) if test.kind == "plan" else test.motion_radii
    for case, weights in test.cases:
        for radius in radii:
            for run in range(test.runs):
                yield case, weights, radius, run, seed + run, None if radius is None else motion_seed + run


def _step_lengths(waypoints) -> list:
    """(..., W - 1) 3-D lengths of the flown steps of (..., W, 3) way-points (z above ground)."""
    return np.linalg.norm(np.diff(np.asarray(waypoints, np.float64), axis=-2), axis=-1)


def _flight_records(flights, indices):
    records = []
    steps = _step_lengths(flights.waypoints)
    for index in indices:
        records.append(dict(
            checkpoint_costs=_floats(flights.checkpoint_costs[index]),
            checkpoint_terms=_floats(flights.checkpoint_terms[index]),
            waypoints=_floats(flights.waypoints[index]),
            feasible=bool(flights.feasible[index]),
            min_clearance=_float(flights.min_clearance[index]),
            flown_length=_float(flights.flown_length[index]),
            collided=bool(flights.collisions[index] > 0),
            collisions=int(flights.collisions[index]),
            flown_cost=_float(flights.flown_cost[index]),
            flown_terms=_floats(flights.flown_terms[index]),
            fallbacks=[int(code) for code in flights.fallbacks[index]],
            step_lengths=_floats(steps[index]),
        ))
    return records


def _plan_records(plans, scenario: Scenario, indices):
    points = plans.best_points  # (F, M, 3)
    layouts = jnp.broadcast_to(scenario.threats, (points.shape[1] - 1,) + scenario.threats.shape)
    clearances = np.asarray(jax.vmap(lambda path: segment_clearance(path, layouts, scenario.drone_size))(
        jnp.asarray(points)))  # (F, M - 1, K), once for every distinct plan
    records = []
    steps = _step_lengths(points)
    for index in indices:
        min_clearance = _float(clearances[index].min()) if clearances[index].size else math.inf
        collisions = int(np.any(clearances[index] < 0, axis=-1).sum())
        cost = _float(plans.best_cost[index])
        records.append(dict(
            checkpoint_costs=[cost],
            checkpoint_terms=[_floats(plans.best_terms[index])],
            waypoints=_floats(points[index]),
            feasible=math.isfinite(cost) and min_clearance >= 0,
            min_clearance=min_clearance,
            flown_length=_float(plans.best_terms[index][0]),
            collided=collisions > 0,
            collisions=collisions,
            flown_cost=cost,
            flown_terms=_floats(plans.best_terms[index]),
            fallbacks=[0],
            step_lengths=_floats(steps[index]),
        ))
    return records


@dataclass
class _Phase:
    """One compiled program of an experiment: an algorithm's flights (or plans) of one variant."""

    algorithm: str
    kind: str
    planner: str | None
    model: str | None
    label: str
    what: str
    entries: list
    unique: dict
    report: CheckpointProgress | None = None
    batch: LoweredBatch | None = None
    run: Callable | None = None


def usable_cores() -> int:
    """The CPU cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def run_experiment(
    scenario: Scenario,
    tests: list[Test],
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
) -> ExperimentOutcome:
    """Runs every test with every algorithm; each algorithm's flights are one compiled call.

    Runs that several tests share (same kind, planner, motion model, seeds, radius and weights)
    are computed once. For each algorithm there is one program for the static plans and one for
    the dynamic flights of each planner and motion model. Each program starts compiling in a
    thread (one a core) as soon as it is traced, while the next one is traced; when all are
    compiled they run one after another. Compiling and running are timed apart.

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
      progress: called with one line per phase and per checkpoint; ``None`` for silence.
        Checkpoint reports are host callbacks, which keep those programs out of JAX's
        persistent compilation cache.

    Returns:
      An :class:`ExperimentOutcome`; each record holds test, algorithm, case, weights,
      motion_radius, motion_model and planner (None for static plans), run, seed, motion_seed
      and the run's outcome.
    """
    say = progress or (lambda line: None)
    motion_seed = seed + MOTION_SEED_OFFSET if motion_seed is None else motion_seed
    timing = Timing()
    records, examples = [], {}

    # one program per algorithm, kind, planner and motion model (static in the flights' program)
    def variant(test):
        return ("plan", None, None) if test.kind == "plan" else ("dynamic", test.planner,
                                                                 test.motion_model or motion_model)

    variants = list(dict.fromkeys(variant(test) for test in sorted(tests, key=lambda test: KINDS.index(test.kind))))
    several_flight_variants = sum(variant[0] == "dynamic" for variant in variants) > 1
    phases, compiling = [], []
    started = time.perf_counter()

    def compile_phase(phase):
        phase.run = phase.batch.compile()
        say(f"{phase.label}: compiled ({time.perf_counter() - started:.1f} s)")

    # XLA releases Python's lock while it compiles, so tracing the next program (Python) and
    # compiling the previous ones share the cores: one compiling thread a core
    with ThreadPoolExecutor(max_workers=usable_cores()) as pool:
        for (algorithm, settings), (kind, planner, model) in itertools.product(algorithms.items(), variants):
            entries = [(test.name, *entry) for test in tests if variant(test) == (kind, planner, model)
                       for entry in _entries(test, seed, motion_seed)]
            unique = {}
            for _, _, weights, radius, _, run_seed, run_motion_seed in entries:
                unique.setdefault((weights, radius, run_seed, run_motion_seed), len(unique))
            jobs = list(unique)
            keys = jax.vmap(jax.random.key)(jnp.asarray([job[2] for job in jobs]))
            weights = np.asarray([job[0] for job in jobs])
            label = f"{algorithm} {planner} {model}" if kind == "dynamic" and several_flight_variants else algorithm
            phase = _Phase(algorithm, kind, planner, model, label,
                           f"{len(jobs)} {'flights' if kind == 'dynamic' else 'plans'}", entries, unique)
            say(f"{label}: tracing {phase.what} ...")
            if kind == "dynamic":
                motion_keys = jax.vmap(jax.random.key)(jnp.asarray([job[3] for job in jobs]))
                radii = np.asarray([job[1] for job in jobs])
                phase.report = None if progress is None else CheckpointProgress(say, label, n_waypoints - 2)
                phase.batch = lower_flights(keys, motion_keys, radii, weights, scenario, optimizer=algorithm,
                                            n_waypoints=n_waypoints, motion_model=model, planner=planner,
                                            prediction_window=prediction_window, motion_at_start=motion_at_start,
                                            warm_start=warm_start, on_checkpoint=phase.report,
                                            **settings)
            else:
                phase.batch = lower_plans(keys, weights, scenario, optimizer=algorithm, n_nodes=n_nodes, **settings)
            phases.append(phase)
            say(f"{label}: compiling ...")
            compiling.append(pool.submit(compile_phase, phase))
        for done in compiling:
            done.result()  # re-raises a compile error here
    timing.compile_s = time.perf_counter() - started

    for phase in phases:
        say(f"{phase.label}: running {phase.what} ...")
        run_started = time.perf_counter()
        if phase.report is not None:
            phase.report.started = run_started  # checkpoint times count from the start of the run
        outcome = jax.block_until_ready(phase.run(*phase.batch.arguments))
        finished = time.perf_counter()
        evaluations = int(np.sum(np.asarray(outcome.evaluations, np.int64)))
        timing.run_s += finished - run_started
        timing.evaluations += evaluations
        say(f"{phase.label}: {phase.what} in {finished - run_started:.1f} s "
            f"({evaluations / max(finished - run_started, 1e-9) / 1e6:.2f}M evaluations/s)")
        indices = [phase.unique[(w, r, s, m)] for _, _, w, r, _, s, m in phase.entries]
        outcome = jax.tree_util.tree_map(np.asarray, outcome)  # one transfer, then NumPy indexing
        if phase.kind == "dynamic":
            outcomes = _flight_records(outcome, indices)
        else:
            outcomes = _plan_records(outcome, scenario, indices)
        for entry, index in zip(phase.entries, indices):
            if (entry[0], phase.algorithm) not in examples:
                one = jax.tree_util.tree_map(lambda leaf: leaf[index], outcome)
                examples[(entry[0], phase.algorithm)] = (np.asarray(entry[2]), one)
        for (test, case, weights, radius, run, run_seed, run_motion_seed), result in zip(phase.entries, outcomes):
            records.append(dict(test=test, algorithm=phase.algorithm, case=case, weights=list(weights),
                                motion_radius=radius, motion_model=phase.model, planner=phase.planner,
                                run=run, seed=run_seed, motion_seed=run_motion_seed, **result))
    return ExperimentOutcome(records, timing, examples)

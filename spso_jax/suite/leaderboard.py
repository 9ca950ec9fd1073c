"""The leaderboard's runs: every entrant on every instance at one counted budget, both tracks."""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from importlib import resources
from typing import NamedTuple

import jax
import numpy as np

from ..batching.sharding import usable_cores
from ..optimizers.options import COST_KERNELS, SETTINGS
from ..optimizers.registry import OPTIMIZERS, get_optimizer
from ..optimizers.shared_swarm import evosax_strategy
from ..problem.scenario import Scenario
from ..validation import check_choice, check_int, check_level
from .instances import stack_instances
from .tracks import Entrant, TrackRun, check_entrant, prepare, program_of

# Every registered optimiser: the paper's three, spso_plus and seven evosax strategies (needs the
# extra).
EVOSAX_ENTRANTS = (
    "CMA_ES",
    "Sep_CMA_ES",
    "DifferentialEvolution",
    "PSO",
    "SNES",
    "xNES",
    "Open_ES",
)
DEFAULT_ENTRANTS = (
    "spso",
    "spso_plus",
    "pso",
    "ga",
    *(f"evosax.{name}" for name in EVOSAX_ENTRANTS),
)
BEST_KNOWN = "best_known.json"  # in spso_jax/data: made by benchmarks/best_known.py


class Leaderboard(NamedTuple):
    """What a leaderboard run produced.

    Attributes:
      records: one dict per (track, instance[, motion radius], entrant, seed): ``instance``,
        ``track``, ``algorithm``, ``seed``, ``best_cost`` (static) or ``flown_cost`` (dynamic,
        with ``motion_radius``), ``success``, ``evaluations``, ``wall_s``.
      failures: entrant name -> the one-line error that stopped it (its runs are missing).
      histories: entrant -> (instances, seeds, T) best cost after each iteration (static).
      best_paths: instance -> (M, 3) the best static path any entrant found, or None.
      timing: ``compile_s`` and ``run_s`` per track, summed over programs, and ``evaluations``.
    """

    records: list[dict]
    failures: dict[str, str]
    histories: dict[str, np.ndarray]
    best_paths: dict[str, np.ndarray | None]
    timing: dict


def best_known_costs() -> dict[str, float]:
    """The shipped best-known static costs per instance name (``spso_jax/data/best_known.json``)."""
    path = resources.files("spso_jax.data") / BEST_KNOWN
    if not path.is_file():
        return {}
    return {name: float(cost) for name, cost in json.loads(path.read_text())["costs"].items()}


def custom_optimizer(target: str) -> str:
    """Registers the planner ``module:function`` (importable) as an optimiser named ``target``.

    Returns:
      Its name in :data:`~spso_jax.OPTIMIZERS`.

    Raises:
      ValueError: ``target`` is not ``module:function``, cannot be imported, or is not callable.
    """
    module_name, _, function_name = str(target).partition(":")
    if not module_name or not function_name:
        raise ValueError(f"algorithm.target must be module:function, got {target!r}")
    try:
        planner = getattr(importlib.import_module(module_name), function_name)
    except (ImportError, AttributeError) as error:
        raise ValueError(f"algorithm.target: cannot import {target}: {error}") from None
    if not callable(planner):
        raise ValueError(f"algorithm.target: {target} is not callable")
    OPTIMIZERS[target] = planner
    return target


def entrant(name: str) -> Entrant:
    """The entrant of a leaderboard name: a registered optimiser (``spso``, ``ga``, a registered
    custom target) or ``evosax.STRATEGY``.

    Raises:
      ValueError: an unknown name, or evosax missing.
    """
    if name.startswith("evosax."):
        from ..optimizers.evosax_planner import strategy_names

        get_optimizer("evosax")
        strategy = name.partition(".")[2]
        if strategy not in strategy_names():
            raise ValueError(f"experiment.algorithms: evosax has no strategy {strategy!r}")
        return Entrant(name, "evosax", (("strategy", strategy),))
    get_optimizer(name)
    return Entrant(name, name)


def split_budget(evaluations: int, population: int, setting: str) -> int:
    """The iterations T of a budget of ``evaluations`` = P x (T + 1) with population P.

    Raises:
      ValueError: naming ``setting``, when the budget is not a multiple of P of at least 2 P.
    """
    check_int(setting, evaluations, 1)
    if evaluations % population or evaluations < 2 * population:
        raise ValueError(
            f"{setting}: {evaluations} evaluations cannot be split equally into plans of "
            f"population {population}: it must be P x (T + 1), a multiple of {population} "
            f"of at least {2 * population}"
        )
    return evaluations // population - 1


def run_leaderboard(
    instances: Mapping[str, Scenario],
    entrants: Sequence[Entrant],
    *,
    seeds: int,
    budget: Mapping,
    dynamic: Sequence[str] = (),
    dynamic_seeds: int = 10,
    dynamic_budget: Mapping | None = None,
    motion_radii: Sequence[float] = (50.0, 100.0, 200.0),
    seed: int = 0,
    chunk_size: int = 2,
    compile_threads: int | None = None,
    one_evosax_program: bool = False,
    cost_kernel: str = "unrolled",
    optimization_level: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> Leaderboard:
    """Runs every entrant on every instance (static track) and on the ``dynamic`` ones (dynamic
    track), at one budget each, with common random numbers: seed s is the same key for every
    entrant and instance.

    Every entrant of a planner of one's own is checked first
    (:func:`~spso_jax.suite.tracks.check_entrant`, tracing only; the package's optimisers satisfy
    the protocol, as their tests show); an entrant that fails later is reported in ``failures``
    and the others' runs are kept. Programs compile in a pool, those with the most runs first,
    and each runs as soon as it is compiled; the records keep the order of tracks and entrants.

    Args:
      instances: name -> scenario (:func:`~spso_jax.suite_instances`); an
        :class:`~spso_jax.suite.instances.InstancesInTheMaking` compiles against its stand-ins
        while its terrains are made, and runs on its instances.
      entrants: the optimisers (:func:`entrant`).
      seeds: static runs per instance and entrant, >= 1.
      budget: ``n_nodes``, ``population``, ``iterations`` of a static plan.
      dynamic: names of instances also flown on the dynamic track.
      dynamic_seeds: flights per instance, radius and entrant, >= 1.
      dynamic_budget: ``n_waypoints``, ``population``, ``iterations`` of each plan of a flight.
      motion_radii: the dynamic track's radii of threat motion, grid units.
      seed: the key of seed 0 (seed s: ``seed + s``); the motion uses ``seed + 100000 + s``.
      chunk_size: instances run at once.
      compile_threads: programs compiled at once, while earlier ones run; None: half the usable
        cores, at least 1. XLA's CPU compiler runs one compile on more than one core and the
        runs take the cores too: on 2 cores, two compiles at once took longer than one at a time
        (docs/suite.md).
      one_evosax_program: the evosax entrants of a track run one program, compiled once
        (:func:`~spso_jax.optimizers.evosax_planner.evosax_plan_any`): a compile instead of one
        per strategy, for small budgets, where compiling takes most of the time; on several CPU
        devices it runs on one, as CMA-ES's does.
      cost_kernel: the cost kernel of every registered optimiser that has the setting
        (``"unrolled"`` or ``"compact"``, :data:`~spso_jax.optimizers.options.COST_KERNELS`):
        compact compiles in about half the time and runs slower, for small budgets; a custom
        planner keeps its own.
      optimization_level: XLA's backend optimisation level of every program, 0 to 3, or None
        for XLA's default: on CPU, 1 compiles the evosax programs in a half to two thirds of the
        time and runs them slower, for small budgets (docs/suite.md).
      progress: None, or called with a line per program.

    Raises:
      ValueError: an entrant that does not satisfy the protocol, or a dynamic instance that is
        not among ``instances``.
    """
    check_int("seeds", seeds, 1)
    check_choice("suite.cost_kernel", cost_kernel, COST_KERNELS)
    check_level("suite.optimization_level", optimization_level)
    entrants = [with_cost_kernel(contender, cost_kernel) for contender in entrants]
    missing = [name for name in dynamic if name not in instances]
    if missing:
        raise ValueError(f"suite.dynamic_instances: {missing} are not instances of the suite")
    stand_ins = getattr(instances, "stand_ins", None)  # InstancesInTheMaking's, while made
    compiled_for = instances if stand_ins is None else stand_ins
    first = next(iter(compiled_for.values()))
    for contender in entrants:
        if contender.optimizer not in SETTINGS:  # the package's own satisfy the protocol
            check_entrant(contender, first, budget)
    say = progress or (lambda line: None)
    plans = [("static", list(instances), seeds, budget)]
    if dynamic:
        plans.append(("dynamic", list(dynamic), dynamic_seeds, dynamic_budget))
    # (track, seeds, entrant, instance names, arguments and keywords of prepare, program_of's)
    jobs = []
    named = (evosax_strategy(entry.optimizer, dict(entry.settings)) for entry in entrants)
    strategies = tuple(dict.fromkeys(filter(None, named))) if one_evosax_program else ()
    for track, names, count, track_budget in plans:
        arguments = dict(
            budget=track_budget,
            motion_radii=motion_radii,
            motion_keys=jax.random.split(jax.random.key(seed + 100000), count),
            chunk_size=chunk_size,
            evosax_strategies=strategies,
            optimization_level=optimization_level,
        )
        keys = jax.random.split(jax.random.key(seed), count)
        scenarios = [compiled_for[name] for name in names]
        for contender in entrants:
            program = program_of(track, contender, track_budget, strategies)
            jobs.append((track, count, contender, names, (scenarios, keys), arguments, program))
    runs, failures = _run_jobs(jobs, instances, compiled_for, compile_threads, say)
    records, histories = [], {}
    best_paths = {name: None for name in instances}
    best_cost = dict.fromkeys(instances, np.inf)
    timing = {
        track: {"compile_s": 0.0, "run_s": 0.0, "evaluations": 0} for track in ("static", "dynamic")
    }
    for track, count, contender, names, *_ in jobs:  # in the jobs' order, whatever ran first
        run = runs.get((track, contender.name))
        if run is None or contender.name in failures:
            continue
        timing[track]["compile_s"] += run.compile_s
        timing[track]["run_s"] += float(run.wall_s.sum())
        timing[track]["evaluations"] += int(run.evaluations.sum())
        records += _records(track, contender.name, names, run, count, motion_radii, seed)
        if track == "static":
            histories[contender.name] = run.history
            for row, name in enumerate(names):
                best = int(np.argmin(run.cost[row]))
                if run.cost[row, best] < best_cost[name]:
                    best_cost[name] = float(run.cost[row, best])
                    best_paths[name] = run.points[row, best]
    return Leaderboard(records, failures, histories, best_paths, timing)


def _run_jobs(jobs, instances, compiled_for, compile_threads, say) -> tuple[dict, dict]:
    """Compiles each program once (SPSO and PSO share one) in a pool, those with the most runs
    first, and runs each program's jobs as soon as it is compiled, so that the last program
    compiled is one with few runs after it.

    Returns:
      ``(runs, failures)``: (track, entrant name) -> :class:`TrackRun`, and entrant name -> the
      one-line error that stopped it.
    """
    by_program: dict[tuple, list] = {}
    for job in jobs:
        by_program.setdefault(job[-1][0], []).append(job)
    order = sorted(by_program, key=lambda identity: -len(by_program[identity]))
    threads = max(1, usable_cores() // 2) if compile_threads is None else max(1, compile_threads)
    runs, failures, stacked = {}, {}, {}  # stacked: instance names -> the instances stacked
    with ThreadPoolExecutor(threads) as pool:
        compiling = {}
        for identity in order:
            track, _, contender, _, positional, keywords, _ = by_program[identity][0]
            compiling[pool.submit(prepare, track, contender, *positional, **keywords)] = identity
        for compiled in as_completed(compiling):
            for track, count, contender, names, *_, (_, coefficients) in by_program[
                compiling[compiled]
            ]:
                if contender.name in failures:
                    continue
                try:
                    program = compiled.result()._replace(coefficients=coefficients)
                    if compiled_for is not instances:  # compiled against stand-ins
                        if tuple(names) not in stacked:
                            made = [instances[name] for name in names]
                            stacked[tuple(names)] = stack_instances(made)
                        program = program.on(stacked[tuple(names)])
                    run = program.run()
                except Exception as error:  # noqa: BLE001  (one entrant's failure spares the rest)
                    text = str(error).strip().splitlines()
                    failures[contender.name] = f"{type(error).__name__}: {text[0] if text else ''}"
                    say(f"{track}: {contender.name} failed: {failures[contender.name]}")
                    continue
                say(
                    f"{track}: {contender.name} on {len(names)} instances x {count} seeds, "
                    f"compiled in {run.compile_s:.0f} s, ran in {run.wall_s.sum():.1f} s"
                )
                runs[track, contender.name] = run
    return runs, failures


def with_cost_kernel(contender: Entrant, cost_kernel: str) -> Entrant:
    """The entrant with ``cost_kernel`` among its settings where its optimiser has that setting
    and it is not the default (so that default runs keep their programs)."""
    if cost_kernel == "unrolled" or "cost_kernel" not in SETTINGS.get(contender.optimizer, {}):
        return contender
    settings = (*dict(contender.settings).items(), ("cost_kernel", cost_kernel))
    return contender._replace(settings=settings)


def _records(track, algorithm, names, run: TrackRun, count, motion_radii, seed) -> list[dict]:
    cost_name = "best_cost" if track == "static" else "flown_cost"
    records = []
    for row, instance in enumerate(names):
        for column in range(run.cost.shape[1]):
            record = {"instance": instance, "track": track, "algorithm": algorithm}
            if track == "dynamic":
                record["motion_radius"] = float(motion_radii[column // count])
            cost = float(run.cost[row, column])
            record |= {
                "seed": seed + column % count,
                cost_name: cost if np.isfinite(cost) else None,
                "success": bool(run.success[row, column]),
                "evaluations": int(run.evaluations[row, column]),
                "wall_s": float(run.wall_s[row]) / run.cost.shape[1],
            }
            records.append(record)
    return records

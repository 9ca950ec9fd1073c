"""Batched studies: many dynamic flights (or static plans) as one jit-compiled computation.

Each batch (flights, plans) has its run, lower and compile entry points, which share one argument
check.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..flight.dynamic import DynamicResult, plan_dynamic
from ..optimizers.options import ITERATIONS, N_NODES, POPULATION
from ..optimizers.registry import OPTIMIZERS, get_optimizer
from ..optimizers.result import PlanResult
from ..optimizers.shared_swarm import program_optimizer, shared_program
from ..problem.checks import validate_scenario
from ..problem.scenario import WEIGHT_CASES, Scenario
from ..problem.terrain import Terrain
from ..validation import check_choice, check_int, check_range
from .chunks import Chunk, chunk_members, concatenated, member_bytes, resolve_chunk_size, run_chunks
from .program_cache import argument_signature, lower_cached
from .sharding import drop_padding, per_device, replicated, spread_over_devices

# the pytrees that cross a cached program's boundary: its arguments and its results
PYTREES = (Terrain, Scenario, DynamicResult, PlanResult)


def _check_optimizer(optimizer: str) -> None:
    get_optimizer(optimizer)


def case_weights(cases) -> list[tuple[float, ...]]:
    """Weight vectors of ``cases``: names of :data:`~spso_jax.WEIGHT_CASES` or 4-vectors."""
    weights = []
    for case in cases:
        if isinstance(case, str):
            check_choice("case", case, WEIGHT_CASES)
            case = WEIGHT_CASES[case]
        weights.append(tuple(float(w) for w in case))
    return weights


def _check_weights(scenario, weights) -> None:
    """Validates the scenario with each distinct row of ``weights`` (F, 4) in place of its own."""
    for row in np.unique(np.asarray(weights, np.float64).reshape(-1, 4), axis=0):
        validate_scenario(scenario._replace(weights=jnp.asarray(row, scenario.start.dtype)))


def run_flights(
    keys: jax.Array,
    motion_keys: jax.Array,
    motion_radii: jax.Array,
    weights: jax.Array,
    scenario: Scenario,
    *,
    optimizer: str = "spso",
    n_waypoints: int = 10,
    chunk_size: int | None = None,
    **optimizer_settings,
) -> DynamicResult:
    """Flies F independent dynamic flights, in chunks through one jitted computation.

    Flight f uses optimiser key ``keys[f]``, motion key ``motion_keys[f]``, motion radius
    ``motion_radii[f]`` and weights ``weights[f]``. The flights run ``chunk_size`` at a time
    (:mod:`~spso_jax.batching.chunks`), every chunk through one program compiled once per
    optimiser, settings and chunk size; new keys, radii, weights or threat layouts reuse it, and
    SPSO and PSO with the same sizes share it (:mod:`~spso_jax.optimizers.shared_swarm`: their
    encoding and numeric coefficients are its arguments). A flight's outcome is the same bitwise
    whatever the chunk size. With several local devices each chunk is split across them
    (:func:`~spso_jax.batching.sharding.spread_over_devices`) and each device flies its own
    share, with no communication (``jax.shard_map``).

    Args:
      keys, motion_keys: (F,) PRNG keys.
      motion_radii: (F,) grid units, >= 0.
      weights: (F, 4) b1..b4.
      scenario: the problem; its weights are replaced by each flight's.
      optimizer: a name of :data:`~spso_jax.OPTIMIZERS`, static.
      n_waypoints: W, static.
      chunk_size: flights run at once, >= 1; None: the machine's default
        (:func:`~spso_jax.batching.chunks.resolve_chunk_size`).
      **optimizer_settings: passed to the optimiser (hashable values), static.

    Returns:
      A :class:`~spso_jax.DynamicResult` whose fields lead with (F,).
    """
    _check_optimizer(optimizer)
    check_int("n_waypoints", n_waypoints, 3)
    members = flight_members(keys, motion_keys, motion_radii, weights, scenario)
    size = flight_chunk_size(chunk_size, len(keys), n_waypoints, optimizer_settings)
    arguments, static, _ = _flight_arguments(
        *chunk_members(members, Chunk(0, 0, min(size, len(keys))), size),
        scenario,
        optimizer,
        n_waypoints,
        optimizer_settings,
    )
    return _run_in_chunks(functools.partial(_flights, **static), arguments[4:], members, size)


def _run_in_chunks(program: Callable, shared: tuple, members: tuple, chunk_size: int):
    """Every chunk of ``members`` through ``program`` (a jitted function: compiled once per
    process), the results joined as JAX arrays."""
    return concatenated([result for _, result in run_chunks(program, shared, members, chunk_size)])


def flight_members(keys, motion_keys, motion_radii, weights, scenario) -> tuple:
    """The per-flight inputs of :func:`run_flights`, checked, radii and weights in the
    scenario's dtype: what :func:`~spso_jax.batching.chunks.run_chunks` slices."""
    check_int("flights", len(keys), 1)
    radii = np.asarray(motion_radii, np.float64)
    if radii.size and not np.all(radii >= 0):
        check_range("motion_radius", float(np.min(np.where(radii >= 0, np.inf, radii))), 0, np.inf)
    _check_weights(scenario, weights)
    dtype = scenario.start.dtype
    return keys, motion_keys, jnp.asarray(motion_radii, dtype), jnp.asarray(weights, dtype)


def _sizes(settings: dict) -> tuple[int, int]:
    return int(settings.get("population", POPULATION)), int(settings.get("iterations", ITERATIONS))


def flight_chunk_size(chunk_size, count: int, n_waypoints: int, settings: dict) -> int:
    """:func:`~spso_jax.batching.chunks.resolve_chunk_size` for flights with these settings."""
    population, iterations = _sizes(settings)
    checkpoints = max(int(n_waypoints) - 2, 1)
    per_flight = member_bytes(
        population=population,
        nodes=checkpoints,
        iterations=iterations,
        plans=checkpoints,
    )
    return resolve_chunk_size(chunk_size, count, per_flight)


def plan_chunk_size(chunk_size, count: int, settings: dict) -> int:
    """:func:`~spso_jax.batching.chunks.resolve_chunk_size` for static plans with these
    settings."""
    population, iterations = _sizes(settings)
    per_plan = member_bytes(
        population=population,
        nodes=int(settings.get("n_nodes", N_NODES)),
        iterations=iterations,
    )
    return resolve_chunk_size(chunk_size, count, per_plan)


class LoweredBatch(NamedTuple):
    """A batched study traced and lowered, not yet compiled.

    XLA releases Python's lock while it compiles, so several batches compile in parallel in
    threads (one a core): :func:`~spso_jax.run_experiment` does that. Batches with the same
    ``program`` (SPSO's and PSO's of the same sizes, :mod:`~spso_jax.optimizers.shared_swarm`)
    need one compile.

    Attributes:
      lowered: the lowered program.
      arguments: its (sharded) arguments.
      count: the batch's real members (the rest is padding).
      program: what identifies the compiled program (hashable): the function, its static
        settings and the arguments' types and shardings.
      members: how many of ``arguments`` lead with the batch axis (the rest are shared).
    """

    lowered: Any
    arguments: tuple
    count: int
    program: tuple = ()
    members: int = 0

    @property
    def shared(self) -> tuple:
        """The arguments every member shares (replicated scenario and coefficients)."""
        return self.arguments[self.members :]

    def compile(self) -> Callable:
        """Compiles the program; returns ``run`` with ``run(*arguments)`` the batch's result."""
        return self.runner(self.lowered.compile())

    def runner(self, compiled) -> Callable:
        """``run`` of :meth:`compile` from ``compiled``, the program compiled for this batch or for
        another with the same ``program``."""
        return lambda *batch: drop_padding(compiled(*batch), self.count)


def _lowered_batch(
    function, static: dict, arguments: tuple, count: int, program_cache, members: int
) -> LoweredBatch:
    """``function`` lowered on ``arguments`` through ``program_cache``, and what identifies it."""
    program = (function.__name__, tuple(sorted(static.items())), argument_signature(arguments))
    lowered = lower_cached(function, static, arguments, program_cache, PYTREES)
    return LoweredBatch(lowered, arguments, count, program, members)


def lower_flights(
    keys,
    motion_keys,
    motion_radii,
    weights,
    scenario,
    *,
    optimizer="spso",
    n_waypoints=10,
    program_cache=None,
    **optimizer_settings,
) -> LoweredBatch:
    """Checks the inputs of :func:`run_flights` and lowers its program, to compile later.

    ``program_cache``: None, or a folder where the traced program is kept
    (:func:`~spso_jax.batching.program_cache.lower_cached`): the same batch shapes and settings
    in a later run are lowered without tracing.
    """
    arguments, static, count = _flight_arguments(
        keys,
        motion_keys,
        motion_radii,
        weights,
        scenario,
        optimizer,
        n_waypoints,
        optimizer_settings,
    )
    return _lowered_batch(_flights, static, arguments, count, program_cache, 4)


def compile_flights(
    keys,
    motion_keys,
    motion_radii,
    weights,
    scenario,
    *,
    optimizer="spso",
    n_waypoints=10,
    **optimizer_settings,
):
    """Checks the inputs of :func:`run_flights` and compiles its program ahead of time.

    Returns:
      ``(run, arguments)``: ``run(*arguments)`` flies the flights (the result of
      :func:`run_flights`), so that compiling and running can be timed apart.
    """
    batch = lower_flights(
        keys,
        motion_keys,
        motion_radii,
        weights,
        scenario,
        optimizer=optimizer,
        n_waypoints=n_waypoints,
        **optimizer_settings,
    )
    return batch.compile(), batch.arguments


def _flight_arguments(
    keys, motion_keys, motion_radii, weights, scenario, optimizer, n_waypoints, settings
):
    _check_optimizer(optimizer)
    check_int("n_waypoints", n_waypoints, 3)
    batch, count = spread_over_devices(
        flight_members(keys, motion_keys, motion_radii, weights, scenario)
    )
    program, settings, coefficients = shared_program(optimizer, settings)
    static = dict(
        optimizer=program, n_waypoints=int(n_waypoints), settings=tuple(sorted(settings.items()))
    )
    return (*batch, replicated(scenario), replicated(coefficients)), static, count


def _vmapped_flights(program: str, n_waypoints: int, settings: tuple) -> Callable:
    """``(keys, motion_keys, radii, weights, scenario, coefficients) -> DynamicResult``: the batch's
    flights, vmapped.

    ``program`` and ``coefficients`` are :func:`~spso_jax.optimizers.shared_swarm.shared_program`'s;
    ``settings`` holds the static settings as ``(name, value)`` pairs.
    """

    def flights(keys, motion_keys, radii, weights, scenario, coefficients):
        optimizer, traced = program_optimizer(program, coefficients)

        def flight(key, motion_key, radius, flight_weights):
            return plan_dynamic(
                key,
                scenario._replace(weights=flight_weights),
                optimizer=optimizer,
                motion_radius=radius,
                motion_key=motion_key,
                n_waypoints=n_waypoints,
                **dict(settings),
                **traced,
            )

        return jax.vmap(flight)(keys, motion_keys, radii, weights)

    return flights


@functools.partial(jax.jit, static_argnames=("optimizer", "n_waypoints", "settings"))
def _flights(
    keys, motion_keys, radii, weights, scenario, coefficients, *, optimizer, n_waypoints, settings
):
    flights = _vmapped_flights(optimizer, n_waypoints, settings)
    return per_device(flights, 4)(keys, motion_keys, radii, weights, scenario, coefficients)


def run_plans(
    keys: jax.Array,
    weights: jax.Array,
    scenario: Scenario,
    *,
    optimizer: str = "spso",
    chunk_size: int | None = None,
    **optimizer_settings,
) -> PlanResult:
    """Runs F independent static plans, in chunks through one jitted computation (as
    :func:`run_flights` does).

    Args:
      keys: (F,) PRNG keys.
      weights: (F, 4) b1..b4 of each plan.
      scenario: the problem; its weights are replaced by each plan's.
      optimizer: a name of :data:`~spso_jax.OPTIMIZERS`, static.
      chunk_size: plans run at once, >= 1; None: the machine's default.
      **optimizer_settings: passed to the optimiser (``n_nodes``, ``population``, ...), static.

    Returns:
      A :class:`~spso_jax.PlanResult` whose fields lead with (F,).
    """
    _check_optimizer(optimizer)
    members = plan_members(keys, weights, scenario)
    size = plan_chunk_size(chunk_size, len(keys), optimizer_settings)
    arguments, static, _ = _plan_arguments(
        *chunk_members(members, Chunk(0, 0, min(size, len(keys))), size),
        scenario,
        optimizer,
        optimizer_settings,
    )
    return _run_in_chunks(functools.partial(_plans, **static), arguments[2:], members, size)


def plan_members(keys, weights, scenario) -> tuple:
    """The per-plan inputs of :func:`run_plans`, checked, weights in the scenario's dtype."""
    check_int("plans", len(keys), 1)
    _check_weights(scenario, weights)
    return keys, jnp.asarray(weights, scenario.start.dtype)


def lower_plans(
    keys, weights, scenario, *, optimizer="spso", program_cache=None, **optimizer_settings
) -> LoweredBatch:
    """Checks the inputs of :func:`run_plans` and lowers its program, to compile later
    (``program_cache``: see :func:`lower_flights`)."""
    arguments, static, count = _plan_arguments(
        keys, weights, scenario, optimizer, optimizer_settings
    )
    return _lowered_batch(_plans, static, arguments, count, program_cache, 2)


def compile_plans(keys, weights, scenario, *, optimizer="spso", **optimizer_settings):
    """Checks the inputs of :func:`run_plans` and compiles its program ahead of time.

    Returns:
      ``(run, arguments)``: ``run(*arguments)`` runs the plans (the result of :func:`run_plans`).
    """
    batch = lower_plans(keys, weights, scenario, optimizer=optimizer, **optimizer_settings)
    return batch.compile(), batch.arguments


def _plan_arguments(keys, weights, scenario, optimizer, settings):
    _check_optimizer(optimizer)
    batch, count = spread_over_devices(plan_members(keys, weights, scenario))
    program, settings, coefficients = shared_program(optimizer, settings)
    static = dict(optimizer=program, settings=tuple(sorted(settings.items())))
    return (*batch, replicated(scenario), replicated(coefficients)), static, count


@functools.partial(jax.jit, static_argnames=("optimizer", "settings"))
def _plans(keys, weights, scenario, coefficients, *, optimizer, settings):
    def plans(keys, weights, scenario, coefficients):
        planner, traced = program_optimizer(optimizer, coefficients)
        planner = OPTIMIZERS[planner] if isinstance(planner, str) else planner

        def plan(key, plan_weights):
            return planner(key, scenario._replace(weights=plan_weights), **dict(settings), **traced)

        return jax.vmap(plan)(keys, weights)

    return per_device(plans, 2)(keys, weights, scenario, coefficients)


def run_study(
    key: jax.Array,
    scenario: Scenario,
    *,
    optimizer: str = "spso",
    cases=("base",),
    motion_radii=(50.0,),
    runs: int = 10,
    motion_key: jax.Array | None = None,
    n_waypoints: int = 10,
    chunk_size: int | None = None,
    **optimizer_settings,
) -> DynamicResult:
    """Flies ``runs`` dynamic flights for every weight case and motion radius, through one
    jitted program.

    Run i uses the i-th optimiser key and the i-th motion key in every case and radius (common
    random numbers), and the same ``motion_key`` gives every optimiser the same motion keys (the
    paper's fixed-motion test). The flights go to :func:`run_flights` as one flat batch, run in
    chunks through a program compiled once per optimiser (SPSO and PSO share a program),
    settings and chunk size.

    Args:
      key: PRNG key of the optimisers.
      scenario: the problem; its weights are replaced by each case's.
      optimizer: a name of :data:`~spso_jax.OPTIMIZERS`.
      cases: weight-case names (see :data:`~spso_jax.WEIGHT_CASES`) or (4,) weight vectors.
      motion_radii: radii of the threat motion, >= 0.
      runs: flights per case and radius, >= 1.
      motion_key: PRNG key of the motion; default derived from ``key``.
      n_waypoints: W, static.
      chunk_size: flights run at once (see :func:`run_flights`).
      **optimizer_settings: passed to the optimiser (hashable values: ints, floats, strings).

    Returns:
      A :class:`~spso_jax.DynamicResult` whose fields lead with (cases, radii, runs).
    """
    _check_optimizer(optimizer)
    check_int("runs", runs, 1)
    if not len(cases) or not len(motion_radii):
        raise ValueError("cases and motion_radii must each name at least one value")
    weights = case_weights(cases)
    if motion_key is None:
        key, motion_key = jax.random.split(key)
    n_cases, n_radii = len(weights), len(motion_radii)
    shape = (n_cases, n_radii, runs)
    case_index, radius_index, run_index = (index.ravel() for index in jnp.indices(shape))
    dtype = scenario.start.dtype
    flights = run_flights(
        jax.random.split(key, runs)[run_index],
        jax.random.split(motion_key, runs)[run_index],
        jnp.asarray(motion_radii, dtype)[radius_index],
        jnp.asarray(weights, dtype)[case_index],
        scenario,
        optimizer=optimizer,
        n_waypoints=n_waypoints,
        chunk_size=chunk_size,
        **optimizer_settings,
    )
    return jax.tree_util.tree_map(lambda leaf: leaf.reshape(shape + leaf.shape[1:]), flights)

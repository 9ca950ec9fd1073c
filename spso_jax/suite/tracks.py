"""The suite's two tracks, each a batch of instances x seeds vmapped through one program."""

from __future__ import annotations

import functools
import time
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..batching.chunks import Chunk, chunk_members, run_chunks
from ..batching.sharding import per_device, replicated, spread_over_devices
from ..flight.dynamic import plan_dynamic
from ..optimizers.registry import OPTIMIZERS
from ..optimizers.shared_swarm import program_optimizer, shared_program
from ..problem.scenario import Scenario
from .instances import stack_instances

TRACKS = ("static", "dynamic")
# Strategies whose programs run on one device where there are several CPU devices: CMA-ES's
# eigendecomposition never returns when two CPU devices run it at once (jax 0.10.2).
ONE_CPU_DEVICE = frozenset({"CMA_ES"})
# The XLA compiler option that :func:`prepare`'s ``optimization_level`` sets.
LEVEL_OPTION = "xla_backend_optimization_level"


class Entrant(NamedTuple):
    """An optimiser on the leaderboard: its name there, a registered optimiser and its settings.

    Attributes:
      name: as the leaderboard shows it (``spso``, ``evosax.CMA_ES``, a custom target, ...).
      optimizer: a name of :data:`~spso_jax.OPTIMIZERS`.
      settings: its settings beyond the budget, as ``(name, value)`` pairs (static).
    """

    name: str
    optimizer: str
    settings: tuple = ()


class TrackRun(NamedTuple):
    """One entrant's runs on the instances of a track, as NumPy arrays.

    Attributes:
      cost: (I, S) the best cost (static) or the flown cost (dynamic); +inf if none.
      success: (I, S) a finite plan (static); no collision and no infinite plan flown (dynamic).
      evaluations: (I, S) int, cost evaluations spent.
      wall_s: (I,) seconds of its chunk's run, shared evenly by the chunk's instances.
      compile_s: () seconds to trace and compile the program.
      history: (I, S, T) best cost after each iteration (static; the dynamic track: None).
      points: (I, S, M, 3) the best (static) or flown (dynamic) path.
    """

    cost: np.ndarray
    success: np.ndarray
    evaluations: np.ndarray
    wall_s: np.ndarray
    compile_s: float
    history: np.ndarray | None
    points: np.ndarray


class TrackProgram(NamedTuple):
    """One entrant's compiled program on the instances of a track, ready to run (:func:`prepare`).

    Attributes:
      compiled: the program of one chunk.
      coefficients: its replicated traced settings.
      batch: its per-instance arguments, each leading with (I,).
      chunk_size: instances a chunk.
      compile_s: seconds to trace and compile it.
      spread: whether a chunk is split across the local devices.
    """

    compiled: object
    coefficients: dict
    batch: tuple
    chunk_size: int
    compile_s: float
    spread: bool

    def on(self, stacked: Scenario) -> TrackProgram:
        """The program with the batch of the ``stacked`` instances
        (:func:`~spso_jax.suite.instances.stack_instances`) in place of those it was prepared with
        (stand-ins of the same shapes and dtypes,
        :class:`~spso_jax.suite.instances.InstancesInTheMaking`).

        Raises:
          ValueError: the instances' shapes or dtypes differ from the program's.
        """
        leaves = jax.tree_util.tree_leaves(stacked)
        members = self.batch[: len(self.batch) - len(leaves)]
        for old, new in zip(self.batch[len(members) :], leaves, strict=True):
            if old.shape != new.shape or old.dtype != new.dtype:
                raise ValueError(
                    f"the scenarios do not have the program's shapes: {new.shape} {new.dtype} "
                    f"for {old.shape} {old.dtype}"
                )
        return self._replace(batch=(*members, *leaves))

    def run(self) -> TrackRun:
        """Runs every chunk of the instances: the :class:`TrackRun`."""
        count = len(self.batch[-1])
        parts, walls = [], np.zeros(count)
        shared = (replicated(self.coefficients) if self.spread else self.coefficients,)
        started = time.perf_counter()
        chunks = run_chunks(self.compiled, shared, self.batch, self.chunk_size, spread=self.spread)
        for chunk, result in chunks:
            now = time.perf_counter()
            walls[chunk.start : chunk.stop] = (now - started) / (chunk.stop - chunk.start)
            started = now
            parts.append(result)
        joined = jax.tree.map(lambda *part: np.concatenate(part), *parts)
        return TrackRun(*joined[:3], walls, self.compile_s, *joined[3:])


def program_of(
    track: str, entrant: Entrant, budget: Mapping, evosax_strategies: tuple[str, ...] = ()
) -> tuple[tuple, dict]:
    """What a program of ``entrant`` on ``track`` is compiled from, and its traced coefficients.

    Args:
      track, entrant, budget: as for :func:`prepare`.
      evosax_strategies: evosax strategies compiled as one program (two or more), static.

    Returns:
      ``(identity, coefficients)``: entrants of one identity (SPSO and PSO; the
      ``evosax_strategies``; see :func:`~spso_jax.optimizers.shared_swarm.shared_program`) run
      one compiled program, each with its own coefficients.
    """
    program, static, coefficients = _shared(track, entrant, budget, evosax_strategies)
    identity = (track, program, tuple(sorted(static.items())), _spread(static))
    try:
        hash(identity)
    except TypeError:  # a setting that is not hashable: a program of the entrant's own
        identity = (track, entrant.name)
    return identity, coefficients


def prepare(
    track: str,
    entrant: Entrant,
    scenarios: Sequence[Scenario],
    keys: jax.Array,
    *,
    budget: Mapping,
    motion_radii: Sequence[float] = (),
    motion_keys: jax.Array | None = None,
    chunk_size: int = 2,
    evosax_strategies: tuple[str, ...] = (),
    optimization_level: int | None = None,
) -> TrackProgram:
    """Compiles one entrant's runs on I instances and S seeds (x R radii).

    The instances are stacked (:func:`~spso_jax.suite.instances.stack_instances`: threat lists
    padded with null threats, which the cost kernel's threat loop skips) and vmapped, and within
    each instance its runs are vmapped; ``chunk_size`` instances run at a time.

    Args:
      track: ``"static"`` (one plan per instance and seed) or ``"dynamic"`` (SPSO-DPP's flight
        per instance, seed and radius).
      entrant: the optimiser.
      scenarios: (I,) instances.
      keys: (S,) PRNG keys, the same on every instance.
      budget: ``n_nodes``, ``population``, ``iterations`` (static) or ``n_waypoints``,
        ``population``, ``iterations`` (dynamic): the optimiser's settings that set the budget.
      motion_radii: (R,) radii of the threat motion, grid units (dynamic).
      motion_keys: (S,) PRNG keys of the motion (dynamic), the same for every entrant.
      chunk_size: instances run at once.
      evosax_strategies: evosax strategies compiled as one program (:func:`program_of`).
      optimization_level: XLA's backend optimisation level of the program (0 to 3), or None for
        XLA's default (:func:`~spso_jax.run_leaderboard` says what it trades).

    Returns:
      A :class:`TrackProgram`; its run's arrays have (I, S), or (I, R x S) radius major. Another
      entrant of the same :func:`program_of` identity runs it with its own coefficients
      (``program._replace(coefficients=...)``).
    """
    stacked = stack_instances(scenarios)
    leaves, treedef = jax.tree_util.tree_flatten(stacked)
    program, static, coefficients = _shared(track, entrant, budget, evosax_strategies)
    settings = tuple(sorted(static.items()))
    if track == "static":
        members = (keys,)
        body = functools.partial(_static_runs, optimizer=program, settings=settings)
    else:
        radii = jnp.repeat(jnp.asarray(motion_radii, leaves[0].dtype), len(keys))
        tiled = (jnp.tile(keys, len(motion_radii)), jnp.tile(motion_keys, len(motion_radii)))
        members = (*tiled, radii)
        body = functools.partial(
            _dynamic_runs,
            optimizer=program,
            settings=settings,
            n_waypoints=int(budget["n_waypoints"]),
        )
    count = len(scenarios)
    spread = _spread(static)
    devices = len(jax.local_devices()) if spread else 1  # each device: its share of a chunk
    chunk_size = -(-min(chunk_size, count) // devices) * devices
    per_instance = tuple(jnp.broadcast_to(m, (count, *m.shape)) for m in members)
    batch = (*per_instance, *leaves)
    options = {} if optimization_level is None else {LEVEL_OPTION: int(optimization_level)}
    compiled, compile_s = _compiled(
        body, treedef, len(members), batch, chunk_size, coefficients, spread, options
    )
    return TrackProgram(compiled, coefficients, batch, chunk_size, compile_s, spread)


def _spread(static: Mapping) -> bool:
    """Whether chunks of a program of these static settings are split across the local devices."""
    strategies = {static.get("strategy"), *static.get("strategies", ())}
    return not (jax.default_backend() == "cpu" and strategies & ONE_CPU_DEVICE)


def _shared(track, entrant, budget, evosax_strategies) -> tuple[str, dict, dict]:
    """:func:`~spso_jax.optimizers.shared_swarm.shared_program` of the entrant at the budget."""
    settings = {**dict(entrant.settings), **_planner_budget(track, budget)}
    return shared_program(entrant.optimizer, settings, evosax_strategies)


def _planner_budget(track: str, budget: Mapping) -> dict:
    names = ("n_nodes",) if track == "static" else ()
    return {name: int(budget[name]) for name in (*names, "population", "iterations")}


def _compiled(body, treedef, member_count, batch, chunk_size, coefficients, spread, options):
    """The program of one chunk of ``chunk_size`` instances, and the seconds it took to build."""
    started = time.perf_counter()

    @jax.jit
    def program(*arguments):
        *instance_members, coefficient_tree = arguments
        runs = functools.partial(body, treedef, member_count)
        if spread:
            runs = per_device(runs, len(instance_members))
        return runs(*instance_members, coefficient_tree)

    first = Chunk(0, 0, min(chunk_size, len(batch[-1])))
    example = chunk_members(batch, first, chunk_size)
    if spread:
        example, coefficients = spread_over_devices(example)[0], replicated(coefficients)
    compiled = program.lower(*example, coefficients).compile(options)
    return compiled, time.perf_counter() - started


def _scenarios(treedef, leaves) -> Scenario:
    return jax.tree_util.tree_unflatten(treedef, list(leaves))


def _static_runs(treedef, member_count, *arguments, optimizer, settings):
    (keys,), leaves, coefficients = (
        arguments[:member_count],
        arguments[member_count:-1],
        arguments[-1],
    )
    planner, traced = program_optimizer(optimizer, coefficients)
    planner = OPTIMIZERS[planner] if isinstance(planner, str) else planner

    def instance(instance_keys, scenario):
        def plan(key):
            result = planner(key, scenario, **dict(settings), **traced)
            finite = jnp.isfinite(result.best_cost)
            return (
                result.best_cost,
                finite,
                result.evaluations,
                result.history,
                result.best_points,
            )

        return jax.vmap(plan)(instance_keys)

    return jax.vmap(instance)(keys, _scenarios(treedef, leaves))


def _dynamic_runs(treedef, member_count, *arguments, optimizer, settings, n_waypoints):
    (keys, motion_keys, radii), leaves, coefficients = (
        arguments[:member_count],
        arguments[member_count:-1],
        arguments[-1],
    )
    planner, traced = program_optimizer(optimizer, coefficients)

    def instance(instance_keys, instance_motion_keys, instance_radii, scenario):
        def flight(key, motion_key, radius):
            result = plan_dynamic(
                key,
                scenario,
                optimizer=planner,
                motion_radius=radius,
                motion_key=motion_key,
                n_waypoints=n_waypoints,
                **dict(settings),
                **traced,
            )
            return (
                result.flown_cost,
                result.feasible & jnp.isfinite(result.flown_cost),
                result.evaluations,
                result.waypoints,
            )

        return jax.vmap(flight)(instance_keys, instance_motion_keys, instance_radii)

    cost, success, evaluations, points = jax.vmap(instance)(
        keys, motion_keys, radii, _scenarios(treedef, leaves)
    )
    return cost, success, evaluations, None, points


def check_entrant(entrant: Entrant, scenario: Scenario, budget: Mapping) -> None:
    """Traces one static plan of ``entrant`` on ``scenario`` (no compiling): its result must be a
    plan with a scalar ``best_cost``, an integer ``evaluations``, (M, 3) ``best_points`` and a
    (T,) ``history``.

    Raises:
      ValueError: naming the entrant and what its result lacks.
    """
    planner = OPTIMIZERS[entrant.optimizer]
    settings = {**dict(entrant.settings), **_planner_budget("static", budget)}
    try:
        shapes = jax.eval_shape(lambda key: planner(key, scenario, **settings), jax.random.key(0))
    except Exception as error:  # noqa: BLE001  (any failure of a user's planner is its own)
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise ValueError(
            f"{entrant.name}: does not satisfy the Optimizer protocol: {first}"
        ) from None
    wanted = {
        "evaluations": "reports no evaluation count",
        "best_cost": "has no best_cost",
        "best_points": "has no best_points",
        "history": "has no history",
    }
    for field, message in wanted.items():
        if not hasattr(shapes, field):
            raise ValueError(f"{entrant.name}: its result {message} (a PlanResult has it)")
    if shapes.best_cost.shape != () or not jnp.issubdtype(shapes.evaluations.dtype, jnp.integer):
        raise ValueError(
            f"{entrant.name}: best_cost must be a scalar and evaluations an integer count, got "
            f"{shapes.best_cost.shape} and {shapes.evaluations.dtype}"
        )
    if shapes.history.shape != (int(budget["iterations"]),):
        raise ValueError(
            f"{entrant.name}: history must have shape ({int(budget['iterations'])},), "
            f"got {shapes.history.shape}"
        )

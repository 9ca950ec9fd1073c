"""The particle swarm shared by SPSO and the Cartesian PSO, as pure init, step and result."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from .._xla import batched_like, kept_apart, rows_unless_vmapped, stored, unfoldable_one
from ..problem.compact_cost import compact_cost_terms, compact_costs, compact_path_cost
from ..problem.cost import cost_by_axis, cost_of_rows
from ..problem.layout import CARTESIAN_COSTS
from ..problem.motion_risk import motion_risk, path_motion_risk
from ..problem.paths import (
    SearchBox,
    cartesian_search_box,
    decode_by_axis,
    decode_spherical,
    encode_spherical,
    nodes_in_box,
    path_arrays,
    path_rows,
    spherical_search_box,
    steps_in_box,
    with_endpoints,
)
from ..problem.scenario import Scenario
from .driver import Algorithm
from .population import (
    Rows,
    by_kind,
    finite_or_inf,
    initial_population,
    stream_seed,
    uniforms_by_kind,
    warm_start_member,
)
from .result import PlanResult

ENCODINGS = ("spherical", "cartesian")
# The encoding chosen at run time by SwarmParams.spherical: one program serves SPSO and PSO.
SWITCHED = "switched"


class SwarmParams(NamedTuple):
    """The swarm's numeric coefficients, every one a traced leaf: a vmap over them compiles once.

    Attributes:
      inertia: () w of iteration 0, >= 0.
      inertia_damping: () factor in (0, 1]: w of iteration t is ``inertia * inertia_damping ** t``.
      cognitive, social: () c1 and c2, >= 0.
      velocity_fraction: () velocity limit as a fraction of the box width, in (0, 1].
      angle_range: () half-width of the elevation (and default azimuth) window, radians (SPSO).
      azimuth_range: () half-width of the azimuth window, radians, in (0, pi] (SPSO).
      step_floor: () smallest step r as a fraction of the even spacing, in [0, 2] (SPSO).
      motion_risk: () weight of the motion risk in the objective, in units of b2, >= 0 (SPSO,
        with ``SwarmSettings.risk_nodes`` > 0).
      threat_reach: () how far a threat may move at each way-point, grid units, >= 0 (0: the
        threats stand still and the motion risk is 0).
      spherical: None, or () bool: the encoding where the settings' is :data:`SWITCHED`
        (true: SPSO's spherical steps, false: PSO's Cartesian nodes).
    """

    inertia: jax.Array
    inertia_damping: jax.Array
    cognitive: jax.Array
    social: jax.Array
    velocity_fraction: jax.Array
    angle_range: jax.Array
    azimuth_range: jax.Array
    step_floor: jax.Array
    motion_risk: jax.Array
    threat_reach: jax.Array
    spherical: jax.Array | None = None


class SwarmSettings(NamedTuple):
    """The swarm's static settings: what a particle is and the shapes (hashable, static under jit).

    Attributes:
      encoding: ``"spherical"`` (SPSO's steps), ``"cartesian"`` (PSO's nodes) or
        :data:`SWITCHED` (either, by the traced ``SwarmParams.spherical``: the program holds
        both decoders and one cost kernel, and runs the one the flag picks).
      n_nodes: N free nodes.
      population: P particles.
      update_groups: G, a divisor of P: the global best is updated after each group.
      max_init_draws: bound on the initial draws while every particle is infeasible.
      azimuth_window: ``"bearing"`` or ``"reference"`` (SPSO).
      cost_kernel: ``"unrolled"`` (:func:`~spso_jax.problem.cost.cost_of_rows`) or
        ``"compact"`` (:func:`~spso_jax.problem.compact_cost.compact_costs`).
      risk_nodes: free nodes ahead whose motion risk the objective adds
        (:func:`~spso_jax.problem.motion_risk.motion_risk`, weighted by
        ``SwarmParams.motion_risk`` x b2); 0: none, the objective is the cost (spherical only).
    """

    encoding: str
    n_nodes: int
    population: int
    update_groups: int
    max_init_draws: int = 20
    azimuth_window: str = "bearing"
    cost_kernel: str = "unrolled"
    risk_nodes: int = 0


class SwarmState(NamedTuple):
    """State of a swarm of P particles in G groups of P / G, over V = N x 3 variables.

    Positions, velocities and personal bests are stored by variable kind (a tuple of 3 arrays,
    for example r, psi and phi), each with the particles on its last axis: the decoder and the
    cost kernel read a kind as contiguous rows. In one stacked (..., 3, N, B) array, XLA on CPU
    would fuse the velocity update into each reader of a slice of it and run several times slower.
    """

    position: Rows  # 3 x (G, N, P / G)
    velocity: Rows  # 3 x (G, N, P / G)
    personal_best: Rows  # 3 x (G, N, P / G)
    personal_best_cost: jax.Array  # (G, P / G)
    global_best: Rows  # 3 x (N,)
    global_best_cost: jax.Array  # ()
    box: SearchBox  # (N, 3) bounds of the variables
    seed: jax.Array  # (2,) uint32, the counter-hash seed of the iterations' uniforms
    iteration: jax.Array  # () int32, iterations done
    evaluations: jax.Array  # () int32, cost evaluations done, initial draws included


class _Problem(NamedTuple):
    box: SearchBox
    evaluate: Callable[[Rows], jax.Array]  # B positions by kind (3 x (N, B)) -> (B,) costs
    decode: Callable[[jax.Array], jax.Array]  # (N, 3) position -> (N + 2, 3) path
    into_box: Callable  # (path, box) -> (N, 3) position


def _spherical_rows(steps: Rows, scenario: Scenario) -> jax.Array:
    """Costs of B particles' steps (3 x (N, B)), the decoded rows straight into the kernel."""
    return cost_of_rows(*path_rows(decode_by_axis(steps, scenario), scenario), scenario)


def _spherical_arrays(steps: Rows, scenario: Scenario) -> jax.Array:
    """:func:`_spherical_rows` through (N + 2, B) arrays of the path (they vectorise for many)."""
    return cost_by_axis(*path_arrays(decode_by_axis(steps, scenario), scenario), scenario)


def _spherical_compact(steps: Rows, scenario: Scenario) -> jax.Array:
    """:func:`_spherical_rows` by the compact kernel (``cost_kernel="compact"``)."""
    return compact_costs(*path_arrays(decode_by_axis(steps, scenario), scenario), scenario)


# (cost kernel, encoding) -> B positions by kind (3 x (N, B)) and the scenario -> (B,) costs
_EVALUATE = {
    ("unrolled", "spherical"): rows_unless_vmapped(_spherical_rows, _spherical_arrays),
    ("unrolled", "cartesian"): CARTESIAN_COSTS["unrolled"],
    ("compact", "spherical"): _spherical_compact,
    ("compact", "cartesian"): CARTESIAN_COSTS["compact"],
}


def _switched_paths(paths: Callable, position: Rows, spherical: jax.Array, scenario: Scenario):
    """``paths`` (:func:`path_rows` or :func:`path_arrays`) of B positions' nodes, the positions
    decoded under a conditional where ``spherical``: each branch is one encoding's own program."""
    return jax.lax.cond(
        spherical,
        lambda rows: paths(decode_by_axis(rows, scenario), scenario),
        lambda rows: paths(rows, scenario),
        position,
    )


def _switched_rows(position_and_encoding, scenario: Scenario) -> jax.Array:
    """Costs of B positions (3 x (N, B)) and the () bool encoding (spherical?), by rows."""
    return cost_of_rows(*_switched_paths(path_rows, *position_and_encoding, scenario), scenario)


def _switched_arrays(position_and_encoding, scenario: Scenario) -> jax.Array:
    """:func:`_switched_rows` through (N + 2, B) arrays."""
    return cost_by_axis(*_switched_paths(path_arrays, *position_and_encoding, scenario), scenario)


def _switched_compact(position_and_encoding, scenario: Scenario) -> jax.Array:
    """:func:`_switched_rows` by the compact kernel."""
    return compact_costs(*_switched_paths(path_arrays, *position_and_encoding, scenario), scenario)


_SWITCHED_EVALUATE = {
    "unrolled": rows_unless_vmapped(_switched_rows, _switched_arrays),
    "compact": _switched_compact,
}


def _problem(scenario: Scenario, params: SwarmParams, settings: SwarmSettings) -> _Problem:
    """The search box and the cost of positions for the settings' encoding."""
    if settings.encoding == SWITCHED:
        return _switched_problem(scenario, params, settings)
    kernel = _EVALUATE[settings.cost_kernel, settings.encoding]

    def evaluate(position: Rows) -> jax.Array:
        cost = kernel(position, scenario)
        if not settings.risk_nodes:
            return cost
        xs, ys, _ = decode_by_axis(position, scenario)
        risk = motion_risk(
            jnp.stack(xs), jnp.stack(ys), scenario, params.threat_reach, settings.risk_nodes
        )
        return _with_risk(cost, risk, params, scenario)

    if settings.encoding == "spherical":
        box = spherical_search_box(
            scenario,
            settings.n_nodes,
            angle_range=params.angle_range,
            azimuth_window=settings.azimuth_window,
            step_floor=params.step_floor,
            azimuth_range=params.azimuth_range,
        )
        return _Problem(
            box, evaluate, lambda omega: decode_spherical(omega, scenario), steps_in_box
        )
    return _Problem(
        cartesian_search_box(scenario, settings.n_nodes),
        evaluate,
        lambda nodes: with_endpoints(nodes, scenario),
        nodes_in_box,
    )


def _with_risk(cost: jax.Array, risk: jax.Array, params: SwarmParams, scenario: Scenario):
    """The objective of members of ``cost`` and motion ``risk``: cost + motion_risk x b2 x risk."""
    return cost + (params.motion_risk * scenario.weights[1]).astype(cost.dtype) * risk


def objective_path_cost(params: SwarmParams, settings: SwarmSettings) -> Callable:
    """``(path, scenario) -> ()``: the objective of one (N + 2, 3) path, as the swarm's
    members are costed: the cost, plus the weighted motion risk where ``risk_nodes`` > 0."""

    def path_cost(path: jax.Array, scenario: Scenario) -> jax.Array:
        cost = compact_path_cost(path, scenario)
        if not settings.risk_nodes:
            return cost
        risk = path_motion_risk(path, scenario, params.threat_reach, settings.risk_nodes)
        return _with_risk(cost, risk, params, scenario)

    return path_cost


def _switched_problem(scenario: Scenario, params: SwarmParams, settings: SwarmSettings) -> _Problem:
    """:func:`_problem` of the encoding ``params.spherical`` picks at run time.

    The paths are assembled under a conditional (the spherical steps decoded, the Cartesian nodes
    as they are) and costed by one kernel; the boxes and the small per-plan conversions are both
    computed and selected.
    """
    spherical = jnp.asarray(params.spherical, bool)
    steps, nodes = (
        _problem(scenario, params, settings._replace(encoding=encoding)) for encoding in ENCODINGS
    )

    def evaluate(position: Rows) -> jax.Array:
        return _SWITCHED_EVALUATE[settings.cost_kernel]((position, spherical), scenario)

    def pick(from_steps, from_nodes):
        return jax.tree.map(lambda a, b: jnp.where(spherical, a, b), from_steps, from_nodes)

    return _Problem(
        pick(steps.box, nodes.box),
        evaluate,
        lambda position: pick(steps.decode(position), nodes.decode(position)),
        lambda path, box: pick(steps.into_box(path, box), nodes.into_box(path, box)),
    )


def swarm_init(
    key: jax.Array,
    scenario: Scenario,
    params: SwarmParams,
    settings: SwarmSettings,
    *,
    warm_start: jax.Array | None = None,
) -> SwarmState:
    """A swarm's first state: positions uniform in the box, redrawn while every one is infeasible.

    Pure and jittable (``settings`` static). Velocities start at zero. Costs are evaluated, so
    the state holds personal and global bests from the start.

    Args:
      key: PRNG key of the whole run (the initial draws and every iteration's uniforms).
      scenario: the problem.
      params: the numeric coefficients (the box's windows and floor are read here).
      settings: the static settings.
      warm_start: None, or (N + 2, 3) a known path (its ends are replaced by the scenario's start
        and goal): re-encoded into the box, it becomes particle 0 where its cost is finite.

    Returns:
      A :class:`SwarmState` at iteration 0.
    """
    problem = _problem(scenario, params, settings)
    box, population, groups = problem.box, settings.population, settings.update_groups
    first_member = None
    if warm_start is not None:
        first_member = warm_start_member(warm_start, scenario, box, problem.into_box)
    init_key, loop_key = jax.random.split(key)
    position, costs, draws = initial_population(
        init_key,
        box,
        population,
        lambda drawn: problem.evaluate(by_kind(drawn)),
        settings.max_init_draws,
        first_member,
    )
    best = jnp.argmin(costs)
    grouped_shape = (groups, population // groups) + position.shape[1:]  # (G, P / G, N, 3)
    position_by_kind = by_kind(position.reshape(grouped_shape))
    velocity = batched_like(
        jax.tree.map(jnp.zeros_like, position_by_kind), position_by_kind
    )  # see carries
    return SwarmState(
        position_by_kind,
        velocity,
        position_by_kind,
        costs.reshape(groups, population // groups),
        tuple(position[best].T),
        costs[best],
        box,
        stream_seed(loop_key),
        jnp.int32(0),
        (draws * population).astype(jnp.int32),
    )


def inertia_weight(params: SwarmParams, iteration: jax.Array) -> jax.Array:
    """w of 0-based ``iteration``: ``inertia * inertia_damping ** iteration``.

    The same values as ``optax.exponential_decay(inertia, 1, inertia_damping)``.
    """
    power = jnp.power(
        params.inertia_damping,
        jnp.asarray(iteration).astype(jnp.result_type(params.inertia_damping)),
    )
    return jnp.where(iteration <= 0, params.inertia, params.inertia * power)


def swarm_step(
    state: SwarmState,
    scenario: Scenario,
    params: SwarmParams,
    settings: SwarmSettings,
    inertia: jax.Array | None = None,
) -> SwarmState:
    """One iteration of the reference PSO loop (SPSO_MAIN.m), the global best updated by group.

    Pure and jittable (``settings`` static). A variable's velocity is limited to
    ``velocity_fraction`` of the box width; a variable that leaves the box has its velocity
    mirrored and its position clamped. The groups move one after another, and the global best
    is updated after each: 1 group is the synchronous update (every particle sees the best of
    the previous iteration), P groups the reference's particle-by-particle update. The
    iteration's uniforms are counter-hashed from the state's seed and iteration, so the state
    alone decides the step.

    Args:
      state: the swarm (from :func:`swarm_init` or a previous step).
      scenario: the problem the costs are taken on.
      params: the numeric coefficients.
      settings: the static settings the state was made with.
      inertia: () this iteration's w; default :func:`inertia_weight` of the state's iteration.

    Returns:
      The next :class:`SwarmState` (iteration and evaluations counted on).
    """
    evaluate = _problem(scenario, params, settings).evaluate
    dtype = state.box.lower.dtype
    kinds = state.box.lower.shape[-1]
    lower, upper = (
        tuple(bound[:, k, None] for k in range(kinds)) for bound in state.box
    )  # 3 x (N, 1)
    fraction = jnp.asarray(params.velocity_fraction, dtype)
    velocity_limit = tuple(fraction * (high - low) for low, high in zip(lower, upper, strict=True))
    groups, nodes, group_size = state.position[0].shape
    size = groups * group_size * nodes * kinds
    cognitive, social = jnp.asarray(params.cognitive, dtype), jnp.asarray(params.social, dtype)
    iteration = state.iteration

    def draws(g):
        """Group g's uniforms of hashed_uniform(seed, iteration, (2, P, N, 3)): 2 x 3 x (N, P / G).

        Element (i, b) of a kind's rows is that kind of node i of particle g x P / G + b.
        """
        return tuple(
            uniforms_by_kind(
                state.seed,
                iteration,
                (group_size, nodes, kinds),
                dtype,
                first=g * group_size,
                start=draw * size,
            )
            for draw in range(2)
        )

    # Each group step reads its group from the state's arrays and writes the moved group into new
    # arrays, whatever axes a vmap puts in front of them: scanned over as the loop's inputs and
    # outputs, they were transposed into and out of the loop's group-major layout at every
    # iteration under vmap; written back into the arrays it reads, XLA copied them at every step.
    def take(rows, g):
        return tuple(jax.lax.dynamic_index_in_dim(x, g, keepdims=False) for x in rows)

    def put(rows, g, values):
        return tuple(
            jax.lax.dynamic_update_index_in_dim(x, value, g, 0)
            for x, value in zip(rows, values, strict=True)
        )

    # Each group step moves and evaluates one group and takes the previous group's costs into the
    # bests, so that the costs cross the loop boundary before they are used. Used in the step that
    # computes them, by several consumers (the personal-best selects, the argmin), they would have
    # XLA fuse copies of the cheap tail of the cost kernel into each consumer, splitting the kernel
    # into about a hundred loops that run several times slower.

    def absorb(best, outputs, pending):
        """Takes group g's (P / G,) new costs into its personal bests (written out) and the global
        best."""
        global_best, global_best_cost = best
        costs, position, g = pending
        kept = take(state.personal_best, g)
        kept_cost = jax.lax.dynamic_index_in_dim(state.personal_best_cost, g, keepdims=False)
        improved = costs < kept_cost
        kept = tuple(jnp.where(improved, x, old) for x, old in zip(position, kept, strict=True))
        kept_cost = jnp.where(improved, costs, kept_cost)
        best = jnp.argmin(kept_cost)
        better = kept_cost[best] < global_best_cost
        global_best = tuple(
            jnp.where(better, x[:, best], old) for x, old in zip(kept, global_best, strict=True)
        )
        global_best_cost = jnp.where(better, kept_cost[best], global_best_cost)
        moved_position, moved_velocity, personal_best, personal_best_cost = outputs
        outputs = (
            moved_position,
            moved_velocity,
            put(personal_best, g, kept),
            jax.lax.dynamic_update_index_in_dim(personal_best_cost, kept_cost, g, 0),
        )
        return (global_best, global_best_cost), outputs

    def move(inertia, x, v, personal, best, r1, r2, low, high, limit):
        """One kind's (N, P / G) velocities and positions after the update."""
        v = inertia * v + cognitive * r1 * (personal - x) + social * r2 * (best[:, None] - x)
        v = jnp.clip(v, -limit, limit)
        x = x + v
        outside = (x < low) | (x > high)
        # stored once, not copied into each loop that reads the positions: the decoder's three
        # steps and the stored positions
        return stored(jnp.clip(x, low, high), one), jnp.where(outside, -v, v)

    def group_step(inertia, g, carry):
        """Absorbs the pending (previous) group, then moves and evaluates group g."""
        best, pending, outputs = carry
        best, outputs = absorb(best, outputs, pending)
        r1, r2 = draws(g)
        moved = [
            move(inertia, *kind)
            for kind in zip(
                take(state.position, g),
                take(state.velocity, g),
                take(state.personal_best, g),
                best[0],
                r1,
                r2,
                lower,
                upper,
                velocity_limit,
                strict=True,
            )
        ]
        position, velocity = tuple(x for x, _ in moved), tuple(v for _, v in moved)
        moved_position, moved_velocity, personal_best, personal_best_cost = outputs
        outputs = (
            put(moved_position, g, position),
            put(moved_velocity, g, velocity),
            personal_best,
            personal_best_cost,
        )
        return best, (evaluate_apart(position), position, g), outputs

    def evaluate_apart(position):
        """(P / G,) finite-or-inf costs; with one group, in a conditional, so they stay apart."""
        if groups > 1:
            return finite_or_inf(evaluate(position))
        # One group's loop is inlined by XLA, and the costs would meet their consumers in one
        # computation.
        return kept_apart(lambda p: finite_or_inf(evaluate(p)), position, iteration)

    inertia = jnp.asarray(inertia_weight(params, iteration) if inertia is None else inertia, dtype)
    one = unfoldable_one(iteration, dtype)  # outside the loop, for stored
    # Nothing is pending before the first group: +inf costs change no best (group 0's personal
    # bests are written out unchanged, then again after group 0 moved).
    nothing = (
        batched_like(jnp.full((group_size,), jnp.inf, dtype), state.personal_best_cost),
        take(state.position, 0),
        jnp.int32(0),
    )
    outputs = batched_like(jax.tree.map(jnp.zeros_like, tuple(state[:4])), state.personal_best_cost)
    best = (state.global_best, state.global_best_cost)
    best, pending, outputs = jax.lax.fori_loop(
        jnp.int32(0),
        jnp.int32(groups),
        functools.partial(group_step, inertia),
        (best, nothing, outputs),
    )  # int32 indices under x64 too
    best, (position, velocity, personal_best, personal_best_cost) = absorb(best, outputs, pending)
    return SwarmState(
        position,
        velocity,
        personal_best,
        personal_best_cost,
        *best,
        state.box,
        state.seed,
        iteration + 1,
        state.evaluations + groups * group_size,
    )


def _steps_of(
    position: jax.Array, points: jax.Array, params: SwarmParams, settings: SwarmSettings
) -> jax.Array:
    """(N, 3) the spherical steps of a best position (N, 3) whose decoded path is ``points``."""
    if settings.encoding == "spherical":
        return position
    if settings.encoding == SWITCHED:
        return jnp.where(jnp.asarray(params.spherical, bool), position, encode_spherical(points))
    return encode_spherical(points)


def swarm_result(
    state: SwarmState,
    scenario: Scenario,
    params: SwarmParams,
    settings: SwarmSettings,
    history: jax.Array,
) -> PlanResult:
    """The swarm's global best as a :class:`~spso_jax.PlanResult`.

    Its ``best_cost`` (and the ``history``) is the objective's: with ``risk_nodes`` > 0 the cost
    plus the weighted motion risk; ``best_terms`` are the path's J1..J4.

    Args:
      history: (T,) the best cost after each iteration, as the caller recorded it.
    """
    position = jnp.stack(state.global_best, axis=-1)
    points = _problem(scenario, params, settings).decode(position)
    return PlanResult(
        best_omega=_steps_of(position, points, params, settings),
        best_points=points,
        best_cost=state.global_best_cost,
        best_terms=compact_cost_terms(points, scenario),
        history=history,
        evaluations=state.evaluations,
    )


def _global_best_cost(state: SwarmState) -> jax.Array:
    return state.global_best_cost


# The swarm for the generic driver (spso_jax.optimizers.driver.run_algorithm)
SWARM = Algorithm(swarm_init, swarm_step, swarm_result, _global_best_cost)

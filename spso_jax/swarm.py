"""The particle swarm shared by SPSO and the Cartesian PSO: the engine and the planner on it.

About 350 lines: the swarm's state, its update and the planner that sets them up change together
(every setting threads through all three), so they stay in one module.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import optax

from .cost import cost_by_axis, cost_terms
from .paths import (
    AZIMUTH_WINDOWS,
    SearchBox,
    cartesian_search_box,
    decode_by_axis,
    decode_spherical,
    encode_spherical,
    spherical_search_box,
    stack_rows,
    steps_in_box,
    with_endpoints,
    with_ends_by_axis,
)
from .polish import polish
from .population import finite_or_inf, initial_population, stream_seed, uniform_at, warm_start
from .plan_result import PlanResult, known_path, prefer_known_path
from .scenario import Scenario, validate_scenario
from .validation import check_choice, check_int, check_plan_sizes, check_range

ENCODINGS = ("spherical", "cartesian")


Rows = tuple[jax.Array, ...]  # one (..., N, B) array per variable kind, particles last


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


class SwarmOutcome(NamedTuple):
    """What :func:`run_swarm` returns."""

    best_position: jax.Array  # (N, 3)
    best_cost: jax.Array  # ()
    history: jax.Array  # (iterations,) best cost after each iteration
    evaluations: jax.Array  # () int32


def by_kind(particles: jax.Array) -> Rows:
    """(..., B, N, 3) particles to their 3 variable kinds, each (..., N, B)."""
    return tuple(jnp.swapaxes(particles[..., k], -1, -2) for k in range(particles.shape[-1]))


def run_swarm(
    key: jax.Array,
    box: SearchBox,
    evaluate: Callable[[Rows], jax.Array],
    *,
    population: int,
    iterations: int,
    inertia_schedule: Callable[[jax.Array], jax.Array],
    cognitive: jax.Array,
    social: jax.Array,
    velocity_fraction: jax.Array,
    max_init_draws: int,
    update_groups: int = 1,
    known: tuple[jax.Array, jax.Array] | None = None,
) -> SwarmOutcome:
    """Runs the reference PSO loop (SPSO_MAIN.m), updating the global best group by group.

    Velocities start at zero and are limited to ``velocity_fraction`` of the box width per
    variable; a variable that leaves the box has its velocity mirrored and its position clamped.
    The swarm moves in ``update_groups`` groups of equal size, one after another, and the
    global best is updated after each group: 1 group is the synchronous update (every particle
    sees the best of the previous iteration), P groups the reference's particle-by-particle
    update, where each particle is attracted by the best found so far, earlier particles of the
    same iteration included.

    Args:
      key: PRNG key.
      box: (N, 3) bounds of the variables.
      evaluate: maps B positions by kind (3 arrays of shape (N, B): ``rows[k][i, b]`` is variable
        k of node i of particle b) to (B,) costs (+inf infeasible).
      population, iterations: P >= 2 and T >= 1, static.
      inertia_schedule: iteration index (0-based) -> inertia weight.
      cognitive, social: c1 and c2.
      velocity_fraction: velocity limit as a fraction of the box width.
      max_init_draws: bound on initial draws while every particle is infeasible, static.
      update_groups: number of groups G, a divisor of P, static.
      known: None, or ``(position, use)``: an (N, 3) position in the box that becomes particle 0
        of the initial swarm where the () bool ``use`` is true (a warm start).
    """
    dtype = box.lower.dtype
    kinds = box.lower.shape[-1]
    lower, upper = (tuple(bound[:, k, None] for k in range(kinds)) for bound in box)  # 3 x (N, 1)
    fraction = jnp.asarray(velocity_fraction, dtype)
    velocity_limit = tuple(fraction * (high - low) for low, high in zip(lower, upper))
    init_key, loop_key = jax.random.split(key)
    position, costs, draws = initial_population(init_key, box, population, lambda drawn: evaluate(by_kind(drawn)),
                                                max_init_draws, known)
    best = jnp.argmin(costs)
    group_size = population // update_groups
    grouped_shape = (update_groups, group_size) + position.shape[1:]  # (G, P / G, N, 3)
    position_by_kind = by_kind(position.reshape(grouped_shape))
    # element (g, i, b) of a kind's (G, N, P / G) rows is variable kind of node i of particle
    # g x P / G + b: its index in the particle-major numbering of a (G, P / G, N, 3) array
    group, node, member = (jax.lax.broadcasted_iota(jnp.uint32, position_by_kind[0].shape, axis) for axis in range(3))
    numbered = ((group * group_size + member) * position.shape[1] + node) * kinds
    size = population * position.shape[1] * kinds
    state = SwarmState(position_by_kind, jax.tree.map(jnp.zeros_like, position_by_kind), position_by_kind,
                       costs.reshape(update_groups, group_size), tuple(position[best].T), costs[best])
    seed = stream_seed(loop_key)

    # Each group step moves and evaluates one group and takes the previous group's costs into the
    # bests, so that the costs cross the loop boundary before they are used. Used in the step that
    # computes them, by several consumers (the personal-best selects, the argmin), they would have
    # XLA fuse copies of the cheap tail of the cost kernel into each consumer, splitting the kernel
    # into about a hundred loops that run several times slower.

    def absorb(best, group):
        """Takes a group's (P / G,) new costs into its personal bests and the global best."""
        global_best, global_best_cost = best
        costs, position, personal_best, personal_best_cost = group
        improved = costs < personal_best_cost
        personal_best = tuple(jnp.where(improved, x, kept) for x, kept in zip(position, personal_best))
        personal_best_cost = jnp.where(improved, costs, personal_best_cost)
        best = jnp.argmin(personal_best_cost)
        better = personal_best_cost[best] < global_best_cost
        global_best = tuple(jnp.where(better, kept[:, best], g) for kept, g in zip(personal_best, global_best))
        global_best_cost = jnp.where(better, personal_best_cost[best], global_best_cost)
        return (global_best, global_best_cost), (personal_best, personal_best_cost)

    def move(inertia, x, v, personal, best, r1, r2, low, high, limit):
        """One kind's (N, P / G) velocities and positions after the update."""
        v = (inertia * v + jnp.asarray(cognitive, dtype) * r1 * (personal - x)
             + jnp.asarray(social, dtype) * r2 * (best[:, None] - x))
        v = jnp.clip(v, -limit, limit)
        x = x + v
        outside = (x < low) | (x > high)
        return jnp.clip(x, low, high), jnp.where(outside, -v, v)

    def group_step(inertia, carry, group):
        """Absorbs the pending (previous) group, then moves and evaluates this one."""
        best, pending = carry
        position, velocity, personal_best, personal_best_cost, r1, r2 = group
        best, absorbed = absorb(best, pending)
        moved = [move(inertia, *kind) for kind in zip(position, velocity, personal_best, best[0], r1, r2, lower, upper,
                                                       velocity_limit)]
        position, velocity = tuple(x for x, _ in moved), tuple(v for _, v in moved)
        pending = (finite_or_inf(evaluate(position)), position, personal_best, personal_best_cost)
        return (best, pending), (position, velocity) + absorbed

    def step(state: SwarmState, iteration):
        """One iteration: every group in turn; returns the best cost after it."""
        # the uniforms of hashed_uniform(seed, iteration, (2, G, P / G, N, 3)), drawn by kind
        r1, r2 = ((tuple(uniform_at(seed, iteration, numbered + (draw * size + k), dtype) for k in range(kinds)))
                  for draw in range(2))
        inertia = jnp.asarray(inertia_schedule(iteration), dtype)
        # Nothing is pending before the first group: +inf costs change no best.
        first = tuple(x[0] for x in state.position)
        nothing = (jnp.full((group_size,), jnp.inf, dtype), first, first, state.personal_best_cost[0])
        best = (state.global_best, state.global_best_cost)
        (best, pending), (position, velocity, personal_best, personal_best_cost) = jax.lax.scan(
            functools.partial(group_step, inertia), (best, nothing), (*state[:4], r1, r2)
        )
        best, last = absorb(best, pending)
        # the absorbed groups come out one step late: group g - 1 at step g
        personal_best, personal_best_cost = jax.tree.map(lambda done, tail: jnp.concatenate([done[1:], tail[None]]),
                                                         (personal_best, personal_best_cost), last)
        state = SwarmState(position, velocity, personal_best, personal_best_cost, *best)
        return state, state.global_best_cost

    state, history = jax.lax.scan(step, state, jnp.arange(iterations))
    evaluations = (draws + iterations) * population
    return SwarmOutcome(jnp.stack(state.global_best, axis=-1), state.global_best_cost, history,
                        evaluations.astype(jnp.int32))


GROUP_SIZE = 10


def default_update_groups(population: int) -> int:
    """The number of groups whose size is the divisor of ``population`` closest to 10.

    500 particles give 50 groups of 10, 24 give 2 groups of 12, 23 give 23 groups of 1.
    """
    divisors = [d for d in range(1, population + 1) if population % d == 0]
    return min(divisors, key=lambda groups: (abs(population / groups - GROUP_SIZE), groups))


def plan_with_swarm(
    key: jax.Array,
    scenario: Scenario,
    *,
    encoding: str,
    n_nodes: int,
    population: int,
    iterations: int,
    inertia: float,
    inertia_damping: float,
    inertia_schedule: Callable | None,
    cognitive: float,
    social: float,
    velocity_fraction: float,
    max_init_draws: int,
    update_groups: int | None,
    angle_range: float = math.pi / 4,
    azimuth_window: str = "bearing",
    polish_steps: int = 0,
    polish_learning_rate: float = 1e-3,
    step_floor: float = 0.0,
    azimuth_range: float | None = None,
    initial_path: jax.Array | None = None,
) -> PlanResult:
    """Checks the settings eagerly, then plans with the jit-compiled swarm.

    ``encoding`` selects what a particle is: ``"spherical"`` steps (SPSO) or ``"cartesian"``
    nodes (PSO). See :func:`spso_jax.spso` for the settings; the Cartesian search ignores
    ``angle_range``, ``azimuth_range``, ``azimuth_window``, ``step_floor`` and the polish
    (spherical steps only).
    """
    check_choice("encoding", encoding, ENCODINGS)
    check_plan_sizes(n_nodes, population, iterations, max_init_draws)
    if update_groups is None:
        update_groups = default_update_groups(population)
    check_int("update_groups", update_groups, 1)
    if population % update_groups:
        raise ValueError(f"update_groups must divide population ({population}), got {update_groups}")
    check_range("inertia", inertia, 0.0, math.inf)
    check_range("inertia_damping", inertia_damping, 0.0, 1.0, low_open=True)
    check_range("cognitive", cognitive, 0.0, math.inf)
    check_range("social", social, 0.0, math.inf)
    check_range("velocity_fraction", velocity_fraction, 0.0, 1.0, low_open=True)
    check_range("angle_range", angle_range, 0.0, math.pi / 2, low_open=True)
    if azimuth_range is None:
        azimuth_range = angle_range
    check_range("azimuth_range", azimuth_range, 0.0, math.pi, low_open=True)
    check_choice("azimuth_window", azimuth_window, AZIMUTH_WINDOWS)
    check_range("step_floor", step_floor, 0.0, 2.0)
    check_int("polish_steps", polish_steps, 0)
    check_range("polish_learning_rate", polish_learning_rate, 0.0, 1.0, low_open=True)
    validate_scenario(scenario)
    initial_path = known_path(initial_path, n_nodes)
    dtype = jnp.result_type(float)
    coefficients = tuple(jnp.asarray(v, dtype) for v in (inertia, cognitive, social, velocity_fraction, angle_range,
                                                           azimuth_range, polish_learning_rate, step_floor))
    return _plan_with_swarm(
        key,
        scenario,
        initial_path,
        *coefficients,
        encoding=encoding,
        n_nodes=int(n_nodes),
        population=int(population),
        iterations=int(iterations),
        inertia_damping=float(inertia_damping),
        inertia_schedule=inertia_schedule,
        azimuth_window=azimuth_window if encoding == "spherical" else "bearing",
        max_init_draws=int(max_init_draws),
        update_groups=int(update_groups),
        polish_steps=int(polish_steps) if encoding == "spherical" else 0,
    )


@functools.partial(
    jax.jit,
    static_argnames=("encoding", "n_nodes", "population", "iterations", "inertia_damping", "inertia_schedule",
                     "azimuth_window", "max_init_draws", "update_groups", "polish_steps"),
)
def _plan_with_swarm(key, scenario, initial_path, inertia, cognitive, social, velocity_fraction, angle_range,
                     azimuth_range, polish_learning_rate, step_floor, *,
                     encoding, n_nodes, population, iterations, inertia_damping, inertia_schedule, azimuth_window,
                     max_init_draws, update_groups, polish_steps):
    if encoding == "spherical":
        box = spherical_search_box(scenario, n_nodes, angle_range=angle_range, azimuth_window=azimuth_window,
                                   step_floor=step_floor, azimuth_range=azimuth_range)
        into_box = steps_in_box

        def decode(omega):
            return decode_spherical(omega, scenario)

        def evaluate(steps):
            return cost_by_axis(*decode_by_axis(steps, scenario), scenario)
    else:
        box = cartesian_search_box(scenario, n_nodes)

        def into_box(points, box):
            return jnp.clip(points[1:-1], box.lower, box.upper)

        def decode(nodes):
            return with_endpoints(nodes, scenario)

        def evaluate(nodes):
            # restacked node by node: under vmap the nodes then lead the batch, and the cost kernel
            # reads each node's row contiguously (the state's rows keep the batch in front)
            rows = (stack_rows([row[i] for i in range(n_nodes)]) for row in nodes)
            return cost_by_axis(*(with_ends_by_axis(row, scenario, axis) for axis, row in enumerate(rows)), scenario)

    known = None
    if initial_path is not None:
        initial_path, known_cost, known = warm_start(initial_path, scenario, box, into_box)
    outcome = run_swarm(
        key,
        box,
        evaluate,
        population=population,
        iterations=iterations,
        inertia_schedule=inertia_schedule or optax.exponential_decay(inertia, 1, inertia_damping),
        cognitive=cognitive,
        social=social,
        velocity_fraction=velocity_fraction,
        max_init_draws=max_init_draws,
        update_groups=update_groups,
        known=known,
    )
    best_position, best_cost, evaluations = outcome.best_position, outcome.best_cost, outcome.evaluations
    if polish_steps:
        best_position, best_cost = polish(best_position, best_cost, scenario, box, steps=polish_steps,
                                          learning_rate=polish_learning_rate)
        evaluations = evaluations + 1
    points = decode(best_position)
    result = PlanResult(
        best_omega=best_position if encoding == "spherical" else encode_spherical(points),
        best_points=points,
        best_cost=best_cost,
        best_terms=cost_terms(points, scenario),
        history=outcome.history,
        evaluations=evaluations,
    )
    if initial_path is None:
        return result
    return prefer_known_path(result, initial_path, known_cost, cost_terms(initial_path, scenario))

"""The particle swarm shared by SPSO and the Cartesian PSO: the engine and the planner on it."""

from __future__ import annotations

import functools
import math
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import optax

from .cost import cost_terms, path_cost
from .paths import (
    AZIMUTH_WINDOWS,
    SearchBox,
    cartesian_search_box,
    decode_spherical,
    encode_spherical,
    spherical_search_box,
    with_endpoints,
)
from .polish import polish
from .population import finite_or_inf, hashed_uniform, initial_population, stream_seed
from .result import PlanResult
from .scenario import Scenario, validate_scenario
from .validation import check_int, check_plan_sizes, check_range

ENCODINGS = ("spherical", "cartesian")


class SwarmState(NamedTuple):
    """State of a swarm of P particles in G groups of P / G, over V = N x 3 variables."""

    position: jax.Array  # (G, P / G, N, 3)
    velocity: jax.Array  # (G, P / G, N, 3)
    personal_best: jax.Array  # (G, P / G, N, 3)
    personal_best_cost: jax.Array  # (G, P / G)
    global_best: jax.Array  # (N, 3)
    global_best_cost: jax.Array  # ()


class SwarmOutcome(NamedTuple):
    """What :func:`run_swarm` returns."""

    best_position: jax.Array  # (N, 3)
    best_cost: jax.Array  # ()
    history: jax.Array  # (iterations,) best cost after each iteration
    evaluations: jax.Array  # () int32


def run_swarm(
    key: jax.Array,
    box: SearchBox,
    evaluate: Callable[[jax.Array], jax.Array],
    *,
    population: int,
    iterations: int,
    inertia_schedule: Callable[[jax.Array], jax.Array],
    cognitive: jax.Array,
    social: jax.Array,
    velocity_fraction: jax.Array,
    max_init_draws: int,
    update_groups: int = 1,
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
      evaluate: maps (P, N, 3) positions to (P,) costs (+inf infeasible).
      population, iterations: P >= 2 and T >= 1, static.
      inertia_schedule: iteration index (0-based) -> inertia weight.
      cognitive, social: c1 and c2.
      velocity_fraction: velocity limit as a fraction of the box width.
      max_init_draws: bound on initial draws while every particle is infeasible, static.
      update_groups: number of groups G, a divisor of P, static.
    """
    dtype = box.lower.dtype
    lower, upper = box.lower[None], box.upper[None]
    velocity_limit = jnp.asarray(velocity_fraction, dtype) * (upper - lower)
    init_key, loop_key = jax.random.split(key)
    position, costs, draws = initial_population(init_key, box, population, evaluate, max_init_draws)
    best = jnp.argmin(costs)
    group_size = population // update_groups
    position = position.reshape((update_groups, group_size) + position.shape[1:])
    state = SwarmState(position, jnp.zeros_like(position), position, costs.reshape(update_groups, group_size),
                       position[best // group_size, best % group_size], costs[best])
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
        personal_best = jnp.where(improved[:, None, None], position, personal_best)
        personal_best_cost = jnp.where(improved, costs, personal_best_cost)
        best = jnp.argmin(personal_best_cost)
        better = personal_best_cost[best] < global_best_cost
        global_best = jnp.where(better, personal_best[best], global_best)
        global_best_cost = jnp.where(better, personal_best_cost[best], global_best_cost)
        return (global_best, global_best_cost), (personal_best, personal_best_cost)

    def group_step(inertia, carry, group):
        """Absorbs the pending (previous) group, then moves and evaluates this one."""
        best, pending = carry
        position, velocity, personal_best, personal_best_cost, r1, r2 = group
        best, absorbed = absorb(best, pending)
        global_best = best[0]
        velocity = (
            inertia * velocity
            + jnp.asarray(cognitive, dtype) * r1 * (personal_best - position)
            + jnp.asarray(social, dtype) * r2 * (global_best[None] - position)
        )
        velocity = jnp.clip(velocity, -velocity_limit, velocity_limit)
        position = position + velocity
        outside = (position < lower) | (position > upper)
        velocity = jnp.where(outside, -velocity, velocity)
        position = jnp.clip(position, lower, upper)
        pending = (finite_or_inf(evaluate(position)), position, personal_best, personal_best_cost)
        return (best, pending), (position, velocity) + absorbed

    def step(state: SwarmState, iteration):
        """One iteration: every group in turn; returns the best cost after it."""
        r1, r2 = hashed_uniform(seed, iteration, (2,) + state.position.shape, dtype)
        inertia = jnp.asarray(inertia_schedule(iteration), dtype)
        # Nothing is pending before the first group: +inf costs change no best.
        nothing = (jnp.full((group_size,), jnp.inf, dtype), state.position[0], state.position[0],
                   state.personal_best_cost[0])
        best = (state.global_best, state.global_best_cost)
        (best, pending), (position, velocity, personal_best, personal_best_cost) = jax.lax.scan(
            functools.partial(group_step, inertia), (best, nothing), (*state[:4], r1, r2)
        )
        best, last = absorb(best, pending)
        # the absorbed groups come out one step late: group g - 1 at step g
        personal_best = jnp.concatenate([personal_best[1:], last[0][None]])
        personal_best_cost = jnp.concatenate([personal_best_cost[1:], last[1][None]])
        state = SwarmState(position, velocity, personal_best, personal_best_cost, *best)
        return state, state.global_best_cost

    state, history = jax.lax.scan(step, state, jnp.arange(iterations))
    evaluations = (draws + iterations) * population
    return SwarmOutcome(state.global_best, state.global_best_cost, history, evaluations.astype(jnp.int32))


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
) -> PlanResult:
    """Checks the settings eagerly, then plans with the jit-compiled swarm.

    ``encoding`` selects what a particle is: ``"spherical"`` steps (SPSO) or ``"cartesian"``
    nodes (PSO). See :func:`spso_jax.spso` for the settings; the Cartesian search ignores
    ``angle_range``, ``azimuth_window`` and the polish (spherical steps only).
    """
    if encoding not in ENCODINGS:
        raise ValueError(f"encoding must be one of {', '.join(ENCODINGS)}, got {encoding!r}")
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
    if azimuth_window not in AZIMUTH_WINDOWS:
        raise ValueError(f"azimuth_window must be one of {', '.join(AZIMUTH_WINDOWS)}, got {azimuth_window!r}")
    check_range("step_floor", step_floor, 0.0, 2.0)
    check_int("polish_steps", polish_steps, 0)
    check_range("polish_learning_rate", polish_learning_rate, 0.0, 1.0, low_open=True)
    validate_scenario(scenario)
    dtype = jnp.result_type(float)
    coefficients = tuple(jnp.asarray(v, dtype) for v in (inertia, cognitive, social, velocity_fraction, angle_range,
                                                           polish_learning_rate, step_floor))
    return _plan_with_swarm(
        key,
        scenario,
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
def _plan_with_swarm(key, scenario, inertia, cognitive, social, velocity_fraction, angle_range, polish_learning_rate,
                     step_floor, *,
                     encoding, n_nodes, population, iterations, inertia_damping, inertia_schedule, azimuth_window,
                     max_init_draws, update_groups, polish_steps):
    if encoding == "spherical":
        box = spherical_search_box(scenario, n_nodes, angle_range=angle_range, azimuth_window=azimuth_window,
                                   step_floor=step_floor)

        def decode(omega):
            return decode_spherical(omega, scenario)
    else:
        box = cartesian_search_box(scenario, n_nodes)

        def decode(nodes):
            return with_endpoints(nodes, scenario)

    outcome = run_swarm(
        key,
        box,
        lambda position: path_cost(decode(position), scenario),
        population=population,
        iterations=iterations,
        inertia_schedule=inertia_schedule or optax.exponential_decay(inertia, 1, inertia_damping),
        cognitive=cognitive,
        social=social,
        velocity_fraction=velocity_fraction,
        max_init_draws=max_init_draws,
        update_groups=update_groups,
    )
    best_position, best_cost, evaluations = outcome.best_position, outcome.best_cost, outcome.evaluations
    if polish_steps:
        best_position, best_cost = polish(best_position, best_cost, scenario, box, steps=polish_steps,
                                          learning_rate=polish_learning_rate)
        evaluations = evaluations + 1
    points = decode(best_position)
    return PlanResult(
        best_omega=best_position if encoding == "spherical" else encode_spherical(points),
        best_points=points,
        best_cost=best_cost,
        best_terms=cost_terms(points, scenario),
        history=outcome.history,
        evaluations=evaluations,
    )

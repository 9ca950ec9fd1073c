"""The particle swarm engine shared by SPSO and the Cartesian PSO: one search box, one cost."""

from __future__ import annotations

import functools
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp

from .paths import SearchBox


class SwarmState(NamedTuple):
    """State of a swarm of P particles over V = N x 3 variables."""

    position: jax.Array  # (P, N, 3)
    velocity: jax.Array  # (P, N, 3)
    personal_best: jax.Array  # (P, N, 3)
    personal_best_cost: jax.Array  # (P,)
    global_best: jax.Array  # (N, 3)
    global_best_cost: jax.Array  # ()


class SwarmOutcome(NamedTuple):
    """What :func:`run_swarm` returns."""

    best_position: jax.Array  # (N, 3)
    best_cost: jax.Array  # ()
    history: jax.Array  # (iterations,) best cost after each iteration
    evaluations: jax.Array  # () int32


def finite_or_inf(costs: jax.Array) -> jax.Array:
    """NaN costs mapped to +inf, so that they can never become a best."""
    return jnp.where(jnp.isnan(costs), jnp.inf, costs)


def _initial_positions(key, box: SearchBox, population: int, evaluate, max_draws: int):
    """Uniform positions in the box, redrawn (at most ``max_draws`` times in all) while every
    particle is infeasible, as the reference loops until one is feasible."""
    shape = (population,) + box.lower.shape

    def draw(draw_key):
        position = jax.random.uniform(draw_key, shape, box.lower.dtype, box.lower[None], box.upper[None])
        return position, finite_or_inf(evaluate(position))

    def needs_redraw(carry):
        draws, _, _, costs = carry
        return (draws < max_draws) & ~jnp.any(jnp.isfinite(costs))

    def redraw(carry):
        draws, draw_key, _, _ = carry
        draw_key, sub = jax.random.split(draw_key)
        return (draws + 1, draw_key, *draw(sub))

    key, sub = jax.random.split(key)
    draws, _, position, costs = jax.lax.while_loop(needs_redraw, redraw, (jnp.int32(1), key, *draw(sub)))
    return position, costs, draws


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
    """Runs the reference PSO loop (SPSO_MAIN.m) with synchronous best updates.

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
    position, costs, draws = _initial_positions(init_key, box, population, evaluate, max_init_draws)
    best = jnp.argmin(costs)
    state = SwarmState(position, jnp.zeros_like(position), position, costs, position[best], costs[best])

    def move_group(inertia, best, group):
        """Moves one group of particles against the current global best, then updates it."""
        global_best, global_best_cost = best
        position, velocity, personal_best, personal_best_cost, r1, r2 = group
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
        costs = finite_or_inf(evaluate(position))
        improved = costs < personal_best_cost
        personal_best = jnp.where(improved[:, None, None], position, personal_best)
        personal_best_cost = jnp.where(improved, costs, personal_best_cost)
        best = jnp.argmin(personal_best_cost)
        better = personal_best_cost[best] < global_best_cost
        global_best = jnp.where(better, personal_best[best], global_best)
        global_best_cost = jnp.where(better, personal_best_cost[best], global_best_cost)
        return (global_best, global_best_cost), (position, velocity, personal_best, personal_best_cost)

    group_size = population // update_groups

    def grouped(array):  # (P, ...) -> (G, P / G, ...)
        return array.reshape((update_groups, group_size) + array.shape[1:])

    def step(state: SwarmState, inputs):
        iteration, step_key = inputs
        r1, r2 = jax.random.uniform(step_key, (2,) + state.position.shape, dtype)
        inertia = jnp.asarray(inertia_schedule(iteration), dtype)
        groups = tuple(map(grouped, (state.position, state.velocity, state.personal_best,
                                     state.personal_best_cost, r1, r2)))
        best = (state.global_best, state.global_best_cost)
        best, moved = jax.lax.scan(functools.partial(move_group, inertia), best, groups)
        position, velocity, personal_best, personal_best_cost = (
            m.reshape((population,) + m.shape[2:]) for m in moved
        )
        new_state = SwarmState(position, velocity, personal_best, personal_best_cost, *best)
        return new_state, best[1]

    steps = (jnp.arange(iterations), jax.random.split(loop_key, iterations))
    state, history = jax.lax.scan(step, state, steps)
    evaluations = (draws + iterations) * population
    return SwarmOutcome(state.global_best, state.global_best_cost, history, evaluations.astype(jnp.int32))

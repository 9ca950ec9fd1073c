"""Initial populations: uniform draws in a search box, redrawn while wholly infeasible."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .paths import SearchBox


def finite_or_inf(costs: jax.Array) -> jax.Array:
    """NaN costs mapped to +inf, so that they can never become a best."""
    return jnp.where(jnp.isnan(costs), jnp.inf, costs)


def initial_population(key, box: SearchBox, population: int, evaluate, max_draws: int):
    """Uniform positions in the box, redrawn (at most ``max_draws`` draws in all) while every
    member is infeasible, as the reference loops until one is feasible.

    Args:
      key: PRNG key.
      box: (N, 3) bounds.
      population: P, static.
      evaluate: (P, N, 3) -> (P,) costs.
      max_draws: bound on the draws, static.

    Returns:
      (P, N, 3) positions, their (P,) costs (NaN mapped to +inf) and the int32 number of draws.
    """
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


def philox_stream(key: jax.Array) -> jax.Array:
    """A philox4x32 key seeded from ``key`` (of any implementation) for an optimiser's loop.

    The swarm draws 2 x P x N x 3 uniforms every iteration and the GA as many; threefry, the
    default, takes about six times as long as philox for them on the CPU, as long as the cost
    evaluations themselves. Works under ``vmap`` over keys.
    """
    return jax.random.wrap_key_data(jax.random.bits(key, (2,), jnp.uint32), impl="philox4x32")

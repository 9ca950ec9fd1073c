"""The GA's variation operators: SBX, polynomial mutation and the elite and worst indices."""

from __future__ import annotations

import jax
import jax.numpy as jnp


GA_STREAMS = 6  # uniform streams a generation: SBX 0-2, mutation 3-4, tournaments 5


def power(base, exponent):
    """``base ** exponent`` for ``base >= 0`` as exp(exponent log(base)), elementwise.

    XLA on CPU evaluates ``**`` with a scalar library call per element, about half the GA's
    time; exp and log run in its SIMD loops, three times as fast. For bases up to 2^23 (the
    operators' range) the result is within (1.5 + 16 exponent) float32 ulps of the exact power:
    2.5 at the default distribution indices, where ``**`` is within 1. 0 ** 0 is 1 and 0 ** e is
    0 for e > 0, as with ``**``.
    """
    return jnp.where(base > 0, jnp.exp(exponent * jnp.log(base)), jnp.where(exponent == 0, 1.0, 0.0))


def sbx(uniform, first, second, rate, eta):
    """Simulated binary crossover of paired parents (pairs, N, 3): (2, pairs, N, 3) children,
    unclamped, each pair's two children at [0, k] and [1, k].

    ``uniform(stream, shape)`` draws uniforms in [0, 1); streams 0-2 are used.
    """
    u = uniform(0, first.shape)
    exponent = 1.0 / (eta + 1.0)
    beta = power(jnp.where(u <= 0.5, 2.0 * u, 0.5 / (1.0 - u)), exponent)  # one power a variable
    crossed = (uniform(1, first.shape[:1]) < rate)[:, None, None] & (uniform(2, first.shape) < 0.5)
    beta = jnp.where(crossed, beta, 1.0)  # beta = 1 leaves both parents as they are
    mean, half_gap = 0.5 * (first + second), 0.5 * (second - first)
    # mean -/+ beta half_gap as one broadcast, not a concatenation: XLA on CPU evaluates a
    # concatenation's operands element by element, outside its SIMD loops
    side = jnp.asarray([-1.0, 1.0], mean.dtype).reshape((2,) + (1,) * mean.ndim)
    return mean[None] + side * (beta * half_gap)[None]


def elites_and_worst(costs, child_costs, elites: int):
    """``argsort(costs)[:elites]`` and ``argsort(child_costs)[-elites:]`` (stable sorts: equal
    costs in index order), without sorting the population: ``top_k`` takes the lower index first
    among equal values, so the worst are taken from the reversed costs."""
    elite = jax.lax.top_k(-costs, elites)[1]
    worst = (child_costs.shape[0] - 1 - jax.lax.top_k(child_costs[::-1], elites)[1])[::-1]
    return elite, worst


def polynomial_mutation(uniform, genomes, lower, upper, rate, eta):
    """Polynomial mutation of each variable with probability ``rate``, children unclamped.

    ``uniform(stream, shape)`` draws uniforms in [0, 1); streams 3-4 are used.
    """
    u = uniform(3, genomes.shape)
    exponent = 1.0 / (eta + 1.0)
    below = u < 0.5
    spread = power(jnp.where(below, 2.0 * u, 2.0 * (1.0 - u)), exponent)  # one power a variable
    delta = jnp.where(below, spread - 1.0, 1.0 - spread)
    mutate = uniform(4, genomes.shape) < rate
    return jnp.where(mutate, genomes + delta * (upper - lower), genomes)

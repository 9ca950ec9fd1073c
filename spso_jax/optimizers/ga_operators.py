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
    return jnp.where(
        base > 0, jnp.exp(exponent * jnp.log(base)), jnp.where(exponent == 0, 1.0, 0.0)
    )


def sbx(u_beta, pair_crossed, u_variable, first, second, eta):
    """Simulated binary crossover of paired parents: the two children, unclamped.

    Elementwise over any layout: ``first`` and ``second`` are the parents' variables, ``u_beta``
    and ``u_variable`` a uniform in [0, 1) per variable, ``pair_crossed`` a bool per pair
    broadcastable to them (the pair is crossed); a crossed pair crosses a variable with
    probability 0.5.
    """
    exponent = 1.0 / (eta + 1.0)
    # one power a variable
    beta = power(jnp.where(u_beta <= 0.5, 2.0 * u_beta, 0.5 / (1.0 - u_beta)), exponent)
    # beta = 1 leaves both parents as they are
    beta = jnp.where(pair_crossed & (u_variable < 0.5), beta, 1.0)
    mean, half_gap = 0.5 * (first + second), 0.5 * (second - first)
    return mean - beta * half_gap, mean + beta * half_gap


def elites_and_worst(costs, child_costs, elites: int):
    """``argsort(costs)[:elites]`` and ``argsort(child_costs)[-elites:]`` (stable sorts: equal
    costs in index order), without sorting the population: ``top_k`` takes the lower index first
    among equal values, so the worst are taken from the reversed costs."""
    elite = jax.lax.top_k(-costs, elites)[1]
    worst = (child_costs.shape[0] - 1 - jax.lax.top_k(child_costs[::-1], elites)[1])[::-1]
    return elite, worst


def polynomial_mutation(u_spread, u_mutate, genomes, lower, upper, rate, eta):
    """Polynomial mutation of each variable with probability ``rate``, children unclamped.

    Elementwise over any layout: ``u_spread`` and ``u_mutate`` are uniforms in [0, 1) per
    variable, ``lower`` and ``upper`` the bounds broadcastable to ``genomes``.
    """
    exponent = 1.0 / (eta + 1.0)
    below = u_spread < 0.5
    # one power a variable
    spread = power(jnp.where(below, 2.0 * u_spread, 2.0 * (1.0 - u_spread)), exponent)
    delta = jnp.where(below, spread - 1.0, 1.0 - spread)
    return jnp.where(u_mutate < rate, genomes + delta * (upper - lower), genomes)

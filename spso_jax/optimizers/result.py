"""The result type every optimiser returns."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..problem.paths import encode_spherical


class PlanResult(NamedTuple):
    """The best path an optimiser found, and how it got there.

    Attributes:
      best_omega: (N, 3) the best path as spherical steps (r, psi, phi) between consecutive nodes
        from the start (for Cartesian searches, the steps of the path they found).
      best_points: (N + 2, 3) the best path x, y, z (z above ground), start and goal included.
      best_cost: () its weighted cost F; +inf if no feasible path was found.
      best_terms: (4,) its J1..J4.
      history: (iterations,) best cost after each iteration (non-increasing).
      evaluations: () int32, cost evaluations spent, initial draws included.
    """

    best_omega: jax.Array
    best_points: jax.Array
    best_cost: jax.Array
    best_terms: jax.Array
    history: jax.Array
    evaluations: jax.Array


def prefer_known_path(
    result: PlanResult, path: jax.Array, cost: jax.Array, terms: jax.Array
) -> PlanResult:
    """``result``, or a known path where that path costs less (a warm start never ends worse).

    Args:
      result: what the search found.
      path: (N + 2, 3) the known path, start and goal included.
      cost: () its cost (+inf or NaN: never preferred); counted as one more evaluation.
      terms: (4,) its J1..J4.
    """
    better = cost < result.best_cost  # False for NaN
    known_cost = jnp.where(jnp.isfinite(cost), cost, jnp.inf)
    return PlanResult(
        best_omega=jnp.where(
            better, encode_spherical(path).astype(result.best_omega.dtype), result.best_omega
        ),
        best_points=jnp.where(better, path.astype(result.best_points.dtype), result.best_points),
        best_cost=jnp.where(better, cost, result.best_cost),
        best_terms=jnp.where(better, terms, result.best_terms),
        history=jnp.minimum(result.history, known_cost),  # the known path was there from the start
        evaluations=result.evaluations + 1,
    )


def known_path(path, n_nodes: int):
    """A warm start's known path as an array, its shape checked eagerly (None passes through).

    Raises:
      ValueError: ``path`` is not (n_nodes + 2, 3).
    """
    if path is None:
        return None
    path = jnp.asarray(path)
    if path.shape != (n_nodes + 2, 3):
        raise ValueError(
            f"initial_path must have shape (n_nodes + 2, 3) = ({n_nodes + 2}, 3), got {path.shape}"
        )
    return path

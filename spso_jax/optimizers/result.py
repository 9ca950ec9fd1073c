"""The result type every optimiser returns."""

from __future__ import annotations

from typing import NamedTuple

import jax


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

"""PSO: the Cartesian particle swarm baseline (Phung & Ha 2021; the seed paper's comparison)."""

from __future__ import annotations

from collections.abc import Callable

import jax

from ..problem.scenario import Scenario
from .result import PlanResult
from .swarm_plan import plan_with_swarm


def pso(
    key: jax.Array,
    scenario: Scenario,
    *,
    n_nodes: int = 10,
    population: int = 500,
    iterations: int = 200,
    inertia: float = 1.0,
    inertia_damping: float = 0.98,
    inertia_schedule: Callable | None = None,
    cognitive: float = 1.5,
    social: float = 1.5,
    velocity_fraction: float = 0.5,
    max_init_draws: int = 20,
    update_groups: int | None = None,
    initial_path: jax.Array | None = None,
) -> PlanResult:
    """Plans a path with the classic PSO searching the free nodes' Cartesian (x, y, z).

    The same algorithm, coefficients, velocity limits, mirroring and clamping as
    :func:`spso_jax.spso`, on a different search space: each particle is N nodes inside the map
    and altitude bounds (x in [xmin, xmax], y in [ymin, ymax], z in [zmin, zmax] above
    ground), initialised uniformly in that box. Same budget for the same settings.

    Args:
      key, scenario, n_nodes, population, iterations, inertia, inertia_damping,
      inertia_schedule, cognitive, social, velocity_fraction, max_init_draws, update_groups:
        as for :func:`spso_jax.spso`.
      initial_path: (N + 2, 3) a known path (a warm start), or None: its free nodes become one
        particle of the initial swarm, and the result is never worse than the path. Ignored
        where its cost is not finite.

    Returns:
      A :class:`~spso_jax.PlanResult`; ``best_omega`` holds the spherical steps between the
      best path's nodes.
    """
    return plan_with_swarm(
        key,
        scenario,
        encoding="cartesian",
        n_nodes=n_nodes,
        population=population,
        iterations=iterations,
        inertia=inertia,
        inertia_damping=inertia_damping,
        inertia_schedule=inertia_schedule,
        cognitive=cognitive,
        social=social,
        velocity_fraction=velocity_fraction,
        max_init_draws=max_init_draws,
        update_groups=update_groups,
        initial_path=initial_path,
    )

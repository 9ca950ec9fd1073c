"""PSO: the Cartesian particle swarm baseline (Phung & Ha 2021; the seed paper's comparison)."""

from __future__ import annotations

from collections.abc import Callable

import jax

from ..problem.scenario import Scenario
from .options import ITERATIONS, N_NODES, POPULATION, resolve
from .result import PlanResult
from .swarm_plan import plan_with_swarm


def pso(
    key: jax.Array,
    scenario: Scenario,
    *,
    n_nodes: int = N_NODES,
    population: int = POPULATION,
    iterations: int = ITERATIONS,
    warm_start: jax.Array | None = None,
    inertia_schedule: Callable | None = None,
    **settings,
) -> PlanResult:
    """Plans a path with the classic PSO searching the free nodes' Cartesian (x, y, z).

    The same algorithm, coefficients, velocity limits, mirroring and clamping as
    :func:`spso_jax.spso`, on a different search space: each particle is N nodes inside the map
    and altitude bounds (x in [xmin, xmax], y in [ymin, ymax], z in [zmin, zmax] above
    ground), initialised uniformly in that box. Same budget for the same settings.

    Args:
      key, scenario, n_nodes, population, iterations, inertia_schedule: as for
        :func:`spso_jax.spso`.
      warm_start: (N + 2, 3) a known path, or None: its free nodes become one particle of the
        initial swarm, and the result is never worse than the path. Ignored where its cost is
        not finite.
      settings: any of PSO's settings (:data:`spso_jax.optimizers.options.SETTINGS` ``["pso"]``):
        ``inertia``, ``inertia_damping``, ``cognitive``, ``social``, ``velocity_fraction``,
        ``max_init_draws``, ``update_groups``, ``cost_kernel``.

    Returns:
      A :class:`~spso_jax.PlanResult`; ``best_omega`` holds the spherical steps between the
      best path's nodes.

    Raises:
      ValueError: an unknown setting, or one out of range, naming it and the allowed range.
    """
    return plan_with_swarm(
        key,
        scenario,
        encoding="cartesian",
        n_nodes=n_nodes,
        population=population,
        iterations=iterations,
        warm_start=warm_start,
        inertia_schedule=inertia_schedule,
        **resolve("pso", settings),
    )

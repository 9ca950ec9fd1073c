"""SPSO: the spherical-vector particle swarm optimiser of Phung & Ha (2021)."""

from __future__ import annotations

from collections.abc import Callable

import jax

from ..problem.scenario import Scenario
from .driver import recosted
from .options import ITERATIONS, N_NODES, POPULATION, resolve
from .result import PlanResult
from .swarm_plan import plan_with_swarm, weighs_motion_risk


def spso(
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
    """Plans a path with the spherical-vector PSO (reference settings by default).

    Each particle is N spherical steps (r, psi, phi) from the start, decoded by
    :func:`~spso_jax.decode_spherical` and costed by :func:`~spso_jax.path_cost`. The inertia
    weight follows ``optax.exponential_decay(inertia, 1, inertia_damping)`` (w = 1 damped by
    0.98 per iteration) unless ``inertia_schedule`` is given.

    The planner is jit-compiled once per combination of static settings (``n_nodes``,
    ``population``, ``iterations``, ``inertia_damping``, ``inertia_schedule``,
    ``azimuth_window``, ``max_init_draws``, ``update_groups``, ``polish_steps``,
    ``cost_kernel``); keys, scenario
    leaves and the numeric coefficients are traced, so ``jax.vmap`` over any of them gives
    independent runs without recompiling. Settings are checked eagerly; scenario values when
    they are concrete.

    Args:
      key: PRNG key.
      scenario: the problem; the plan starts at ``scenario.start``.
      n_nodes: N free nodes, >= 1.
      population: particles P, >= 2.
      iterations: T, >= 1; a plan costs P x (T + initial draws) evaluations.
      warm_start: (N + 2, 3) a known path from the start to the goal (e.g. what is left of the
        previous plan), or None. Its free nodes, re-encoded as steps inside the box
        (:func:`~spso_jax.problem.paths.steps_in_box`), become one particle of the initial
        swarm, and the result is never worse than the path itself: if the search ends above its
        cost, the path is returned. Ignored where its cost is not finite. Costs one more
        evaluation.
      inertia_schedule: optional optax schedule (iteration -> w) replacing ``inertia`` and
        ``inertia_damping``.
      settings: any of SPSO's settings, with their defaults and ranges in
        :data:`spso_jax.optimizers.options.SETTINGS` ``["spso"]`` (docs/settings.md lists
        them): ``inertia``, ``inertia_damping``, ``cognitive``, ``social``,
        ``velocity_fraction``, ``max_init_draws``, ``update_groups``, ``angle_range``,
        ``azimuth_window``, ``polish_steps``, ``polish_learning_rate``, ``step_floor``,
        ``azimuth_range``, ``risk_nodes``, ``motion_risk``, ``threat_reach``, ``cost_kernel``.
        With ``risk_nodes`` > 0 and a ``threat_reach`` (None, the default, in a static plan) the
        search's objective is the cost plus ``motion_risk`` x b2 x the
        :func:`~spso_jax.problem.motion_risk.motion_risk` of that many next way-points, for
        threats that move up to ``threat_reach`` a way-point.

    Returns:
      A :class:`~spso_jax.PlanResult`; ``best_omega`` holds the best particle's steps. With a
      motion risk, ``best_cost`` and ``best_terms`` are the plan's cost, ``history`` the
      objective's, and a ``warm_start`` is never bettered in the objective.

    Raises:
      ValueError: an unknown setting, or one out of range, naming it and the allowed range.
    """
    settings = resolve("spso", settings)
    plan = plan_with_swarm(
        key,
        scenario,
        encoding="spherical",
        n_nodes=n_nodes,
        population=population,
        iterations=iterations,
        warm_start=warm_start,
        inertia_schedule=inertia_schedule,
        **settings,
    )
    return recosted(plan, scenario) if weighs_motion_risk(settings) else plan

"""SPSO: the spherical-vector particle swarm optimiser of Phung & Ha (2021)."""

from __future__ import annotations

import math
from collections.abc import Callable

import jax

from ..problem.scenario import Scenario
from .result import PlanResult
from .swarm_plan import plan_with_swarm


def spso(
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
    angle_range: float = math.pi / 4,
    azimuth_window: str = "bearing",
    max_init_draws: int = 20,
    update_groups: int | None = None,
    polish_steps: int = 0,
    polish_learning_rate: float = 1e-3,
    step_floor: float = 0.0,
    azimuth_range: float | None = None,
    initial_path: jax.Array | None = None,
) -> PlanResult:
    """Plans a path with the spherical-vector PSO (reference settings by default).

    Each particle is N spherical steps (r, psi, phi) from the start, decoded by
    :func:`~spso_jax.decode_spherical` and costed by :func:`~spso_jax.path_cost`. The inertia
    weight follows ``optax.exponential_decay(inertia, 1, inertia_damping)`` (w = 1 damped by
    0.98 per iteration) unless ``inertia_schedule`` is given.

    The planner is jit-compiled once per combination of static settings (``n_nodes``,
    ``population``, ``iterations``, ``inertia_damping``, ``inertia_schedule``,
    ``azimuth_window``, ``max_init_draws``, ``update_groups``); keys, scenario leaves and the
    numeric coefficients are traced, so ``jax.vmap`` over any of them gives independent runs
    without recompiling. Settings are checked eagerly; scenario values when they are concrete.

    Args:
      key: PRNG key.
      scenario: the problem; the plan starts at ``scenario.start``.
      n_nodes: N free nodes, >= 1.
      population: particles P, >= 2.
      iterations: T, >= 1; a plan costs P x (T + initial draws) evaluations.
      inertia: initial inertia weight w, >= 0.
      inertia_damping: factor applied to w each iteration, in (0, 1].
      inertia_schedule: optional optax schedule (iteration -> w) replacing the two above.
      cognitive, social: c1 and c2, >= 0.
      velocity_fraction: velocity limit as a fraction of each variable's range, in (0, 1].
      angle_range: half-width of the elevation and azimuth windows, radians, in (0, pi/2].
      azimuth_window: ``"bearing"`` (centred on the goal's bearing) or ``"reference"``
        (the MATLAB program's atan2(dy, dx) centre).
      max_init_draws: bound on draws of the initial swarm while it is wholly infeasible.
      update_groups: the swarm moves in this many equal groups, one after another, and the global
        best is updated after each; it must divide ``population``. 1 is the synchronous update,
        ``population`` the reference's particle-by-particle update. The default (None) makes
        groups of about 50 particles (10 groups of a 500-particle swarm): close to the
        reference's update in plan quality while the evaluations stay batched (measured in the
        README).
      polish_steps: Adam steps on the best particle through a smooth twin of the cost after the
        swarm (:func:`spso_jax.optimizers.polish.polish`), kept only if the true cost drops; 0 (default)
        skips it. The polished candidate costs one more evaluation.
      polish_learning_rate: Adam's step size, in units of each variable's search-box width.
      step_floor: smallest step magnitude r as a fraction of the even spacing |start - goal| / N,
        in [0, 2]; 0 (default) is the reference's box. In dynamic planning a floor keeps the
        UAV moving: with r free down to 0, a re-plan whose first step is (nearly) zero leaves it
        where it is (see the README).
      azimuth_range: half-width of the azimuth window alone, radians, in (0, pi]; None (default):
        ``angle_range``. Dynamic planning widens it when no feasible plan is found.
      initial_path: (N + 2, 3) a known path from the start to the goal (a warm start, e.g. the
        previous plan's remainder), or None. Its free nodes, re-encoded as steps inside the box
        (:func:`~spso_jax.problem.paths.steps_in_box`), become one particle of the initial swarm, and
        the result is never worse than the path itself: if the search ends above its cost, the
        path is returned. Ignored where its cost is not finite. Costs one more evaluation.

    Returns:
      A :class:`~spso_jax.PlanResult`; ``best_omega`` holds the best particle's steps.

    Raises:
      ValueError: a setting out of range, naming it and the allowed range.
    """
    return plan_with_swarm(
        key,
        scenario,
        encoding="spherical",
        n_nodes=n_nodes,
        population=population,
        iterations=iterations,
        inertia=inertia,
        inertia_damping=inertia_damping,
        inertia_schedule=inertia_schedule,
        cognitive=cognitive,
        social=social,
        velocity_fraction=velocity_fraction,
        angle_range=angle_range,
        azimuth_window=azimuth_window,
        max_init_draws=max_init_draws,
        update_groups=update_groups,
        polish_steps=polish_steps,
        polish_learning_rate=polish_learning_rate,
        step_floor=step_floor,
        azimuth_range=azimuth_range,
        initial_path=initial_path,
    )

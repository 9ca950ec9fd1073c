"""SPSO: the spherical-vector particle swarm optimiser of Phung & Ha (2021)."""

from __future__ import annotations

import functools
import math
from typing import Callable

import jax
import jax.numpy as jnp
import optax

from .cost import cost_terms, path_cost
from .paths import AZIMUTH_WINDOWS, decode_spherical, spherical_search_box
from .result import PlanResult
from .scenario import Scenario, validate_scenario
from .swarm import run_swarm
from .validation import check_int, check_range

_STATIC = ("n_nodes", "population", "iterations", "inertia_damping", "inertia_schedule",
           "azimuth_window", "max_init_draws", "update_groups")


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
    update_groups: int = 50,
) -> PlanResult:
    """Plans a path with the spherical-vector PSO (reference settings by default).

    Each particle is N spherical steps (r, psi, phi) from the start, decoded by
    :func:`~spso_jax.decode_spherical` and costed by :func:`~spso_jax.path_cost`. The inertia
    weight follows ``optax.exponential_decay(inertia, 1, inertia_damping)`` (w = 1 damped by
    0.98 per iteration) unless ``inertia_schedule`` is given.

    The function is jit-compiled once per combination of static settings (``n_nodes``,
    ``population``, ``iterations``, ``inertia_damping``, ``inertia_schedule``,
    ``azimuth_window``, ``max_init_draws``); keys, scenario leaves and the numeric coefficients
    are traced, so ``jax.vmap`` over any of them gives independent runs without recompiling.
    Settings are checked eagerly; scenario values are checked when they are concrete.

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
      max_init_draws: bound on redraws of the initial swarm while it is wholly infeasible.
      update_groups: the swarm moves in this many equal groups, one after another, and the global
        best is updated after each; it must divide ``population``. 1 is the synchronous update,
        ``population`` the reference's particle-by-particle update. The default 50 (groups of 10
        particles of a 500-particle swarm) matched the reference's update in quality on the
        Christmas map (mean best cost over 100 seeds 4788 against 4801; synchronous: 4846; see
        the README) while keeping the swarm's evaluations batched.

    Returns:
      A :class:`~spso_jax.result.PlanResult`.

    Raises:
      ValueError: a setting out of range, naming it and the allowed range.
    """
    check_int("n_nodes", n_nodes, 1)
    check_int("population", population, 2)
    check_int("iterations", iterations, 1)
    check_int("max_init_draws", max_init_draws, 1)
    check_range("inertia", inertia, 0.0, math.inf)
    check_range("inertia_damping", inertia_damping, 0.0, 1.0, low_open=True)
    check_range("cognitive", cognitive, 0.0, math.inf)
    check_range("social", social, 0.0, math.inf)
    check_range("velocity_fraction", velocity_fraction, 0.0, 1.0, low_open=True)
    check_range("angle_range", angle_range, 0.0, math.pi / 2, low_open=True)
    if azimuth_window not in AZIMUTH_WINDOWS:
        raise ValueError(f"azimuth_window must be one of {', '.join(AZIMUTH_WINDOWS)}, got {azimuth_window!r}")
    check_int("update_groups", update_groups, 1)
    if population % update_groups:
        raise ValueError(f"update_groups must divide population ({population}), got {update_groups}")
    validate_scenario(scenario)
    dtype = jnp.result_type(float)
    return _spso(
        key,
        scenario,
        jnp.asarray(inertia, dtype),
        jnp.asarray(cognitive, dtype),
        jnp.asarray(social, dtype),
        jnp.asarray(velocity_fraction, dtype),
        jnp.asarray(angle_range, dtype),
        n_nodes=int(n_nodes),
        population=int(population),
        iterations=int(iterations),
        inertia_damping=float(inertia_damping),
        inertia_schedule=inertia_schedule,
        azimuth_window=azimuth_window,
        max_init_draws=int(max_init_draws),
        update_groups=int(update_groups),
    )


@functools.partial(jax.jit, static_argnames=_STATIC)
def _spso(key, scenario, inertia, cognitive, social, velocity_fraction, angle_range, *, n_nodes,
          population, iterations, inertia_damping, inertia_schedule, azimuth_window, max_init_draws,
          update_groups):
    box = spherical_search_box(scenario, n_nodes, angle_range=angle_range, azimuth_window=azimuth_window)
    schedule = inertia_schedule or optax.exponential_decay(inertia, 1, inertia_damping)

    def evaluate(omega):
        return path_cost(decode_spherical(omega, scenario), scenario)

    outcome = run_swarm(
        key,
        box,
        evaluate,
        population=population,
        iterations=iterations,
        inertia_schedule=schedule,
        cognitive=cognitive,
        social=social,
        velocity_fraction=velocity_fraction,
        max_init_draws=max_init_draws,
        update_groups=update_groups,
    )
    points = decode_spherical(outcome.best_position, scenario)
    return PlanResult(
        best_omega=outcome.best_position,
        best_points=points,
        best_cost=outcome.best_cost,
        best_terms=cost_terms(points, scenario),
        history=outcome.history,
        evaluations=outcome.evaluations,
    )

"""Planning with the swarm: checked parameters and settings, and the jitted whole run (init, steps, result)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import jax
import jax.numpy as jnp

from ..problem.checks import validate_scenario
from ..problem.compact_cost import compact_cost_terms
from ..problem.paths import AZIMUTH_WINDOWS
from ..problem.scenario import Scenario
from ..validation import check_choice, check_int, check_plan_sizes, check_range
from .polish import polish
from .result import PlanResult, known_path, prefer_known_path
from .swarm import (
    ENCODINGS,
    SWITCHED,
    SwarmParams,
    SwarmSettings,
    known_particle,
    swarm_init,
    swarm_result,
    swarm_step,
)

GROUP_SIZE = 50


def default_update_groups(population: int) -> int:
    """The number of groups whose size is the divisor of ``population`` closest to 50.

    500 particles give 10 groups of 50, 120 give 2 groups of 60, 24 one group of 24 (the
    synchronous update). Groups of 50 plan and fly as well as groups of 10 over 100 seeds, at 1.7
    to 2 times the rate (the README's "update_groups" table, benchmarks/flight_groups.py).
    """
    divisors = [d for d in range(1, population + 1) if population % d == 0]
    return min(divisors, key=lambda groups: (abs(population / groups - GROUP_SIZE), groups))


def swarm_params(
    *,
    inertia: float = 1.0,
    inertia_damping: float = 0.98,
    cognitive: float = 1.5,
    social: float = 1.5,
    velocity_fraction: float = 0.5,
    angle_range: float = math.pi / 4,
    azimuth_range: float | None = None,
    step_floor: float = 0.0,
    spherical: bool | jax.Array | None = None,
) -> SwarmParams:
    """Checked :class:`SwarmParams` (the reference program's defaults), float leaves of the default dtype.

    ``spherical``: None, or the () bool encoding of a :data:`~spso_jax.optimizers.swarm.SWITCHED` swarm.

    Raises:
      ValueError: a coefficient out of range, naming it and the allowed range.
    """
    check_range("inertia", inertia, 0.0, math.inf)
    check_range("inertia_damping", inertia_damping, 0.0, 1.0, low_open=True)
    check_range("cognitive", cognitive, 0.0, math.inf)
    check_range("social", social, 0.0, math.inf)
    check_range("velocity_fraction", velocity_fraction, 0.0, 1.0, low_open=True)
    check_range("angle_range", angle_range, 0.0, math.pi / 2, low_open=True)
    azimuth_range = angle_range if azimuth_range is None else azimuth_range
    check_range("azimuth_range", azimuth_range, 0.0, math.pi, low_open=True)
    check_range("step_floor", step_floor, 0.0, 2.0)
    dtype = jnp.result_type(float)
    coefficients = (
        inertia,
        inertia_damping,
        cognitive,
        social,
        velocity_fraction,
        angle_range,
        azimuth_range,
        step_floor,
    )
    return SwarmParams(
        *(jnp.asarray(value, dtype) for value in coefficients),
        spherical=None if spherical is None else jnp.asarray(spherical, bool),
    )


def swarm_settings(
    *,
    encoding: str,
    n_nodes: int,
    population: int,
    update_groups: int | None = None,
    max_init_draws: int = 20,
    azimuth_window: str = "bearing",
) -> SwarmSettings:
    """Checked :class:`SwarmSettings`; ``update_groups=None`` picks :func:`default_update_groups`.

    Raises:
      ValueError: a setting out of range, naming it and the allowed range.
    """
    check_choice("encoding", encoding, ENCODINGS + (SWITCHED,))
    check_plan_sizes(n_nodes, population, 1, max_init_draws)
    if update_groups is None:
        update_groups = default_update_groups(population)
    check_int("update_groups", update_groups, 1)
    if population % update_groups:
        raise ValueError(
            f"update_groups must divide population ({population}), got {update_groups}"
        )
    check_choice("azimuth_window", azimuth_window, AZIMUTH_WINDOWS)
    return SwarmSettings(
        encoding,
        int(n_nodes),
        int(population),
        int(update_groups),
        int(max_init_draws),
        "bearing" if encoding == "cartesian" else azimuth_window,
    )


def plan_with_swarm(
    key: jax.Array,
    scenario: Scenario,
    *,
    encoding: str | jax.Array,
    n_nodes: int,
    population: int,
    iterations: int,
    inertia: float,
    inertia_damping: float,
    inertia_schedule: Callable | None,
    cognitive: float,
    social: float,
    velocity_fraction: float,
    max_init_draws: int,
    update_groups: int | None,
    angle_range: float = math.pi / 4,
    azimuth_window: str = "bearing",
    polish_steps: int = 0,
    polish_learning_rate: float = 1e-3,
    step_floor: float = 0.0,
    azimuth_range: float | None = None,
    initial_path: jax.Array | None = None,
) -> PlanResult:
    """Checks the settings eagerly, then plans with the jit-compiled swarm (:func:`swarm_init`, then
    ``iterations`` x :func:`swarm_step` in a scan).

    ``encoding`` selects what a particle is: ``"spherical"`` steps (SPSO) or ``"cartesian"``
    nodes (PSO), or a () bool array (true: spherical) read at run time, so that one compiled
    program plans with either (:data:`~spso_jax.optimizers.swarm.SWITCHED`; no polish). See :func:`spso_jax.spso` for the settings; the Cartesian search ignores
    ``angle_range``, ``azimuth_range``, ``azimuth_window``, ``step_floor`` and the polish
    (spherical steps only). An ``inertia_schedule`` is evaluated here, eagerly, at iterations
    0..T-1: its values are traced, so a new schedule object does not recompile.
    """
    spherical = None
    if not isinstance(encoding, str):
        spherical, encoding = encoding, SWITCHED
        if polish_steps:
            raise ValueError(
                "polish_steps must be 0 when the encoding is chosen at run time, got "
                f"{polish_steps}"
            )
    settings = swarm_settings(
        encoding=encoding,
        n_nodes=n_nodes,
        population=population,
        update_groups=update_groups,
        max_init_draws=max_init_draws,
        azimuth_window=azimuth_window,
    )
    check_int("iterations", iterations, 1)  # (swarm_settings checked the other sizes)
    params = swarm_params(
        inertia=inertia,
        inertia_damping=inertia_damping,
        cognitive=cognitive,
        social=social,
        velocity_fraction=velocity_fraction,
        angle_range=angle_range,
        azimuth_range=azimuth_range,
        step_floor=step_floor,
        spherical=spherical,
    )
    check_int("polish_steps", polish_steps, 0)
    check_range("polish_learning_rate", polish_learning_rate, 0.0, 1.0, low_open=True)
    validate_scenario(scenario)
    initial_path = known_path(initial_path, n_nodes)
    inertia_weights = None
    if inertia_schedule is not None:
        inertia_weights = jnp.asarray(
            [inertia_schedule(t) for t in range(int(iterations))], jnp.result_type(float)
        )
    return swarm_run(
        key,
        scenario,
        params,
        settings,
        iterations=int(iterations),
        initial_path=initial_path,
        inertia_weights=inertia_weights,
        polish_steps=int(polish_steps) if encoding == "spherical" else 0,
        polish_learning_rate=jnp.asarray(polish_learning_rate, jnp.result_type(float)),
    )


@functools.partial(jax.jit, static_argnames=("settings", "iterations", "polish_steps"))
def swarm_run(
    key: jax.Array,
    scenario: Scenario,
    params: SwarmParams,
    settings: SwarmSettings,
    *,
    iterations: int,
    initial_path: jax.Array | None = None,
    inertia_weights: jax.Array | None = None,
    polish_steps: int = 0,
    polish_learning_rate: jax.Array | float = 1e-3,
) -> PlanResult:
    """A whole plan, jitted: :func:`swarm_init`, ``iterations`` x :func:`swarm_step` in a scan, the result.

    :func:`spso_jax.spso` and :func:`spso_jax.pso` check their settings and call this. Every leaf of
    ``params`` is traced, so ``jax.vmap`` over a coefficient compiles once; ``settings``,
    ``iterations`` and ``polish_steps`` are static. Inside a caller's ``jit`` nothing is checked:
    build ``params`` with :func:`swarm_params` and ``settings`` with :func:`swarm_settings` (both
    check eagerly), and check the scenario with :func:`~spso_jax.validate_scenario`.

    Args:
      key: PRNG key.
      scenario: the problem.
      params, settings: see :class:`SwarmParams` and :class:`SwarmSettings`.
      iterations: T >= 1.
      initial_path: None, or (N + 2, 3) a known path (a warm start): the result is never worse.
      inertia_weights: None, or (T,) w of each iteration instead of the params' exponential decay.
      polish_steps: Adam steps of the gradient polish after the search (spherical only; 0: none).
      polish_learning_rate: the polish's Adam learning rate.

    Returns:
      A :class:`~spso_jax.PlanResult`.
    """
    known = None
    if initial_path is not None:
        initial_path, known_cost, known = known_particle(initial_path, scenario, params, settings)
    state = swarm_init(key, scenario, params, settings, known=known)

    def iterate(state, inertia):
        state = swarm_step(state, scenario, params, settings, inertia=inertia)
        return state, state.global_best_cost

    if inertia_weights is None:
        state, history = jax.lax.scan(
            lambda state, _: iterate(state, None), state, None, length=iterations
        )
    else:
        state, history = jax.lax.scan(iterate, state, inertia_weights)
    if polish_steps:  # the polished best replaces the swarm's, for one more evaluation
        best_position, best_cost = polish(
            jnp.stack(state.global_best, axis=-1),
            state.global_best_cost,
            scenario,
            state.box,
            steps=polish_steps,
            learning_rate=polish_learning_rate,
        )
        state = state._replace(
            global_best=tuple(best_position.T),
            global_best_cost=best_cost,
            evaluations=state.evaluations + 1,
        )
    result = swarm_result(state, scenario, params, settings, history)
    if initial_path is None:
        return result
    return prefer_known_path(
        result, initial_path, known_cost, compact_cost_terms(initial_path, scenario)
    )

"""Planning with the swarm: checked parameters and settings, and the jitted whole run."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import jax
import jax.numpy as jnp

from ..problem.checks import validate_scenario
from ..problem.scenario import Scenario
from ..validation import check_choice, check_int, check_plan_sizes
from .driver import checked_warm_start, run_algorithm
from .options import SETTINGS, check_setting, defaults
from .polish import polish
from .result import PlanResult
from .swarm import ENCODINGS, SWARM, SWITCHED, SwarmParams, SwarmSettings, objective_path_cost

GROUP_SIZE = 50
_SPSO = SETTINGS["spso"]
# SwarmParams' coefficients, in its field order, with SPSO's defaults
COEFFICIENTS = tuple(name for name in SwarmParams._fields if name != "spherical")


def default_update_groups(population: int) -> int:
    """The number of groups whose size is the divisor of ``population`` closest to 50.

    500 particles give 10 groups of 50, 120 give 2 groups of 60, 24 one group of 24 (the
    synchronous update). Groups of about 50 keep the evaluations batched while the global best
    moves almost as often as in the reference's particle-by-particle update
    (benchmarks/flight_groups.py measures plan quality and rate by grouping).
    """
    small = [d for d in range(1, math.isqrt(population) + 1) if population % d == 0]
    divisors = sorted(set(small + [population // d for d in small]))
    return min(divisors, key=lambda groups: (abs(population / groups - GROUP_SIZE), groups))


def swarm_params(*, spherical: bool | jax.Array | None = None, **coefficients) -> SwarmParams:
    """Checked :class:`SwarmParams`, float leaves of the default dtype.

    Args:
      spherical: None, or the () bool encoding of a :data:`~spso_jax.optimizers.swarm.SWITCHED`
        swarm.
      coefficients: any of :data:`COEFFICIENTS` (``inertia``, ``inertia_damping``, ``cognitive``,
        ``social``, ``velocity_fraction``, ``angle_range``, ``azimuth_range``, ``step_floor``,
        ``motion_risk``, ``threat_reach``); the others take SPSO's defaults
        (:data:`~spso_jax.optimizers.options.SETTINGS`). ``azimuth_range=None`` is
        ``angle_range``, ``threat_reach=None`` 0.

    Raises:
      ValueError: an unknown coefficient, or one out of range, naming it and the allowed range.
    """
    unknown = sorted(set(coefficients) - set(COEFFICIENTS))
    if unknown:
        raise ValueError(
            f"{', '.join(unknown)} is not a swarm coefficient; valid: {', '.join(COEFFICIENTS)}"
        )
    values = {name: coefficients.get(name, _SPSO[name].default) for name in COEFFICIENTS}
    if values["azimuth_range"] is None:
        values["azimuth_range"] = values["angle_range"]
    if values["threat_reach"] is None:
        values["threat_reach"] = 0.0
    for name, value in values.items():
        if value is None:
            raise ValueError(f"{name} must be a number, got None")
        check_setting("spso", name, value)
    dtype = jnp.result_type(float)
    return SwarmParams(
        *(jnp.asarray(values[name], dtype) for name in COEFFICIENTS),
        spherical=None if spherical is None else jnp.asarray(spherical, bool),
    )


def swarm_settings(
    *,
    encoding: str,
    n_nodes: int,
    population: int,
    update_groups: int | None = _SPSO["update_groups"].default,
    max_init_draws: int = _SPSO["max_init_draws"].default,
    azimuth_window: str = _SPSO["azimuth_window"].default,
    cost_kernel: str = _SPSO["cost_kernel"].default,
    risk_nodes: int = _SPSO["risk_nodes"].default,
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
    check_setting("spso", "azimuth_window", azimuth_window)
    check_setting("spso", "cost_kernel", cost_kernel)
    check_setting("spso", "risk_nodes", risk_nodes)
    if risk_nodes and encoding != "spherical":
        raise ValueError(
            f"risk_nodes must be 0 unless the particles are spherical steps, got {risk_nodes}"
        )
    return SwarmSettings(
        encoding,
        int(n_nodes),
        int(population),
        int(update_groups),
        int(max_init_draws),
        "bearing" if encoding == "cartesian" else azimuth_window,
        cost_kernel,
        int(risk_nodes),
    )


def weighs_motion_risk(settings: dict) -> bool:
    """Whether SPSO's ``settings`` add a motion risk to the objective: ``risk_nodes`` > 0 and a
    ``threat_reach`` given (a dynamic flight gives its motion radius; a static plan has none)."""
    return bool(settings.get("risk_nodes")) and settings.get("threat_reach") is not None


def plan_with_swarm(
    key: jax.Array,
    scenario: Scenario,
    *,
    encoding: str | jax.Array,
    n_nodes: int,
    population: int,
    iterations: int,
    warm_start: jax.Array | None = None,
    inertia_schedule: Callable | None = None,
    **settings,
) -> PlanResult:
    """Checks the settings eagerly, then plans with the jit-compiled swarm.

    ``encoding`` selects what a particle is: ``"spherical"`` steps (SPSO) or ``"cartesian"``
    nodes (PSO), or a () bool array (true: spherical) read at run time, so that one compiled
    program plans with either (:data:`~spso_jax.optimizers.swarm.SWITCHED`; no polish). See
    :func:`spso_jax.spso` for the settings (``settings``: any of SPSO's, as
    :func:`~spso_jax.optimizers.options.resolve` checked them, the others at their defaults;
    the sizes and coefficients are checked here again, as their own builders check them); the
    Cartesian search ignores ``angle_range``, ``azimuth_range``,
    ``azimuth_window``, ``step_floor`` and the polish (spherical steps only). An
    ``inertia_schedule`` is evaluated here, eagerly, at iterations 0..T-1: its values are
    traced, so a new schedule object does not recompile.
    """
    settings = {**defaults("spso"), **settings}
    spherical = None
    if not isinstance(encoding, str):
        spherical, encoding = encoding, SWITCHED
        if settings["polish_steps"]:
            raise ValueError(
                "polish_steps must be 0 when the encoding is chosen at run time, got "
                f"{settings['polish_steps']}"
            )
    risk_nodes = settings["risk_nodes"] if weighs_motion_risk(settings) else 0
    if settings["polish_steps"] and risk_nodes:
        raise ValueError(
            f"polish_steps must be 0 with risk_nodes > 0 (the polish lowers the cost alone), "
            f"got {settings['polish_steps']}"
        )
    swarm = swarm_settings(
        encoding=encoding,
        n_nodes=n_nodes,
        population=population,
        update_groups=settings["update_groups"],
        max_init_draws=settings["max_init_draws"],
        azimuth_window=settings["azimuth_window"],
        cost_kernel=settings["cost_kernel"],
        risk_nodes=risk_nodes,
    )
    check_int("iterations", iterations, 1)  # (swarm_settings checked the other sizes)
    params = swarm_params(spherical=spherical, **{name: settings[name] for name in COEFFICIENTS})
    validate_scenario(scenario)
    inertia_weights = None
    if inertia_schedule is not None:
        inertia_weights = jnp.asarray(
            [inertia_schedule(t) for t in range(int(iterations))], jnp.result_type(float)
        )
    return _swarm_plan(
        key,
        scenario,
        params,
        swarm,
        iterations=int(iterations),
        warm_start=checked_warm_start(warm_start, n_nodes),
        inertia_weights=inertia_weights,
        polish_steps=int(settings["polish_steps"]) if encoding == "spherical" else 0,
        polish_learning_rate=jnp.asarray(settings["polish_learning_rate"], jnp.result_type(float)),
    )


@functools.partial(jax.jit, static_argnames=("settings", "iterations", "polish_steps"))
def _swarm_plan(
    key: jax.Array,
    scenario: Scenario,
    params: SwarmParams,
    settings: SwarmSettings,
    *,
    iterations: int,
    warm_start: jax.Array | None,
    inertia_weights: jax.Array | None,
    polish_steps: int,
    polish_learning_rate: jax.Array,
) -> PlanResult:
    """:func:`~spso_jax.optimizers.driver.run_algorithm` of the swarm, with its inertia schedule
    (``inertia_weights``: (T,) w of each iteration, or None) and polish (``polish_steps`` Adam
    steps on the best particle, spherical only; 0: none)."""

    def polished(state, scenario):
        """The polished best replaces the swarm's, for one more evaluation."""
        best_position, best_cost = polish(
            jnp.stack(state.global_best, axis=-1),
            state.global_best_cost,
            scenario,
            state.box,
            steps=polish_steps,
            learning_rate=polish_learning_rate,
        )
        return state._replace(
            global_best=tuple(best_position.T),
            global_best_cost=best_cost,
            evaluations=state.evaluations + 1,
        )

    return run_algorithm(
        SWARM,
        key,
        scenario,
        params,
        settings,
        iterations=iterations,
        warm_start=warm_start,
        step_inputs=inertia_weights,
        refine=polished if polish_steps else None,
        path_cost=objective_path_cost(params, settings),
    )

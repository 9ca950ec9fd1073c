"""Optimisers that share one program: SPSO and PSO (their encoding and swarm coefficients are
arguments, not constants) and evosax's strategies (the strategy is an argument)."""

from __future__ import annotations

import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp

from ..problem.scenario import Scenario
from .options import ITERATIONS, N_NODES, POPULATION, SETTINGS, defaults, resolve
from .result import PlanResult
from .spso import spso
from .swarm_plan import COEFFICIENTS, plan_with_swarm, swarm_params

# The program name that stands for SPSO's and PSO's batches, and each one's encoding (spherical?)
SHARED = "spso_or_pso"
ENCODING_OF = {"spso": True, "pso": False}
# The program name that stands for evosax strategies' batches compiled as one
SHARED_EVOSAX = "evosax_any"


def spso_or_pso(spherical: jax.Array) -> Callable[..., PlanResult]:
    """An optimiser with :func:`~spso_jax.spso`'s settings that plans as SPSO or the Cartesian PSO.

    ``spherical`` is a () bool, traced: a program that calls the optimiser holds both decoders
    and one cost kernel, and one compile serves both optimisers' plans (the swarm's
    ``"switched"`` encoding). Where it is false the spherical-only settings are ignored, as
    :func:`~spso_jax.pso` has none. ``polish_steps`` must be 0.
    """

    @functools.wraps(spso)
    def plan(
        key: jax.Array,
        scenario: Scenario,
        *,
        n_nodes: int = N_NODES,
        population: int = POPULATION,
        iterations: int = ITERATIONS,
        warm_start: jax.Array | None = None,
        **settings,
    ) -> PlanResult:
        return plan_with_swarm(
            key,
            scenario,
            encoding=spherical,
            n_nodes=n_nodes,
            population=population,
            iterations=iterations,
            warm_start=warm_start,
            **resolve("spso", settings),
        )

    return plan


def evosax_strategy(optimizer: str, settings: dict) -> str | None:
    """The evosax strategy ``optimizer`` plans with under ``settings`` (the default where none is
    set), or None for an optimiser that is not evosax's."""
    if optimizer != "evosax":
        return None
    return settings.get("strategy", defaults("evosax")["strategy"])


def shared_program(
    optimizer: str, settings: dict, evosax_strategies: tuple[str, ...] = ()
) -> tuple[str, dict, dict]:
    """How a batch of ``optimizer`` with ``settings`` is compiled: its program's optimiser, static
    settings and traced coefficients.

    SPSO and PSO become :data:`SHARED`: their coefficients (:data:`COEFFICIENTS`, defaults
    filled in, checked here) and encoding are () arrays of the default float dtype and bool,
    under ``"spherical"`` for the encoding, and the static settings drop those at SPSO's
    defaults. Other optimisers keep every setting static and have no coefficients, and so do
    SPSO with a polish, a motion risk or an inertia schedule and PSO given SPSO's own settings
    (which then fail as they would). An evosax strategy among two or more
    ``evosax_strategies`` becomes :data:`SHARED_EVOSAX`: ``strategies`` static, its
    ``strategy_index`` a () int32 coefficient
    (:func:`~spso_jax.optimizers.evosax_planner.evosax_plan_any`).

    Args:
      optimizer: a name of :data:`~spso_jax.OPTIMIZERS`.
      settings: its settings, and any other keywords of the program (the dynamic protocol's).
      evosax_strategies: strategies compiled as one program, static.

    Returns:
      ``(name, static, coefficients)``.

    Raises:
      ValueError: a coefficient out of range, naming it and the allowed range.
    """
    strategy = evosax_strategy(optimizer, settings)
    if len(evosax_strategies) > 1 and strategy in evosax_strategies:
        static = {name: value for name, value in settings.items() if name != "strategy"}
        static["strategies"] = tuple(evosax_strategies)
        index = jnp.asarray(evosax_strategies.index(strategy), jnp.int32)
        return SHARED_EVOSAX, static, {"strategy_index": index}
    if (
        optimizer not in ENCODING_OF
        or settings.get("polish_steps")
        or settings.get("risk_nodes")
        or settings.get("inertia_schedule") is not None
    ):
        return optimizer, settings, {}
    spso_defaults = defaults("spso")
    if (set(SETTINGS["spso"]) - set(SETTINGS[optimizer])) & set(settings):
        return optimizer, settings, {}
    coefficients = {name: settings.get(name, spso_defaults[name]) for name in COEFFICIENTS}
    if coefficients["azimuth_range"] is None:
        coefficients["azimuth_range"] = coefficients["angle_range"]
    params = swarm_params(**coefficients)  # checks each coefficient, eagerly
    traced = {name: getattr(params, name) for name in COEFFICIENTS}
    traced["spherical"] = jnp.asarray(ENCODING_OF[optimizer])
    # the static rest, less any setting at SPSO's default: the same program whether it is given
    # or not
    at_default = {
        name
        for name, value in settings.items()
        if name in spso_defaults
        and (value is None or isinstance(value, (int, float, str)))
        and value == spso_defaults[name]
    }
    dropped = (
        set(COEFFICIENTS)
        | {"polish_steps", "polish_learning_rate", "inertia_schedule"}
        | at_default
    )
    static = {name: value for name, value in settings.items() if name not in dropped}
    return SHARED, static, traced


def program_optimizer(name: str, coefficients: dict) -> tuple[str | Callable, dict]:
    """The optimiser a program calls and its traced settings: the inverse of :func:`shared_program`.

    Returns:
      ``(optimizer, settings)``: a name of :data:`~spso_jax.OPTIMIZERS` and no settings, for
      :data:`SHARED` the :func:`spso_or_pso` optimiser and its coefficients, for
      :data:`SHARED_EVOSAX` :func:`~spso_jax.optimizers.evosax_planner.evosax_plan_any` and its
      strategy's index.
    """
    if name == SHARED_EVOSAX:
        from .evosax_planner import evosax_plan_any

        return evosax_plan_any, dict(coefficients)
    if name != SHARED:
        return name, {}
    coefficients = dict(coefficients)
    return spso_or_pso(coefficients.pop("spherical")), coefficients

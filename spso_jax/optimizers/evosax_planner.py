"""evosax strategies as planners: any evosax 0.3 strategy on SPSO's spherical steps, same box, cost and budget."""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp

from ..problem.checks import validate_scenario
from ..problem.compact_cost import compact_cost_terms, compact_path_cost
from ..problem.cost import path_cost
from ..problem.paths import decode_spherical, spherical_search_box, steps_in_box
from ..problem.scenario import Scenario
from ..validation import check_choice, check_plan_sizes, check_range
from .polish import smooth_cost
from .population import finite_or_inf
from .result import PlanResult, known_path, prefer_known_path

# An infeasible path's fitness: this offset plus its smooth cost (+inf would break evosax's fitness
# shaping, and a constant would leave a strategy whose candidates are all infeasible no direction).
INFEASIBLE_FITNESS = 1e7


def strategy_names() -> tuple[str, ...]:
    """The strategies of the installed evosax (``evosax.algorithms``), e.g. CMA_ES, DifferentialEvolution, PSO.

    Raises:
      ImportError: evosax is not installed (``pip install -e ".[evosax]"``).
    """
    from evosax.algorithms import algorithms

    return tuple(sorted(algorithms))


def evosax_plan(
    key: jax.Array,
    scenario: Scenario,
    *,
    strategy: str = "CMA_ES",
    n_nodes: int = 10,
    population: int = 500,
    iterations: int = 200,
    angle_range: float = math.pi / 4,
    azimuth_range: float | None = None,
    step_floor: float = 0.0,
    std_init: float = 0.25,
    initial_path: jax.Array | None = None,
) -> PlanResult:
    """Plans a path with an evosax strategy searching SPSO's spherical steps.

    The strategy searches the unit cube [0, 1]^(N x 3), mapped affinely onto the box
    :func:`~spso_jax.spherical_search_box` gives SPSO for the same settings; its candidates are
    clamped into the cube before they are costed with :func:`~spso_jax.path_cost`. An infeasible
    path is told to the strategy as :data:`INFEASIBLE_FITNESS` plus its smooth cost
    (:func:`~spso_jax.optimizers.polish.smooth_cost`), so that all-infeasible candidates still rank. The
    budget is SPSO's for the same population and iterations, P x (T + 1) evaluations: P uniform
    draws, then T generations of P. A population-based strategy (DE, PSO, GA) starts from the draws; a distribution-based
    one (CMA-ES, SNES, ...) starts at the best draw (the cube's centre if none is feasible).

    Args:
      key: PRNG key.
      scenario: the problem.
      strategy: a name of :func:`strategy_names`, static.
      n_nodes, population, iterations: N, P and T, static.
      angle_range, azimuth_range, step_floor: the box's windows and step floor, as for
        :func:`~spso_jax.spso`.
      std_init: initial standard deviation of a distribution-based strategy, in cube units.
      initial_path: (N + 2, 3) a known path (a warm start), or None: it is draw 0, and the result
        is never worse than the path.

    Returns:
      A :class:`~spso_jax.PlanResult`; ``history`` is the best cost after each of the T generations.

    Raises:
      ValueError: a setting out of range, or a strategy evosax does not have.
      ImportError: evosax is not installed.
    """
    check_plan_sizes(n_nodes, population, iterations, 1)
    check_range("angle_range", angle_range, 0.0, math.pi / 2, low_open=True)
    azimuth_range = angle_range if azimuth_range is None else azimuth_range
    check_range("azimuth_range", azimuth_range, 0.0, math.pi, low_open=True)
    check_range("step_floor", step_floor, 0.0, 2.0)
    check_range("std_init", std_init, 0.0, math.inf, low_open=True)
    validate_scenario(scenario)
    check_choice("strategy", strategy, strategy_names())  # last: it imports evosax (seconds)
    dtype = jnp.result_type(float)
    coefficients = tuple(
        jnp.asarray(v, dtype) for v in (angle_range, azimuth_range, step_floor, std_init)
    )
    return _evosax_plan(
        key,
        scenario,
        known_path(initial_path, n_nodes),
        *coefficients,
        strategy=strategy,
        n_nodes=int(n_nodes),
        population=int(population),
        iterations=int(iterations),
    )


@functools.partial(jax.jit, static_argnames=("strategy", "n_nodes", "population", "iterations"))
def _evosax_plan(
    key,
    scenario,
    initial_path,
    angle_range,
    azimuth_range,
    step_floor,
    std_init,
    *,
    strategy,
    n_nodes,
    population,
    iterations,
):
    with jax.numpy_rank_promotion("allow"):  # evosax's own arithmetic broadcasts implicitly
        return _traced_plan(
            key,
            scenario,
            initial_path,
            angle_range,
            azimuth_range,
            step_floor,
            std_init,
            strategy=strategy,
            n_nodes=n_nodes,
            population=population,
            iterations=iterations,
        )


def _traced_plan(
    key,
    scenario,
    initial_path,
    angle_range,
    azimuth_range,
    step_floor,
    std_init,
    *,
    strategy,
    n_nodes,
    population,
    iterations,
):
    from evosax.algorithms import algorithms
    from evosax.algorithms.distribution_based.base import DistributionBasedAlgorithm

    box = spherical_search_box(
        scenario,
        n_nodes,
        angle_range=angle_range,
        step_floor=step_floor,
        azimuth_range=azimuth_range,
    )
    lower, width = box.lower.reshape(-1), (box.upper - box.lower).reshape(-1)
    dims = lower.size

    def steps(unit):  # (..., N x 3) in the cube -> (..., N, 3) spherical steps in the box
        lead = (1,) * (unit.ndim - 1)
        return (
            lower.reshape(lead + (dims,)) + jnp.clip(unit, 0.0, 1.0) * width.reshape(lead + (dims,))
        ).reshape(unit.shape[:-1] + (n_nodes, 3))

    def costs(units):  # (P, N x 3) -> (P,) costs, +inf infeasible
        return finite_or_inf(path_cost(decode_spherical(steps(units), scenario), scenario))

    def fitness(
        units, cost
    ):  # what the strategy ranks: the cost, or the offset smooth cost if infeasible
        smooth = jax.vmap(lambda path: smooth_cost(path, scenario))(
            decode_spherical(steps(units), scenario)
        )
        return jnp.where(
            jnp.isfinite(cost), cost, INFEASIBLE_FITNESS + jnp.minimum(smooth, INFEASIBLE_FITNESS)
        )

    def keep_best(best, units, cost):
        index = jnp.argmin(cost)
        better = cost[index] < best[1]
        return jnp.where(better, units[index], best[0]), jnp.where(better, cost[index], best[1])

    algorithm = algorithms[strategy](
        population_size=population, solution=jnp.zeros(dims, lower.dtype)
    )
    params = algorithm.default_params
    known = None
    if initial_path is not None:
        known_unit = (steps_in_box(initial_path, box).reshape(-1) - lower) / jnp.where(
            width > 0, width, 1.0
        )
        known_cost = compact_path_cost(initial_path, scenario)
        known = (jnp.clip(known_unit, 0.0, 1.0), jnp.isfinite(known_cost))
    init_key, loop_key = jax.random.split(key)
    best = (jnp.full((dims,), 0.5, lower.dtype), jnp.asarray(jnp.inf, lower.dtype))
    # P uniform draws (the known path as draw 0): a population-based strategy's first population,
    # a distribution-based one's first mean (the best draw; the cube's centre if none is feasible)
    draw_key, init_key = jax.random.split(init_key)
    units = jax.random.uniform(draw_key, (population, dims), lower.dtype)
    if known is not None:
        units = units.at[0].set(jnp.where(known[1], known[0], units[0]))
    first = costs(units)
    best = keep_best(best, units, first)
    if isinstance(algorithm, DistributionBasedAlgorithm):
        if hasattr(params, "std_init"):
            params = params.replace(std_init=std_init)
        state = algorithm.init(init_key, best[0], params)
    else:
        state = algorithm.init(init_key, units, fitness(units, first), params)

    def generation(carry, step_key):
        state, best = carry
        ask_key, tell_key = jax.random.split(step_key)
        units, state = algorithm.ask(ask_key, state, params)
        units = jnp.clip(units, 0.0, 1.0)
        cost = costs(units)
        state, _ = algorithm.tell(tell_key, units, fitness(units, cost), state, params)
        best = keep_best(best, units, cost)
        return (state, best), best[1]

    (state, (best_unit, best_cost)), history = jax.lax.scan(
        generation, (state, best), jax.random.split(loop_key, iterations)
    )
    omega = steps(best_unit)
    points = decode_spherical(omega, scenario)
    result = PlanResult(
        best_omega=omega,
        best_points=points,
        best_cost=best_cost,
        best_terms=compact_cost_terms(points, scenario),
        history=history,
        evaluations=jnp.int32(population * (iterations + 1)),
    )
    if initial_path is None:
        return result
    return prefer_known_path(
        result, initial_path, known_cost, compact_cost_terms(initial_path, scenario)
    )

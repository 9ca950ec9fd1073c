"""An evosax strategy's search started at a plan's best path, in the plan's own box."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..problem.compact_cost import compact_cost_terms
from ..problem.paths import SearchBox, decode_spherical
from ..problem.scenario import Scenario
from .evosax_planner import cube_costs, cube_steps, keep_best
from .result import PlanResult


def refine_strategy_names() -> tuple[str, ...]:
    """The distribution-based strategies of the installed evosax, sorted (CMA_ES, SNES, ...).

    Raises:
      ImportError: evosax is not installed (``pip install -e ".[evosax]"``).
    """
    from evosax.algorithms.distribution_based import distribution_based_algorithms

    return tuple(sorted(distribution_based_algorithms))


def refine_plan(
    key: jax.Array,
    scenario: Scenario,
    plan: PlanResult,
    box: SearchBox,
    *,
    strategy: str,
    population: int,
    generations: int,
    std_init: jax.Array | float,
    cost_kernel: str = "unrolled",
) -> PlanResult:
    """``plan`` refined by ``generations`` generations of an evosax distribution-based strategy.

    The strategy searches the unit cube mapped affinely onto ``box`` (as
    :func:`~spso_jax.optimizers.evosax_planner.evosax_plan` does), its mean starting at the
    plan's best steps and its spread at ``std_init``; infeasible candidates are ranked as there.
    The result is never worse than ``plan``: its best path is kept unless a candidate costs less.

    Args:
      key: PRNG key.
      scenario: the problem the plan was made for.
      plan: the plan to refine; its ``best_omega`` (N, 3) lies in ``box``.
      box: the (N, 3) spherical search box of the plan.
      strategy: a distribution-based strategy of ``evosax.algorithms`` (CMA_ES, Sep_CMA_ES,
        SNES, ...), static.
      population: candidates a generation, static.
      generations: G >= 1, static.
      std_init: () initial standard deviation, in units of the box.
      cost_kernel: ``"unrolled"`` or ``"compact"``, the candidates' cost kernel, static.

    Returns:
      A :class:`~spso_jax.PlanResult` with ``population x G`` more evaluations and G more
      history entries (the best cost after each generation).
    """
    from evosax.algorithms import algorithms

    lower, width = box.lower.reshape(-1), (box.upper - box.lower).reshape(-1)
    dtype = lower.dtype
    algorithm = algorithms[strategy](population_size=population, solution=jnp.zeros_like(lower))
    params = algorithm.default_params.replace(std_init=jnp.asarray(std_init, dtype))
    start = (plan.best_omega.reshape(-1) - lower) / jnp.where(width > 0, width, 1.0)
    start = jnp.clip(start, 0.0, 1.0)
    init_key, loop_key = jax.random.split(key)

    def generation(carry, generation_key):
        state, best = carry
        ask_key, tell_key = jax.random.split(generation_key)
        units, state = algorithm.ask(ask_key, state, params)
        units = jnp.clip(units, 0.0, 1.0)
        cost, fitness = cube_costs(units, box, scenario, cost_kernel)
        state, _ = algorithm.tell(tell_key, units, fitness, state, params)
        best = keep_best(best, units, cost)
        return (state, best), best[1]

    with jax.numpy_rank_promotion("allow"):  # evosax's own arithmetic broadcasts implicitly
        state = algorithm.init(init_key, start, params)
        best = (start, plan.best_cost.astype(dtype))
        (_, (unit, cost)), history = jax.lax.scan(
            generation, (state, best), jax.random.split(loop_key, generations)
        )
    improved = cost < plan.best_cost
    omega = jnp.where(improved, cube_steps(unit, box), plan.best_omega)
    points = jnp.where(improved, decode_spherical(omega, scenario), plan.best_points)
    return PlanResult(
        best_omega=omega,
        best_points=points,
        best_cost=jnp.where(improved, cost, plan.best_cost),
        best_terms=jnp.where(improved, compact_cost_terms(points, scenario), plan.best_terms),
        history=jnp.concatenate([plan.history, jnp.minimum(history, plan.history[-1])]),
        evaluations=(plan.evaluations + population * generations).astype(jnp.int32),
    )

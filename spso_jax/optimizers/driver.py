"""One driver for every optimiser: init, a scan of steps, and the result or a better warm start."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from ..problem.compact_cost import compact_cost_terms, compact_path_cost
from ..problem.cost import weighted_cost
from ..problem.paths import encode_spherical
from ..problem.scenario import Scenario
from .population import warm_start_path
from .result import PlanResult


class Algorithm(NamedTuple):
    """An optimiser as pure functions, arguments ordered ``(…, scenario, params, settings)``.

    Attributes:
      init: ``(key, scenario, params, settings, *, warm_start=None) -> state``; ``warm_start`` is
        None or an (N + 2, 3) known path that becomes one member of the first population.
      step: ``(state, scenario, params, settings, *inputs) -> state``, one iteration; ``inputs``
        are the driver's ``step_inputs`` of that iteration, if any.
      result: ``(state, scenario, params, settings, history) -> PlanResult``.
      best_cost: ``state -> ()`` the best cost so far, recorded after each step.
      init_iterations: iterations that ``init`` already performs (0, or 1 for the GA, whose init
        breeds and costs the first children).
    """

    init: Callable[..., Any]
    step: Callable[..., Any]
    result: Callable[..., PlanResult]
    best_cost: Callable[[Any], jax.Array]
    init_iterations: int = 0


def run_algorithm(
    algorithm: Algorithm,
    key: jax.Array,
    scenario: Scenario,
    params: Any,
    settings: Any,
    *,
    iterations: int,
    warm_start: jax.Array | None = None,
    step_inputs: Any = None,
    refine: Callable[[Any, Scenario], Any] | None = None,
    path_cost: Callable[[jax.Array, Scenario], jax.Array] = compact_path_cost,
) -> PlanResult:
    """A whole plan: ``init``, ``iterations`` in a ``lax.scan`` of ``step``, ``result``.

    Pure and jittable (``algorithm``, ``settings`` and ``iterations`` static); nothing is checked
    here: the optimisers' wrappers (:func:`~spso_jax.spso`, :func:`~spso_jax.ga`, ...) check
    their settings eagerly and call this inside their ``jit``.

    Args:
      algorithm: the optimiser's functions.
      key: PRNG key of the whole run.
      scenario: the problem.
      params: the optimiser's numeric coefficients (a pytree of traced leaves).
      settings: its static settings (hashable).
      iterations: T >= 1; the scan runs ``T - algorithm.init_iterations`` steps.
      warm_start: None, or (N + 2, 3) a known path: one member of the first population, and the
        result is never worse than it (its ends are the scenario's start and goal; it costs one
        more evaluation; ignored where its cost is not finite).
      step_inputs: None, or a pytree of arrays with a leading axis of the steps' count, scanned
        over and passed to each step (the swarm's inertia schedule).
      refine: None, or ``(state, scenario) -> state`` applied after the last step (the polish).
      path_cost: ``(path, scenario) -> ()`` the objective of one (N + 2, 3) path, as the
        members are costed: the warm start's, compared with the result's ``best_cost``.

    Returns:
      A :class:`~spso_jax.PlanResult`; ``history`` holds the best cost after each iteration.
    """
    state = algorithm.init(key, scenario, params, settings, warm_start=warm_start)

    def iterate(state, inputs):
        state = algorithm.step(state, scenario, params, settings, *inputs)
        return state, algorithm.best_cost(state)

    steps = iterations - algorithm.init_iterations
    if step_inputs is None:
        state, history = jax.lax.scan(lambda s, _: iterate(s, ()), state, None, length=steps)
    else:
        state, history = jax.lax.scan(lambda s, x: iterate(s, (x,)), state, step_inputs)
    if refine is not None:
        state = refine(state, scenario)
    result = algorithm.result(state, scenario, params, settings, history)
    if warm_start is None:
        return result
    return keep_better(result, warm_start, scenario, path_cost)


def checked_warm_start(warm_start, n_nodes: int) -> jax.Array | None:
    """A warm start as an array, its shape checked eagerly (None passes through).

    Raises:
      ValueError: ``warm_start`` is not (n_nodes + 2, 3).
    """
    if warm_start is None:
        return None
    warm_start = jnp.asarray(warm_start)
    if warm_start.shape != (n_nodes + 2, 3):
        raise ValueError(
            f"warm_start must have shape (n_nodes + 2, 3) = ({n_nodes + 2}, 3), "
            f"got {warm_start.shape}"
        )
    return warm_start


def keep_better(
    result: PlanResult,
    warm_start: jax.Array,
    scenario: Scenario,
    path_cost: Callable[[jax.Array, Scenario], jax.Array] = compact_path_cost,
) -> PlanResult:
    """``result``, or the warm start where that path costs less: a warm start never ends worse.

    Args:
      result: what the search found.
      warm_start: (N + 2, 3) the known path; its ends are replaced by the scenario's.
      scenario: the problem it is costed on (+inf or NaN: never preferred); the comparison
        counts as one more evaluation.
      path_cost: the objective of one path that ``result.best_cost`` is the value of.
    """
    path = warm_start_path(warm_start, scenario, result.best_points.dtype)
    cost = path_cost(path, scenario)
    better = cost < result.best_cost  # False for NaN
    finite_cost = jnp.where(jnp.isfinite(cost), cost, jnp.inf)
    return PlanResult(
        best_omega=jnp.where(
            better, encode_spherical(path).astype(result.best_omega.dtype), result.best_omega
        ),
        best_points=jnp.where(better, path, result.best_points),
        best_cost=jnp.where(better, cost, result.best_cost),
        best_terms=jnp.where(better, compact_cost_terms(path, scenario), result.best_terms),
        history=jnp.minimum(result.history, finite_cost),  # the warm start was there from the start
        evaluations=result.evaluations + 1,
    )


def recosted(plan: PlanResult, scenario: Scenario) -> PlanResult:
    """The plan with its cost and terms taken against ``scenario`` (+inf stays +inf): the cost
    of a plan that a search found by another objective (a wider danger band, a motion risk)."""
    terms = compact_cost_terms(plan.best_points, scenario)
    feasible = jnp.isfinite(plan.best_cost)
    return plan._replace(
        best_cost=jnp.where(feasible, weighted_cost(terms, scenario.weights), jnp.inf).astype(
            plan.best_cost.dtype
        ),
        best_terms=jnp.where(feasible, terms, plan.best_terms).astype(plan.best_terms.dtype),
    )

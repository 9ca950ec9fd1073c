"""Planners defined outside the package, for the leaderboard's custom-optimiser route."""

import jax
import jax.numpy as jnp

from spso_jax import PlanResult, cost_terms, decode_spherical, spherical_search_box
from spso_jax.problem.cost import weighted_cost


def random_search(key, scenario, *, n_nodes=10, population=50, iterations=10, warm_start=None):
    """Uniform draws in SPSO's box, P x (T + 1) of them, the best kept: a planner of one's own."""
    del warm_start
    box = spherical_search_box(scenario, n_nodes)
    draws = jax.random.uniform(key, (iterations + 1, population, n_nodes, 3))
    omegas = box.lower[None, None] + draws * (box.upper - box.lower)[None, None]
    points = jax.vmap(jax.vmap(lambda omega: decode_spherical(omega, scenario)))(omegas)
    terms = jax.vmap(lambda batch: cost_terms(batch, scenario))(points)
    costs = weighted_cost(terms, scenario.weights)
    best_per_round = jnp.min(costs, axis=1)
    flat = jnp.argmin(costs.reshape(-1))
    round_, member = flat // population, flat % population
    return PlanResult(
        best_omega=omegas[round_, member],
        best_points=points[round_, member],
        best_cost=costs.reshape(-1)[flat],
        best_terms=terms[round_, member],
        history=jax.lax.cummin(best_per_round)[1:],
        evaluations=jnp.int32(population * (iterations + 1)),
    )


def uncounted(key, scenario, *, n_nodes=10, population=50, iterations=10, warm_start=None):
    """A planner whose result has no evaluation count."""
    result = random_search(key, scenario, n_nodes=n_nodes, population=population, iterations=1)
    return {"best_cost": result.best_cost, "best_points": result.best_points}


not_a_planner = 42

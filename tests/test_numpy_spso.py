"""The NumPy baseline of benchmarks/numpy_spso.py against the JAX kernel and SPSO."""

import jax
import jax.numpy as jnp
import numpy as np
import numpy_spso  # benchmarks/numpy_spso.py, on pytest's `pythonpath` (pyproject.toml)
import pytest

from spso_jax import cost_terms, decode_spherical, paper_scenario, spherical_search_box

N_NODES = 8


def random_paths(scenario, count, seed):
    """Uniform spherical steps in the search box (NumPy draws), decoded by spso_jax."""
    box = spherical_search_box(scenario, N_NODES)
    lower, upper = np.asarray(box.lower), np.asarray(box.upper)
    omega = lower + np.random.default_rng(seed).random((count, N_NODES, 3)) * (upper - lower)
    omega = omega.astype(lower.dtype)
    return omega, np.asarray(decode_spherical(jnp.asarray(omega), scenario))


@pytest.mark.parametrize(
    "x64", [True, pytest.param(False, marks=pytest.mark.slow)], ids=["float64", "float32"]
)
def test_numpy_cost_equals_cost_terms(christmas, x64):
    with jax.enable_x64(x64):
        scenario = paper_scenario(christmas, "base")
        _, points = random_paths(scenario, 20_000, seed=1)
        ours = np.asarray(cost_terms(jnp.asarray(points), scenario))
    mine = numpy_spso.cost_terms_np(points.astype(np.float64), numpy_spso.from_scenario(scenario))
    assert mine.shape == (points.shape[0], 4)
    assert not np.isnan(mine).any()
    infinite = ~np.isfinite(ours)
    np.testing.assert_array_equal(~np.isfinite(mine), infinite)
    feasible = ~infinite.any(axis=1)
    assert feasible.sum() > 50, "too few feasible random paths to compare"
    if x64:
        np.testing.assert_allclose(mine[~infinite], ours[~infinite], rtol=1e-4)
    else:
        # float32: J4 of paths with near-zero segments (all of them infeasible here) is
        # ill-conditioned, an angle between vectors of a few float32 ulps; compare J4 where
        # the path is feasible, the other terms everywhere.
        for k in range(3):
            finite = ~infinite[:, k]
            np.testing.assert_allclose(mine[finite, k], ours[finite, k], rtol=1e-4)
        np.testing.assert_allclose(mine[feasible, 3], ours[feasible, 3], rtol=1e-4)


def test_numpy_cost_matches_weighted_cost(christmas):
    scenario = paper_scenario(christmas, "base")
    _, points = random_paths(scenario, 2_000, seed=2)
    np_scenario = numpy_spso.from_scenario(scenario)
    terms = numpy_spso.cost_terms_np(points, np_scenario)
    costs = numpy_spso.path_cost_np(points, np_scenario)
    feasible = np.isfinite(terms).all(axis=1)
    np.testing.assert_array_equal(np.isfinite(costs), feasible)
    np.testing.assert_allclose(
        costs[feasible], terms[feasible] @ np.asarray(scenario.weights), rtol=1e-6
    )


def test_numpy_decode_equals_decode_spherical(christmas):
    scenario = paper_scenario(christmas, "base")
    omega, points = random_paths(scenario, 1_000, seed=3)
    np_scenario = numpy_spso.from_scenario(scenario, dtype=omega.dtype)
    decoded = numpy_spso.decode_np(omega, np_scenario)
    assert decoded.shape == (1_000, N_NODES + 2, 3)
    np.testing.assert_allclose(decoded, points, rtol=1e-5, atol=1e-3)
    box = spherical_search_box(scenario, N_NODES)
    lower, upper = numpy_spso.spherical_box_np(np_scenario, N_NODES)
    np.testing.assert_allclose(lower, np.asarray(box.lower), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(upper, np.asarray(box.upper), rtol=1e-6, atol=1e-6)


def test_numpy_spso_improves_and_stays_in_bounds(christmas):
    np_scenario = numpy_spso.from_scenario(paper_scenario(christmas, "base"))
    runs, population, iterations = 3, 40, 15
    result = numpy_spso.spso_np(
        np.random.default_rng(0),
        np_scenario,
        N_NODES,
        population,
        iterations,
        runs=runs,
        update_groups=4,
    )
    assert result.history.shape == (runs, iterations)
    assert result.best_omega.shape == (runs, N_NODES, 3)
    assert np.isfinite(result.best_cost).all()
    assert (np.diff(result.history, axis=1) <= 0).all(), "best cost must never increase"
    np.testing.assert_array_equal(result.history[:, -1], result.best_cost)
    lower, upper = numpy_spso.spherical_box_np(np_scenario, N_NODES)
    assert ((result.best_omega >= lower) & (result.best_omega <= upper)).all()
    nodes = result.best_points[:, 1:-1]
    assert ((nodes >= np_scenario.lower) & (nodes <= np_scenario.upper)).all()
    # the reported best cost is the cost of the reported best path
    np.testing.assert_allclose(
        numpy_spso.path_cost_np(result.best_points, np_scenario), result.best_cost
    )
    assert (result.evaluations >= (iterations + 1) * population).all()
    assert (result.evaluations % population == 0).all()


def test_numpy_spso_rejects_bad_groups(christmas):
    np_scenario = numpy_spso.from_scenario(paper_scenario(christmas, "base"))
    with pytest.raises(ValueError, match="update_groups"):
        numpy_spso.spso_np(np.random.default_rng(0), np_scenario, N_NODES, 10, 2, update_groups=3)

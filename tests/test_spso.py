"""SPSO: invariants of a plan, jit/vmap behaviour, compile counts and the paper-map quality bar."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax import paper_scenario, path_cost, spso, synthetic_terrain, weighted_cost
from spso_jax import spso as spso_module_function
from spso_jax.spso import _spso

SMALL = dict(n_nodes=6, population=24, iterations=15)


@pytest.fixture(scope="module")
def scenario():
    return paper_scenario(synthetic_terrain(), "base")


def test_plan_invariants(scenario):
    result = spso(jax.random.key(0), scenario, **SMALL)
    history = np.asarray(result.history)
    assert history.shape == (SMALL["iterations"],)
    assert np.all(np.diff(history) <= 0), "best cost increased"
    assert float(result.best_cost) == history[-1]
    assert np.isfinite(float(result.best_cost))
    points = np.asarray(result.best_points)
    assert points.shape == (SMALL["n_nodes"] + 2, 3)
    np.testing.assert_allclose(points[0], scenario.start)
    np.testing.assert_allclose(points[-1], scenario.goal)
    lower, upper = np.asarray(scenario.lower), np.asarray(scenario.upper)
    assert np.all(points[1:-1] >= lower) and np.all(points[1:-1] <= upper)
    np.testing.assert_allclose(weighted_cost(result.best_terms, scenario.weights), result.best_cost, rtol=1e-5)
    np.testing.assert_allclose(path_cost(result.best_points, scenario), result.best_cost, rtol=1e-5)
    assert result.best_omega.shape == (SMALL["n_nodes"], 3)
    draws = int(result.evaluations) // SMALL["population"] - SMALL["iterations"]
    assert draws >= 1 and int(result.evaluations) == SMALL["population"] * (SMALL["iterations"] + draws)


def test_omega_stays_in_search_box(scenario):
    from spso_jax import spherical_search_box

    result = spso(jax.random.key(3), scenario, **SMALL)
    box = spherical_search_box(scenario, SMALL["n_nodes"])
    assert np.all(np.asarray(result.best_omega) >= np.asarray(box.lower) - 1e-6)
    assert np.all(np.asarray(result.best_omega) <= np.asarray(box.upper) + 1e-6)


def test_user_jit_with_static_shapes_matches_call(scenario):
    jitted = jax.jit(spso_module_function, static_argnames=("n_nodes", "population", "iterations"))
    ours = jitted(jax.random.key(5), scenario, **SMALL)
    plain = spso(jax.random.key(5), scenario, **SMALL)
    np.testing.assert_allclose(ours.best_cost, plain.best_cost, rtol=1e-6)
    np.testing.assert_allclose(ours.best_points, plain.best_points, rtol=1e-5)


def test_vmap_over_keys_member_equals_single_run(scenario):
    keys = jax.random.split(jax.random.key(11), 4)
    batched = jax.vmap(lambda k: spso(k, scenario, **SMALL))(keys)
    assert batched.best_cost.shape == (4,)
    for i in (0, 3):
        single = spso(keys[i], scenario, **SMALL)
        np.testing.assert_allclose(batched.best_cost[i], single.best_cost, rtol=1e-5)
        np.testing.assert_allclose(batched.best_points[i], single.best_points, rtol=1e-4, atol=1e-3)
        np.testing.assert_allclose(batched.history[i], single.history, rtol=1e-5)
    assert len(set(np.asarray(batched.best_cost).tolist())) > 1, "runs are not independent"


def test_vmap_over_weights_and_threats(scenario):
    key = jax.random.key(2)
    weights = jnp.asarray([[1.0, 5.0, 10.0, 1.0], [1.0, 500.0, 10.0, 1.0]])
    by_weights = jax.vmap(lambda w: spso(key, scenario._replace(weights=w), **SMALL))(weights)
    for i in range(2):
        single = spso(key, scenario._replace(weights=weights[i]), **SMALL)
        np.testing.assert_allclose(by_weights.best_cost[i], single.best_cost, rtol=1e-5)
    shifted = scenario.threats.at[:, 0].add(15.0)
    layouts = jnp.stack([scenario.threats, shifted])
    by_threats = jax.vmap(lambda t: spso(key, scenario._replace(threats=t), **SMALL))(layouts)
    single = spso(key, scenario._replace(threats=shifted), **SMALL)
    np.testing.assert_allclose(by_threats.best_cost[1], single.best_cost, rtol=1e-5)


def test_new_keys_weights_and_threats_do_not_retrace(scenario):
    spso(jax.random.key(0), scenario, **SMALL)
    compiled = _spso._cache_size()
    spso(jax.random.key(1), scenario._replace(weights=jnp.asarray([2.0, 50.0, 5.0, 3.0])), **SMALL)
    spso(jax.random.key(2), scenario._replace(threats=scenario.threats + 1.0), **SMALL, cognitive=1.2)
    spso(jax.random.key(3), paper_scenario(synthetic_terrain(seed=4), "safest"), **SMALL)
    assert _spso._cache_size() == compiled


def test_same_key_is_bitwise_reproducible(scenario):
    first = spso(jax.random.key(9), scenario, **SMALL)
    second = spso(jax.random.key(9), scenario, **SMALL)
    np.testing.assert_array_equal(first.best_points, second.best_points)
    np.testing.assert_array_equal(first.history, second.history)


def test_runs_under_x64(scenario):
    with jax.enable_x64(True):
        result = spso(jax.random.key(0), paper_scenario(synthetic_terrain(), "base"), **SMALL)
        assert result.best_points.dtype == jnp.float64
        assert np.isfinite(float(result.best_cost))
        assert np.all(np.diff(np.asarray(result.history)) <= 0)


def test_wholly_infeasible_start_is_redrawn_a_bounded_number_of_times(scenario):
    # a wall of threats around the start: every path collides, nothing becomes NaN
    walls = np.array([[scenario.start[0] + dx, scenario.start[1] + dy, 100.0, 40.0]
                      for dx in (-60, 0, 60) for dy in (-60, 0, 60) if dx or dy])
    trapped = scenario._replace(threats=jnp.asarray(walls, scenario.threats.dtype))
    result = spso(jax.random.key(0), trapped, **SMALL, max_init_draws=3)
    assert np.isinf(float(result.best_cost)) and not np.isnan(np.asarray(result.history)).any()
    assert int(result.evaluations) == SMALL["population"] * (SMALL["iterations"] + 3)


@pytest.mark.parametrize(
    "setting, value, message",
    [
        ("n_nodes", 0, "n_nodes must be >= 1"),
        ("population", 1, "population must be >= 2"),
        ("iterations", 0, "iterations must be >= 1"),
        ("inertia_damping", 1.5, "inertia_damping must be in (0, 1]"),
        ("velocity_fraction", 0.0, "velocity_fraction must be in (0, 1]"),
        ("cognitive", -1.0, "cognitive must be in [0, inf]"),
        ("azimuth_window", "north", "azimuth_window must be one of"),
    ],
)
def test_bad_settings_raise_before_tracing(scenario, setting, value, message):
    compiled = _spso._cache_size()
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        spso(jax.random.key(0), scenario, **{**SMALL, setting: value})
    assert _spso._cache_size() == compiled


def test_christmas_reference_weights_reach_the_reference_program(christmas):
    """10 seeds of the paper-size plan in one vmapped call: mean best cost <= 4800 (reference 4755)."""
    scenario = paper_scenario(christmas, "reference")
    keys = jax.random.split(jax.random.key(2026), 10)
    results = jax.vmap(lambda k: spso(k, scenario, n_nodes=10, population=500, iterations=200))(keys)
    costs = np.asarray(results.best_cost)
    assert np.isfinite(costs).all()
    assert costs.mean() <= 4800.0, costs

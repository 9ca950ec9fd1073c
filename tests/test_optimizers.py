"""Properties every optimiser of the registry shares: monotone history, bounds, batches, budgets."""

import importlib.util

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import SMALL

from spso_jax import OPTIMIZERS, path_cost, weighted_cost
from spso_jax.optimizers.ga import _ga_plan
from spso_jax.optimizers.registry import PAPER_OPTIMIZERS, get_optimizer
from spso_jax.optimizers.swarm_plan import _swarm_plan

COMPILED = {"spso": _swarm_plan, "pso": _swarm_plan, "ga": _ga_plan, "spso_plus": _swarm_plan}
if "evosax" in OPTIMIZERS:
    from spso_jax.optimizers.evosax_planner import _evosax_plan

    COMPILED["evosax"] = _evosax_plan


@pytest.fixture(scope="module")
def scenario(small_scenario):
    """The shared small scenario (conftest.py), so that the optimiser programs are reused."""
    return small_scenario


# evosax's planner (the optional extra, when installed) compiles programs of its own: slow tier
@pytest.fixture(
    scope="module",
    params=[
        pytest.param(name, marks=pytest.mark.slow) if name == "evosax" else name
        for name in sorted(OPTIMIZERS)
    ],
)
def name(request):
    """Each optimiser of the registry (evosax's in the slow tier)."""
    return request.param


def test_registry_names():
    assert set(PAPER_OPTIMIZERS) == {"spso", "pso", "ga"}
    assert set(OPTIMIZERS) - {"evosax"} == {*PAPER_OPTIMIZERS, "spso_plus"}
    assert ("evosax" in OPTIMIZERS) == (importlib.util.find_spec("evosax") is not None)
    assert all(get_optimizer(name) is OPTIMIZERS[name] for name in OPTIMIZERS)
    with pytest.raises(ValueError, match="optimizer must be one of"):
        get_optimizer("sppso")


def test_every_optimiser_has_the_registry_signature(small_scenario):
    import inspect

    for name, optimizer in OPTIMIZERS.items():
        parameters = inspect.signature(optimizer).parameters
        assert list(parameters)[:2] == ["key", "scenario"], name
        assert {"n_nodes", "population", "iterations", "warm_start"} <= set(parameters), name
        assert all(
            p.kind in (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.VAR_KEYWORD)
            for p in list(parameters.values())[2:]
        ), name
        with pytest.raises(ValueError, match=f"no_such_setting is not a setting of {name}"):
            optimizer(jax.random.key(0), small_scenario, no_such_setting=1.0)


def test_history_bounds_and_consistency(scenario, name):
    result = OPTIMIZERS[name](jax.random.key(0), scenario, **SMALL)
    history = np.asarray(result.history)
    assert history.shape == (SMALL["iterations"],)
    assert np.all(np.diff(history) <= 0), "best cost increased"
    assert float(result.best_cost) == history[-1] and np.isfinite(history[-1])
    points = np.asarray(result.best_points)
    assert points.shape == (SMALL["n_nodes"] + 2, 3)
    np.testing.assert_allclose(points[[0, -1]], np.stack([scenario.start, scenario.goal]))
    assert np.all(points[1:-1] >= np.asarray(scenario.lower)) and np.all(
        points[1:-1] <= np.asarray(scenario.upper)
    )
    np.testing.assert_allclose(path_cost(result.best_points, scenario), result.best_cost, rtol=1e-5)
    np.testing.assert_allclose(
        weighted_cost(result.best_terms, scenario.weights), result.best_cost, rtol=1e-5
    )
    assert result.best_omega.shape == (SMALL["n_nodes"], 3)


def test_equal_settings_give_equal_budgets(scenario):  # (evosax's: test_evosax.py)
    budgets = {
        n: int(OPTIMIZERS[n](jax.random.key(1), scenario, **SMALL).evaluations)
        for n in PAPER_OPTIMIZERS
    }
    assert set(budgets.values()) == {SMALL["population"] * (SMALL["iterations"] + 1)}, budgets


# a batched program per optimiser: SPSO's in the fast tier, the other two in the slow one
@pytest.mark.parametrize(
    "name",
    [
        "spso",
        pytest.param("pso", marks=pytest.mark.slow),
        pytest.param("ga", marks=pytest.mark.slow),
    ],
)
def test_a_batch_over_keys_weights_and_threats_equals_its_single_runs(scenario, name):
    optimizer = OPTIMIZERS[name]
    keys = jax.random.split(jax.random.key(4), 4)
    keys = keys.at[3].set(keys[0])  # member 3: member 0's key, other threats
    weights = jnp.asarray(
        [
            [1.0, 5.0, 10.0, 1.0],
            [1.0, 5.0, 10.0, 1.0],
            [2.0, 500.0, 10.0, 1.0],
            [1.0, 5.0, 10.0, 1.0],
        ]
    )
    shifted = scenario.threats.at[:, 1].add(-25.0)
    threats = jnp.stack([scenario.threats] * 3 + [shifted])
    batched = jax.vmap(
        lambda k, w, t: optimizer(k, scenario._replace(weights=w, threats=t), **SMALL)
    )(keys, weights, threats)
    assert float(batched.best_cost[0]) != float(batched.best_cost[1]), "runs are not independent"
    for member in range(4):
        single = optimizer(
            keys[member],
            scenario._replace(weights=weights[member], threats=threats[member]),
            **SMALL,
        )
        np.testing.assert_allclose(batched.best_cost[member], single.best_cost, rtol=1e-5)
        np.testing.assert_allclose(batched.history[member], single.history, rtol=1e-5)
        np.testing.assert_allclose(
            batched.best_points[member], single.best_points, rtol=1e-4, atol=1e-3
        )


def test_new_keys_weights_and_threats_do_not_retrace(scenario, name):
    optimizer, compiled = OPTIMIZERS[name], COMPILED[name]
    optimizer(jax.random.key(0), scenario, **SMALL)
    count = compiled._cache_size()
    optimizer(
        jax.random.key(1), scenario._replace(weights=jnp.asarray([2.0, 50.0, 5.0, 3.0])), **SMALL
    )
    optimizer(jax.random.key(2), scenario._replace(threats=scenario.threats + 1.0), **SMALL)
    assert compiled._cache_size() == count


def test_another_key_gives_another_run(scenario, name):
    # (the same key in a batch and alone gives the same run: the batch test above)
    first = OPTIMIZERS[name](jax.random.key(9), scenario, **SMALL)
    other = OPTIMIZERS[name](jax.random.key(10), scenario, **SMALL)
    assert not np.array_equal(np.asarray(other.history), np.asarray(first.history))
    assert not np.array_equal(np.asarray(other.best_points), np.asarray(first.best_points))


@pytest.mark.parametrize("setting, value", [("population", 1), ("iterations", 0), ("n_nodes", 0)])
def test_shared_settings_are_checked(scenario, name, setting, value):
    with pytest.raises(ValueError, match=f"{setting} must be >= "):
        OPTIMIZERS[name](jax.random.key(0), scenario, **{**SMALL, setting: value})

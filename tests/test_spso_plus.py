"""SPSO+: SPSO's budget split among searches, swarms and a refinement (registry properties:
test_optimizers.py)."""

import jax
import numpy as np
import pytest
from conftest import SMALL

from spso_jax import OPTIMIZERS, path_cost, spherical_search_box, spso
from spso_jax.optimizers.evosax_planner import cube_costs
from spso_jax.optimizers.options import resolve
from spso_jax.optimizers.refine import refine_plan
from spso_jax.optimizers.spso_plus import _feasible_window


@pytest.fixture(scope="module")
def scenario(small_scenario):
    return small_scenario


def test_one_search_of_one_swarm_is_spso_bitwise(scenario):
    ours = OPTIMIZERS["spso_plus"](
        jax.random.key(5), scenario, swarms=1, first_window=None, **SMALL
    )
    theirs = spso(jax.random.key(5), scenario, **SMALL)
    for field in ("best_cost", "best_points", "history", "evaluations"):
        np.testing.assert_array_equal(getattr(ours, field), getattr(theirs, field))


@pytest.mark.parametrize(
    "first_window, swarms, refine, extra",
    [
        (None, 4, 0, 0),
        (0.5, 1, 0, 1),
        pytest.param(None, 1, 3, 0, marks=pytest.mark.slow),  # fast: the refinement's own test
        pytest.param(0.5, 2, 0, 2, marks=pytest.mark.slow),
        pytest.param(0.5, 1, 3, 1, marks=pytest.mark.slow),
    ],
)  # two parts at once: slow tier (each part alone runs in the fast one)
def test_the_searches_spend_spsos_budget_and_keep_the_best(
    scenario, first_window, swarms, refine, extra
):
    parts = dict(first_window=first_window, swarms=swarms, refine_generations=refine)
    plus = OPTIMIZERS["spso_plus"](jax.random.key(2), scenario, **parts, **SMALL)
    alone = spso(jax.random.key(2), scenario, **SMALL)
    budget = SMALL["population"] * (SMALL["iterations"] + 1)
    # the second search's warm start: one evaluation for each of its swarms
    assert int(alone.evaluations) == budget and int(plus.evaluations) == budget + extra
    assert plus.history.shape == (SMALL["iterations"],)
    assert np.all(np.diff(np.asarray(plus.history)) <= 0)
    # the best swarm's plan: its cost is the history's last value and the path's cost
    assert float(plus.best_cost) == float(plus.history[-1])
    np.testing.assert_allclose(path_cost(plus.best_points, scenario), plus.best_cost, rtol=1e-5)


def test_a_warm_start_is_never_lost(scenario):
    warm = spso(jax.random.key(7), scenario, **SMALL)
    plus = OPTIMIZERS["spso_plus"](
        jax.random.key(8), scenario, warm_start=warm.best_points, **{**SMALL, "iterations": 1}
    )
    assert float(plus.best_cost) <= float(path_cost(warm.best_points, scenario)) * (1 + 1e-6)


@pytest.mark.parametrize("swarms", [0, 3, 20])
def test_swarms_must_split_the_population(scenario, swarms):
    # 20 particles: 0 is below the range, 3 does not divide 20, 20 leaves swarms of 1
    with pytest.raises(ValueError, match="swarms"):
        OPTIMIZERS["spso_plus"](jax.random.key(0), scenario, swarms=swarms, **SMALL)


@pytest.mark.parametrize(
    "strategy", ["Sep_CMA_ES", pytest.param("CMA_ES", marks=pytest.mark.slow)]
)  # the default in the fast tier
def test_a_refinement_spends_its_generations_and_never_loses_the_plan(scenario, strategy):
    plan = spso(jax.random.key(3), scenario, **SMALL)
    box = spherical_search_box(scenario, SMALL["n_nodes"])
    population, generations = SMALL["population"], 4
    sizes = dict(population=population, generations=generations)
    refined = refine_plan(
        jax.random.key(4), scenario, plan, box, strategy=strategy, std_init=0.05, **sizes
    )
    assert int(refined.evaluations) == int(plan.evaluations) + population * generations
    assert refined.history.shape == (SMALL["iterations"] + generations,)
    assert np.all(np.diff(np.asarray(refined.history)) <= 0)
    assert float(refined.best_cost) == float(refined.history[-1]) <= float(plan.best_cost)
    np.testing.assert_allclose(
        path_cost(refined.best_points, scenario), refined.best_cost, rtol=1e-5
    )
    # a spread too small to move the best path off its steps keeps the plan as it was
    kept = refine_plan(
        jax.random.key(4), scenario, plan, box, strategy=strategy, std_init=1e-12, **sizes
    )
    assert float(kept.best_cost) >= float(plan.best_cost) * (1 - 1e-6)


def test_a_refinement_is_checked_before_any_work(scenario):
    with pytest.raises(ValueError, match="refine_generations must be below iterations"):
        OPTIMIZERS["spso_plus"](jax.random.key(0), scenario, refine_generations=12, **SMALL)
    with pytest.raises(ValueError, match="refine_strategy must be one of .*CMA_ES"):
        OPTIMIZERS["spso_plus"](
            jax.random.key(0), scenario, refine_generations=2, refine_strategy="PSO", **SMALL
        )


@pytest.mark.slow  # two more plans and a costing program
def test_a_danger_margin_searches_a_wider_band_and_costs_the_true_one(scenario):
    margin = 40.0
    plus = OPTIMIZERS["spso_plus"](jax.random.key(3), scenario, danger_margin=margin, **SMALL)
    wider = scenario._replace(danger_distance=scenario.danger_distance + margin)
    searched = OPTIMIZERS["spso_plus"](jax.random.key(3), wider, **SMALL)
    # the same search, on the wider band
    np.testing.assert_array_equal(plus.best_points, searched.best_points)
    np.testing.assert_array_equal(plus.history, searched.history)
    # its plan costed at the true band, which a wider band never undercuts
    np.testing.assert_allclose(path_cost(plus.best_points, scenario), plus.best_cost, rtol=1e-5)
    assert float(plus.best_cost) <= float(searched.best_cost)


@pytest.mark.slow  # two more plans (the fast tier covers the two searches above)
def test_a_fresh_second_search_keeps_the_cheaper_of_two(scenario):
    seeded = OPTIMIZERS["spso_plus"](jax.random.key(4), scenario, **SMALL)
    fresh = OPTIMIZERS["spso_plus"](jax.random.key(4), scenario, second_search="fresh", **SMALL)
    first = SMALL["iterations"] // 2 + 1  # the first search's history, the same in both
    np.testing.assert_array_equal(fresh.history[:first], seeded.history[:first])
    # no warm start of the second search: exactly SPSO's budget
    assert int(fresh.evaluations) == SMALL["population"] * (SMALL["iterations"] + 1)
    assert float(fresh.best_cost) <= float(fresh.history[first - 1])
    assert float(fresh.best_cost) == float(fresh.history[-1])
    np.testing.assert_allclose(path_cost(fresh.best_points, scenario), fresh.best_cost, rtol=1e-5)


@pytest.fixture(scope="module")
def blocked(small_scenario):
    """A threat across the straight line from start to goal, which no path within 0.05 rad of
    the goal's bearing passes."""
    return small_scenario._replace(
        threats=small_scenario.threats[:1].at[0].set(jax.numpy.array([500.0, 450.0, 150.0, 120.0]))
    )


@pytest.mark.slow  # a drawing program of its own
def test_the_first_window_widens_until_a_draw_is_feasible(scenario, blocked):
    settings = resolve("spso", {})
    sizes = dict(n_nodes=SMALL["n_nodes"], population=64)
    usual = settings["angle_range"]
    *open_windows, open_draws = _feasible_window(
        jax.random.key(1), scenario, sizes, settings, 0.05, 0.1
    )
    np.testing.assert_allclose(open_windows, 0.05, rtol=1e-6)
    assert int(open_draws) == 1
    elevation, azimuth, draws = _feasible_window(
        jax.random.key(1), blocked, sizes, settings, 0.05, 0.1
    )
    assert 2 <= int(draws) and 0.05 < float(azimuth) <= usual
    assert float(azimuth) == pytest.approx(min(0.05 + 0.1 * (int(draws) - 1), usual), rel=1e-6)
    assert float(elevation) == float(azimuth)
    # a wider azimuth window (a fallback search's) widens on alone past the elevation's
    wide = {**settings, "azimuth_range": 3.0}
    elevation, azimuth, _ = _feasible_window(jax.random.key(1), blocked, sizes, wide, 0.05, 10.0)
    assert float(elevation) == pytest.approx(usual) and float(azimuth) == pytest.approx(3.0)
    # the search's own draws there find a feasible path, where the narrow window finds none
    box = spherical_search_box(blocked, sizes["n_nodes"], angle_range=0.05)
    units = jax.random.uniform(jax.random.key(2), (256, 3 * sizes["n_nodes"]))
    assert not np.any(np.isfinite(cube_costs(units, box, blocked)[0]))


@pytest.mark.slow  # a plan of its own program
def test_a_widened_first_window_counts_its_draws(blocked):
    sizes = dict(n_nodes=SMALL["n_nodes"], population=SMALL["population"])
    key = jax.random.key(6)
    plus = OPTIMIZERS["spso_plus"](key, blocked, first_window=0.05, first_window_step=0.1, **SMALL)
    *_, draws = _feasible_window(
        jax.random.fold_in(key, 3), blocked, sizes, resolve("spso", {}), 0.05, 0.1
    )
    budget = SMALL["population"] * (SMALL["iterations"] + 1)
    assert int(plus.evaluations) == budget + 1 + int(draws) * SMALL["population"]
    assert np.isfinite(float(plus.best_cost))
    np.testing.assert_allclose(path_cost(plus.best_points, blocked), plus.best_cost, rtol=1e-5)

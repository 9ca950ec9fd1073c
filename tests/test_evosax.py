"""evosax's strategies as planners: SPSO's box, cost and budget; registered, flown, on the CLI."""

import jax
import numpy as np
import pytest

from spso_jax import OPTIMIZERS, christmas_terrain, paper_scenario, path_cost, plan_dynamic
from spso_jax.optimizers.evosax_planner import evosax_plan, evosax_plan_any, strategy_names

BUDGET = dict(n_nodes=8, population=60, iterations=40)


def test_registered_and_checked_before_work(
    small_scenario,
):  # (evosax itself is imported in the slow tier only)
    assert OPTIMIZERS["evosax"] is evosax_plan
    with pytest.raises(ValueError, match=r"std_init must be in \(0, inf\]"):
        evosax_plan(jax.random.key(0), small_scenario, std_init=0.0)
    with pytest.raises(ValueError, match=r"azimuth_range must be in \(0, 3.14159\]"):
        evosax_plan(jax.random.key(0), small_scenario, azimuth_range=4.0)


@pytest.mark.slow  # imports evosax (seconds)
def test_strategies_are_evosaxs_and_an_unknown_one_is_refused(small_scenario):
    assert {"CMA_ES", "DifferentialEvolution", "PSO", "SNES"} <= set(strategy_names())
    with pytest.raises(ValueError, match="strategy must be one of"):
        evosax_plan(jax.random.key(0), small_scenario, strategy="NO_SUCH_ES")


@pytest.fixture(scope="module")
def christmas():
    """The base case on the paper's packaged map."""
    return paper_scenario(christmas_terrain(), "base")


@pytest.mark.slow  # a program per strategy
@pytest.mark.parametrize("strategy", ["CMA_ES", "DifferentialEvolution", "SNES"])
def test_a_strategy_plans_a_feasible_path_on_the_paper_map_at_spsos_budget(christmas, strategy):
    result = evosax_plan(jax.random.key(0), christmas, strategy=strategy, **BUDGET)
    assert np.isfinite(float(result.best_cost))
    np.testing.assert_allclose(
        path_cost(result.best_points, christmas), result.best_cost, rtol=1e-5
    )
    assert int(result.evaluations) == BUDGET["population"] * (BUDGET["iterations"] + 1)
    history = np.asarray(result.history)
    # the best so far: +inf until a feasible path is found, then never rising
    assert history.shape == (BUDGET["iterations"],) and np.array_equal(
        np.minimum.accumulate(history), history
    )
    assert history[-1] == float(result.best_cost)
    # a warm start from that path never ends worse
    warm = evosax_plan(
        jax.random.key(1), christmas, strategy=strategy, warm_start=result.best_points, **BUDGET
    )
    assert float(warm.best_cost) <= float(result.best_cost) * (1 + 1e-5)


@pytest.mark.slow  # a flight program of its own
def test_plan_dynamic_flies_an_evosax_strategy(small_scenario):
    flight = jax.jit(
        lambda key: plan_dynamic(
            key,
            small_scenario,
            optimizer="evosax",
            population=10,
            iterations=3,
            n_waypoints=5,
            strategy="SNES",
        )
    )(jax.random.key(0))
    assert np.isfinite(np.asarray(flight.checkpoint_costs)).all() and int(flight.collisions) == 0
    np.testing.assert_array_equal(flight.waypoints[-1], small_scenario.goal)
    for k in range(3):  # each checkpoint's plan is the flown way-points, then its own nodes
        np.testing.assert_array_equal(flight.plans[k, : k + 2], flight.waypoints[: k + 2])


@pytest.mark.slow  # a plan program of its own
def test_the_command_line_plans_with_a_named_strategy(tmp_path, monkeypatch):
    from cli_runner import in_process

    from spso_jax.app.results_file import read_results

    done = in_process(
        monkeypatch,
        "experiment=plan",
        "algorithm=evosax",
        "algorithm.settings.strategy=SNES",
        "population=8",
        "iterations=2",
        "n_nodes=3",
        "runs=2",
        "plots=false",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    document = read_results(tmp_path / "results.json")
    assert [run["algorithm"] for run in document["runs"]] == ["evosax", "evosax"]
    assert document["config"]["algorithm"]["settings"]["strategy"] == "SNES"
    assert document["timing"]["evaluations"] == 2 * 8 * (2 + 1)  # two plans at SPSO's budget


@pytest.mark.slow  # one program of every default strategy
def test_one_program_of_several_strategies_plans_as_each_strategy_alone(christmas):
    strategies = ("CMA_ES", "DifferentialEvolution", "SNES")
    # short: the two programs round differently, and a strategy's search amplifies the difference
    budget = dict(n_nodes=8, population=40, iterations=4)
    plan = jax.jit(
        lambda key, index: evosax_plan_any(
            key, christmas, strategies=strategies, strategy_index=index, **budget
        )
    )
    for index, strategy in enumerate(strategies):
        alone = evosax_plan(jax.random.key(3), christmas, strategy=strategy, **budget)
        mine = plan(jax.random.key(3), index)
        np.testing.assert_allclose(mine.history, alone.history, rtol=1e-4, err_msg=strategy)
        assert int(mine.evaluations) == int(alone.evaluations)
    assert plan._cache_size() == 1
    with pytest.raises(ValueError, match="strategy is chosen by strategy_index"):
        evosax_plan_any(
            jax.random.key(0), christmas, strategies=strategies, strategy_index=0, strategy="SNES"
        )

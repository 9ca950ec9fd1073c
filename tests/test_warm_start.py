"""Warm starts: a known path in the initial population, and a result never worse than that path."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax import OPTIMIZERS, paper_scenario, path_cost, spherical_search_box, synthetic_terrain
from spso_jax.problem.paths import decode_spherical, encode_spherical, steps_in_box

BUDGET = dict(n_nodes=4, population=10, iterations=2)
NOMINAL = BUDGET["population"] * (BUDGET["iterations"] + 1)  # evaluations without redraws


@pytest.fixture(scope="module")
def scenario():
    return paper_scenario(synthetic_terrain(), "base")


# A program pair (cold and warm) per optimiser, so these run in the slow tier; the fast tier's
# flights warm-start every re-plan (test_dynamic.py).
WARM_STARTED = [
    pytest.param(name, marks=pytest.mark.slow) for name in sorted(OPTIMIZERS)
]  # evosax's too, if installed


@pytest.fixture(scope="module")
def good_path(scenario):
    """A feasible path better than a typical run of the warm-started budget: the best of 16 SPSO
    runs of that budget, with keys the tests below do not use."""
    runs = [
        OPTIMIZERS["spso"](key, scenario, **BUDGET)
        for key in jax.random.split(jax.random.key(0), 16)
    ]
    best = min(runs, key=lambda run: float(run.best_cost))
    assert np.isfinite(float(best.best_cost))
    return best.best_points


@pytest.mark.parametrize("name", WARM_STARTED)
def test_a_warm_start_never_ends_worse_than_its_path(scenario, good_path, name):
    known = float(path_cost(good_path, scenario))
    for seed in range(3):
        cold = OPTIMIZERS[name](jax.random.key(seed + 10), scenario, **BUDGET)
        warm = OPTIMIZERS[name](jax.random.key(seed + 10), scenario, warm_start=good_path, **BUDGET)
        assert float(warm.best_cost) <= known
        assert float(warm.history[0]) <= known  # the known path is there from the first iteration
        np.testing.assert_allclose(path_cost(warm.best_points, scenario), warm.best_cost, rtol=1e-5)
        assert float(cold.best_cost) > known  # the known path is a better one than a cold run finds
        # a feasible known particle: no redraw, the budget's evaluations and the known path's
        assert int(warm.evaluations) == NOMINAL + 1


@pytest.mark.parametrize("name", WARM_STARTED)
def test_a_warm_start_costs_one_evaluation_more(small_scenario, good_path, name):
    # two threats: the cold runs' uniform draws are feasible too, so both draw once
    assert np.isfinite(float(path_cost(good_path, small_scenario)))
    for seed in range(3):
        cold = OPTIMIZERS[name](jax.random.key(seed + 10), small_scenario, **BUDGET)
        warm = OPTIMIZERS[name](
            jax.random.key(seed + 10), small_scenario, warm_start=good_path, **BUDGET
        )
        assert int(cold.evaluations) == NOMINAL  # no redraw: like is compared with like below
        assert int(warm.evaluations) == int(cold.evaluations) + 1


@pytest.mark.parametrize("name", WARM_STARTED)
def test_an_infeasible_warm_path_is_ignored(scenario, name):
    through_a_threat = jnp.asarray(
        [
            [200.0, 100.0, 150.0],
            [400.0, 500.0, 150.0],
            [400.0, 500.0, 150.0],
            [400.0, 500.0, 150.0],
            [400.0, 500.0, 150.0],
            [800.0, 800.0, 150.0],
        ]
    )
    assert np.isinf(float(path_cost(through_a_threat, scenario)))
    cold = OPTIMIZERS[name](jax.random.key(3), scenario, **BUDGET)
    warm = OPTIMIZERS[name](jax.random.key(3), scenario, warm_start=through_a_threat, **BUDGET)
    np.testing.assert_array_equal(warm.best_cost, cold.best_cost)  # the same search, bitwise


def test_steps_in_box_reencode_a_path_of_the_box_exactly(scenario):
    box = spherical_search_box(scenario, 4)
    omega = jax.random.uniform(jax.random.key(1), (4, 3), minval=box.lower, maxval=box.upper)
    path = decode_spherical(omega, scenario)
    again = steps_in_box(path, box)
    assert np.all(np.asarray(again) >= np.asarray(box.lower) - 1e-6)
    assert np.all(np.asarray(again) <= np.asarray(box.upper) + 1e-6)
    np.testing.assert_allclose(decode_spherical(again, scenario), path, atol=2e-3)


def test_encode_spherical_inverts_decoding_inside_the_bounds(scenario):
    # steps drawn in the box decode (with clamps) to nodes inside the bounds; encoding those
    # nodes and decoding again gives the same path, and the steps between them
    box = spherical_search_box(scenario, 4)
    omega = jax.random.uniform(jax.random.key(2), (32, 4, 3), minval=box.lower, maxval=box.upper)
    paths = decode_spherical(omega, scenario)
    steps = encode_spherical(paths)
    assert steps.shape == (32, 4, 3)
    np.testing.assert_allclose(decode_spherical(steps, scenario), paths, atol=2e-3)
    lengths = np.linalg.norm(np.diff(np.asarray(paths)[:, :-1], axis=1), axis=-1)
    np.testing.assert_allclose(steps[..., 0], lengths, rtol=1e-5, atol=1e-3)


def test_steps_in_box_take_the_azimuth_on_the_windows_branch():
    # heading south, the window straddles +-180 degrees: a step's atan2 of +174 degrees is -186
    # in it
    south = paper_scenario(
        synthetic_terrain(), start=(500.0, 800.0, 150.0), goal=(490.0, 100.0, 150.0)
    )
    box = spherical_search_box(south, 1)
    path = jnp.asarray([[500.0, 800.0, 150.0], [510.0, 700.0, 150.0], [490.0, 100.0, 150.0]])
    steps = steps_in_box(path, box)
    np.testing.assert_allclose(steps[0, 2], np.arctan2(10.0, -100.0) - 2 * np.pi, rtol=1e-6)
    np.testing.assert_allclose(decode_spherical(steps, south), path, atol=1e-3)


def test_a_warm_path_of_the_wrong_shape_is_refused(scenario):
    six_points = jnp.linspace(scenario.start, scenario.goal, 6)  # a path of 4 free nodes
    with pytest.raises(
        ValueError, match=r"warm_start must have shape \(n_nodes \+ 2, 3\) = \(8, 3\)"
    ):
        OPTIMIZERS["spso"](
            jax.random.key(0),
            scenario,
            n_nodes=6,
            population=10,
            iterations=2,
            warm_start=six_points,
        )

"""Scenario construction, its one tree structure, the paper's cases and the value checks.

The checks run eagerly and, under jit, through checkify.
"""

import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.experimental import checkify

from spso_jax import (
    WEIGHT_CASES,
    Scenario,
    checkify_scenario,
    make_scenario,
    paper_scenario,
    path_cost,
    synthetic_terrain,
    validate_scenario,
)
from spso_jax.problem.scenario import PAPER_THREATS


@pytest.fixture(scope="module")
def terrain():
    """The synthetic map."""
    return synthetic_terrain()


def test_paper_cases(terrain):
    assert set(WEIGHT_CASES) == {"base", "safer", "shorter", "safest", "reference"}
    for case, weights in WEIGHT_CASES.items():
        scenario = paper_scenario(terrain, case)
        np.testing.assert_array_equal(scenario.weights, weights)
    scenario = paper_scenario(terrain)
    np.testing.assert_array_equal(scenario.weights, [1, 5, 10, 1])
    np.testing.assert_array_equal(scenario.threats, PAPER_THREATS)
    np.testing.assert_array_equal(scenario.lower, [1, 1, 100])
    np.testing.assert_array_equal(scenario.upper, [1045, 879, 200])
    assert scenario.threats.dtype == jnp.float32


def test_overrides_and_no_threats(terrain):
    scenario = paper_scenario(
        terrain, "safer", start=(10, 20, 120), goal=(900, 700, 130), threats=np.zeros((0, 4))
    )
    assert scenario.threats.shape == (0, 4)
    np.testing.assert_array_equal(scenario.start, [10, 20, 120])
    np.testing.assert_array_equal(
        paper_scenario(terrain, weights=(2, 2, 2, 2)).weights, [2, 2, 2, 2]
    )


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(case="bold"), "case must be one of base, safer, shorter, safest, reference"),
        (dict(start=(0, 100, 150)), r"start x must be in \[1, 1045\], got 0"),
        (dict(goal=(800, 900, 150)), r"goal y must be in \[1, 879\], got 900"),
        (dict(start=(400, 480, 150)), "start .* inside threat 1's collision zone"),
        (dict(weights=(1, -5, 10, 1)), "weights must be 4 finite values >= 0"),
        (dict(threats=[(500, 500, 100, 0)]), "threat 1 radius R must be > 0, got 0"),
        (dict(threats=[(500, 500, 100)]), r"threats must have shape \(K, 4\)"),
    ],
)
def test_bad_values_name_the_setting(terrain, kwargs, message):
    with pytest.raises(ValueError, match=message):
        paper_scenario(terrain, **kwargs)


def test_altitude_limits_must_be_ordered(terrain):
    with pytest.raises(ValueError, match="zmin < zmax, got zmin=200, zmax=100"):
        make_scenario(terrain, (200, 100, 150), (800, 800, 150), altitude=(200, 100))


def _routes(terrain):
    """The scenario of the paper built by every public route."""
    made = paper_scenario(terrain)
    return {
        "paper_scenario": made,
        "make_scenario": make_scenario(terrain, made.start, made.goal, PAPER_THREATS),
        "Scenario defaults": Scenario(*made[:9]),
        "Scenario python values": Scenario(*made[:9], pinned_nodes=2, threat_velocities=None),
        "_replace pinned": made._replace(pinned_nodes=3),
        "_replace standing": made._replace(threat_velocities=None),
        "_replace threats": made._replace(threats=made.threats[::-1]),
        "jit round trip": jax.jit(lambda scenario: scenario)(made),
    }


def test_every_route_builds_one_structure_and_one_trace(terrain):
    routes = _routes(terrain)
    reference = routes["paper_scenario"]

    def signature(scenario):
        return [(np.shape(leaf), jnp.result_type(leaf)) for leaf in jax.tree.leaves(scenario)]

    for name, scenario in routes.items():
        assert jax.tree.structure(scenario) == jax.tree.structure(reference), name
        assert signature(scenario) == signature(reference), name
    assert reference.pinned_nodes.dtype == jnp.int32 and reference.threat_velocities.shape == (0, 2)
    traces = []

    @jax.jit
    def costed(scenario):
        traces.append(1)
        return path_cost(jnp.stack([scenario.start, scenario.goal]), scenario)

    costs = [float(costed(scenario)) for scenario in routes.values()]
    assert len(traces) == 1
    assert costs[0] == costs[1] == costs[2] == costs[-1]


def test_stacked_scenarios_vmap_along_every_leaf(terrain):
    first, second = (
        paper_scenario(terrain, "base"),
        paper_scenario(terrain, "safer", start=(150, 100, 150)),
    )
    stacked = jax.tree.map(lambda *leaves: jnp.stack(leaves), first, second)

    def path(scenario):
        return jnp.stack([scenario.start, jnp.asarray([500.0, 300.0, 150.0]), scenario.goal])

    batched = jax.vmap(lambda scenario: path_cost(path(scenario), scenario))(stacked)
    np.testing.assert_array_equal(
        batched, [path_cost(path(first), first), path_cost(path(second), second)]
    )


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(weights=jnp.asarray([1.0, -5.0, 10.0, 1.0])), "weights must be 4 finite values >= 0"),
        (
            dict(start=jnp.asarray([400.0, 480.0, 150.0])),
            "start .* inside threat 1's collision zone",
        ),
        (dict(lower=jnp.asarray([1.0, 1.0, 300.0])), "zmin < zmax, got zmin=300, zmax=200"),
    ],
)
def test_checkify_catches_bad_values_under_jit(terrain, change, message):
    scenario = paper_scenario(terrain)
    with pytest.raises(ValueError, match=message):  # the eager check says the same
        validate_scenario(scenario._replace(**change))

    @jax.jit
    def checked_cost(scenario):
        checkify_scenario(scenario)
        return path_cost(jnp.stack([scenario.start, scenario.goal]), scenario)

    checked = checkify.checkify(checked_cost)
    error, _ = checked(scenario)
    assert error.get() is None
    error, cost = checked(scenario._replace(**change))
    assert re.search(message, error.get())
    assert not np.isnan(float(cost))


def test_unchecked_non_finite_values_under_jit_cost_inf_never_nan(terrain):
    scenario = paper_scenario(terrain)
    points = jnp.stack([scenario.start, jnp.asarray([500.0, 300.0, 150.0]), scenario.goal])
    cost = jax.jit(path_cost)
    for change in (
        dict(weights=jnp.asarray([1.0, jnp.nan, 10.0, 1.0])),
        dict(weights=jnp.asarray([jnp.inf] * 4)),
        dict(threats=scenario.threats.at[0, 0].set(jnp.nan)),
    ):
        assert float(cost(points, scenario._replace(**change))) == np.inf, change

"""Scenario construction, the paper's cases and the eager value checks."""

import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax import WEIGHT_CASES, make_scenario, paper_scenario, synthetic_terrain
from spso_jax.scenario import PAPER_THREATS


@pytest.fixture(scope="module")
def terrain():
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
    scenario = paper_scenario(terrain, "safer", start=(10, 20, 120), goal=(900, 700, 130), threats=np.zeros((0, 4)))
    assert scenario.threats.shape == (0, 4)
    np.testing.assert_array_equal(scenario.start, [10, 20, 120])
    np.testing.assert_array_equal(paper_scenario(terrain, weights=(2, 2, 2, 2)).weights, [2, 2, 2, 2])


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

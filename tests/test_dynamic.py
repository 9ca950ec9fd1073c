"""SPSO-DPP: the checkpoint protocol, the cost of each plan, batching, and every optimiser."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax import OPTIMIZERS, paper_scenario, path_cost, synthetic_terrain
from spso_jax.dynamic import plan_dynamic, segment_clearance

TINY = dict(population=20, iterations=6)
SHORT = dict(TINY, n_waypoints=5)  # 3 checkpoints: batching does not depend on the count


@pytest.fixture(scope="module")
def scenario():
    return paper_scenario(synthetic_terrain(), "base")


@pytest.fixture(scope="module")
def flight(scenario):
    return plan_dynamic(jax.random.key(0), scenario, motion_radius=100.0, **TINY)


def test_checkpoint_protocol(scenario, flight):
    waypoints, plans = np.asarray(flight.waypoints), np.asarray(flight.plans)
    assert waypoints.shape == (10, 3) and plans.shape == (8, 10, 3)
    assert flight.checkpoint_costs.shape == (8,) and flight.checkpoint_terms.shape == (8, 4)
    np.testing.assert_array_equal(waypoints[0], scenario.start)
    np.testing.assert_array_equal(waypoints[-1], scenario.goal)
    for k in range(8):  # 0-based checkpoint: the UAV is at waypoints[k]
        np.testing.assert_array_equal(plans[k, : k + 1], waypoints[: k + 1])  # flown so far
        np.testing.assert_array_equal(plans[k, k + 1], waypoints[k + 1])  # the plan's first node is flown
        np.testing.assert_array_equal(plans[k, -1], scenario.goal)
    np.testing.assert_array_equal(flight.threat_layouts[0], scenario.threats)  # first plan: unmoved
    assert flight.threat_layouts.shape == (9, 6, 4)
    assert int(flight.evaluations) >= 8 * TINY["population"] * (TINY["iterations"] + 1)


def test_each_checkpoint_cost_is_its_remaining_path_against_the_threats_then(scenario, flight):
    for k in range(8):
        here = scenario._replace(start=flight.waypoints[k], threats=flight.threat_layouts[k])
        remaining = flight.plans[k, k:]  # way-point k, the planned nodes, the goal
        expected = path_cost(remaining, here)
        if np.isinf(expected):
            assert np.isinf(flight.checkpoint_costs[k])
        else:
            np.testing.assert_allclose(flight.checkpoint_costs[k], expected, rtol=1e-5)


def test_threats_move_within_the_radius_between_checkpoints(flight):
    step = np.hypot(*np.moveaxis(np.diff(np.asarray(flight.threat_layouts)[..., :2], axis=0), -1, 0))
    assert np.all(step <= 100.0 + 1e-3) and step.max() > 0


def test_clearance_summary(scenario, flight):
    clearance = segment_clearance(flight.waypoints, flight.threat_layouts, scenario.drone_size)
    assert clearance.shape == (9, 6)
    assert float(flight.min_clearance) == pytest.approx(float(clearance.min()))
    expected = bool(np.isfinite(flight.checkpoint_costs).all() and clearance.min() >= 0)
    assert bool(flight.feasible) == expected


def test_batched_flight_equals_the_single_one(scenario):
    keys = jax.random.split(jax.random.key(3), 2)
    radii = jnp.array([50.0, 200.0])
    motion = jax.random.key(11)
    study = jax.jit(jax.vmap(jax.vmap(
        lambda k, r: plan_dynamic(k, scenario, motion_radius=r, motion_key=motion, **SHORT), in_axes=(None, 0)
    ), in_axes=(0, None)))
    batched = study(keys, radii)
    assert batched.checkpoint_costs.shape == (2, 2, 3)
    single = plan_dynamic(keys[1], scenario, motion_radius=radii[0], motion_key=motion, **SHORT)
    np.testing.assert_allclose(batched.checkpoint_costs[1, 0], single.checkpoint_costs, rtol=1e-5)
    np.testing.assert_allclose(batched.waypoints[1, 0], single.waypoints, rtol=1e-5, atol=1e-3)
    keys_again = jax.random.split(jax.random.key(4), 2)
    compiled = study._cache_size()
    study(keys_again, radii * 0.5)
    assert study._cache_size() == compiled == 1


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_every_optimiser_flies(scenario, name):
    flight = plan_dynamic(jax.random.key(1), scenario, optimizer=name, population=10, iterations=3)
    np.testing.assert_array_equal(flight.waypoints[-1], scenario.goal)
    assert not np.isnan(np.asarray(flight.checkpoint_costs)).any()


def test_bad_settings(scenario):
    with pytest.raises(ValueError, match="optimizer must be one of spso, pso, ga"):
        plan_dynamic(jax.random.key(0), scenario, optimizer="de")
    with pytest.raises(ValueError, match="n_waypoints must be >= 3"):
        plan_dynamic(jax.random.key(0), scenario, n_waypoints=2)
    with pytest.raises(ValueError, match=r"motion_radius must be in \[0, inf\], got -5"):
        plan_dynamic(jax.random.key(0), scenario, motion_radius=-5.0)

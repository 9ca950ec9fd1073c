"""SPSO-DPP: the checkpoint protocol, the cost of each plan, batching, and every optimiser."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flights import FLY, fly

from spso_jax import (
    OPTIMIZERS,
    make_scenario,
    move_threats,
    paper_scenario,
    path_cost,
    synthetic_terrain,
)
from spso_jax.flight.dynamic import HOLD, START_STREAM, _fallback_ladder, _flyable, plan_dynamic
from spso_jax.flight.motion import CLEARANCE_MARGIN
from spso_jax.optimizers.result import PlanResult
from spso_jax.problem.geometry import segment_clearance

SHORT = dict(
    population=20, iterations=6, n_waypoints=5
)  # 3 checkpoints: batching does not depend on the count
CHECKPOINTS = FLY["n_waypoints"] - 2


@pytest.fixture(scope="module")
def scenario():
    """The base case on the synthetic map."""
    return paper_scenario(synthetic_terrain(), "base")


@pytest.fixture(scope="module")
def flight(scenario):
    """One SPSO-DPP flight on the small budget of tests/flights.py, motion radius 100."""
    return fly()(jax.random.key(0), jax.random.key(1), 100.0, scenario)


def test_checkpoint_protocol(scenario, flight):
    waypoints, plans = np.asarray(flight.waypoints), np.asarray(flight.plans)
    W, C = FLY["n_waypoints"], CHECKPOINTS
    assert waypoints.shape == (W, 3) and plans.shape == (C, W, 3)
    assert flight.checkpoint_costs.shape == (C,) and flight.checkpoint_terms.shape == (C, 4)
    np.testing.assert_array_equal(waypoints[0], scenario.start)
    np.testing.assert_array_equal(waypoints[-1], scenario.goal)
    for k in range(C):  # 0-based checkpoint: the UAV is at waypoints[k]
        np.testing.assert_array_equal(plans[k, : k + 1], waypoints[: k + 1])  # flown so far
        np.testing.assert_array_equal(
            plans[k, k + 1], waypoints[k + 1]
        )  # the plan's first node is flown
    assert flight.threat_layouts.shape == (C + 1, 6, 4)
    # each search spends P x (T + initial draws, 1 to 20) and one for a warm start's known path; a
    # fallback of step f ran min(f, 2) + 1 searches (a hold follows the three failed ones)
    searches = np.minimum(np.asarray(flight.fallbacks), 2) + 1
    P, T, evaluations = FLY["population"], FLY["iterations"], int(flight.evaluations)
    assert searches.sum() * P * (T + 1) <= evaluations <= searches.sum() * (P * (T + 20) + 1)
    assert evaluations % P <= searches.sum()  # the known paths' evaluations are the only remainder


def test_each_checkpoint_cost_is_its_remaining_path_against_the_threats_then(scenario, flight):
    for k in range(CHECKPOINTS):
        here = scenario._replace(start=flight.waypoints[k], threats=flight.threat_layouts[k])
        remaining = flight.plans[k, k:]  # way-point k, the planned nodes, the goal
        expected = path_cost(remaining, here)
        if np.isinf(expected):
            assert np.isinf(flight.checkpoint_costs[k])
        else:
            np.testing.assert_allclose(flight.checkpoint_costs[k], expected, rtol=1e-5)


def test_threats_move_within_the_radius_at_every_way_point_the_first_included(scenario, flight):
    layouts = np.concatenate(
        [np.asarray(scenario.threats)[None], np.asarray(flight.threat_layouts)]
    )
    step = np.hypot(
        *np.moveaxis(np.diff(layouts[..., :2], axis=0), -1, 0)
    )  # (C + 1, K): before plan 1, then after each
    assert np.all(step <= 100.0 + 1e-3)
    assert np.all(
        step.max(axis=1) > 0
    )  # every move moved some threat, the one before the first plan too


def test_clearance_summary(scenario, flight):
    clearance = segment_clearance(flight.waypoints, flight.threat_layouts, scenario.drone_size)
    assert clearance.shape == (CHECKPOINTS + 1, 6)
    assert float(flight.min_clearance) == pytest.approx(float(clearance.min()))
    expected = bool(np.isfinite(flight.checkpoint_costs).all() and int(flight.collisions) == 0)
    assert bool(flight.feasible) == expected
    # every flown segment comes from a finite plan, and the motion keeps the UAV's segment clear
    assert int(flight.collisions) == 0 and clearance.min() > 0 and bool(flight.feasible)


@pytest.mark.slow  # a program of its own (two vmaps of a flight)
def test_batched_flight_equals_the_single_one(scenario):
    keys = jax.random.split(jax.random.key(3), 2)
    radii = jnp.array([50.0, 200.0])
    motion = jax.random.key(11)
    study = jax.jit(
        jax.vmap(
            jax.vmap(
                lambda k, r: plan_dynamic(k, scenario, motion_radius=r, motion_key=motion, **SHORT),
                in_axes=(None, 0),
            ),
            in_axes=(0, None),
        )
    )
    batched = study(keys, radii)
    assert batched.checkpoint_costs.shape == (2, 2, 3)
    single = plan_dynamic(keys[1], scenario, motion_radius=radii[0], motion_key=motion, **SHORT)
    np.testing.assert_allclose(batched.checkpoint_costs[1, 0], single.checkpoint_costs, rtol=1e-5)
    np.testing.assert_allclose(batched.waypoints[1, 0], single.waypoints, rtol=1e-5, atol=1e-3)
    keys_again = jax.random.split(jax.random.key(4), 2)
    compiled = study._cache_size()
    study(keys_again, radii * 0.5)
    assert study._cache_size() == compiled == 1


# slow: a flight program per optimiser; the fast tier flies SPSO (above) and the ladders below
@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_every_optimiser_flies(scenario, name):
    flight = jax.jit(
        lambda key, here: plan_dynamic(key, here, optimizer=name, population=10, iterations=3)
    )(jax.random.key(1), scenario)
    assert not np.isnan(np.asarray(flight.checkpoint_costs)).any()
    for k in range(
        flight.checkpoint_costs.shape[0]
    ):  # each plan is wired into the flight: pinned, flown, costed
        np.testing.assert_array_equal(flight.plans[k, : k + 2], flight.waypoints[: k + 2])
        here = scenario._replace(start=flight.waypoints[k], threats=flight.threat_layouts[k])
        np.testing.assert_allclose(
            flight.checkpoint_costs[k], path_cost(flight.plans[k, k:], here), rtol=1e-5
        )


def test_bad_settings(scenario):
    with pytest.raises(ValueError, match="optimizer must be one of spso, pso, ga"):
        plan_dynamic(jax.random.key(0), scenario, optimizer="de")
    with pytest.raises(ValueError, match="n_waypoints must be >= 3"):
        plan_dynamic(jax.random.key(0), scenario, n_waypoints=2)
    with pytest.raises(ValueError, match=r"motion_radius must be in \[0, inf\], got -5"):
        plan_dynamic(jax.random.key(0), scenario, motion_radius=-5.0)


def _far_threats(count):
    """Small threats in the map's north-west corner, out of every path's way."""
    return [(60.0 + 40.0 * i, 850.0, 100.0, 10.0) for i in range(count)]


def test_the_first_plan_sees_the_threats_moved(scenario):
    motion = jax.random.key(7)
    moved = fly()(jax.random.key(1), motion, 100.0, scenario)
    expected = move_threats(
        jax.random.fold_in(motion, START_STREAM), scenario, scenario.start, 100.0
    )
    np.testing.assert_allclose(moved.threat_layouts[0], expected, atol=1e-3)
    assert np.abs(np.asarray(moved.threat_layouts[0] - scenario.threats)).max() > 1.0
    here = scenario._replace(threats=moved.threat_layouts[0])
    np.testing.assert_allclose(
        moved.checkpoint_costs[0], path_cost(moved.plans[0], here), rtol=1e-5
    )


@pytest.mark.slow  # a flight program of its own
def test_the_old_protocol_plans_first_against_the_unmoved_threats(scenario):
    unmoved = fly(motion_at_start=False)(jax.random.key(1), jax.random.key(7), 100.0, scenario)
    np.testing.assert_array_equal(unmoved.threat_layouts[0], scenario.threats)
    moved = np.abs(np.asarray(unmoved.threat_layouts[1] - scenario.threats)).max(axis=-1)
    assert moved.max() > 1.0  # then the threats move after the first segment


def _blocked_window():
    """Threat 1 blocks every step within +-45 degrees of the goal's bearing from the start."""
    # start (500, 100), goal (500, 800): bearing north; a ray at angle t passes the centre at
    # 150 sin t < R + D = 121 for every |t| <= 45 degrees, and the last leg to the goal crosses too
    threats = [(500.0, 250.0, 100.0, 120.0)] + _far_threats(5)
    return make_scenario(synthetic_terrain(), (500.0, 100.0, 150.0), (500.0, 800.0, 150.0), threats)


def _enclosed():
    """The UAV inside a ring of six touching threats: no path leaves it."""
    angles = np.arange(6) * np.pi / 3
    threats = [(500.0 + 120.0 * np.cos(a), 400.0 + 120.0 * np.sin(a), 100.0, 60.0) for a in angles]
    return make_scenario(synthetic_terrain(), (500.0, 400.0, 150.0), (500.0, 800.0, 150.0), threats)


@pytest.mark.parametrize(
    ("gap", "cost", "expected"),
    [
        (CLEARANCE_MARGIN / 2, 900.0, False),
        (2 * CLEARANCE_MARGIN, 900.0, True),
        (5.0, np.inf, False),
    ],
)
def test_a_plan_is_flown_only_if_finite_and_its_first_segment_clears_the_zones(gap, cost, expected):
    # the UAV at (500, 400) after one flown segment (pinned_nodes 1); the first segment it would
    # fly next runs north, passing a threat at `gap` beyond its collision zone (R + D = 61)
    threat = (500.0 + 61.0 + gap, 450.0, 100.0, 60.0)
    here = make_scenario(
        synthetic_terrain(), (500.0, 400.0, 150.0), (500.0, 800.0, 150.0), [threat]
    )._replace(pinned_nodes=1)
    points = jnp.asarray(
        [[500.0, 400.0, 150.0], [500.0, 400.0, 150.0], [500.0, 500.0, 150.0], [500.0, 800.0, 150.0]]
    )
    plan = PlanResult(
        best_omega=jnp.zeros((2, 3)),
        best_points=points,
        best_cost=jnp.float32(cost),
        best_terms=jnp.zeros(4),
        history=jnp.zeros(1),
        evaluations=jnp.int32(1),
    )
    assert bool(_flyable(plan, here)) is expected


def test_a_blocked_window_falls_back_to_a_wider_one_and_the_flight_stays_clear():
    blocked = _blocked_window()
    flight = fly()(jax.random.key(2), jax.random.key(3), 0.0, blocked)
    assert (
        int(flight.fallbacks[0]) == 1
    )  # the plain search in the +-45 degree window found no finite plan
    assert np.isfinite(np.asarray(flight.checkpoint_costs)).all()
    assert int(flight.collisions) == 0 and bool(flight.feasible)
    step = np.asarray(flight.waypoints[1] - flight.waypoints[0])
    assert abs(math.degrees(math.atan2(step[0], step[1]))) > 45.0  # flew outside the narrow window
    assert int(flight.evaluations) >= 4 * FLY["population"] * (
        FLY["iterations"] + 1
    )  # 3 plans + 1 fallback


def test_an_enclosed_uav_holds_position_and_reports_what_it_flew():
    enclosed = _enclosed()
    flight = fly()(jax.random.key(2), jax.random.key(3), 0.0, enclosed)
    np.testing.assert_array_equal(np.asarray(flight.fallbacks), [HOLD] * 3)
    np.testing.assert_array_equal(
        np.asarray(flight.waypoints[:4]), np.broadcast_to(enclosed.start, (4, 3))
    )
    assert np.isinf(np.asarray(flight.checkpoint_costs)).all()
    # holding is the last resort: the final segment to the goal, flown without a plan, crosses the
    # ring
    assert int(flight.collisions) == 1 and not bool(flight.feasible)
    assert (
        int(flight.evaluations) >= 3 * 3 * FLY["population"] * FLY["iterations"]
    )  # every search was made


@pytest.mark.slow  # a ladder program each; the fast tier climbs SPSO's ladder in its flights
@pytest.mark.parametrize("name", ["pso", "ga"])
def test_the_cartesian_optimisers_search_again_then_hold(name):
    ladder = jax.jit(
        _fallback_ladder(OPTIMIZERS[name], 3, dict(population=10, iterations=3)), static_argnums=2
    )
    enclosed = _enclosed()
    result, fallback = ladder(jax.random.key(0), enclosed, None)
    assert int(fallback) == HOLD and np.isinf(float(result.best_cost))
    assert int(result.evaluations) >= 3 * 10 * 4  # three searches, all counted
    open_field = enclosed._replace(threats=jnp.asarray(_far_threats(6), enclosed.threats.dtype))
    result, fallback = ladder(jax.random.key(0), open_field, None)
    assert int(fallback) == 0 and np.isfinite(float(result.best_cost))


def test_a_warm_started_replan_is_never_worse_than_the_previous_remainder(scenario):
    index = np.arange(FLY["n_waypoints"])[:, None]
    compared = 0
    for seed in range(4):  # small moves, so that most remainders stay feasible
        flight = fly()(jax.random.key(seed), jax.random.key(100 + seed), 20.0, scenario)
        for k in range(1, FLY["n_waypoints"] - 2):
            here = scenario._replace(
                start=flight.waypoints[k], threats=flight.threat_layouts[k], pinned_nodes=k
            )
            remainder = jnp.where(index <= k, flight.waypoints[k], flight.plans[k - 1])
            still = float(
                path_cost(remainder, here)
            )  # the remainder against the threats as they stand now
            if np.isfinite(still):
                assert float(flight.checkpoint_costs[k]) <= still
                compared += 1
    assert compared >= 4

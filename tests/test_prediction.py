"""The predictive planner: velocity estimates, the predicted threat cost, the flights it plans."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax import cost_terms, paper_scenario, path_cost, plan_dynamic, synthetic_terrain
from spso_jax.flight.motion import drift_threats
from spso_jax.flight.prediction import estimate_velocities, observe
from spso_jax.optimizers.polish import polish
from spso_jax.problem.paths import decode_spherical, spherical_search_box
from spso_jax.problem.scenario import validate_scenario

# Far from each other, from the edges and from the UAV: nothing blocks a straight drift.
OPEN_THREATS = [
    (300.0, 300.0, 100.0, 30.0),
    (700.0, 300.0, 100.0, 30.0),
    (500.0, 600.0, 100.0, 30.0),
]
HEADINGS = jnp.array([0.3, 2.0, -1.2])
SPEED = 12.5


@pytest.fixture(scope="module")
def scenario():
    """The synthetic map with :data:`OPEN_THREATS`, from corner to corner."""
    return paper_scenario(
        synthetic_terrain(),
        start=(100.0, 100.0, 150.0),
        goal=(950.0, 800.0, 150.0),
        threats=OPEN_THREATS,
    )


@pytest.fixture(scope="module")
def noiseless_drift(scenario):
    """(7, K, 2) centres of threats drifting 6 times with turn_noise=0 and nothing in the way."""

    def step(carry, key):
        threats, headings = drift_threats(
            key,
            scenario._replace(threats=carry[0]),
            jnp.array([100.0, 100.0]),
            carry[1],
            SPEED,
            turn_noise=0.0,
        )
        return (threats, headings), threats[:, :2]

    _, moved = jax.jit(
        lambda: jax.lax.scan(
            step, (scenario.threats, HEADINGS), jax.random.split(jax.random.key(0), 6)
        )
    )()
    return jnp.concatenate([scenario.threats[None, :, :2], moved])


@pytest.mark.parametrize("window", [2, 3, 5])
def test_velocity_estimate_is_exact_on_noiseless_constant_velocity_motion(noiseless_drift, window):
    centres = noiseless_drift
    truth = SPEED * np.stack([np.cos(HEADINGS), np.sin(HEADINGS)], axis=-1)
    observed, count = jnp.zeros((window,) + centres.shape[1:]), jnp.int32(0)
    for step, now in enumerate(centres):
        observed, count = observe(observed, count, now)
        assert int(count) == min(step + 1, window)
        estimate = np.asarray(estimate_velocities(observed, count))
        if step == 0:
            np.testing.assert_array_equal(estimate, 0.0)  # one observation: no motion known
        else:  # float32 positions of about 500: rounding of a few 1e-5 grid units
            np.testing.assert_allclose(estimate, truth, rtol=0, atol=2e-4)


def test_velocity_estimate_is_the_least_squares_slope():
    rng = np.random.default_rng(0)
    observed = rng.normal(size=(5, 4, 2)) * 10 + 300
    for count in (2, 3, 5):
        times = np.arange(count, dtype=float)
        expected = np.polyfit(times, observed[-count:].reshape(count, -1), 1)[0].reshape(4, 2)
        np.testing.assert_allclose(
            estimate_velocities(jnp.asarray(observed, jnp.float32), count),
            expected,
            rtol=1e-4,
            atol=1e-4,
        )


@pytest.mark.parametrize("pinned", [0, 2])
def test_each_segment_is_costed_against_the_threats_predicted_for_its_flight(scenario, pinned):
    velocities = jnp.array([[20.0, -5.0], [-15.0, 10.0], [0.0, 25.0]])
    points = jax.random.uniform(
        jax.random.key(2),
        (32, 7, 3),
        minval=jnp.array([1.0, 1.0, 100.0]),
        maxval=jnp.array([1045.0, 879.0, 200.0]),
    )
    points = points.at[:, 1 : pinned + 1].set(points[:, :1])  # pinned nodes sit on the start
    predicted = scenario._replace(threat_velocities=velocities, pinned_nodes=pinned)
    j2 = np.asarray(cost_terms(points, predicted)[:, 1])
    expected = np.zeros(points.shape[0])
    for segment in range(pinned, points.shape[1] - 1):  # segment s flown s - pinned checkpoints on
        moved = scenario.threats.at[:, :2].add((segment - pinned) * velocities)
        expected += np.asarray(
            cost_terms(points[:, segment : segment + 2], scenario._replace(threats=moved))[:, 1]
        )
    np.testing.assert_allclose(j2, expected, rtol=1e-5, atol=1e-3)
    assert np.isinf(j2).sum() == np.isinf(expected).sum()


@pytest.mark.slow  # a program of its own
def test_polish_never_worsens_a_predictive_plan(scenario):
    predicted = scenario._replace(
        threat_velocities=jnp.array([[20.0, -5.0], [-15.0, 10.0], [0.0, 25.0]])
    )
    box = spherical_search_box(predicted, 6)
    omega = jax.random.uniform(jax.random.key(3), (16, 6, 3), minval=box.lower, maxval=box.upper)
    costs = path_cost(decode_spherical(omega, predicted), predicted)
    polished, polished_cost = jax.jit(
        jax.vmap(lambda o, c: polish(o, c, predicted, box, steps=20))
    )(omega, costs)
    assert np.all(np.asarray(polished_cost) <= np.asarray(costs))
    np.testing.assert_allclose(
        path_cost(decode_spherical(polished, predicted), predicted), polished_cost, rtol=1e-6
    )


@pytest.fixture(scope="module")
def flights(scenario):
    """``planner -> DynamicResult``: one drifting flight a planner, flown when first asked for."""
    settings = dict(
        population=16,
        iterations=4,
        n_waypoints=6,
        motion_model="drifting",
        turn_noise=0.0,
        motion_radius=SPEED,
        motion_key=jax.random.key(7),
    )

    @functools.cache
    def flight(planner):  # jitted whole: a flight compiles faster as one program than run eagerly
        return jax.jit(lambda key, here: plan_dynamic(key, here, planner=planner, **settings))(
            jax.random.key(5), scenario
        )

    return flight


# slow: a predictive flight program; the fast tier tests the estimates and the predicted cost
@pytest.mark.slow
def test_predictive_plans_see_the_estimated_motion(scenario, flights):
    predictive = flights("predictive")
    # the scenario's own layout is the observation before the first move, so checkpoint 1 already
    # sees a displacement
    layouts = jnp.concatenate([scenario.threats[None], predictive.threat_layouts])
    for k in range(predictive.checkpoint_costs.shape[0]):
        velocities = layouts[k + 1, :, :2] - layouts[k, :, :2]  # the last displacement (window 2)
        here = scenario._replace(
            start=predictive.waypoints[k],
            threats=layouts[k + 1],
            pinned_nodes=k,
            threat_velocities=velocities,
        )
        plan = (
            predictive.plans[k].at[: k + 1].set(predictive.waypoints[k])
        )  # flown part: pinned on the UAV
        np.testing.assert_allclose(path_cost(plan, here), predictive.checkpoint_costs[k], rtol=1e-5)


@pytest.mark.slow  # a flight program per planner
@pytest.mark.parametrize("planner", ["predictive", "reactive"])
def test_flown_summary_counts_collisions_and_costs_each_segment_against_its_threats(
    scenario, flights, planner
):
    flight = flights(planner)
    per_segment = [
        float(
            cost_terms(
                flight.waypoints[s : s + 2], scenario._replace(threats=flight.threat_layouts[s])
            )[1]
        )
        for s in range(flight.waypoints.shape[0] - 1)
    ]
    assert int(flight.collisions) == sum(np.isinf(per_segment))  # the threat cost's own test
    j2 = sum(per_segment)
    np.testing.assert_allclose(flight.flown_terms[1], j2, rtol=1e-5)
    np.testing.assert_allclose(
        np.asarray(flight.flown_terms)[[0, 2, 3]],
        np.asarray(cost_terms(flight.waypoints, scenario))[[0, 2, 3]],
        rtol=1e-6,
    )
    assert bool(jnp.isinf(flight.flown_cost)) == (int(flight.collisions) > 0)


def test_bad_prediction_settings(scenario):
    with pytest.raises(ValueError, match="planner must be one of reactive, predictive"):
        plan_dynamic(jax.random.key(0), scenario, planner="psychic", population=4, iterations=1)
    with pytest.raises(ValueError, match="prediction_window"):
        plan_dynamic(
            jax.random.key(0),
            scenario,
            planner="predictive",
            prediction_window=1,
            population=4,
            iterations=1,
        )
    with pytest.raises(
        ValueError,
        match=r"threat_velocities must have shape \(3, 2\), or \(0, 2\) for standing threats, "
        r"got \(2, 2\)",
    ):
        validate_scenario(scenario._replace(threat_velocities=jnp.zeros((2, 2))))

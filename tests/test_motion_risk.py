"""The motion risk: its expected band depth, and SPSO's objective and flights that weigh it."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import SMALL

from spso_jax import OPTIMIZERS, make_scenario, path_cost, plan_dynamic, spso, synthetic_terrain
from spso_jax.optimizers.swarm_plan import plan_with_swarm
from spso_jax.problem.motion_risk import motion_risk, path_motion_risk

THREAT = (500.0, 500.0, 100.0, 50.0)  # R + D = 51, the band to R + D + S = 61


@pytest.fixture(scope="module")
def one_threat():
    return make_scenario(
        synthetic_terrain(), (100.0, 100.0, 150.0), (800.0, 800.0, 150.0), [THREAT]
    )


def _risk(scenario, x, reach, nodes=1, y=500.0):
    xs = jnp.asarray([[x], [x]])  # two free nodes, both at (x, y)
    return float(motion_risk(xs, jnp.full_like(xs, y), scenario, reach, nodes)[0])


def test_a_threat_that_barely_moves_costs_the_band_depth_where_the_node_stands(one_threat):
    # 56 from the centre: 5 inside the band; a reach of 1e-3 spreads it by no more than that
    assert _risk(one_threat, 556.0, 1e-3) == pytest.approx(5.0, abs=1e-2)
    assert _risk(one_threat, 580.0, 1e-3) == 0.0  # outside the band
    assert _risk(one_threat, 556.0, 0.0) == 0.0  # standing threats: no risk


def test_the_risk_is_the_mean_depth_over_the_moved_centres(one_threat):
    # the disc of a 30-unit move, sampled densely, against the 32 fixed points
    rng = np.random.default_rng(0)
    radius, angle = 30.0 * np.sqrt(rng.random(200_000)), 2 * np.pi * rng.random(200_000)
    distance = np.hypot(556.0 - (500.0 + radius * np.cos(angle)), radius * np.sin(angle))
    possible = distance >= 51.0
    expected = np.maximum(61.0 - distance[possible], 0.0).mean()
    assert _risk(one_threat, 556.0, 30.0) == pytest.approx(expected, rel=0.1)
    # farther from the threat, less risk; nearer it, more
    assert _risk(one_threat, 600.0, 30.0) < _risk(one_threat, 556.0, 30.0) < 10.0


def test_the_risk_counts_the_nodes_after_the_pinned_ones(one_threat):
    xs = jnp.asarray([556.0, 900.0, 556.0])  # free nodes 0 and 2 inside the band, 1 far off
    ys = jnp.asarray([500.0, 900.0, 500.0])
    risk = lambda scenario, nodes: float(motion_risk(xs, ys, scenario, 1e-3, nodes))  # noqa: E731
    assert risk(one_threat, 1) == pytest.approx(5.0, abs=1e-2)
    assert risk(one_threat, 3) == pytest.approx(10.0, abs=2e-2)
    pinned = one_threat._replace(pinned_nodes=1)
    assert risk(pinned, 1) == 0.0  # node 1 is the next way-point
    assert risk(pinned, 4) == pytest.approx(5.0, abs=1e-2)  # nodes past the last add nothing
    path = jnp.concatenate(
        [one_threat.start[None], jnp.stack([xs, ys, xs], 1), one_threat.goal[None]]
    )
    assert float(path_motion_risk(path, one_threat, 1e-3, 3)) == risk(one_threat, 3)


def test_spso_weighing_the_risk_returns_the_plans_cost(small_scenario):
    settings = dict(risk_nodes=3, threat_reach=50.0, **SMALL)
    plan = spso(jax.random.key(1), small_scenario, **settings)
    np.testing.assert_allclose(
        plan.best_cost, path_cost(plan.best_points, small_scenario), rtol=1e-5
    )
    risk = path_motion_risk(plan.best_points, small_scenario, 50.0, 3)
    objective = plan.best_cost + 2.0 * small_scenario.weights[1] * risk
    assert float(plan.history[-1]) == pytest.approx(float(objective), rel=1e-5)
    # without a reach (a static plan) the risk is not weighed: SPSO's plan, bitwise
    static = spso(jax.random.key(1), small_scenario, risk_nodes=3, **SMALL)
    plain = spso(jax.random.key(1), small_scenario, **SMALL)
    np.testing.assert_array_equal(static.best_points, plain.best_points)
    np.testing.assert_array_equal(static.best_cost, plain.best_cost)


def test_the_risk_is_refused_where_it_cannot_be_weighed(small_scenario):
    risk = dict(risk_nodes=1, threat_reach=50.0, **SMALL)
    with pytest.raises(ValueError, match="risk_nodes must be 0 unless"):
        plan_with_swarm(jax.random.key(0), small_scenario, encoding="cartesian", **risk)
    with pytest.raises(ValueError, match="polish_steps must be 0 with risk_nodes"):
        spso(jax.random.key(0), small_scenario, polish_steps=3, **risk)
    with pytest.raises(ValueError, match="refine_generations must be 0 with risk_nodes"):
        OPTIMIZERS["spso_plus"](jax.random.key(0), small_scenario, refine_generations=2, **risk)


@pytest.mark.slow  # spso_plus's own programs (SPSO's test above covers the risk in the fast tier)
def test_spso_plus_weighing_the_risk_returns_the_plans_cost(small_scenario):
    settings = dict(risk_nodes=3, threat_reach=50.0, **SMALL)
    plan = OPTIMIZERS["spso_plus"](jax.random.key(1), small_scenario, **settings)
    np.testing.assert_allclose(
        plan.best_cost, path_cost(plan.best_points, small_scenario), rtol=1e-5
    )
    assert float(plan.history[-1]) >= float(plan.best_cost) * (1 - 1e-6)  # the objective's


def test_a_flight_gives_its_motion_radius_to_an_optimiser_that_takes_a_reach(small_scenario):
    reaches = []

    def planner(key, scenario, *, threat_reach=None, **settings):
        reaches.append(threat_reach)
        return spso(key, scenario, **settings)

    sizes = dict(population=SMALL["population"], iterations=SMALL["iterations"])
    flight = lambda: plan_dynamic(  # noqa: E731
        jax.random.key(0), small_scenario, optimizer=planner, motion_radius=70.0, **sizes
    )
    jax.eval_shape(flight)  # traced, not compiled: every plan's call is made
    assert reaches and all(float(reach) == 70.0 for reach in reaches)

"""Property tests (hypothesis) over random valid scenarios and random or extreme spherical steps."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from spso_jax import cost_terms, decode_spherical, make_scenario, spso, synthetic_terrain

TERRAIN = synthetic_terrain(seed=3, shape=(60, 80))
HEIGHT, WIDTH = TERRAIN.heights.shape
N_NODES, N_THREATS = 5, 3
PROPERTY = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def scenarios(draw):
    """A valid scenario: start and goal inside the map and outside every collision zone."""
    coordinate = st.floats(1.0, float(WIDTH)), st.floats(1.0, float(HEIGHT))
    threats = [
        (draw(coordinate[0]), draw(coordinate[1]), 150.0, draw(st.floats(1.0, 15.0)))
        for _ in range(N_THREATS)
    ]
    zmin = draw(st.floats(0.0, 200.0))
    zmax = zmin + draw(st.floats(1.0, 200.0))
    ends = []
    for _ in range(2):
        x, y = draw(coordinate[0]), draw(coordinate[1])
        assume(all(np.hypot(x - tx, y - ty) > r + 1.0 + 1e-3 for tx, ty, _, r in threats))
        ends.append((x, y, draw(st.floats(0.0, 300.0))))
    weights = [draw(st.floats(0.0, 100.0)) for _ in range(4)]
    return make_scenario(TERRAIN, ends[0], ends[1], threats, weights=weights, altitude=(zmin, zmax))


extreme = st.one_of(
    st.floats(-1e6, 1e6), st.sampled_from([0.0, -0.0, 1e-30, np.pi, -np.pi, 1e9, -1e9])
)
omegas = st.lists(st.tuples(extreme, extreme, extreme), min_size=N_NODES, max_size=N_NODES)
# steps inside a search box: r in [1, 40] grid units, elevation and azimuth offsets within pi / 4
steps = st.lists(
    st.tuples(st.floats(1.0, 40.0), st.floats(-0.78, 0.78), st.floats(-3.14, 3.14)),
    min_size=N_NODES,
    max_size=N_NODES,
)


@PROPERTY
@given(scenario=scenarios(), omega=omegas)
def test_decoded_nodes_stay_in_bounds_and_terms_are_never_nan(scenario, omega):
    points = np.asarray(decode_spherical(jnp.asarray(omega, jnp.float32), scenario))
    nodes = points[1:-1]
    lower, upper = np.asarray(scenario.lower), np.asarray(scenario.upper)
    assert np.isfinite(nodes).all()
    assert (nodes >= lower - 1e-4).all() and (nodes <= upper + 1e-4).all()
    terms = np.asarray(cost_terms(jnp.asarray(points), scenario))
    assert not np.isnan(terms).any()
    assert ((terms >= 0) | np.isposinf(terms)).all()


@PROPERTY
@given(scenario=scenarios(), omega=steps)
def test_float32_and_x64_costs_agree_where_finite(scenario, omega):
    points32 = decode_spherical(jnp.asarray(omega, jnp.float32), scenario)
    terms32 = np.asarray(cost_terms(points32, scenario), np.float64)
    with jax.enable_x64(True):
        wide = jax.tree_util.tree_map(
            lambda leaf: (
                jnp.asarray(np.asarray(leaf), jnp.float64)
                if jnp.issubdtype(leaf.dtype, jnp.floating)
                else leaf
            ),
            scenario,
        )
        terms64 = np.asarray(cost_terms(jnp.asarray(np.asarray(points32), jnp.float64), wide))
    assert (np.isfinite(terms32) == np.isfinite(terms64)).all()
    finite = np.isfinite(terms32)
    np.testing.assert_allclose(terms32[finite], terms64[finite], rtol=1e-3, atol=1e-3)


@pytest.fixture(scope="module")
def plan():
    """A jitted SPSO plan ``(key, scenario) -> PlanResult`` on a tiny budget."""
    return jax.jit(
        lambda key, scenario: spso(key, scenario, n_nodes=N_NODES, population=8, iterations=3)
    )


@pytest.mark.slow  # a program per drawn threat count; test_optimizers.py batches every optimiser
@settings(
    max_examples=10,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(scenario=scenarios(), seed=st.integers(0, 2**31 - 1))
def test_same_seed_is_bit_identical_and_a_batched_member_equals_its_run(plan, scenario, seed):
    key = jax.random.key(seed)
    first, second = plan(key, scenario), plan(key, scenario)
    jax.tree.map(np.testing.assert_array_equal, first, second)  # a structure mismatch fails too
    keys = jax.random.split(key, 3)
    batched = jax.vmap(plan, in_axes=(0, None))(keys, scenario)
    alone = plan(keys[2], scenario)
    np.testing.assert_allclose(
        np.asarray(batched.best_cost[2]), np.asarray(alone.best_cost), rtol=1e-5
    )
    np.testing.assert_allclose(
        np.asarray(batched.best_points[2]), np.asarray(alone.best_points), rtol=1e-5, atol=1e-3
    )
    assert not np.isnan(np.asarray(batched.best_cost)).any()

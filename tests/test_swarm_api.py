"""The swarm and the GA as init and step: a loop of steps is the wrapper, parameters are pytrees."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import SMALL

import spso_jax
from spso_jax import (
    SwarmParams,
    ga,
    ga_init,
    ga_params,
    ga_result,
    ga_settings,
    ga_step,
    inertia_weight,
    paper_scenario,
    path_cost,
    pso,
    spso,
    swarm_init,
    swarm_params,
    swarm_result,
    swarm_settings,
    swarm_step,
    synthetic_terrain,
)

NODES, POPULATION, ITERATIONS = (
    SMALL["n_nodes"],
    SMALL["population"],
    SMALL["iterations"],
)  # the wrappers' programs
TINY = dict(n_nodes=2, population=4)  # programs of their own, kept small


@pytest.fixture(scope="module")
def scenario():
    return paper_scenario(synthetic_terrain(), "base")


def _assert_same_result(mine, theirs):
    """Two plan results are bitwise the same, in structure and in every field."""
    jax.tree_util.tree_map_with_path(
        lambda path, a, b: np.testing.assert_array_equal(a, b, err_msg=jax.tree_util.keystr(path)),
        mine,
        theirs,
    )


@pytest.mark.slow  # init and step programs of their own
@pytest.mark.parametrize("encoding, wrapper", [("spherical", spso), ("cartesian", pso)])
def test_a_hand_written_loop_of_steps_is_the_wrapper_bitwise(scenario, encoding, wrapper):
    settings = swarm_settings(encoding=encoding, n_nodes=NODES, population=POPULATION)
    params = swarm_params()
    init = jax.jit(swarm_init, static_argnames="settings")
    step = jax.jit(swarm_step, static_argnames="settings")
    key = jax.random.key(7)
    state = init(key, scenario, params, settings)
    history = []
    for iteration in range(ITERATIONS):
        assert int(state.iteration) == iteration
        state = step(state, scenario, params, settings)
        history.append(state.global_best_cost)
    mine = swarm_result(state, scenario, params, settings, jnp.stack(history))
    theirs = wrapper(key, scenario, n_nodes=NODES, population=POPULATION, iterations=ITERATIONS)
    _assert_same_result(mine, theirs)
    assert int(state.evaluations) == int(theirs.evaluations) >= POPULATION * (ITERATIONS + 1)


@pytest.mark.slow  # a program of its own
def test_a_vmap_over_a_coefficient_traces_the_step_once(scenario):
    traces = []

    def counted_step(*arguments, **settings):  # runs only while a program is traced
        traces.append(1)
        return swarm_step(*arguments, **settings)

    settings = swarm_settings(encoding="spherical", **TINY)
    params = swarm_params()

    @jax.jit
    def sweep(cognitive, inertia):
        def one(c1, w):
            here = params._replace(cognitive=c1, inertia=w)
            state = counted_step(
                swarm_init(jax.random.key(1), scenario, here, settings), scenario, here, settings
            )
            return counted_step(state, scenario, here, settings).velocity[0]

        return jax.vmap(one)(cognitive, inertia)

    velocities = sweep(jnp.asarray([0.5, 1.5, 2.5]), jnp.asarray([1.0, 0.8, 0.6]))
    assert len(traces) == 2  # the two steps, traced once for all three members
    again = sweep(jnp.asarray([1.0, 2.0, 3.0]), jnp.asarray([0.9, 0.7, 0.5]))
    assert len(traces) == 2  # new coefficients: no new trace
    # every member moved with its own coefficients, from the same key
    assert np.isfinite(velocities).all() and not np.array_equal(velocities[0], velocities[1])
    assert not np.array_equal(velocities, again)


@pytest.mark.slow  # an init program of its own
def test_a_warm_started_state_is_never_worse_than_its_known_path(scenario):
    settings = swarm_settings(encoding="spherical", n_nodes=NODES, population=POPULATION)
    params = swarm_params()
    known_plan = spso(
        jax.random.key(2), scenario, n_nodes=NODES, population=POPULATION, iterations=ITERATIONS
    )
    cost = path_cost(known_plan.best_points, scenario)
    assert np.isfinite(cost)
    state = swarm_init(
        jax.random.key(3), scenario, params, settings, warm_start=known_plan.best_points
    )
    # the known particle is particle 0 of the swarm, re-encoded into the box: it costs what the
    # path costs
    particle = jnp.stack([kind[0, :, 0] for kind in state.position], axis=-1)
    np.testing.assert_allclose(
        path_cost(spso_jax.decode_spherical(particle, scenario), scenario), cost, rtol=1e-4
    )
    assert float(state.global_best_cost) <= float(cost) * (1 + 1e-5)
    for _ in range(2):
        state = swarm_step(state, scenario, params, settings)
    assert float(state.global_best_cost) <= float(cost) * (1 + 1e-5)


def test_params_and_settings_are_checked_where_they_are_made():
    with pytest.raises(ValueError, match=r"cognitive must be in \[0, inf\]"):
        swarm_params(cognitive=-1.0)
    with pytest.raises(ValueError, match=r"inertia_damping must be in \(0, 1\]"):
        swarm_params(inertia_damping=0.0)
    with pytest.raises(ValueError, match="update_groups must divide population"):
        swarm_settings(encoding="spherical", n_nodes=3, population=10, update_groups=3)
    with pytest.raises(ValueError, match="encoding must be one of"):
        swarm_settings(encoding="polar", n_nodes=3, population=10)
    with pytest.raises(ValueError, match=r"crossover_rate must be in \[0, 1\]"):
        ga_params(crossover_rate=1.5, mutation_rate=0.1)
    with pytest.raises(ValueError, match=r"elites must be in \[0, population - 1 = 9\]"):
        ga_settings(n_nodes=3, population=10, elites=10)
    assert all(leaf.shape == () for leaf in ga_params(mutation_rate=0.1))
    params = swarm_params()
    assert isinstance(params, SwarmParams) and all(
        leaf.shape == () for leaf in jax.tree.leaves(params)
    )
    assert (
        params.spherical is None and swarm_params(spherical=True).spherical.dtype == bool
    )  # a switched swarm's
    assert jax.tree_util.tree_structure(params) == jax.tree_util.tree_structure(
        swarm_params(social=2.0)
    )


@pytest.mark.parametrize("inertia, damping", [(1.0, 0.98), (0.9, 0.995), (0.5, 0.7), (1.2, 1.0)])
def test_inertia_weight_is_optax_exponential_decay(inertia, damping):
    import optax

    iterations = jnp.arange(201)  # T = 200, beyond the paper's budget
    params = swarm_params(inertia=inertia, inertia_damping=damping)
    schedule = optax.exponential_decay(init_value=inertia, transition_steps=1, decay_rate=damping)
    expected = np.asarray(schedule(iterations))
    weights = np.asarray(jax.vmap(lambda t: inertia_weight(params, t))(iterations))
    # both float32 powers of the damping: a few ulps apart
    np.testing.assert_allclose(weights, expected, rtol=1e-6)
    assert weights[0] == np.float32(inertia)  # iteration 0 is the undamped inertia, exactly
    np.testing.assert_allclose(inertia_weight(params, 7), schedule(7), rtol=1e-6)


@pytest.mark.slow  # a plan program of its own
def test_a_new_inertia_schedule_object_reuses_the_compiled_plan(scenario, monkeypatch):
    import optax

    traces = []
    swarm = spso_jax.optimizers.swarm_plan.SWARM  # what the plan steps with

    def counted_step(*arguments, **settings):  # runs only while a program is traced
        traces.append(1)
        return swarm.step(*arguments, **settings)

    monkeypatch.setattr(spso_jax.optimizers.swarm_plan, "SWARM", swarm._replace(step=counted_step))
    small = dict(n_nodes=NODES, population=POPULATION, iterations=ITERATIONS)
    first = spso(
        jax.random.key(0),
        scenario,
        inertia_schedule=optax.linear_schedule(1.0, 0.2, ITERATIONS),
        **small,
    )
    traced = len(traces)
    assert traced > 0  # the counter sees a trace: its silence below is no retrace
    second = spso(
        jax.random.key(0),
        scenario,
        inertia_schedule=optax.linear_schedule(1.0, 0.2, ITERATIONS),
        **small,
    )
    assert len(traces) == traced
    np.testing.assert_array_equal(first.history, second.history)
    other = spso(
        jax.random.key(0), scenario, inertia_schedule=optax.constant_schedule(0.3), **small
    )
    assert len(traces) == traced and not np.array_equal(other.history, first.history)


@pytest.mark.slow  # init and step programs of their own
def test_a_hand_written_loop_of_ga_steps_is_ga_bitwise(scenario):
    settings = ga_settings(n_nodes=NODES, population=POPULATION)
    params = ga_params(mutation_rate=1.0 / (3 * NODES))
    init = jax.jit(ga_init, static_argnames="settings")
    step = jax.jit(ga_step, static_argnames="settings")
    key = jax.random.key(7)
    state = init(key, scenario, params, settings)
    history = []
    for generation in range(1, ITERATIONS):
        assert int(state.generation) == generation
        state = step(state, scenario, params, settings)
        history.append(state.best_cost)
    mine = ga_result(state, scenario, params, settings, jnp.stack(history))
    theirs = ga(key, scenario, n_nodes=NODES, population=POPULATION, iterations=ITERATIONS)
    _assert_same_result(mine, theirs)
    assert int(theirs.evaluations) >= POPULATION * (ITERATIONS + 1)


@pytest.mark.slow  # programs of their own
def test_ga_params_vmap_in_one_trace_and_a_known_genome_is_never_beaten_down(scenario):
    traces = []

    def counted_step(*arguments, **settings):  # runs only while a program is traced
        traces.append(1)
        return ga_step(*arguments, **settings)

    settings = ga_settings(**TINY)
    params = ga_params(mutation_rate=0.2)

    @jax.jit
    def sweep(rates):
        def one(rate):
            here = params._replace(crossover_rate=rate, mutation_rate=rate)
            return counted_step(
                ga_init(jax.random.key(1), scenario, here, settings), scenario, here, settings
            ).children

        return jax.vmap(one)(rates)

    by_kind = sweep(jnp.asarray([0.0, 0.5, 1.0]))  # 3 x (rates, N, P): x, y, z, genomes last
    sweep(jnp.asarray([0.1, 0.6, 0.9]))
    assert len(traces) == 1
    assert len(by_kind) == 3 and by_kind[0].shape == (3, TINY["n_nodes"], TINY["population"])
    children = np.stack(by_kind, axis=-1).swapaxes(1, 2)  # (rates, P, N, 3)
    # rates 0: neither crossed nor mutated, every child is one of the initial genomes (SBX's
    # mean - half gap returns a parent up to rounding)
    parents = np.stack(
        ga_init(jax.random.key(1), scenario, params, settings).genomes, axis=-1
    ).swapaxes(0, 1)
    gaps = np.abs(np.asarray(children[0])[:, None] - parents[None]).max(axis=(2, 3)).min(axis=1)
    assert gaps.max() <= 1e-3 * np.abs(parents).max()
    assert not np.array_equal(children[0], children[2])

    known_plan = spso(
        jax.random.key(2), scenario, n_nodes=NODES, population=POPULATION, iterations=ITERATIONS
    )
    cost = path_cost(known_plan.best_points, scenario)
    state = ga_init(
        jax.random.key(3),
        scenario,
        ga_params(mutation_rate=0.1),
        ga_settings(n_nodes=NODES, population=POPULATION),
        warm_start=known_plan.best_points,
    )
    assert np.isfinite(cost) and float(state.best_cost) <= float(cost) * (1 + 1e-5)

"""SPSO specifics: the search box, user jit, x64, redraws, settings and the paper-map quality bar.

Properties shared with the other optimisers are in test_optimizers.py."""

import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import SMALL

from spso_jax import (
    paper_scenario,
    path_cost,
    spherical_search_box,
    spso,
    swarm_init,
    swarm_params,
    swarm_settings,
    swarm_step,
    synthetic_terrain,
)
from spso_jax import spso as spso_module_function
from spso_jax.optimizers import swarm_plan
from spso_jax.optimizers.swarm_plan import default_update_groups


@pytest.fixture(scope="module")
def scenario(small_scenario):
    return small_scenario  # and SMALL: the programs test_optimizers.py compiled are reused


def test_omega_stays_in_search_box(scenario):
    result = spso(jax.random.key(3), scenario, **SMALL)
    box = spherical_search_box(scenario, SMALL["n_nodes"])
    # the box computed here and in the plan's program: float32 roundings apart
    slack = 1e-6 * np.abs(np.asarray(box.upper))
    assert np.all(np.asarray(result.best_omega) >= np.asarray(box.lower) - slack)
    assert np.all(np.asarray(result.best_omega) <= np.asarray(box.upper) + slack)
    # every particle of the swarm, step by step, pushed at the walls: moves of up to the box's
    # width with undamped inertia
    settings = swarm_settings(encoding="spherical", n_nodes=3, population=8, update_groups=2)
    params = swarm_params(inertia=1.0, inertia_damping=1.0, velocity_fraction=1.0)

    @jax.jit
    def positions(key):
        def step(state, _):
            state = swarm_step(state, scenario, params, settings)
            return state, state.position

        state = swarm_init(key, scenario, params, settings)
        return state.box, jax.lax.scan(step, state, None, length=6)[1]

    box, by_kind = positions(jax.random.key(4))  # the swarm's own box, as its steps clamp to it
    jax.tree.map(
        lambda ours, public: np.testing.assert_allclose(ours, public, rtol=1e-6),
        box,
        spherical_search_box(scenario, settings.n_nodes),
    )
    on_a_wall = 0
    for kind, steps in enumerate(by_kind):  # (steps, groups, N, P / groups)
        lower = np.asarray(box.lower)[:, kind, None]
        upper = np.asarray(box.upper)[:, kind, None]
        steps = np.asarray(steps)
        assert steps.shape == (6, 2, 3, 4)
        assert np.all((lower <= steps) & (steps <= upper)), f"variable kind {kind} left the box"
        on_a_wall += int(np.sum((steps == lower) | (steps == upper)))
    assert on_a_wall > 0  # some particles were clamped: the walls were tried


def test_user_jit_with_static_shapes_matches_call(scenario):
    jitted = jax.jit(spso_module_function, static_argnames=("n_nodes", "population", "iterations"))
    ours = jitted(jax.random.key(5), scenario, **SMALL)
    plain = spso(jax.random.key(5), scenario, **SMALL)
    np.testing.assert_allclose(ours.best_cost, plain.best_cost, rtol=1e-6)
    np.testing.assert_allclose(ours.best_points, plain.best_points, rtol=1e-5)


@pytest.mark.slow  # a float64 program of its own
def test_runs_under_x64(scenario):
    with jax.enable_x64(True):
        result = spso(jax.random.key(0), paper_scenario(synthetic_terrain(), "base"), **SMALL)
        assert result.best_points.dtype == jnp.float64
        assert np.isfinite(float(result.best_cost))
        assert np.all(np.diff(np.asarray(result.history)) <= 0)


@pytest.mark.slow  # a program of its own
def test_wholly_infeasible_start_is_redrawn_a_bounded_number_of_times(scenario):
    # a wall of threats around the start: every path collides, nothing becomes NaN
    walls = np.array(
        [
            [scenario.start[0] + dx, scenario.start[1] + dy, 100.0, 40.0]
            for dx in (-60, 0, 60)
            for dy in (-60, 0, 60)
            if dx or dy
        ]
    )
    trapped = scenario._replace(threats=jnp.asarray(walls, scenario.threats.dtype))
    result = spso(jax.random.key(0), trapped, **SMALL, max_init_draws=3)
    assert np.isinf(float(result.best_cost)) and not np.isnan(np.asarray(result.history)).any()
    assert int(result.evaluations) == SMALL["population"] * (SMALL["iterations"] + 3)


def test_default_update_groups_make_groups_of_about_fifty():
    assert [default_update_groups(p) for p in (500, 120, 100, 24, 23, 2)] == [10, 2, 2, 1, 1, 1]


def test_update_groups_must_divide_the_population(scenario):
    with pytest.raises(ValueError, match=r"update_groups must divide population \(20\), got 3"):
        spso(jax.random.key(0), scenario, **SMALL, update_groups=3)


@pytest.mark.slow  # a plan program per grouping
@pytest.mark.parametrize("groups", [1, 20])  # synchronous, one by one
def test_every_grouping_keeps_the_best_cost_falling(scenario, groups):
    result = spso(jax.random.key(0), scenario, **SMALL, update_groups=groups)
    assert np.all(np.diff(np.asarray(result.history)) <= 0)
    np.testing.assert_allclose(path_cost(result.best_points, scenario), result.best_cost, rtol=1e-5)


@pytest.mark.parametrize(
    "setting, value, message",
    [
        ("n_nodes", 0, "n_nodes must be >= 1"),
        ("population", 1, "population must be >= 2"),
        ("iterations", 0, "iterations must be >= 1"),
        ("inertia_damping", 1.5, "inertia_damping must be in (0, 1]"),
        ("velocity_fraction", 0.0, "velocity_fraction must be in (0, 1]"),
        ("cognitive", -1.0, "cognitive must be in [0, inf]"),
        ("azimuth_window", "north", "azimuth_window must be one of"),
    ],
)
def test_bad_settings_raise_before_tracing(scenario, setting, value, message, monkeypatch):
    # the jitted planner is never called, so nothing is traced or run, static or traced settings
    # alike
    calls = []
    monkeypatch.setattr(
        swarm_plan, "_swarm_plan", lambda *arguments, **settings: calls.append(settings)
    )
    with pytest.raises(ValueError, match=re.escape(message)):
        spso(jax.random.key(0), scenario, **{**SMALL, setting: value})
    assert calls == []
    spso(jax.random.key(0), scenario, **SMALL)  # the same call with good settings reaches it
    assert len(calls) == 1


@pytest.mark.slow  # paper-scale: 20 plans of 500 x 200
def test_christmas_reference_weights_reach_the_reference_program(christmas):
    """20 paper-size plans in one vmapped call: their median best cost <= 4800 (reference 4755).

    The costs are bimodal: about one run in eight takes the longer western route (about 5460), so
    a 10-seed mean crosses 4800 for 2 to 4 seed sets in 10 (README). The median of 20 exceeds 4800
    only when 10 runs do: at the measured share of runs above 4800 (0.13), about once in 14 000.
    """
    scenario = paper_scenario(christmas, "reference")
    keys = jax.random.split(jax.random.key(0), 20)
    results = jax.vmap(lambda k: spso(k, scenario, n_nodes=10, population=500, iterations=200))(
        keys
    )
    costs = np.asarray(results.best_cost)
    assert np.isfinite(costs).all()
    assert np.median(costs) <= 4800.0, costs


@pytest.mark.parametrize("window", ["bearing", "reference"])
def test_search_box_centres_its_azimuth_window_and_floors_the_steps(scenario, window):
    box = spherical_search_box(scenario, 4, azimuth_window=window, step_floor=0.5)
    dx, dy, _ = np.asarray(scenario.goal - scenario.start, np.float64)
    centre = (
        np.arctan2(dx, dy) if window == "bearing" else np.arctan2(dy, dx)
    )  # the MATLAB program's
    lower, upper = np.asarray(box.lower), np.asarray(box.upper)
    np.testing.assert_allclose((lower[:, 2] + upper[:, 2]) / 2, centre, rtol=1e-6)
    np.testing.assert_allclose((upper[:, 2] - lower[:, 2]) / 2, np.pi / 4, rtol=1e-6)
    r_max = 2 * np.linalg.norm(np.asarray(scenario.goal - scenario.start, np.float64)) / 4
    np.testing.assert_allclose(upper[:, 0], r_max, rtol=1e-6)
    np.testing.assert_allclose(lower[:, 0], 0.5 * 0.5 * r_max, rtol=1e-6)  # a quarter of r_max


@pytest.mark.slow  # a plan program of its own
def test_a_plan_keeps_the_step_floor_in_the_reference_window(scenario):
    result = spso(jax.random.key(6), scenario, **SMALL, step_floor=1.0, azimuth_window="reference")
    box = spherical_search_box(
        scenario, SMALL["n_nodes"], step_floor=1.0, azimuth_window="reference"
    )
    omega = np.asarray(result.best_omega)
    assert np.all(omega >= np.asarray(box.lower) - 1e-5) and np.all(
        omega <= np.asarray(box.upper) + 1e-5
    )
    np.testing.assert_allclose(path_cost(result.best_points, scenario), result.best_cost, rtol=1e-5)


@pytest.mark.slow  # a plan program per schedule
def test_an_inertia_schedule_sets_the_inertia_of_each_iteration(scenario):
    import optax

    key = jax.random.key(7)
    constant = spso(key, scenario, **SMALL, inertia_schedule=optax.constant_schedule(0.3))
    damped_by_one = spso(key, scenario, **SMALL, inertia=0.3, inertia_damping=1.0)
    np.testing.assert_allclose(constant.history, damped_by_one.history, rtol=1e-5)
    np.testing.assert_allclose(
        constant.best_points, damped_by_one.best_points, rtol=1e-5, atol=1e-3
    )
    falling = spso(
        key,
        scenario,
        **SMALL,
        inertia_schedule=optax.linear_schedule(1.2, 0.0, SMALL["iterations"]),
    )
    assert not np.array_equal(np.asarray(falling.history), np.asarray(constant.history))

"""SPSO and PSO as one program: the same plans bitwise, one compile, and which settings share it."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import SMALL

from spso_jax import paper_scenario, pso, spso, synthetic_terrain
from spso_jax.optimizers.shared_swarm import SHARED, SHARED_EVOSAX, shared_program, spso_or_pso


@pytest.fixture(scope="module")
def scenario():
    """The base case on the synthetic map."""
    return paper_scenario(synthetic_terrain(), "base")


@pytest.mark.slow  # three programs of its own; the shared program's settings: the tests below
def test_one_compiled_plan_is_spso_or_pso_bitwise(scenario):
    plan = jax.jit(
        lambda key, spherical, floor: spso_or_pso(spherical)(
            key, scenario, step_floor=floor, **SMALL
        )
    )
    key = jax.random.key(4)
    expected = {
        True: spso(key, scenario, step_floor=0.5, **SMALL),
        False: pso(key, scenario, **SMALL),
    }
    for spherical, floor in ((True, 0.5), (False, 0.0)):
        mine = plan(key, jnp.asarray(spherical), jnp.asarray(floor))
        for field, value in mine._asdict().items():
            np.testing.assert_array_equal(
                value, getattr(expected[spherical], field), err_msg=f"{spherical} {field}"
            )
    assert plan._cache_size() == 1
    assert not np.array_equal(
        expected[True].best_points, expected[False].best_points
    )  # two searches indeed


def test_spso_and_pso_settings_make_one_program_with_their_own_coefficients():
    spso_name, spso_static, spso_traced = shared_program(
        "spso", dict(population=20, step_floor=0.5, azimuth_window="bearing", max_init_draws=20)
    )
    pso_name, pso_static, pso_traced = shared_program("pso", dict(population=20))
    assert spso_name == pso_name == SHARED
    assert (
        spso_static == pso_static == dict(population=20)
    )  # settings at SPSO's defaults are dropped
    assert bool(spso_traced["spherical"]) and not bool(pso_traced["spherical"])
    assert float(spso_traced["step_floor"]) == 0.5 and float(pso_traced["step_floor"]) == 0.0
    assert (
        float(pso_traced["azimuth_range"])
        == float(pso_traced["angle_range"])
        == pytest.approx(np.pi / 4)
    )
    assert jax.tree.structure(spso_traced) == jax.tree.structure(pso_traced)


@pytest.mark.parametrize(
    "optimizer, settings",
    [
        ("ga", dict(population=20)),
        ("spso", dict(polish_steps=3)),  # the polish is SPSO's alone
        ("pso", dict(step_floor=0.5)),  # not a PSO setting: it fails as it would without sharing
    ],
)
def test_other_optimisers_and_settings_keep_their_own_program(optimizer, settings):
    assert shared_program(optimizer, settings) == (optimizer, settings, {})


def test_a_coefficient_out_of_range_is_named_before_any_tracing():
    with pytest.raises(ValueError, match="inertia must be in"):
        shared_program("pso", dict(inertia=-1.0))


def test_evosax_strategies_of_one_leaderboard_make_one_program_with_their_own_index():
    strategies = ("SNES", "CMA_ES")
    made = [shared_program("evosax", dict(strategy=name), strategies) for name in strategies]
    assert [name for name, _, _ in made] == [SHARED_EVOSAX] * 2
    assert made[0][1] == made[1][1] == dict(strategies=strategies)  # the strategy is traced
    assert [int(traced["strategy_index"]) for _, _, traced in made] == [0, 1]
    # one strategy alone, or one not among them, keeps its own program
    assert shared_program("evosax", dict(strategy="SNES"), ("SNES",))[0] == "evosax"
    assert shared_program("evosax", dict(strategy="xNES"), strategies)[0] == "evosax"
    assert shared_program("ga", dict(population=20), strategies)[0] == "ga"


def test_a_program_with_cma_es_among_its_strategies_is_not_spread_over_cpu_devices():
    from spso_jax.suite.tracks import _spread

    on_cpu = jax.default_backend() == "cpu"
    assert _spread(dict(strategies=("SNES", "CMA_ES"))) is not on_cpu
    assert _spread(dict(strategy="CMA_ES")) is not on_cpu
    assert _spread(dict(strategies=("SNES", "PSO")))

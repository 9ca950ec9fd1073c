"""Batched studies: shapes, a member equal to its flight run alone, one compile, fixed motion."""

import jax
import numpy as np
import pytest

from spso_jax import paper_scenario, synthetic_terrain
from spso_jax.dynamic import plan_dynamic
from spso_jax.study import PAPER_TESTS, _flights, run_study

TINY = dict(population=10, iterations=3, n_waypoints=5)  # 3 checkpoints


@pytest.fixture(scope="module")
def scenario():
    return paper_scenario(synthetic_terrain(), "base")


def test_member_equals_its_flight_and_compiles_once(scenario):
    key, motion = jax.random.key(0), jax.random.key(1)
    study = run_study(key, scenario, cases=("base", "safest"), motion_radii=(50.0, 200.0), runs=2,
                      motion_key=motion, **TINY)
    assert study.checkpoint_costs.shape == (2, 2, 2, 3)
    keys, motion_keys = jax.random.split(key, 2), jax.random.split(motion, 2)
    alone = plan_dynamic(keys[1], paper_scenario(synthetic_terrain(), "safest"), motion_radius=200.0,
                         motion_key=motion_keys[1], **TINY)
    np.testing.assert_allclose(study.checkpoint_costs[1, 1, 1], alone.checkpoint_costs, rtol=1e-5)
    np.testing.assert_allclose(study.waypoints[1, 1, 1], alone.waypoints, rtol=1e-5, atol=1e-3)
    compiled = _flights._cache_size()
    run_study(jax.random.key(5), scenario, cases=("shorter", "safer"), motion_radii=(100.0, 10.0), runs=2, **TINY)
    assert _flights._cache_size() == compiled


def test_same_motion_key_gives_every_optimiser_the_same_first_move(scenario):
    motion = jax.random.key(9)
    layouts = [run_study(jax.random.key(i), scenario, optimizer=name, runs=1, motion_key=motion, **TINY).threat_layouts
               for i, name in enumerate(("spso", "ga"))]
    # the move before the first plan depends on the motion key and the start only: the same for both
    np.testing.assert_array_equal(layouts[0][0, 0, 0, 0], layouts[1][0, 0, 0, 0])
    assert np.abs(np.asarray(layouts[0][0, 0, 0, 0] - scenario.threats)).max() > 1.0
    # the next move depends on the UAV only through the clearance test; it is mostly the same
    same = np.isclose(layouts[0][0, 0, 0, 1], layouts[1][0, 0, 0, 1]).all(axis=-1)
    assert same.mean() >= 0.5


def test_paper_presets_and_bad_input(scenario):
    assert PAPER_TESTS["radius_sweep"]["motion_radii"] == (50.0, 100.0, 200.0)
    assert PAPER_TESTS["averaged"]["runs"] == 10 and PAPER_TESTS["fixed_motion"]["runs"] == 1
    with pytest.raises(ValueError, match="case must be one of"):
        run_study(jax.random.key(0), scenario, cases=("bold",), **TINY)
    with pytest.raises(ValueError, match="runs must be >= 1"):
        run_study(jax.random.key(0), scenario, runs=0, **TINY)
    with pytest.raises(ValueError, match=r"motion_radius must be in \[0, inf\]"):
        run_study(jax.random.key(0), scenario, motion_radii=(50.0, -1.0), **TINY)

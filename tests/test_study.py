"""Batched studies: shapes, a member equal to its flight run alone, one compile (SPSO's and PSO's
alike), fixed motion."""

import jax
import numpy as np
import pytest
from flights import FLY as TINY  # the shared flight program: W = 5 (3 checkpoints)
from flights import fly

from spso_jax import move_threats, paper_scenario, synthetic_terrain
from spso_jax.batching.study import _flights, run_study


@pytest.fixture(scope="module")
def scenario():
    """The base case on the synthetic map."""
    return paper_scenario(synthetic_terrain(), "base")


# slow: a study program of its own; the fast tier runs the study's plan programs (test_cli.py)
@pytest.mark.slow
def test_member_equals_its_flight_and_compiles_once(scenario):
    key, motion = jax.random.key(0), jax.random.key(1)
    study = run_study(
        key,
        scenario,
        cases=("base", "safest"),
        motion_radii=(50.0, 200.0),
        runs=2,
        motion_key=motion,
        **TINY,
    )
    assert study.checkpoint_costs.shape == (2, 2, 2, 3)
    keys, motion_keys = jax.random.split(key, 2), jax.random.split(motion, 2)
    alone = fly()(keys[1], motion_keys[1], 200.0, paper_scenario(synthetic_terrain(), "safest"))
    np.testing.assert_allclose(study.checkpoint_costs[1, 1, 1], alone.checkpoint_costs, rtol=1e-5)
    np.testing.assert_allclose(study.waypoints[1, 1, 1], alone.waypoints, rtol=1e-5, atol=1e-3)
    compiled = _flights._cache_size()
    run_study(
        jax.random.key(5),
        scenario,
        cases=("shorter", "safer"),
        motion_radii=(100.0, 10.0),
        runs=2,
        **TINY,
    )
    assert _flights._cache_size() == compiled


@pytest.mark.slow  # a study program of its own and a PSO flight program
def test_spso_and_pso_studies_are_one_program_and_each_member_is_its_flight_alone(scenario):
    key, motion = jax.random.key(2), jax.random.key(3)
    spso_study = run_study(key, scenario, runs=2, motion_key=motion, **TINY)
    compiled = _flights._cache_size()
    pso_study = run_study(key, scenario, optimizer="pso", runs=2, motion_key=motion, **TINY)
    assert _flights._cache_size() == compiled  # PSO's flights ran SPSO's program
    keys, motion_keys = jax.random.split(key, 2), jax.random.split(motion, 2)
    for flight, study in ((fly(), spso_study), (fly(optimizer="pso"), pso_study)):
        alone = flight(keys[1], motion_keys[1], 50.0, scenario)
        np.testing.assert_allclose(
            study.checkpoint_costs[0, 0, 1], alone.checkpoint_costs, rtol=1e-5
        )
        np.testing.assert_allclose(study.waypoints[0, 0, 1], alone.waypoints, rtol=1e-5, atol=1e-3)
    assert not np.allclose(spso_study.waypoints, pso_study.waypoints)


@pytest.mark.slow  # two study programs of their own
def test_same_motion_key_gives_every_optimiser_the_same_first_move(scenario):
    motion = jax.random.key(9)
    flights = [
        run_study(jax.random.key(i), scenario, optimizer=name, runs=1, motion_key=motion, **TINY)
        for i, name in enumerate(("spso", "ga"))
    ]
    layouts = [flight.threat_layouts[0, 0, 0] for flight in flights]
    # the move before the first plan depends on the motion key and the start only: the same for both
    np.testing.assert_array_equal(layouts[0][0], layouts[1][0])
    assert np.abs(np.asarray(layouts[0][0] - scenario.threats)).max() > 1.0
    # the next move draws from the same key for both and differs only through each UAV's segment:
    # it is move_threats from that key, with the flight's own way-point 2 and the segment it flies
    # next
    second_key = jax.random.split(jax.random.split(motion, 1)[0], TINY["n_waypoints"] - 2)[0]
    for flight, layout in zip(flights, layouts, strict=True):
        here = scenario._replace(threats=layout[0])
        plan = flight.plans[0, 0, 0, 0]
        np.testing.assert_array_equal(
            move_threats(second_key, here, plan[1], 50.0, segment_end=plan[2]), layout[1]
        )


def test_bad_input(
    scenario,
):  # (the paper presets equal the paper experiment's config: test_cli.py)
    with pytest.raises(ValueError, match="case must be one of"):
        run_study(jax.random.key(0), scenario, cases=("bold",), **TINY)
    with pytest.raises(ValueError, match="runs must be >= 1"):
        run_study(jax.random.key(0), scenario, runs=0, **TINY)
    with pytest.raises(ValueError, match=r"motion_radius must be in \[0, inf\]"):
        run_study(jax.random.key(0), scenario, motion_radii=(50.0, -1.0), **TINY)

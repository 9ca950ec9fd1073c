"""Gradient polish: never a worse path, a smooth cost close to the true one, finite everywhere."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import SMALL

from spso_jax import (
    decode_spherical,
    paper_scenario,
    path_cost,
    spherical_search_box,
    spso,
    synthetic_terrain,
)
from spso_jax.optimizers.polish import bilinear_ground, polish, smooth_cost


@pytest.fixture(scope="module")
def scenario():
    """The base case on the synthetic map."""
    return paper_scenario(synthetic_terrain(), "base")


def test_bilinear_ground_hits_cell_centres_and_interpolates(scenario):
    heights = scenario.terrain.heights
    assert float(bilinear_ground(heights, jnp.float32(5.0), jnp.float32(7.0))) == pytest.approx(
        float(heights[6, 4])
    )
    middle = float(bilinear_ground(heights, jnp.float32(5.5), jnp.float32(7.0)))
    assert middle == pytest.approx(0.5 * float(heights[6, 4] + heights[6, 5]), rel=1e-6)


def test_polish_never_returns_a_worse_path(scenario):
    box = spherical_search_box(scenario, 5)
    omegas = jax.random.uniform(jax.random.key(0), (64, 5, 3), minval=box.lower, maxval=box.upper)
    costs = path_cost(decode_spherical(omegas, scenario), scenario)
    assert np.isinf(np.asarray(costs)).any() and np.isfinite(np.asarray(costs)).any()
    polished, polished_costs = jax.jit(
        jax.vmap(lambda o, c: polish(o, c, scenario, box, steps=60, learning_rate=3e-3))
    )(omegas, costs)
    assert (np.asarray(polished_costs) <= np.asarray(costs)).all()
    np.testing.assert_allclose(
        polished_costs, path_cost(decode_spherical(polished, scenario), scenario), rtol=1e-6
    )
    before, after = np.asarray(costs), np.asarray(polished_costs)
    assert (after < before).mean() > 0.3  # it often helps a random path
    assert (np.isinf(before) & np.isfinite(after)).any()  # and pulls some out of collision zones
    assert (np.asarray(polished) >= np.asarray(box.lower) - 1e-5).all()
    assert (np.asarray(polished) <= np.asarray(box.upper) + 1e-5).all()


@pytest.mark.slow  # two programs of their own
def test_smooth_cost_tracks_the_true_cost_and_stays_finite(scenario):
    box = spherical_search_box(scenario, 8)
    omegas = jax.random.uniform(jax.random.key(1), (256, 8, 3), minval=box.lower, maxval=box.upper)
    points = decode_spherical(omegas, scenario)
    true = np.asarray(path_cost(points, scenario))
    smooth = np.asarray(
        jax.jit(jax.vmap(lambda p: smooth_cost(p, scenario)))(points)
    )  # jitted: one program
    assert np.isfinite(smooth).all()
    finite = np.isfinite(true)
    assert np.corrcoef(true[finite], smooth[finite])[0, 1] > 0.95
    assert np.median(smooth[~finite]) > np.median(true[finite])  # collisions are penalised
    gradients = jax.jit(
        jax.vmap(jax.grad(lambda o: smooth_cost(decode_spherical(o, scenario), scenario)))
    )(omegas)
    assert np.isfinite(np.asarray(gradients)).all()


@pytest.mark.slow  # a plan program of its own
def test_spso_polish_option_only_lowers_the_cost(small_scenario):
    scenario, key = small_scenario, jax.random.key(3)  # SMALL: the plain plan's program is shared
    plain = spso(key, scenario, **SMALL)
    polished = spso(key, scenario, **SMALL, polish_steps=80)
    assert float(polished.best_cost) <= float(plain.best_cost)
    assert int(polished.evaluations) == int(plain.evaluations) + 1
    np.testing.assert_array_equal(polished.history, plain.history)
    with pytest.raises(ValueError, match="polish_steps must be >= 0"):
        spso(key, scenario, polish_steps=-1)

"""GA specifics: operator properties, the generations/iterations synonym and its settings."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax import ga, paper_scenario, synthetic_terrain
from spso_jax.optimizers.ga_operators import elites_and_worst, polynomial_mutation, power, sbx


def _uniforms(seed, count, shape):
    """``count`` arrays of uniforms in [0, 1) for the operators, from threefry."""
    return jax.random.uniform(jax.random.key(seed), (count, *shape))


def test_sbx_keeps_each_pair_mean_and_is_identity_without_crossover():
    first = jax.random.uniform(jax.random.key(0), (64, 4, 3)) * 100
    second = jax.random.uniform(jax.random.key(1), (64, 4, 3)) * 100
    u_beta, u_variable = _uniforms(0, 2, first.shape)
    crossed = jnp.ones((64, 1, 1), bool)
    child_a, child_b = sbx(u_beta, crossed, u_variable, first, second, jnp.float32(15.0))
    np.testing.assert_allclose(child_a + child_b, first + second, rtol=1e-5)
    assert not np.allclose(child_a, first)
    assert (
        0.4 < np.mean(~np.isclose(child_a, first, atol=1e-4)) < 0.6
    )  # a crossed pair crosses half its variables
    same_a, same_b = sbx(u_beta, ~crossed, u_variable, first, second, jnp.float32(15.0))
    np.testing.assert_allclose(same_a, first, atol=1e-4)
    np.testing.assert_allclose(same_b, second, atol=1e-4)


def test_power_is_within_its_stated_ulps_of_float64_and_never_nan():
    # the operators' bases: 2u and 1 / (2 (1 - u)) for float32 uniforms u, so 0 to 2^23
    base = np.concatenate(
        [[0.0, 2.0**-24, 0.5, 1.0, 2.0**23], np.geomspace(2.0**-24, 2.0**23, 4001)]
    ).astype(np.float32)
    for exponent in (0.0, 1 / 21, 1 / 16, 0.5, 1.0):
        got = np.asarray(power(jnp.asarray(base), jnp.float32(exponent)), np.float64)
        want = base.astype(np.float64) ** exponent  # 0 ** 0 = 1
        assert not np.isnan(got).any()
        np.testing.assert_allclose(got, want, rtol=2.0**-24 * (1.5 + 16 * exponent), atol=0)


def test_polynomial_mutation_rate_and_reach():
    genomes = jnp.full((2000, 5, 3), 50.0)
    lower, upper = jnp.zeros((1, 5, 3)), jnp.full((1, 5, 3), 100.0)
    u_spread, u_mutate = _uniforms(3, 2, genomes.shape)
    mutated = polynomial_mutation(
        u_spread, u_mutate, genomes, lower, upper, jnp.float32(0.1), jnp.float32(20.0)
    )
    changed = np.asarray(mutated != genomes)
    assert abs(changed.mean() - 0.1) < 0.01
    delta = np.abs(np.asarray(mutated - genomes))[changed]
    assert delta.max() <= 100.0 and np.median(delta) < 10.0  # eta = 20 keeps most steps small


@pytest.mark.parametrize("seed", range(4))
def test_elites_and_worst_equal_the_stable_argsort_with_ties(seed):
    rng = np.random.default_rng(seed)
    # few distinct values, infeasible ones among them: many ties at both ends
    values = np.array([3.0, 1.0, 7.0, np.inf], np.float32)
    costs, child_costs = (jnp.asarray(rng.choice(values, 40)) for _ in range(2))
    for elites in (1, 2, 5):
        elite, worst = elites_and_worst(costs, child_costs, elites)
        np.testing.assert_array_equal(elite, np.argsort(np.asarray(costs), kind="stable")[:elites])
        np.testing.assert_array_equal(
            worst, np.argsort(np.asarray(child_costs), kind="stable")[40 - elites :]
        )


@pytest.mark.parametrize(
    "setting, value, message",
    [
        ("tournament_size", 11, r"tournament_size must be in \[1, population=10\], got 11"),
        ("elites", 10, r"elites must be in \[0, population - 1 = 9\], got 10"),
        ("crossover_rate", 1.5, r"crossover_rate must be in \[0, 1\], got 1.5"),
        ("mutation_eta", -1.0, r"mutation_eta must be in \[0, inf\], got -1"),
    ],
)
def test_bad_ga_settings(setting, value, message):
    scenario = paper_scenario(synthetic_terrain(), threats=np.zeros((0, 4)))
    with pytest.raises(ValueError, match=message):
        ga(jax.random.key(0), scenario, n_nodes=3, population=10, iterations=2, **{setting: value})

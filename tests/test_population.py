"""The counter-hash uniforms of the swarm and GA: uniform, independent across counters, and
addressable element by element."""

import jax
import jax.numpy as jnp
import numpy as np

from spso_jax.optimizers.population import hashed_uniform, stream_seed, uniform_at

COUNT = 200_000


def _ks_statistic(sample):
    """Kolmogorov-Smirnov distance of a sample from the uniform distribution on [0, 1)."""
    x = np.sort(np.asarray(sample, np.float64))
    n = x.size
    return max(np.max(np.arange(1, n + 1) / n - x), np.max(x - np.arange(n) / n))


def test_hashed_uniforms_are_uniform_in_the_unit_interval():
    seed = stream_seed(jax.random.key(0))
    draws = np.asarray(jax.jit(hashed_uniform, static_argnums=2)(seed, 3, (COUNT,)))
    assert draws.min() >= 0.0 and draws.max() < 1.0
    # KS at the 0.1% level: D < 1.95 / sqrt(n)
    assert _ks_statistic(draws) < 1.95 / np.sqrt(COUNT)
    # chi-square over 100 equal bins: 99 degrees of freedom, 0.1% critical value 148.2
    counts = np.bincount((draws * 100).astype(int), minlength=100)
    expected = COUNT / 100
    assert ((counts - expected) ** 2 / expected).sum() < 148.2


def test_consecutive_counters_and_seeds_give_uncorrelated_streams():
    seeds = [stream_seed(key) for key in jax.random.split(jax.random.key(1), 2)]
    streams = [
        np.asarray(hashed_uniform(seed, counter, (COUNT,))) for seed in seeds for counter in (0, 1)
    ]
    bound = 4.0 / np.sqrt(COUNT)  # four standard errors of a correlation coefficient
    for i in range(len(streams)):
        for j in range(i + 1, len(streams)):
            assert abs(np.corrcoef(streams[i], streams[j])[0, 1]) < bound, (i, j)
    # neighbouring elements of one stream are uncorrelated too
    assert abs(np.corrcoef(streams[0][:-1], streams[0][1:])[0, 1]) < bound


def test_uniform_at_gives_the_same_numbers_in_any_layout():
    seed = stream_seed(jax.random.key(2))
    flat = hashed_uniform(seed, 7, (4, 5, 3))
    transposed = jnp.arange(60, dtype=jnp.uint32).reshape(4, 5, 3).transpose(2, 0, 1)
    np.testing.assert_array_equal(
        uniform_at(seed, 7, transposed), np.asarray(flat).transpose(2, 0, 1)
    )
    assert not np.array_equal(np.asarray(hashed_uniform(seed, 8, (4, 5, 3))), np.asarray(flat))

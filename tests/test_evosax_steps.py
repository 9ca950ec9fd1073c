"""The evosax steps of spso_jax.optimizers.evosax_steps against evosax's own."""

import collections

import evosax.algorithms
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats

from spso_jax.optimizers.evosax_steps import XNES, DifferentialEvolution, index_excluding

DRAWS = 2000


def test_index_excluding_is_uniform_over_the_indices_left():
    keys = jax.random.split(jax.random.key(0), 20000)
    draws = jax.vmap(lambda key: index_excluding(key, jnp.array([7, 3, 10]), 10))(keys)
    counts = collections.Counter(np.asarray(draws).tolist())
    assert sorted(counts) == [0, 1, 2, 4, 5, 6, 8, 9]  # 10 is out of range: it excludes nothing
    assert stats.chisquare(list(counts.values())).pvalue > 1e-3


def _coded_trials(strategy_class, elitism: bool, crossover_rate: float, key):
    """The base, partners and trial vectors of DRAWS generations' asks of six members coded so
    that each trial reveals its indices: member i is (i, i^2) and F = 1/64, exact in float32."""
    size, weight = 6, 1 / 64
    population = jnp.stack([jnp.arange(size), jnp.arange(size) ** 2], axis=1).astype(jnp.float32)
    fitness = jnp.array([3.0, 1.0, 4.0, 0.5, 9.0, 2.0])  # member 3 is the best
    strategy = strategy_class(population_size=size, solution=jnp.zeros(2))
    params = strategy.default_params.replace(
        elitism=elitism,
        crossover_rate=crossover_rate,
        differential_weight=weight,
        differential_weight_min=weight,
        differential_weight_max=weight,
    )
    state = strategy.init(jax.random.key(1), population, fitness, params)
    keys = jax.random.split(key, DRAWS)
    trials = jax.vmap(lambda k: strategy.ask(k, state, params)[0])(keys)  # (DRAWS, size, 2)
    trials = np.asarray(trials, np.float64)
    base = np.rint(trials[..., 0])
    difference = np.rint((trials[..., 0] - base) / weight)  # b - c
    square_difference = np.rint((trials[..., 1] - base**2) / weight)  # b^2 - c^2
    total = square_difference / np.where(difference == 0, 1, difference)  # b + c
    partners = ((total + difference) / 2, (total - difference) / 2)
    return base, partners, trials, np.asarray(population)


@pytest.mark.parametrize("elitism", [False, True])
def test_differential_evolution_draws_partners_as_evosax_does(elitism):
    ours = _coded_trials(DifferentialEvolution, elitism, 1.0, jax.random.key(2))
    theirs = _coded_trials(evosax.algorithms.DifferentialEvolution, elitism, 1.0, jax.random.key(3))
    for base, (b, c), _, _ in (ours, theirs):
        member = np.arange(6)[None, :]
        if elitism:
            assert np.all(base == 3)
        else:
            assert np.all(base != member)
        other = [np.where(base == member, -1, base), member]
        assert np.all(b != c) and all(np.all((b != o) & (c != o)) for o in other)
    # the same distribution of (target, base, b, c): a chi-square test of homogeneity
    tables = [
        collections.Counter(
            zip(np.tile(np.arange(6), DRAWS), *(a.ravel() for a in (x, *bc)), strict=True)
        )
        for x, bc, _, _ in (ours, theirs)
    ]
    cells = sorted(set(tables[0]) | set(tables[1]))
    # every allowed combination is drawn: 6 targets x 5 bases x 12 ordered partners, or with
    # elitism 5 targets x 12 and, for the best as its own base, 20
    assert len(cells) == (5 * 12 + 20 if elitism else 6 * 5 * 12)
    counts = np.array([[table[cell] for cell in cells] for table in tables])
    assert stats.chi2_contingency(counts).pvalue > 1e-3


def test_differential_evolution_crossover_keeps_all_but_the_forced_dimension():
    _, _, trials, population = _coded_trials(DifferentialEvolution, False, 0.0, jax.random.key(4))
    changed = trials != population[None]
    assert np.all(changed.sum(axis=-1) == 1)  # b != c: the forced dimension always moves
    assert 0.4 < changed[..., 0].mean() < 0.6


@jax.numpy_rank_promotion("allow")  # evosax's own steps broadcast ranks
def test_xnes_steps_equal_evosaxs_within_float_rounding():
    size, dims = 16, 5
    ours, theirs = (
        cls(population_size=size, solution=jnp.zeros(dims))
        for cls in (XNES, evosax.algorithms.xNES)
    )
    params = theirs.default_params
    states = [s.init(jax.random.key(0), jnp.ones(dims), params) for s in (ours, theirs)]
    for generation in range(5):
        key = jax.random.key(10 + generation)
        asked = [s.ask(key, state, params) for s, state in zip((ours, theirs), states, strict=True)]
        np.testing.assert_allclose(asked[0][0], asked[1][0], rtol=1e-5, atol=1e-6)
        fitness = jnp.sum(asked[1][0] ** 2, axis=1)
        states = [
            s.tell(key, population, fitness, state, params)[0]
            for s, (population, state) in zip((ours, theirs), asked, strict=True)
        ]
        for field in ("mean", "std", "B"):
            np.testing.assert_allclose(
                getattr(states[0], field), getattr(states[1], field), rtol=1e-5, atol=1e-6
            )

"""Studies in chunks: the same flights and plans bitwise whatever the chunk size, the chunking
itself, and the chunk size a machine allows."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flights import FLY

from spso_jax import paper_scenario, run_flights, run_plans, synthetic_terrain
from spso_jax.batching import chunks
from spso_jax.batching.chunks import Chunk, chunk_bounds, chunk_members, resolve_chunk_size

FLIGHTS = 5
PLAN = dict(n_nodes=4, population=12, iterations=3)


@pytest.fixture(scope="module")
def scenario():
    return paper_scenario(synthetic_terrain(), "base")


def _inputs(scenario, count=FLIGHTS):
    return (
        jax.random.split(jax.random.key(3), count),
        jax.random.split(jax.random.key(4), count),
        jnp.asarray(np.resize([50.0, 200.0, 0.0], count)),
        jnp.tile(jnp.asarray(scenario.weights), (count, 1)),
    )


def _same(first, second) -> list[str]:
    """The fields of two results that differ anywhere (bitwise)."""
    return [
        name
        for name, a, b in zip(first._fields, first, second, strict=True)
        if not np.array_equal(np.asarray(a), np.asarray(b))
    ]


def test_chunk_bounds_cover_the_batch_once_in_order():
    bounds = chunk_bounds(11, 4)
    assert bounds == [Chunk(0, 0, 4), Chunk(1, 4, 8), Chunk(2, 8, 11)]
    assert chunk_bounds(4, 4) == [Chunk(0, 0, 4)]


def test_the_last_chunk_is_padded_with_copies_of_its_first_member():
    keys = jax.random.split(jax.random.key(0), 5)
    members = (keys, np.arange(5.0))
    padded_keys, values = chunk_members(members, Chunk(1, 4, 5), 3)
    np.testing.assert_array_equal(values, [4.0, 4.0, 4.0])
    data = jax.random.key_data(padded_keys)
    np.testing.assert_array_equal(data, np.repeat(jax.random.key_data(keys)[4:5], 3, axis=0))


@pytest.mark.slow  # two flight programs of their own; the fast tier has the plans' check
def test_flights_are_bitwise_the_same_whatever_the_chunk_size(scenario):
    inputs = _inputs(scenario)
    whole = run_flights(*inputs, scenario, chunk_size=FLIGHTS, **FLY)
    chunked = run_flights(*inputs, scenario, chunk_size=2, **FLY)  # 3 chunks, the last padded
    assert whole.flown_cost.shape == chunked.flown_cost.shape == (FLIGHTS,)
    assert _same(whole, chunked) == []
    assert np.unique(np.asarray(whole.flown_cost)).size == FLIGHTS  # five different flights


@pytest.mark.slow  # a plan program per chunk size; the fast tier has the chunks' bounds and padding
def test_plans_are_bitwise_the_same_whatever_the_chunk_size(scenario):
    keys, weights = _inputs(scenario, 7)[::3]
    whole = run_plans(keys, weights, scenario, chunk_size=7, **PLAN)
    chunked = run_plans(keys, weights, scenario, chunk_size=3, **PLAN)
    assert _same(whole, chunked) == []


def test_default_chunk_size_is_a_few_runs_a_cpu_device_and_never_more_than_the_study():
    devices = len(jax.local_devices())
    assert resolve_chunk_size(None, 10_000, 1000) == chunks.CPU_MEMBERS_PER_DEVICE * devices
    assert resolve_chunk_size(None, 3, 1000) == 3
    assert resolve_chunk_size(5, 3, 1000) == 3


def test_a_chunk_that_cannot_fit_is_refused_naming_the_setting(monkeypatch):
    monkeypatch.setattr(chunks, "free_memory", lambda device=None: 2**30)  # 1 GiB free
    per_member = chunks.member_bytes(population=500, nodes=8, iterations=200, plans=8)
    allowed = int(chunks.MEMORY_SHARE * 2**30) // per_member
    assert resolve_chunk_size(allowed, 10**6, per_member) == allowed
    with pytest.raises(ValueError, match=rf"chunk_size must be at most {allowed} here"):
        resolve_chunk_size(allowed + 1, 10**6, per_member)
    with pytest.raises(ValueError, match="population, n_nodes, iterations: one run needs"):
        resolve_chunk_size(None, 10, 2**31)
    with pytest.raises(ValueError, match="chunk_size must be >= 1"):
        resolve_chunk_size(0, 10, per_member)


@pytest.mark.slow  # a program compiled for this check only
def test_the_memory_estimate_covers_what_xla_allocates_for_a_chunk(scenario):
    """The estimate per flight is at least XLA's own analysis of the compiled chunk."""
    from spso_jax.batching.study import lower_flights

    size = 4
    batch = lower_flights(*_inputs(scenario, size), scenario, **FLY)
    analysis = batch.lowered.compile().memory_analysis()
    allocated = analysis.temp_size_in_bytes + analysis.output_size_in_bytes
    checkpoints = FLY["n_waypoints"] - 2
    estimate = chunks.member_bytes(
        population=FLY["population"],
        nodes=checkpoints,
        iterations=FLY["iterations"],
        plans=checkpoints,
    )
    assert size * estimate >= allocated
    assert size * estimate <= 20 * allocated  # and not wildly above it

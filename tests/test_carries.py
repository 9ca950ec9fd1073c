"""Loop carries batched from the start: the same values, batched under vmap wherever a reference is."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax._xla import batched_like


def test_values_are_unchanged_and_follow_the_references_batching():
    carry = (jnp.arange(3.0), jnp.int32(-1), jnp.array([jnp.inf, jnp.nan]))
    references = (jnp.array([0.0, jnp.nan]), jnp.zeros((0, 2)))  # NaN and an empty leaf are fine
    same = batched_like(carry, references)
    for a, b in zip(same, carry):
        np.testing.assert_array_equal(a, b)
        assert a.dtype == b.dtype
    # under vmap over the references the carry comes out batched: out_axes=None refuses it
    batched = jax.vmap(lambda r: batched_like(carry, (r, references[1])))(jnp.ones((4, 2)))
    for a, b in zip(batched, carry):
        np.testing.assert_array_equal(a, np.broadcast_to(b, (4,) + b.shape))
    with pytest.raises(ValueError, match="out_axes"):
        jax.vmap(lambda r: batched_like(carry, r), out_axes=None)(jnp.ones((4, 2)))
    # ... and stays unbatched when no reference is batched
    plain = jax.vmap(lambda r: batched_like(carry, references), out_axes=None)(jnp.ones((4, 2)))
    np.testing.assert_array_equal(plain[0], carry[0])


def test_keys_pass_through_and_key_references_count():
    keys = jax.random.split(jax.random.key(0), 3)
    (key,) = batched_like((jax.random.key(1),), keys[0])
    assert jax.random.key_data(key).tolist() == jax.random.key_data(jax.random.key(1)).tolist()
    counts = jax.vmap(lambda k: batched_like(jnp.float32(2.0), k))(keys)
    np.testing.assert_array_equal(counts, [2.0, 2.0, 2.0])

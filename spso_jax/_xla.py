"""Loop carries batched from the start under ``vmap``, so that each batched loop is traced once."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp


def _is_key(leaf) -> bool:
    """Whether ``leaf`` is a typed PRNG key array."""
    return jax.dtypes.issubdtype(jnp.result_type(leaf), jax.dtypes.prng_key)


def _any_leaf_flag(references) -> jax.Array:
    """A () bool computed from every leaf of ``references``: batched under vmap wherever one of them is."""
    flags = []
    for leaf in jax.tree.leaves(references):
        if _is_key(leaf):
            leaf = jax.random.key_data(leaf)
        if jnp.size(leaf):  # an empty leaf (standing threats' velocities) has no element to read
            flags.append(jnp.ravel(jnp.asarray(leaf))[0] != 0)
    return functools.reduce(jnp.logical_or, flags, jnp.bool_(False))


def batched_like(carry, references):
    """``carry`` with the same values, batched under ``vmap`` wherever any leaf of ``references`` is.

    ``lax.scan`` and ``lax.while_loop`` under ``vmap`` trace their body again for every carry
    that the body turns from unbatched into batched, and nested loops multiply those passes
    (a batched flight traced its optimiser several times over). A carry that starts batched
    takes one pass. Each leaf becomes ``select(flag, x, x)`` with a flag computed from the
    references: the same value whatever the flag, which XLA folds back to ``x``; unbatched, it is
    ``x`` as it was. Typed PRNG keys in ``carry`` are left as they are.

    Args:
      carry: a pytree of arrays, the loop's initial carry (or part of it).
      references: a pytree of arrays (keys included) whose batching the carry should follow.
    """
    flag = _any_leaf_flag(references)

    def follow(x):
        if _is_key(x):
            return x
        x = jnp.asarray(x)
        return jax.lax.select(jnp.broadcast_to(flag, x.shape), x, x)

    return jax.tree.map(follow, carry)

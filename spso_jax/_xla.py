"""XLA:CPU workarounds: carries batched from the start, kernels by layout, values kept unfused."""

from __future__ import annotations

import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp


def _is_key(leaf) -> bool:
    """Whether ``leaf`` is a typed PRNG key array."""
    return jax.dtypes.issubdtype(jnp.result_type(leaf), jax.dtypes.prng_key)


def _any_leaf_flag(references) -> jax.Array:
    """A () bool computed from every leaf of ``references``: batched under vmap where one is."""
    flags = []
    for leaf in jax.tree.leaves(references):
        if _is_key(leaf):
            leaf = jax.random.key_data(leaf)
        if jnp.size(leaf):  # an empty leaf (standing threats' velocities) has no element to read
            flags.append(jnp.ravel(jnp.asarray(leaf))[0] != 0)
    return functools.reduce(jnp.logical_or, flags, jnp.bool_(False))


def batched_like(carry, references):
    """``carry`` with the same values, batched under ``vmap`` where any leaf of ``references`` is.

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


def rows_unless_vmapped(rows_kernel: Callable, arrays_kernel: Callable) -> Callable:
    """``f(rows, scenario)``: ``rows_kernel`` called as it is, ``arrays_kernel`` under any ``vmap``.

    Both compute the same (B,) costs of B paths given as rows (..., B); on CPU they compile
    differently. With the decoder's rows fused straight into the cost kernel, a swarm's group step
    is half as many small loops, and an unbatched plan costs mostly the launches of its loops, so
    the rows are faster there. But the terrain lookup inside the kernel's loop then keeps that
    loop from vectorising, and under ``vmap`` (the batched flights) the arrays' layout is faster.
    Traced shapes do not show ``vmap``'s axes, so ``f`` is a ``custom_vmap`` whose rule picks the
    arrays (benchmarks/compare_revisions.py --single and --flights time both uses).

    Args:
      rows_kernel, arrays_kernel: ``(rows, scenario) -> (B,) costs``; ``rows`` a tuple of
        (N, B) arrays, ``scenario`` a :class:`~spso_jax.Scenario`.
    """

    @jax.custom_batching.custom_vmap
    def evaluate(rows, scenario):
        return rows_kernel(rows, scenario)

    @evaluate.def_vmap
    def evaluate_batched(axis_size, in_batched, rows, scenario):
        del axis_size
        leaves, tree = jax.tree.flatten((rows, scenario))
        axes = tuple(0 if batched else None for batched in jax.tree.leaves(in_batched))
        costs = jax.vmap(
            lambda *args: arrays_kernel(*jax.tree.unflatten(tree, args)), in_axes=axes
        )(*leaves)
        return costs, True

    return evaluate


def unfoldable_one(count: jax.Array, dtype) -> jax.Array:
    """A () 1 of ``dtype`` that XLA cannot fold, read from a test on ``count`` it cannot decide.

    Args:
      count: a () integer, never negative, known only at run time (an iteration counter).
      dtype: the floating-point dtype of the 1.
    """
    return jnp.where(count >= 0, 1.0, 2.0).astype(dtype)


def stored(x: jax.Array, one: jax.Array) -> jax.Array:
    """``x`` exactly, computed once and stored rather than copied into each loop that reads it.

    XLA on CPU copies a cheap elementwise producer into every fused loop that reads it, so an
    update read by several loops runs once in each of them. A division is an operation XLA
    computes once and stores: ``x`` is divided by a 1 it cannot fold (docs/performance.md, "XLA
    workarounds"). ``one`` must come from outside the loop that computes ``x``: made
    inside, XLA hoists ``1 / one`` out of the loop and multiplies by it, which it copies again.
    ``jax.lax.optimization_barrier`` does not serve here: XLA:CPU drops it, and the update is
    copied into each reader as without it.

    Args:
      x: a floating-point array.
      one: a () 1 of ``x``'s dtype from :func:`unfoldable_one`.

    Returns:
      ``x``, bitwise.
    """
    return x / one


def kept_apart(f: Callable, x, count: jax.Array):
    """``f(x)`` in a computation of its own, none of it fused into the loops that read the result.

    Where a value meets several consumers in one computation (a loop of one trip is inlined), XLA
    on CPU copies the cheap tail of its producer into each of them, and a large kernel splits into
    many loops. Run inside a conditional on a test XLA cannot decide, ``f`` stays whole
    (docs/performance.md, "XLA workarounds", ``update_groups=1``). An
    ``optimization_barrier`` on ``f(x)`` does not serve: XLA:CPU drops it and fuses as without
    it. Under ``vmap`` over ``count`` the conditional becomes a select: the value is the same.

    Args:
      f: a function of ``x``, returning a pytree of arrays.
      x: a pytree of arrays, ``f``'s argument.
      count: a () integer, never negative, known only at run time (an iteration counter).

    Returns:
      ``f(x)``.
    """

    def unused(x):
        return jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), jax.eval_shape(f, x))

    return jax.lax.cond(count >= 0, f, unused, x)

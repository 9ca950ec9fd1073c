"""A kernel in two layouts: rows for an unbatched call, stacked arrays under ``vmap``."""

from __future__ import annotations

from collections.abc import Callable

import jax

from .cost import cost_by_axis, cost_of_rows
from .paths import path_arrays, path_rows


def rows_unless_vmapped(rows_kernel: Callable, arrays_kernel: Callable) -> Callable:
    """``f(rows, scenario)``: ``rows_kernel`` when called as it is, ``arrays_kernel`` under any ``vmap``.

    Both compute the same (B,) costs of B paths given as rows (..., B); on CPU they compile
    differently. With the decoder's rows fused straight into the cost kernel, a swarm's group step
    is about 40 small loops instead of about 80, and an unbatched plan costs mostly the launches
    of its loops: 3 to 4 times faster for every group size from 10 to 100 particles. But the
    terrain lookup inside the kernel's loop then keeps that loop from vectorising, and under
    ``vmap`` (the batched flights) the arrays' layout is 1.6 times faster. Traced shapes do not
    show ``vmap``'s axes, so ``f`` is a ``custom_vmap`` whose rule picks the arrays (measured in
    benchmarks/README.md, "Two layouts of the swarm's kernel").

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


def _cartesian_rows(nodes, scenario) -> jax.Array:
    """Costs of B paths' free nodes (3 x (N, B)), each node's row straight into the kernel."""
    return cost_of_rows(*path_rows(nodes, scenario), scenario)


def _cartesian_arrays(nodes, scenario) -> jax.Array:
    """:func:`_cartesian_rows` through (N + 2, B) arrays."""
    return cost_by_axis(*path_arrays(nodes, scenario), scenario)


# (B,) costs of B paths' free nodes by kind (x, y, z: 3 x (N, B)): the Cartesian swarm's and the GA's kernel
cartesian_costs = rows_unless_vmapped(_cartesian_rows, _cartesian_arrays)

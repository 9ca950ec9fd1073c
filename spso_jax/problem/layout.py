"""The Cartesian cost kernel in two layouts (rows unbatched, stacked arrays under ``vmap``), and
compact."""

from __future__ import annotations

import jax

from .._xla import rows_unless_vmapped
from .compact_cost import compact_costs
from .cost import cost_by_axis, cost_of_rows
from .paths import path_arrays, path_rows


def _cartesian_rows(nodes, scenario) -> jax.Array:
    """Costs of B paths' free nodes (3 x (N, B)), each node's row straight into the kernel."""
    return cost_of_rows(*path_rows(nodes, scenario), scenario)


def _cartesian_arrays(nodes, scenario) -> jax.Array:
    """:func:`_cartesian_rows` through (N + 2, B) arrays."""
    return cost_by_axis(*path_arrays(nodes, scenario), scenario)


# (B,) costs of B paths' free nodes by kind (x, y, z: 3 x (N, B)): the Cartesian swarm's and
# the GA's kernel
cartesian_costs = rows_unless_vmapped(_cartesian_rows, _cartesian_arrays)


def compact_cartesian_costs(nodes, scenario) -> jax.Array:
    """:data:`cartesian_costs` by the compact kernel (an optimiser's ``cost_kernel="compact"``)."""
    return compact_costs(*path_arrays(nodes, scenario), scenario)


# an optimiser's cost_kernel -> its Cartesian costs of free nodes by kind
CARTESIAN_COSTS = {"unrolled": cartesian_costs, "compact": compact_cartesian_costs}

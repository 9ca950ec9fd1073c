"""Motion risk: how deep a plan's next way-points may sit in a danger band once the threats move.

In a dynamic flight the threats move after every flown segment, and a UAV that a move leaves
inside a danger band pays for it on its next segment whatever it plans then. The risk of a plan
is that cost, expected: for each of its next few free nodes and each threat, the mean depth
(R + D + S) - d, clipped at 0, over the places the threat may have moved to by the time the
UAV stands there. A threat reaches up to ``reach`` a move; after j moves its centre is spread,
as an approximation of the random walk, over the disc of radius ``reach * sqrt(j)``, sampled
at :data:`SAMPLES` fixed points. Places inside the node's collision zone are left out, as the
motion itself rejects them.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .scenario import Scenario

SAMPLES = 32  # fixed points of the disc a moved threat's centre is spread over
_GOLDEN_ANGLE = 2.399963229728653  # pi (3 - sqrt 5): the sunflower pattern's turn per point


def _disc(dtype) -> tuple[jax.Array, jax.Array]:
    """(SAMPLES,) x and y of points spread evenly over the unit disc (a sunflower pattern)."""
    index = jnp.arange(SAMPLES, dtype=dtype)
    radius = jnp.sqrt((index + 0.5) / SAMPLES)
    angle = index * _GOLDEN_ANGLE
    return radius * jnp.cos(angle), radius * jnp.sin(angle)


def motion_risk(
    xs: jax.Array, ys: jax.Array, scenario: Scenario, reach: jax.Array, nodes: int
) -> jax.Array:
    """The expected danger-band depth at the next ``nodes`` free nodes, summed (J2's units).

    Node ``scenario.pinned_nodes + j`` (0-based among the free nodes; the first not pinned is
    the way-point flown to next) stands against each threat moved j + 1 times. Nodes past the
    last free one add nothing. With ``reach`` <= 0 (threats that stand still) the risk is 0.

    Args:
      xs, ys: (N, ...) the free nodes' x and y, grid units, for any batch shape.
      scenario: the problem (threats as they stand now, D, S, pinned nodes).
      reach: () how far a threat may move at each way-point, grid units (traced).
      nodes: how many nodes ahead are counted, >= 1, static.

    Returns:
      (...) the summed expected depth of every counted node in every threat's danger band.
    """
    dtype = xs.dtype
    total = jnp.zeros(xs.shape[1:], dtype)
    threats = scenario.threats.astype(dtype)
    if threats.shape[0] == 0:
        return total
    reach = jnp.asarray(reach, dtype)
    inner = threats[:, 3] + jnp.asarray(scenario.drone_size, dtype)  # (K,)
    outer = inner + jnp.asarray(scenario.danger_distance, dtype)
    disc_x, disc_y = (axis[None] for axis in _disc(dtype))  # (1, SAMPLES)
    pinned = jnp.asarray(scenario.pinned_nodes, jnp.int32)
    last = xs.shape[0] - 1
    batch = (1,) * (xs.ndim - 1)  # the nodes' batch axes, before (K, SAMPLES)
    inner, outer = (jnp.reshape(bound, batch + (-1, 1)) for bound in (inner, outer))
    for ahead in range(nodes):
        index = pinned + ahead
        x, y = xs[jnp.minimum(index, last)], ys[jnp.minimum(index, last)]  # (...)
        spread = reach * jnp.sqrt(jnp.asarray(ahead + 1, dtype))
        centre_x = jnp.reshape(threats[:, 0, None] + spread * disc_x, batch + (-1, SAMPLES))
        centre_y = jnp.reshape(threats[:, 1, None] + spread * disc_y, batch + (-1, SAMPLES))
        distance = jnp.hypot(x[..., None, None] - centre_x, y[..., None, None] - centre_y)
        possible = distance >= inner
        depth = jnp.where(possible, jnp.maximum(outer - distance, 0.0), 0.0)
        mean_depth = jnp.sum(depth, axis=-1) / jnp.maximum(jnp.sum(possible, axis=-1), 1)
        total = total + jnp.where(index <= last, jnp.sum(mean_depth, axis=-1), 0.0)
    return jnp.where(reach > 0, total, 0.0)


def path_motion_risk(points: jax.Array, scenario: Scenario, reach: jax.Array, nodes: int):
    """:func:`motion_risk` of one (N + 2, 3) path, start and goal included: ()."""
    return motion_risk(points[1:-1, 0], points[1:-1, 1], scenario, reach, nodes)

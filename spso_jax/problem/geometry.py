"""Plane geometry of paths and threats: point-to-segment distances and segment clearances."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def distance_sq_from_parts(
    along: jax.Array, cross: jax.Array, length_sq: jax.Array, start_sq: jax.Array, end_sq: jax.Array
) -> jax.Array:
    """Squared distance from a point x to the segment from a to b, decided as DistP2S decides it.

    The perpendicular distance when its foot falls inside the segment (the reference's
    ``dot1 * dot2 >= 0``, with dot1 = |b - a|^2 - dot2, is 0 <= dot2 <= |b - a|^2), else the
    nearer end; a zero-length segment gives the distance to its ends. The cost kernel passes
    parts it shares between threats and segments; :func:`point_segment_distance` computes them.

    Args:
      along: (b - a) . (x - a).
      cross: (b - a) x (x - a), the 2-D cross product.
      length_sq: |b - a|^2.
      start_sq, end_sq: |x - a|^2, |x - b|^2.

    Returns:
      The squared distance (grid units^2), broadcast over the arguments.
    """
    has_length = length_sq > 0
    inside = has_length & (along >= 0) & (along <= length_sq)
    inverse_sq = 1.0 / jnp.where(has_length, length_sq, 1.0)
    return jnp.where(inside, cross * cross * inverse_sq, jnp.minimum(start_sq, end_sq))


def point_segment_distance(point: jax.Array, a: jax.Array, b: jax.Array) -> jax.Array:
    """Horizontal distance from points to segments, by the reference's rule.

    The rule is that of :func:`distance_sq_from_parts`. A zero distance is raised to the square
    root of the smallest normal float, so that the gradient stays finite everywhere (the gradient
    polish differentiates it).

    Args:
      point: (..., 2) x, y of the points (grid units).
      a, b: (..., 2) the segments' ends, of the same rank as ``point`` (broadcast against it).

    Returns:
      (...,) distances, grid units.
    """
    dx, dy = (b - a)[..., 0], (b - a)[..., 1]
    ex, ey = (point - a)[..., 0], (point - a)[..., 1]  # from a
    fx, fy = (point - b)[..., 0], (point - b)[..., 1]  # from b
    distance_sq = distance_sq_from_parts(
        dx * ex + dy * ey,
        dx * ey - dy * ex,
        dx * dx + dy * dy,
        ex * ex + ey * ey,
        fx * fx + fy * fy,
    )
    return jnp.sqrt(jnp.maximum(distance_sq, jnp.finfo(distance_sq.dtype).tiny))


def segment_clearance(waypoints: jax.Array, layouts: jax.Array, drone_size: jax.Array) -> jax.Array:
    """Horizontal clearance of each flown segment from each threat's collision zone.

    Args:
      waypoints: (W, 3) flown path.
      layouts: (W - 1, K, 4) threats while each segment was flown.
      drone_size: () D.

    Returns:
      (W - 1, K) point-to-segment distance minus (R + D); negative inside a collision zone.
    """
    a, b = waypoints[:-1, None, :2], waypoints[1:, None, :2]  # (W - 1, 1, 2)
    return point_segment_distance(layouts[..., :2], a, b) - (layouts[..., 3] + drone_size)

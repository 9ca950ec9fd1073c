"""Plane geometry of paths and threats: point-to-segment distances and segment clearances."""

from __future__ import annotations

import functools
from typing import Callable

import jax
import jax.numpy as jnp


def point_segment_distance(point: jax.Array, a: jax.Array, b: jax.Array, *,
                           norm: Callable[[jax.Array], jax.Array] = functools.partial(jnp.linalg.norm, axis=-1)
                           ) -> jax.Array:
    """Horizontal distance from points to segments: the foot of the perpendicular when it falls
    inside the segment, else the nearer end; a zero-length segment gives the point distance.

    The cost kernel computes the reference's own distance (DistP2S) in its fused loop; this one
    serves the flight summaries and the gradient polish.

    Args:
      point: (..., 2) x, y of the points (grid units).
      a, b: (..., 2) the segments' ends, of the same rank as ``point`` (broadcast against it).
      norm: length of (..., 2) offsets over the last axis; the polish passes one whose gradient
        is finite at 0.

    Returns:
      (...,) distances, grid units.
    """
    along = b - a
    length_sq = jnp.sum(along * along, axis=-1)
    t = jnp.sum((point - a) * along, axis=-1) / jnp.where(length_sq > 0, length_sq, 1.0)
    nearest = a + jnp.clip(t, 0.0, 1.0)[..., None] * along
    return norm(point - nearest)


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

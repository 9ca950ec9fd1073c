"""The path cost of the reference implementation (MyCost): length, threat, altitude, smoothness."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .scenario import Scenario
from .terrain import ground_height

TURNING_MAX_DEG = 45.0
CLIMB_MAX_DEG = 45.0
_DEGREES = 180.0 / jnp.pi


def _safe_sqrt(squared: jax.Array) -> jax.Array:
    """sqrt with a finite gradient at 0 (the value there is 0)."""
    positive = squared > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, squared, 1.0)), 0.0)


def _forward_fill(nonzero, dx, dy):
    """Each segment replaced by the nearest non-zero one at or before it (else the first)."""
    out_x, out_y = [dx[0]], [dy[0]]
    for s in range(1, dx.shape[0]):
        out_x.append(jnp.where(nonzero[s], dx[s], out_x[-1]))
        out_y.append(jnp.where(nonzero[s], dy[s], out_y[-1]))
    return jnp.stack(out_x), jnp.stack(out_y)


def _backward_fill(nonzero, dx, dy):
    """Each segment replaced by the nearest non-zero one at or after it (else the last)."""
    out_x, out_y = [dx[-1]], [dy[-1]]
    for s in range(dx.shape[0] - 2, -1, -1):
        out_x.append(jnp.where(nonzero[s], dx[s], out_x[-1]))
        out_y.append(jnp.where(nonzero[s], dy[s], out_y[-1]))
    return jnp.stack(out_x[::-1]), jnp.stack(out_y[::-1])


def terms_by_axis(x: jax.Array, y: jax.Array, z: jax.Array, scenario: Scenario) -> jax.Array:
    """The four cost terms with the points on the leading axis and the batch behind it.

    This is the kernel behind :func:`cost_terms`; the layout keeps the batch on the fast axis.

    Args:
      x, y, z: (M, ...) coordinates of M >= 2 points per path, start and goal included; x and y
        in grid units, z above ground in metres.
      scenario: the problem (terrain, threats, altitude limits, D and S are used).

    Returns:
      (4, ...) J1 (length), J2 (threats), J3 (altitude), J4 (smoothness, degrees). +inf marks a
      collision or a node below ground; never NaN for finite input.
    """
    batch_ndim = x.ndim - 1

    def per_point(v):  # scenario scalars broadcast against (...) batches
        return jnp.asarray(v, x.dtype)

    z_abs = z + ground_height(scenario.terrain, x, y).astype(x.dtype)
    dx, dy, dz = x[1:] - x[:-1], y[1:] - y[:-1], z_abs[1:] - z_abs[:-1]  # (M - 1, ...)
    horizontal_sq = dx * dx + dy * dy

    # J1: 3-D length with absolute altitudes.
    j1 = jnp.sum(_safe_sqrt(horizontal_sq + dz * dz), axis=0)

    # J2: 2-D distance from each threat centre to each segment (DistP2S), banded cost.
    threats = scenario.threats.astype(x.dtype)
    expand = (slice(None), None) + (None,) * batch_ndim  # (K, 1, 1...) against (M - 1, ...)
    tx, ty, radius = threats[:, 0][expand], threats[:, 1][expand], threats[:, 3][expand]
    ex, ey = tx - x[None, :-1], ty - y[None, :-1]  # threat - segment start, (K, M - 1, ...)
    fx, fy = tx - x[None, 1:], ty - y[None, 1:]  # threat - segment end
    sx, sy = dx[None], dy[None]
    dot_start = sx * ex + sy * ey  # (b - a) . (x - a)
    dot_end = -(sx * fx + sy * fy)  # (a - b) . (x - b)
    has_length = horizontal_sq[None] > 0
    segment_length = _safe_sqrt(horizontal_sq)[None]
    perpendicular = jnp.abs(sx * ey - sy * ex) / jnp.where(has_length, segment_length, 1.0)
    to_start, to_end = _safe_sqrt(ex * ex + ey * ey), _safe_sqrt(fx * fx + fy * fy)
    distance = jnp.where(
        has_length,
        jnp.where(dot_end * dot_start >= 0, perpendicular, jnp.minimum(to_start, to_end)),
        to_start,
    )
    inner = radius + per_point(scenario.drone_size)
    outer = inner + per_point(scenario.danger_distance)
    band = jnp.where(distance > outer, 0.0, jnp.where(distance < inner, jnp.inf, outer - distance))
    j2 = jnp.sum(band, axis=(0, 1)) if threats.shape[0] else jnp.zeros_like(j1)

    # J3: deviation of the free nodes from mid-altitude; below ground is infinite.
    free_z = z[1:-1]
    mid = 0.5 * (scenario.upper[2] + scenario.lower[2]).astype(x.dtype)
    j3 = jnp.sum(jnp.where(free_z < 0, jnp.inf, jnp.abs(free_z - mid)), axis=0)

    # J4: turning and climb angles above 45 degrees at the interior points, skipping segments
    # whose horizontal projection is exactly zero as the reference does.
    if x.shape[0] > 2:
        nonzero = (dx != 0) | (dy != 0)
        before_x, before_y = _forward_fill(nonzero, dx, dy)
        after_x, after_y = _backward_fill(nonzero, dx, dy)
        bx, by = before_x[:-1], before_y[:-1]
        ax, ay = after_x[1:], after_y[1:]
        turning = _DEGREES * jnp.arctan2(jnp.abs(bx * ay - by * ax), bx * ax + by * ay)
        climb_before = jnp.arctan2(dz[:-1], _safe_sqrt(bx * bx + by * by))
        climb_after = jnp.arctan2(dz[1:], _safe_sqrt(ax * ax + ay * ay))
        climb_change = jnp.abs(_DEGREES * climb_after - _DEGREES * climb_before)
        j4 = jnp.sum(
            jnp.where(turning > TURNING_MAX_DEG, turning, 0.0)
            + jnp.where(climb_change > CLIMB_MAX_DEG, climb_change, 0.0),
            axis=0,
        )
    else:
        j4 = jnp.zeros_like(j1)
    return jnp.stack([j1, j2, j3, j4])


@jax.jit
def cost_terms(points: jax.Array, scenario: Scenario) -> jax.Array:
    """The reference's four cost terms of paths (Phung & Ha 2021, eqs. 1-8; MyCost.m).

    Args:
      points: (..., M, 3) paths of M >= 2 points x, y, z including start and goal; x, y in
        1-based grid units, z above ground in metres.
      scenario: the problem.

    Returns:
      (..., 4) J1 length (grid units and metres), J2 threat proximity, J3 altitude deviation
      (metres, free nodes only), J4 smoothness (degrees). Infeasible terms are +inf.
    """
    points = jnp.asarray(points)
    if points.shape[-1] != 3 or points.ndim < 2 or points.shape[-2] < 2:
        raise ValueError(f"points must have shape (..., M, 3) with M >= 2, got {points.shape}")
    if not jnp.issubdtype(points.dtype, jnp.floating):
        points = points.astype(jnp.result_type(float))
    by_axis = jnp.moveaxis(points, (-2, -1), (1, 0))  # (3, M, ...)
    terms = terms_by_axis(by_axis[0], by_axis[1], by_axis[2], scenario)
    return jnp.moveaxis(terms, 0, -1)


def weighted_cost(terms: jax.Array, weights: jax.Array) -> jax.Array:
    """F = b . J over the last axis; +inf where any term is infinite, whatever its weight.

    Args:
      terms: (..., 4) cost terms.
      weights: (4,) b1..b4, >= 0.

    Returns:
      (...) total cost; +inf marks an infeasible path (never NaN, even for a zero weight).
    """
    finite = jnp.isfinite(terms)
    weights = jnp.reshape(weights.astype(terms.dtype), (1,) * (terms.ndim - 1) + (4,))
    total = jnp.sum(jnp.where(finite, terms, 0.0) * weights, axis=-1)
    return jnp.where(jnp.all(finite, axis=-1), total, jnp.inf)


@jax.jit
def path_cost(points: jax.Array, scenario: Scenario) -> jax.Array:
    """The weighted cost F = b1 J1 + b2 J2 + b3 J3 + b4 J4 of paths.

    Args:
      points: (..., M, 3) full paths, see :func:`cost_terms`.
      scenario: the problem; ``scenario.weights`` gives b.

    Returns:
      (...) total cost; +inf for infeasible paths.
    """
    return weighted_cost(cost_terms(points, scenario), scenario.weights)

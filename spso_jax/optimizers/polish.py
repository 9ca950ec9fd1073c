"""Gradient polish: Adam steps on a plan's spherical steps through a smooth twin of the cost."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from ..problem.checks import moving_threats
from ..problem.cost import CLIMB_MAX_DEG, TURNING_MAX_DEG, path_cost
from ..problem.geometry import point_segment_distance
from ..problem.paths import SearchBox, decode_spherical
from ..problem.scenario import Scenario


def bilinear_ground(heights: jax.Array, x: jax.Array, y: jax.Array) -> jax.Array:
    """Ground height in metres, bilinear between cell centres (x: 1-based columns, y: rows)."""
    rows, cols = heights.shape
    u = jnp.clip(x - 1.0, 0.0, cols - 1.0)
    v = jnp.clip(y - 1.0, 0.0, rows - 1.0)
    c0 = jnp.clip(jnp.floor(u).astype(jnp.int32), 0, cols - 2)
    r0 = jnp.clip(jnp.floor(v).astype(jnp.int32), 0, rows - 2)
    fu, fv = u - c0, v - r0
    top = heights[r0, c0] * (1 - fu) + heights[r0, c0 + 1] * fu
    bottom = heights[r0 + 1, c0] * (1 - fu) + heights[r0 + 1, c0 + 1] * fu
    return top * (1 - fv) + bottom * fv


def _soft_relu(value, sharpness):
    return jax.nn.softplus(value * sharpness) / sharpness


def _safe_norm(vector, axis=-1):
    return jnp.sqrt(jnp.sum(vector * vector, axis=axis) + 1e-12)


def smooth_cost(
    points: jax.Array, scenario: Scenario, *, sharpness: float = 1.0, collision_penalty: float = 1e3
) -> jax.Array:
    """A differentiable stand-in for :func:`~spso_jax.path_cost` of one path.

    The same four terms, smoothed: ground heights interpolated bilinearly; the danger band's
    hinge a softplus; a collision zone a steep finite, linear penalty (``collision_penalty`` per
    grid unit inside) instead of +inf; the 45-degree thresholds of J4 sigmoids. Pinned nodes (and
    their zero-length segments) are masked out.

    Args:
      points: (M, 3) path, z above ground.
      scenario: the problem.
      sharpness: 1 / width (grid units, degrees) of the soft thresholds.
      collision_penalty: cost per grid unit of depth inside a collision zone.

    Returns:
      () the smooth cost.
    """
    dtype = points.dtype
    heights = scenario.terrain.heights.astype(dtype)
    count = points.shape[0]
    pinned = jnp.asarray(scenario.pinned_nodes)
    # segment s joins point s and s + 1; the first `pinned` segments have zero length
    segment_live = (jnp.arange(count - 1) >= pinned).astype(dtype)
    ground = bilinear_ground(heights, points[:, 0], points[:, 1])
    absolute = points.at[:, 2].add(ground)
    steps = absolute[1:] - absolute[:-1]
    length = jnp.sum(segment_live * _safe_norm(steps))

    a, b = points[:-1, None, :2], points[1:, None, :2]
    centre = scenario.threats[None, :, :2].astype(dtype)
    if moving_threats(scenario):  # each segment against the predicted centres
        ahead = jnp.maximum(jnp.arange(count - 1) - pinned, 0).astype(dtype)
        centre = centre + ahead[:, None, None] * scenario.threat_velocities.astype(dtype)[None]
    radius = scenario.threats[None, :, 3].astype(dtype)
    distance = point_segment_distance(centre, a, b)
    zone = radius + scenario.drone_size
    band = _soft_relu(zone + scenario.danger_distance - distance, sharpness)
    inside = collision_penalty * jnp.maximum(zone - distance, 0.0)  # exactly 0 outside the zone
    threats = jnp.sum(segment_live[:, None] * (band + inside))

    mid = 0.5 * (scenario.lower[2] + scenario.upper[2])
    free = (jnp.arange(count) > pinned) & (jnp.arange(count) < count - 1)
    altitude = jnp.sum(free * _safe_norm((points[:, 2] - mid)[:, None]))

    horizontal = steps[:, :2]
    flat = _safe_norm(horizontal)
    before, after = horizontal[:-1], horizontal[1:]
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    dot = jnp.sum(before * after, -1)
    turn = jnp.degrees(jnp.arctan2(jnp.sqrt(cross * cross + 1e-12), dot))
    climb = jnp.degrees(jnp.arctan2(steps[:, 2], flat))
    climb_change = jnp.sqrt((climb[1:] - climb[:-1]) ** 2 + 1e-12)
    joint_live = segment_live[:-1] * segment_live[1:]
    gate = lambda angle, limit: angle * jax.nn.sigmoid((angle - limit) * sharpness)  # noqa: E731
    smoothness = jnp.sum(
        joint_live * (gate(turn, TURNING_MAX_DEG) + gate(climb_change, CLIMB_MAX_DEG))
    )

    terms = jnp.stack([length, threats, altitude, smoothness])
    return jnp.dot(scenario.weights.astype(dtype), terms)


def polish(
    omega: jax.Array,
    cost: jax.Array,
    scenario: Scenario,
    box: SearchBox,
    *,
    steps: int = 50,
    learning_rate: float = 0.01,
) -> tuple[jax.Array, jax.Array]:
    """Adam steps on spherical steps through :func:`smooth_cost`, kept where the true cost drops.

    The steps are optimised in box-normalised coordinates (each variable in [0, 1] over its
    search-box width, clipped after every step), so one learning rate suits lengths and angles;
    pinned variables (zero width) do not move.

    Args:
      omega: (N, 3) spherical steps of a plan, inside ``box``.
      cost: () their true cost (+inf if infeasible).
      scenario: the problem.
      box: the (N, 3) search box of the steps.
      steps: Adam steps, static.
      learning_rate: Adam's step size in normalised units.

    Returns:
      ``(omega, cost)``: the polished steps and their true cost if lower, else the inputs.
    """
    width = box.upper - box.lower
    scale = jnp.where(width > 0, width, 1.0)

    def unpack(unit):
        return jnp.where(width > 0, box.lower + unit * scale, box.lower)

    def loss(unit):
        return smooth_cost(decode_spherical(unpack(unit), scenario), scenario)

    optimizer = optax.adam(learning_rate)
    unit = jnp.clip((omega - box.lower) / scale, 0.0, 1.0)

    def step(carry, _):
        unit, state = carry
        gradient = jax.grad(loss)(unit)
        gradient = jnp.where(jnp.isfinite(gradient), gradient, 0.0)
        updates, state = optimizer.update(gradient, state, unit)
        return (jnp.clip(optax.apply_updates(unit, updates), 0.0, 1.0), state), None

    (unit, _), _ = jax.lax.scan(step, (unit, optimizer.init(unit)), None, length=steps)
    polished = unpack(unit)
    polished_cost = path_cost(decode_spherical(polished, scenario), scenario)
    better = polished_cost < cost
    return jnp.where(better, polished, omega), jnp.where(better, polished_cost, cost)

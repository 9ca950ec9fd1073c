"""Threat motion of the dynamic scenario: one random move of every threat (SPSO-DPP)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .scenario import Scenario


def move_threats(
    key: jax.Array,
    scenario: Scenario,
    uav: jax.Array,
    motion_radius: jax.Array,
    *,
    candidates: int = 64,
) -> jax.Array:
    """Moves every threat once, each in turn, to a random valid place near where it stands.

    Threat k draws ``candidates`` centres uniformly in the disc of radius ``motion_radius``
    around its centre and takes the first that is valid: the centre inside the map bounds,
    apart from every other threat (centre distance >= R_k + R_j, the others where they stand
    now, earlier movers already moved), and clear of the UAV and of the goal (horizontal
    distance > R_k + D). If none is valid the threat stays. Heights and radii do not change.

    Args:
      key: PRNG key of the motion, separate from the optimiser's.
      scenario: the problem; its ``threats`` (K, 4) are moved, its ``goal``, map bounds and
        ``drone_size`` constrain the move.
      uav: (2,) or (3,) the UAV's position (x, y used).
      motion_radius: () radius of the disc of candidates, grid units, >= 0.
      candidates: number of draws per threat, static, >= 1.

    Returns:
      (K, 4) the moved threats x, y, z, R.
    """
    threats = scenario.threats
    dtype = threats.dtype
    count = threats.shape[0]
    lower, upper = scenario.lower.astype(dtype), scenario.upper.astype(dtype)
    drone = jnp.asarray(scenario.drone_size, dtype)
    radius = jnp.asarray(motion_radius, dtype)

    def move_one(layout, inputs):
        k, draw_key = inputs
        u = jax.random.uniform(draw_key, (2, candidates), dtype)
        distance, angle = radius * jnp.sqrt(u[0]), 2.0 * jnp.pi * u[1]
        x = layout[k, 0] + distance * jnp.cos(angle)
        y = layout[k, 1] + distance * jnp.sin(angle)
        size = layout[k, 3]
        inside = (x >= lower[0]) & (x <= upper[0]) & (y >= lower[1]) & (y <= upper[1])
        gaps = jnp.hypot(x[:, None] - layout[None, :, 0], y[:, None] - layout[None, :, 1])
        apart = jnp.all((gaps >= size + layout[None, :, 3]) | (jnp.arange(count) == k)[None, :], axis=1)
        clear_uav = jnp.hypot(x - uav[0], y - uav[1]) > size + drone
        clear_goal = jnp.hypot(x - scenario.goal[0], y - scenario.goal[1]) > size + drone
        valid = inside & apart & clear_uav & clear_goal
        first = jnp.argmax(valid)
        found = valid[first]
        centre = jnp.where(found, jnp.stack([x[first], y[first]]), layout[k, :2])
        return layout.at[k, :2].set(centre), found

    if count == 0:
        return threats
    keys = jax.random.split(key, count)
    moved, _ = jax.lax.scan(move_one, threats, (jnp.arange(count), keys))
    return moved

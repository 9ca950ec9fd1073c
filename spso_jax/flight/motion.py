"""Threat motion of the dynamic scenario: the paper's random walk and a drifting model."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..problem.geometry import point_segment_distance
from ..problem.scenario import Scenario

# Extra distance, grid units, by which a moved threat's collision zone clears the UAV's segment:
# the cost kernel computes the same distance with other roundings, and must see it clear too.
CLEARANCE_MARGIN = 1e-2


def move_threats(
    key: jax.Array,
    scenario: Scenario,
    uav: jax.Array,
    motion_radius: jax.Array,
    *,
    segment_end: jax.Array | None = None,
    candidates: int = 64,
) -> jax.Array:
    """Moves every threat once, each in turn, to a random valid place near where it stands.

    Threat k draws ``candidates`` centres uniformly in the disc of radius ``motion_radius``
    around its centre and takes the first that is valid: the centre inside the map bounds,
    apart from every other threat (centre distance >= R_k + R_j, the others where they stand
    now, earlier movers already moved), clear of the UAV's current segment, from ``uav`` to
    ``segment_end`` (horizontal distance > R_k + D + :data:`CLEARANCE_MARGIN`), and clear of the
    goal (> R_k + D): the paper's "threats never jump onto the UAV". If none is valid the threat
    stays. Heights and radii do not change.

    Args:
      key: PRNG key of the motion, separate from the optimiser's.
      scenario: the problem; its ``threats`` (K, 4) are moved, its ``goal``, map bounds and
        ``drone_size`` constrain the move.
      uav: (2,) or (3,) the UAV's position (x, y used).
      motion_radius: () radius of the disc of candidates, grid units, >= 0.
      segment_end: (2,) or (3,) the far end of the segment the UAV flies next (x, y used);
        default: the UAV itself.
      candidates: number of draws per threat, static, >= 1.

    Returns:
      (K, 4) the moved threats x, y, z, R.
    """
    threats = scenario.threats
    dtype = threats.dtype
    count = threats.shape[0]
    radius = jnp.asarray(motion_radius, dtype)

    def move_one(layout, inputs):
        k, draw_key = inputs
        u = jax.random.uniform(draw_key, (2, candidates), dtype)
        distance, angle = radius * jnp.sqrt(u[0]), 2.0 * jnp.pi * u[1]
        x = layout[k, 0] + distance * jnp.cos(angle)
        y = layout[k, 1] + distance * jnp.sin(angle)
        valid = _valid_centres(layout, k, x, y, scenario, uav, segment_end)
        first = jnp.argmax(valid)
        found = valid[first]
        centre = jnp.where(found, jnp.stack([x[first], y[first]]), layout[k, :2])
        return layout.at[k, :2].set(centre), found

    if count == 0:
        return threats
    keys = jax.random.split(key, count)
    moved, _ = jax.lax.scan(move_one, threats, (jnp.arange(count), keys))
    return moved


def _valid_centres(layout, k, x, y, scenario, uav, segment_end):
    """Which candidate centres (x, y) of threat k are valid (see :func:`move_threats`)."""
    dtype = layout.dtype
    lower, upper = scenario.lower.astype(dtype), scenario.upper.astype(dtype)
    drone = jnp.asarray(scenario.drone_size, dtype)
    size = layout[k, 3]
    inside = (x >= lower[0]) & (x <= upper[0]) & (y >= lower[1]) & (y <= upper[1])
    gaps = jnp.hypot(x[:, None] - layout[None, :, 0], y[:, None] - layout[None, :, 1])
    others = jnp.arange(layout.shape[0]) != k
    apart = jnp.all((gaps >= size + layout[None, :, 3]) | ~others[None, :], axis=1)
    end = uav if segment_end is None else segment_end
    segment = (jnp.asarray(uav[:2], dtype)[None], jnp.asarray(end[:2], dtype)[None])  # (1, 2) each
    clear_segment = (
        point_segment_distance(jnp.stack([x, y], axis=-1), *segment)
        > size + drone + CLEARANCE_MARGIN
    )
    clear_goal = jnp.hypot(x - scenario.goal[0], y - scenario.goal[1]) > size + drone
    return inside & apart & clear_segment & clear_goal


def initial_headings(key: jax.Array, count: int, dtype=jnp.float32) -> jax.Array:
    """(K,) headings of drifting threats, uniform in [0, 2 pi), radians (0 is +x)."""
    return jax.random.uniform(key, (count,), dtype, 0.0, 2.0 * jnp.pi)


def drift_threats(
    key: jax.Array,
    scenario: Scenario,
    uav: jax.Array,
    headings: jax.Array,
    speed: jax.Array,
    *,
    segment_end: jax.Array | None = None,
    turn_noise: float = 0.2,
    candidates: int = 64,
) -> tuple[jax.Array, jax.Array]:
    """Moves every threat once along its heading, with noise, turning away at the map's edge.

    Threat k tries ``candidates`` headings: its own plus Gaussian noise of ``turn_noise``
    radians, the noise widening from candidate to candidate (by up to 8x) so that a blocked
    threat finds a way round. A step that would leave the map is reflected off the edge (the
    heading mirrored). It takes the first candidate whose centre is valid, as in
    :func:`move_threats` (clear of the UAV's current segment and of the goal), and keeps that
    heading; if none is valid it stays and turns back.
    With ``turn_noise=0`` and nothing in the way the motion is exactly constant-velocity.

    Args:
      key: PRNG key of the motion.
      scenario: the problem (threats (K, 4), goal, map bounds, drone size).
      uav: (2,) or (3,) the UAV's position.
      headings: (K,) radians.
      speed: () distance moved per checkpoint, grid units, >= 0.
      segment_end: (2,) or (3,) the far end of the UAV's current segment, kept clear as in
        :func:`move_threats`; default: the UAV itself.
      turn_noise: standard deviation of the heading noise, radians.
      candidates: headings tried per threat, static.

    Returns:
      ``(threats, headings)``: (K, 4) moved threats and their (K,) new headings.
    """
    threats = scenario.threats
    count = threats.shape[0]
    if count == 0:
        return threats, headings
    dtype = threats.dtype
    lower, upper = scenario.lower.astype(dtype), scenario.upper.astype(dtype)
    speed = jnp.asarray(speed, dtype)
    widen = jnp.linspace(1.0, 8.0, candidates, dtype=dtype)

    def move_one(carry, inputs):
        layout, headings = carry
        k, draw_key = inputs
        tries = headings[k] + turn_noise * widen * jax.random.normal(draw_key, (candidates,), dtype)
        dx, dy = speed * jnp.cos(tries), speed * jnp.sin(tries)
        x, y = layout[k, 0] + dx, layout[k, 1] + dy
        # reflect off the map's edges: mirror the step component that crosses a bound
        off_x = (x < lower[0]) | (x > upper[0])
        off_y = (y < lower[1]) | (y > upper[1])
        dx, dy = jnp.where(off_x, -dx, dx), jnp.where(off_y, -dy, dy)
        x, y = layout[k, 0] + dx, layout[k, 1] + dy
        valid = _valid_centres(layout, k, x, y, scenario, uav, segment_end)
        first = jnp.argmax(valid)
        found = valid[first]
        centre = jnp.where(found, jnp.stack([x[first], y[first]]), layout[k, :2])
        heading = jnp.where(found, jnp.arctan2(dy[first], dx[first]), headings[k] + jnp.pi)
        return (layout.at[k, :2].set(centre), headings.at[k].set(heading)), None

    keys = jax.random.split(key, count)
    (moved, headings), _ = jax.lax.scan(
        move_one, (threats, headings.astype(dtype)), (jnp.arange(count), keys)
    )
    return moved, headings

"""Path encodings: spherical steps decoded into way-points, and the boxes the optimisers search."""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from .scenario import Scenario

AZIMUTH_WINDOWS = ("bearing", "reference")


class SearchBox(NamedTuple):
    """Per-variable bounds of a search space.

    Attributes:
      lower: (N, 3) lower bound of each node's three variables.
      upper: (N, 3) upper bound, >= lower.
    """

    lower: jax.Array
    upper: jax.Array


def spherical_search_box(
    scenario: Scenario,
    n_nodes: int,
    *,
    angle_range: float = math.pi / 4,
    azimuth_window: str = "bearing",
    step_floor: float = 0.0,
) -> SearchBox:
    """The box of spherical steps (r, psi, phi) for ``n_nodes`` free nodes from the start.

    r in [0, 2 |start - goal| / N] (3-D distance with z above ground), the elevation psi in
    [-angle_range, angle_range] and the azimuth phi within ``angle_range`` of phi0, the direction
    to the goal. With ``azimuth_window="bearing"`` phi0 = atan2(dx, dy), the bearing in the
    decoder's convention (x uses sin(phi)); ``"reference"`` uses the MATLAB program's
    atan2(dy, dx), which mixes the conventions. With ``scenario.pinned_nodes`` = p the first p
    steps are fixed at r = 0 (the nodes stay on the start) and r_max uses the N - p free nodes.
    ``step_floor`` > 0 raises the lower bound of r to that fraction of the even spacing
    |start - goal| / (N - p) (r_max / 2), so that no free step is (nearly) zero: the reference's
    box is 0.

    Args:
      scenario: the problem; its ``start`` is where the plan begins.
      n_nodes: N >= 1, static.
      angle_range: half-width of the psi and phi windows, radians.
      azimuth_window: ``"bearing"`` or ``"reference"``, static.
      step_floor: lower bound of r as a fraction of r_max / 2, in [0, 2].

    Returns:
      A :class:`SearchBox` with (N, 3) bounds in the order r (grid units), psi, phi (radians).
    """
    if azimuth_window not in AZIMUTH_WINDOWS:
        raise ValueError(f"azimuth_window must be one of {AZIMUTH_WINDOWS}, got {azimuth_window!r}")
    delta = scenario.goal - scenario.start
    free = jnp.maximum(n_nodes - jnp.asarray(scenario.pinned_nodes), 1).astype(delta.dtype)
    r_max = 2.0 * jnp.linalg.norm(delta) / free
    if azimuth_window == "bearing":
        phi0 = jnp.arctan2(delta[0], delta[1])
    else:
        phi0 = jnp.arctan2(delta[1], delta[0])
    r_min = 0.5 * step_floor * r_max
    lower = jnp.stack([r_min, -angle_range + jnp.zeros_like(r_max), phi0 - angle_range])
    upper = jnp.stack([r_max, angle_range + jnp.zeros_like(r_max), phi0 + angle_range])
    pinned_step = jnp.stack([jnp.zeros_like(r_max), jnp.zeros_like(r_max), phi0])  # r = 0: stays put
    return _pin(lower, upper, pinned_step, scenario.pinned_nodes, n_nodes)


def _pin(lower, upper, pinned_value, pinned_nodes, n_nodes: int) -> SearchBox:
    """(N, 3) bounds from per-node (3,) bounds, the first ``pinned_nodes`` fixed at one value."""
    pinned = (jnp.arange(n_nodes) < pinned_nodes)[:, None]
    shape = (n_nodes, 3)
    lower, upper, value = (jnp.broadcast_to(v, shape) for v in (lower, upper, pinned_value))
    return SearchBox(jnp.where(pinned, value, lower), jnp.where(pinned, value, upper))


def cartesian_search_box(scenario: Scenario, n_nodes: int) -> SearchBox:
    """The box of Cartesian nodes (x, y, z): the map and altitude bounds for each of N nodes.

    The first ``scenario.pinned_nodes`` nodes are fixed at the start.
    """
    return _pin(scenario.lower, scenario.upper, scenario.start, scenario.pinned_nodes, n_nodes)


def with_endpoints(nodes: jax.Array, scenario: Scenario) -> jax.Array:
    """Adds the start and goal: (..., N, 3) free nodes to the (..., N + 2, 3) full path."""
    batch = nodes.shape[:-2]
    start = jnp.broadcast_to(scenario.start.astype(nodes.dtype), (*batch, 1, 3))
    goal = jnp.broadcast_to(scenario.goal.astype(nodes.dtype), (*batch, 1, 3))
    return jnp.concatenate([start, nodes, goal], axis=-2)


@jax.jit
def decode_spherical(omega: jax.Array, scenario: Scenario) -> jax.Array:
    """Decodes spherical steps into a path, clamping each node before the next step is added.

    x_i = clamp(x_{i-1} + r cos(psi) sin(phi)), y_i = clamp(y_{i-1} + r cos(psi) cos(phi)),
    z_i = clamp(z_{i-1} + r sin(psi)), from x_0 = start, clamped to ``scenario.lower``/``upper``
    (the reference's SphericalToCart).

    Args:
      omega: (..., N, 3) steps (r, psi, phi): length in grid units, elevation and azimuth in
        radians.
      scenario: the problem (start, goal and bounds are used).

    Returns:
      (..., N + 2, 3) way-points x, y, z (z above ground) from start to goal.
    """
    omega = jnp.asarray(omega)
    r, psi, phi = omega[..., 0], omega[..., 1], omega[..., 2]
    horizontal = r * jnp.cos(psi)
    steps = (horizontal * jnp.sin(phi), horizontal * jnp.cos(phi), r * jnp.sin(psi))  # (..., N) each
    # Coordinate by coordinate, node by node (N is small and static: unrolled chains of clamps).
    # Stacked on a last axis of 3 first, the steps would leave XLA a loop over that axis that does
    # not vectorise (each lane a different formula), several times slower than these (..., N) rows.
    coordinates = []
    for axis, step in enumerate(steps):
        lower, upper = scenario.lower[axis].astype(step.dtype), scenario.upper[axis].astype(step.dtype)
        current = jnp.broadcast_to(scenario.start[axis].astype(step.dtype), step.shape[:-1])
        nodes = []
        for i in range(step.shape[-1]):
            current = jnp.clip(current + step[..., i], lower, upper)
            nodes.append(current)
        coordinates.append(jnp.stack(nodes, axis=-1))
    return with_endpoints(jnp.stack(coordinates, axis=-1), scenario)


def encode_spherical(points: jax.Array) -> jax.Array:
    """The spherical steps between consecutive free nodes: the inverse of decoding without clamps.

    Args:
      points: (..., N + 2, 3) full path including start and goal.

    Returns:
      (..., N, 3) steps (r, psi, phi) from the start to each free node in turn.
    """
    steps = points[..., 1:-1, :] - points[..., :-2, :]
    r = jnp.linalg.norm(steps, axis=-1)
    horizontal = jnp.hypot(steps[..., 0], steps[..., 1])
    psi = jnp.arctan2(steps[..., 2], horizontal)
    phi = jnp.arctan2(steps[..., 0], steps[..., 1])
    return jnp.stack([r, psi, phi], axis=-1)

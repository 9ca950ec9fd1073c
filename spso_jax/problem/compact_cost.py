"""The reference's cost terms of a single path as whole-array operations: a small program.

:func:`~spso_jax.problem.cost.cost_terms` unrolls its kernel over every threat-segment pair and
every point, so that XLA fuses the whole cost of a batch of paths into one loop: right for the
swarms' thousands of paths, but each unrolled copy is thousands of instructions to trace and
compile. A plan's or a flight's single paths (a warm start's known path, the best path's terms,
the flown path) need none of that: here the threats and segments are array axes, and the sums
follow the kernel's pairwise order, so the program is about one block long. The values are the
kernel's within float32 rounding (the same operations, fused differently; the kernel's own layouts
differ as much), infinite exactly where the kernel's are (tests/test_compact_cost.py). Vmapped
over a swarm (:func:`compact_costs`, an optimiser's ``cost_kernel="compact"``) it compiles in about
half the time of the unrolled kernel and runs slower: for small studies, where compiling is most
of the time.
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp

from .checks import moving_threats
from .cost import _point_smoothness, _safe_sqrt, collision_rank, weighted_cost
from .geometry import distance_sq_from_parts
from .scenario import Scenario
from .terrain import ground_height


def _pairwise_sum(values: jax.Array) -> jax.Array:
    """Sum over the last axis in the kernel's order: neighbours paired, an odd last one carried.

    The same additions as :func:`spso_jax.problem.cost._sum_rows` of the rows along that axis.
    """
    while values.shape[-1] > 1:
        even = values.shape[-1] & ~1
        paired = values[..., 0:even:2] + values[..., 1:even:2]
        values = jnp.concatenate([paired, values[..., even:]], axis=-1)
    return values[..., 0]


def _filled_from(nonzero: jax.Array, forward: bool) -> jax.Array:
    """(S,) indices of the nearest non-zero segment at or before (forward) or at or after each one.

    Segment 0 (forward) or the last (backward) stands for itself when there is none, as the
    kernel's fills do.
    """
    index = jnp.arange(nonzero.shape[0])
    if forward:
        return jax.lax.cummax(jnp.where(nonzero, index, 0))
    last = nonzero.shape[0] - 1
    return jax.lax.cummin(jnp.where(nonzero | (index == last), index, last), reverse=True)


def compact_cost_terms(points: jax.Array, scenario: Scenario) -> jax.Array:
    """J1..J4 of one path: the values of :func:`~spso_jax.cost_terms`, in a few operations.

    Args:
      points: (M, 3) one path of M >= 2 points, start and goal included (x, y grid units, z above
        ground in metres); vmap it for more.
      scenario: the problem (pinned nodes, threats and their velocities as in the kernel).

    Returns:
      (4,) J1 length, J2 threats, J3 altitude, J4 smoothness; +inf marks a collision or a node
      below ground.
    """
    return jnp.stack(_compact_terms(points, scenario, ranked=False)[:4])


def _compact_terms(points: jax.Array, scenario: Scenario, *, ranked: bool) -> tuple[jax.Array, ...]:
    """J1..J4 of one (M, 3) path, each (); ``ranked``: finite for infeasible paths as the kernel's
    ranked terms are (:func:`~spso_jax.problem.cost.ranked_path_cost`), and a fifth, the free
    nodes below ground."""
    dtype = points.dtype
    x, y, above_ground = points[:, 0], points[:, 1], points[:, 2]
    z = above_ground + ground_height(scenario.terrain, x, y).astype(dtype)
    m = points.shape[0]
    pinned = jnp.asarray(scenario.pinned_nodes, jnp.int32)
    segment = jnp.arange(m - 1)
    dx, dy, dz = x[1:] - x[:-1], y[1:] - y[:-1], z[1:] - z[:-1]
    length_sq = dx * dx + dy * dy
    j1 = _pairwise_sum(_safe_sqrt(length_sq + dz * dz))

    threats = scenario.threats.astype(dtype)
    if threats.shape[0]:
        inner = threats[:, 3] + jnp.asarray(scenario.drone_size, dtype)
        outer = inner + jnp.asarray(scenario.danger_distance, dtype)
        tx, ty = threats[:, 0, None], threats[:, 1, None]  # (K, 1)
        if moving_threats(scenario):  # segment j against the centres j - p checkpoints on
            velocities = scenario.threat_velocities.astype(dtype)
            ahead = jnp.maximum(segment - pinned, 0).astype(dtype)[None]
            cx, cy = (
                tx + velocities[:, 0, None] * ahead,
                ty + velocities[:, 1, None] * ahead,
            )  # (K, S)
            ex, ey = cx - x[None, :-1], cy - y[None, :-1]
            bx, by = cx - x[None, 1:], cy - y[None, 1:]
            start_sq, end_sq = ex * ex + ey * ey, bx * bx + by * by
        else:
            to_x, to_y = tx - x[None], ty - y[None]  # (K, M): threat - each point
            to_point_sq = to_x * to_x + to_y * to_y
            ex, ey, start_sq, end_sq = (
                to_x[:, :-1],
                to_y[:, :-1],
                to_point_sq[:, :-1],
                to_point_sq[:, 1:],
            )
        along = dx[None] * ex + dy[None] * ey
        cross = dx[None] * ey - dy[None] * ex
        distance_sq = distance_sq_from_parts(along, cross, length_sq[None], start_sq, end_sq)
        distance = jnp.sqrt(jnp.maximum(distance_sq, jnp.finfo(dtype).tiny))
        inside = (
            collision_rank(threats.shape[0], m, scenario, dtype) + (outer[:, None] - distance)
            if ranked
            else jnp.inf
        )
        band = jnp.where(
            distance < inner[:, None], inside, jnp.maximum(outer[:, None] - distance, 0.0)
        )
        j2 = _pairwise_sum(_pairwise_sum(jnp.where((segment >= pinned)[None], band, 0.0)))
    else:
        j2 = jnp.zeros_like(j1)

    if m > 2:
        counted = jnp.arange(1, m - 1) > pinned  # the interior points that are not pinned
        mid = 0.5 * (scenario.upper[2] + scenario.lower[2]).astype(dtype)
        inside = above_ground[1:-1]
        deviation = jnp.abs(inside - mid)  # ranked: it grows with the depth below ground
        if not ranked:
            deviation = jnp.where(inside < 0, jnp.inf, deviation)
        j3 = _pairwise_sum(jnp.where(counted, deviation, 0.0))
        sunk = jnp.sum(counted & (inside < 0)).astype(dtype)
        nonzero = (dx != 0) | (dy != 0)
        horizontal = (dx, dy, _safe_sqrt(length_sq))
        earlier, later = _filled_from(nonzero, True)[:-1], _filled_from(nonzero, False)[1:]
        before, after = (tuple(row[fill] for row in horizontal) for fill in (earlier, later))
        neutral = (1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0)
        point = tuple(
            jnp.where(counted, value, fill)
            for value, fill in zip((*before, dz[:-1], *after, dz[1:]), neutral, strict=True)
        )
        j4 = _pairwise_sum(_point_smoothness(point, ()))
    else:
        j3 = j4 = sunk = jnp.zeros_like(j1)
    return j1, j2, j3, j4, sunk


def compact_path_cost(points: jax.Array, scenario: Scenario) -> jax.Array:
    """() F of one (M, 3) path: :func:`~spso_jax.weighted_cost` of :func:`compact_cost_terms`."""
    return weighted_cost(compact_cost_terms(points, scenario), scenario.weights)


def _per_path(cost: Callable, paths: jax.Array, scenario: Scenario):
    """``cost`` of each of the (..., M, 3) paths: one vmapped call a path."""
    flat = paths.reshape(-1, *paths.shape[-2:])
    values = jax.vmap(lambda path: cost(path, scenario))(flat)
    return jax.tree.map(lambda value: value.reshape(paths.shape[:-2]), values)


def compact_costs(x: jax.Array, y: jax.Array, z: jax.Array, scenario: Scenario) -> jax.Array:
    """(...) F of paths given by axis, x, y, z each (M, ...) (z above ground), as
    :func:`~spso_jax.problem.cost.cost_by_axis` gives them: :func:`compact_path_cost` vmapped.

    The swarms' compact cost kernel (``cost_kernel="compact"``): about half the program of the
    unrolled kernel for the same values within float32 rounding, slower to run on many paths.
    """
    paths = jnp.moveaxis(jnp.stack([x, y, z], axis=-1), 0, -2)  # (..., M, 3)
    return _per_path(compact_path_cost, paths, scenario)


def _ranked_path_cost(points: jax.Array, scenario: Scenario) -> tuple[jax.Array, jax.Array]:
    j1, j2, j3, j4, sunk = _compact_terms(points, scenario, ranked=True)
    collided = j2 >= collision_rank(scenario.threats.shape[0], points.shape[0], scenario, j2.dtype)
    rank = weighted_cost(jnp.stack([j1, j2, j3, j4]), scenario.weights)
    return jnp.where(collided | (sunk > 0), jnp.inf, rank), rank


def compact_ranked_costs(points: jax.Array, scenario: Scenario) -> tuple[jax.Array, jax.Array]:
    """:func:`~spso_jax.problem.cost.ranked_path_cost` of (..., M, 3) paths by the compact kernel.

    Returns:
      ``(cost, rank)``, each (...): ``cost`` +inf where infeasible, ``rank`` finite, equal to
      ``cost`` where that is finite.
    """
    return _per_path(_ranked_path_cost, points, scenario)

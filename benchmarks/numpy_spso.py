"""A vectorised NumPy SPSO and reference cost, written as the NumPy baseline of the benchmarks.

What a NumPy user would write without JAX: the reference cost (MyCost) and decoding
(SphericalToCart) vectorised over a batch of paths, and the SPSO loop of
:func:`spso_jax.swarm_step` (same coefficients, velocity limits, mirroring, clamping,
inertia damping and group-wise global-best update) with ``runs`` independent swarms moved
together on one batch axis. NumPy only: the one helper that reads a :class:`spso_jax.Scenario`
just converts its leaves with ``np.asarray``.

Static plans only (no pinned nodes, no SPSO-DPP driver): a static plan of N = 8 nodes does the
same work per evaluation as each re-plan of the dynamic planner.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

TURNING_MAX_DEG = 45.0
CLIMB_MAX_DEG = 45.0


class NumpyScenario(NamedTuple):
    """The planning problem as NumPy arrays (the leaves of a spso_jax ``Scenario``).

    heights: (H, W) ground heights; start, goal: (3,); threats: (K, 4) x, y, z, R;
    lower, upper: (3,) bounds; drone_size, danger_distance: floats; weights: (4,).
    """

    heights: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    threats: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    drone_size: float
    danger_distance: float
    weights: np.ndarray


def from_scenario(scenario, dtype=np.float64) -> NumpyScenario:
    """Converts a ``spso_jax.Scenario`` (static, no pinned nodes) to a :class:`NumpyScenario`.

    The heights keep their own dtype (float32 for maps read by spso_jax), as the JAX kernel does.
    """
    if int(np.asarray(scenario.pinned_nodes)) != 0:
        raise ValueError("the NumPy baseline plans static paths only (pinned_nodes must be 0)")

    def cast(value):
        return np.asarray(value, dtype=dtype)

    return NumpyScenario(
        heights=np.asarray(scenario.terrain.heights),
        start=cast(scenario.start),
        goal=cast(scenario.goal),
        threats=cast(scenario.threats).reshape(-1, 4),
        lower=cast(scenario.lower),
        upper=cast(scenario.upper),
        drone_size=float(scenario.drone_size),
        danger_distance=float(scenario.danger_distance),
        weights=cast(scenario.weights),
    )


def ground_height_np(heights: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``heights[round(y) - 1, round(x) - 1]`` with MATLAB's round (halves up), edge-clamped."""
    rows = np.clip(np.floor(y + 0.5).astype(np.int64) - 1, 0, heights.shape[0] - 1)
    cols = np.clip(np.floor(x + 0.5).astype(np.int64) - 1, 0, heights.shape[1] - 1)
    return heights[rows, cols]


def cost_terms_np(points: np.ndarray, scenario: NumpyScenario) -> np.ndarray:
    """J1..J4 of a batch of full paths, the reference's MyCost vectorised over the batch.

    Args:
      points: (B, M, 3) paths of M >= 2 points (start and goal included); x, y grid units,
        z above ground.
      scenario: the problem.

    Returns:
      (B, 4) J1 length, J2 threats, J3 altitude, J4 smoothness (degrees); +inf where
      infeasible, in the dtype of ``points``.
    """
    points = np.asarray(points)
    if points.ndim != 3 or points.shape[-1] != 3 or points.shape[1] < 2:
        raise ValueError(f"points must have shape (B, M, 3) with M >= 2, got {points.shape}")
    dtype = points.dtype if np.issubdtype(points.dtype, np.floating) else np.float64
    points = points.astype(dtype, copy=False)
    x, y, z = points[..., 0], points[..., 1], points[..., 2]  # (B, M)
    z_abs = z + ground_height_np(scenario.heights, x, y).astype(dtype)
    dx, dy, dz = np.diff(x, axis=1), np.diff(y, axis=1), np.diff(z_abs, axis=1)  # (B, S)
    length_sq = dx * dx + dy * dy

    j1 = np.sqrt(length_sq + dz * dz).sum(axis=1)

    # J2: 2-D point-to-segment distance of every threat centre to every segment, banded.
    threats = np.asarray(scenario.threats, dtype).reshape(-1, 4)
    if threats.shape[0]:
        tx, ty = threats[:, 0, None, None], threats[:, 1, None, None]  # (K, 1, 1)
        inner = (threats[:, 3] + dtype.type(scenario.drone_size))[:, None, None]
        outer = inner + dtype.type(scenario.danger_distance)
        ex, ey = tx - x[None], ty - y[None]  # (K, B, M): threat - point
        to_point_sq = ex * ex + ey * ey
        ex_a, ey_a = ex[..., :-1], ey[..., :-1]
        along = dx * ex_a + dy * ey_a
        cross = dx * ey_a - dy * ex_a
        has_length = length_sq > 0
        inside = has_length & (along >= 0) & (along <= length_sq)
        safe_length_sq = np.where(has_length, length_sq, 1.0)
        nearer_end_sq = np.minimum(to_point_sq[..., :-1], to_point_sq[..., 1:])
        distance = np.sqrt(np.where(inside, cross * cross / safe_length_sq, nearer_end_sq))
        band = np.where(distance < inner, np.inf, np.maximum(outer - distance, 0.0))
        j2 = band.sum(axis=(0, 2))
    else:
        j2 = np.zeros_like(j1)

    # J3: free nodes' deviation from mid-altitude, +inf below ground.
    mid = dtype.type(0.5) * (scenario.upper[2] + scenario.lower[2]).astype(dtype)
    free_z = z[:, 1:-1]
    j3 = np.where(free_z < 0, np.inf, np.abs(free_z - mid)).sum(axis=1)

    # J4: at each interior point, the nearest non-zero horizontal segment at or before the one
    # into it (else the first) and at or after the one out of it (else the last); climbs use
    # the point's own dz.
    s = dx.shape[1]
    if s >= 2:
        index = np.arange(s)
        nonzero = (dx != 0) | (dy != 0)
        before = np.maximum.accumulate(np.where(nonzero, index, 0), axis=1)
        after = np.minimum.accumulate(np.where(nonzero, index, s - 1)[:, ::-1], axis=1)[:, ::-1]
        b, a = before[:, :-1], after[:, 1:]  # (B, M - 2)
        bx, by = np.take_along_axis(dx, b, 1), np.take_along_axis(dy, b, 1)
        ax, ay = np.take_along_axis(dx, a, 1), np.take_along_axis(dy, a, 1)
        turning = np.degrees(np.arctan2(np.abs(bx * ay - by * ax), bx * ax + by * ay))
        climb_before = np.degrees(np.arctan2(dz[:, :-1], np.sqrt(bx * bx + by * by)))
        climb_after = np.degrees(np.arctan2(dz[:, 1:], np.sqrt(ax * ax + ay * ay)))
        climb_change = np.abs(climb_after - climb_before)
        j4 = (
            np.where(turning > TURNING_MAX_DEG, turning, 0.0)
            + np.where(climb_change > CLIMB_MAX_DEG, climb_change, 0.0)
        ).sum(axis=1)
    else:
        j4 = np.zeros_like(j1)
    return np.stack([j1, j2, j3, j4], axis=-1).astype(dtype, copy=False)


def weighted_cost_np(terms: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """F = b . J over the last axis; +inf where any term is infinite (never NaN)."""
    finite = np.isfinite(terms)
    total = (np.where(finite, terms, 0.0) * np.asarray(weights, terms.dtype)).sum(axis=-1)
    return np.where(finite.all(axis=-1), total, np.inf).astype(terms.dtype, copy=False)


def path_cost_np(points: np.ndarray, scenario: NumpyScenario) -> np.ndarray:
    """(B,) weighted cost of (B, M, 3) full paths."""
    return weighted_cost_np(cost_terms_np(points, scenario), scenario.weights)


def decode_np(omega: np.ndarray, scenario: NumpyScenario) -> np.ndarray:
    """Spherical steps (..., N, 3) of (r, psi, phi) to full paths (..., N + 2, 3), each node
    clamped to the bounds before the next step is added (SphericalToCart)."""
    omega = np.asarray(omega)
    dtype = omega.dtype
    r, psi, phi = omega[..., 0], omega[..., 1], omega[..., 2]
    horizontal = r * np.cos(psi)
    steps = np.stack([horizontal * np.sin(phi), horizontal * np.cos(phi), r * np.sin(psi)], axis=-1)
    lower, upper = scenario.lower.astype(dtype), scenario.upper.astype(dtype)
    batch = omega.shape[:-2]
    current = np.broadcast_to(scenario.start.astype(dtype), batch + (3,))
    nodes = []
    for i in range(omega.shape[-2]):
        current = np.clip(current + steps[..., i, :], lower, upper)
        nodes.append(current)
    start = np.broadcast_to(scenario.start.astype(dtype), batch + (1, 3))
    goal = np.broadcast_to(scenario.goal.astype(dtype), batch + (1, 3))
    return np.concatenate([start, np.stack(nodes, axis=-2), goal], axis=-2)


def spherical_box_np(scenario: NumpyScenario, n_nodes: int, angle_range: float = math.pi / 4):
    """(N, 3) lower and upper bounds of (r, psi, phi), centred on the bearing atan2(dx, dy)."""
    delta = scenario.goal - scenario.start
    r_max = 2.0 * np.linalg.norm(delta) / n_nodes
    phi0 = math.atan2(delta[0], delta[1])
    lower = np.array([0.0, -angle_range, phi0 - angle_range], dtype=scenario.start.dtype)
    upper = np.array([r_max, angle_range, phi0 + angle_range], dtype=scenario.start.dtype)
    return np.broadcast_to(lower, (n_nodes, 3)).copy(), np.broadcast_to(upper, (n_nodes, 3)).copy()


def default_update_groups(population: int, group_size: int = 50) -> int:
    """Number of groups whose size is the divisor of ``population`` closest to ``group_size``."""
    divisors = [d for d in range(1, population + 1) if population % d == 0]
    return min(divisors, key=lambda groups: (abs(population / groups - group_size), groups))


class SwarmRuns(NamedTuple):
    """What :func:`spso_np` returns for R runs of N nodes and T iterations."""

    best_omega: np.ndarray  # (R, N, 3)
    best_points: np.ndarray  # (R, N + 2, 3)
    best_cost: np.ndarray  # (R,)
    history: np.ndarray  # (R, T) best cost after each iteration
    evaluations: np.ndarray  # (R,) int


def spso_np(
    rng: np.random.Generator,
    scenario: NumpyScenario,
    n_nodes: int = 8,
    population: int = 500,
    iterations: int = 200,
    runs: int = 1,
    update_groups: int | None = None,
    *,
    inertia: float = 1.0,
    inertia_damping: float = 0.98,
    cognitive: float = 1.5,
    social: float = 1.5,
    velocity_fraction: float = 0.5,
    max_init_draws: int = 20,
    evaluate=None,
) -> SwarmRuns:
    """``runs`` independent SPSO plans, their swarms moved together (batch axis runs x particles).

    The algorithm of ``spso_jax.swarm_step``: positions uniform in the box (redrawn for a run
    while all its particles are infeasible, at most ``max_init_draws`` draws), velocities zero;
    each iteration t the swarm moves in ``update_groups`` groups, one after another, with inertia
    ``inertia * inertia_damping ** t``, velocity limited to ``velocity_fraction`` of the box
    width, mirrored and clamped where a variable leaves the box; personal bests and each run's
    global best are updated after each group.

    Args:
      rng: NumPy generator (the random streams differ from JAX's, the algorithm does not).
      scenario: the problem (static: the plan starts at ``scenario.start``).
      n_nodes, population, iterations, runs: N, P, T, R.
      update_groups: G, a divisor of P; default groups of about 50 particles (as spso_jax).
      evaluate: optional (B, N, 3) steps -> (B,) costs; default decode_np + path_cost_np.
    """
    if update_groups is None:
        update_groups = default_update_groups(population)
    if population % update_groups:
        raise ValueError(
            f"update_groups must divide population ({population}), got {update_groups}"
        )
    dtype = scenario.start.dtype
    if evaluate is None:

        def evaluate(omega):
            return path_cost_np(decode_np(omega, scenario), scenario)

    def costs_of(position):  # (R, p, N, 3) -> (R, p), NaN as +inf
        flat = evaluate(position.reshape((-1, n_nodes, 3)))
        flat = np.where(np.isnan(flat), np.inf, flat)
        return flat.reshape(position.shape[:2])

    lower, upper = spherical_box_np(scenario, n_nodes)
    width = upper - lower
    velocity_limit = velocity_fraction * width

    def draw(count):
        return (lower + rng.random((count, population, n_nodes, 3), dtype=dtype) * width).astype(
            dtype
        )

    position = draw(runs)
    costs = costs_of(position)
    draws = np.ones(runs, dtype=np.int64)
    for _ in range(max_init_draws - 1):
        redo = ~np.isfinite(costs).any(axis=1)
        if not redo.any():
            break
        position[redo] = draw(int(redo.sum()))
        costs[redo] = costs_of(position[redo])
        draws[redo] += 1

    velocity = np.zeros_like(position)
    personal_best, personal_best_cost = position.copy(), costs.copy()
    run_index = np.arange(runs)
    best = np.argmin(costs, axis=1)
    global_best, global_best_cost = position[run_index, best].copy(), costs[run_index, best].copy()
    history = np.empty((runs, iterations), dtype=dtype)
    size = population // update_groups
    for t in range(iterations):
        w = dtype.type(inertia * inertia_damping**t)
        r1 = rng.random(position.shape, dtype=dtype)
        r2 = rng.random(position.shape, dtype=dtype)
        for g in range(update_groups):
            part = slice(g * size, (g + 1) * size)
            pos, pbest = position[:, part], personal_best[:, part]
            vel = (
                w * velocity[:, part]
                + cognitive * r1[:, part] * (pbest - pos)
                + social * r2[:, part] * (global_best[:, None] - pos)
            )
            vel = np.clip(vel, -velocity_limit, velocity_limit)
            pos = pos + vel
            outside = (pos < lower) | (pos > upper)
            vel = np.where(outside, -vel, vel)
            pos = np.clip(pos, lower, upper)
            group_costs = costs_of(pos)
            improved = group_costs < personal_best_cost[:, part]
            pbest = np.where(improved[..., None, None], pos, pbest)
            pbest_cost = np.where(improved, group_costs, personal_best_cost[:, part])
            position[:, part], velocity[:, part] = pos, vel
            personal_best[:, part], personal_best_cost[:, part] = pbest, pbest_cost
            best = np.argmin(personal_best_cost, axis=1)
            candidate = personal_best_cost[run_index, best]
            better = candidate < global_best_cost
            global_best = np.where(
                better[:, None, None], personal_best[run_index, best], global_best
            )
            global_best_cost = np.where(better, candidate, global_best_cost)
        history[:, t] = global_best_cost
    return SwarmRuns(
        best_omega=global_best,
        best_points=decode_np(global_best, scenario),
        best_cost=global_best_cost,
        history=history,
        evaluations=(draws + iterations) * population,
    )

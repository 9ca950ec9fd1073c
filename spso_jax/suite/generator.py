"""Instances generated in the manner of Shehadeh & Kudela's suite: fractal terrains and threats."""

from __future__ import annotations

import numpy as np

from ..problem.scenario import WEIGHT_CASES, Scenario, make_scenario
from ..problem.terrain import terrain_from_array

GRID = 900  # W = H of every generated map, grid units
LEVELS = 8  # refinement levels of the random-point method
BASE_HEIGHT = 130.0  # h0, metres
TERRAINS = 28  # instances i and i + 28 share terrain i
THREAT_COUNTS = (15, 30)  # instances 1..28, then 29..56
ALTITUDE = (100.0, 200.0)  # zmin, zmax above ground, metres
END_HEIGHT = 150.0  # z of start and goal, metres above ground
DRONE_SIZE, DANGER_DISTANCE = 1.0, 10.0
# The suite's weights: the reference program's b1..b4 (Kudela's b1..b4; their b5 has no term here).
WEIGHTS = WEIGHT_CASES["reference"]
SUITE_SEED = 20250124  # every generated instance derives from this and its index


def fractal_heights(rng: np.random.Generator, r0: float, rr: float, size: int = GRID) -> np.ndarray:
    """A terrain by the recursive random-point method, interpolated onto a size x size grid.

    Starting from 1..4 random points (heights ``BASE_HEIGHT + r0 N(0, 1)``, roughness
    ``rr N(0, 1) + r0``), each of :data:`LEVELS` levels k gives every point 3 children at distance
    0.75^k (U + 1) in a uniform direction; a child's roughness and height are its parents' fields
    interpolated linearly at its place plus noise, 0.5^k rr N(0, 1) and (0.5^k / 0.75^k) x
    distance x roughness x N(0, 1). The points are centred on their median, scaled by their
    standard deviation and interpolated onto [-1, 1]^2.

    Args:
      rng: the generator, consumed.
      r0, rr: the base roughness and its spread (Kudela: U[-200, 400] and U[100, 900]).
      size: grid cells per side.

    Returns:
      (size, size) float32 heights, metres (negative heights are kept; the terrain sets them to 0).
    """
    count = int(rng.integers(1, 5))
    xy = rng.standard_normal((count, 2))
    height = BASE_HEIGHT + r0 * rng.standard_normal(count)
    roughness = rr * rng.standard_normal(count) + r0
    for k in range(1, LEVELS + 1):
        parents = len(xy)
        distance = 0.75**k * (rng.uniform(size=(parents, 3)) + 1.0)
        angle = 2.0 * np.pi * rng.uniform(size=(parents, 3))
        children = (
            xy[:, None, :] + distance[..., None] * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
        ).reshape(-1, 2)
        fields = _interpolated(xy, np.stack([roughness, height], axis=-1), children)
        child_roughness = fields[:, 0] + 0.5**k * rr * rng.standard_normal(len(children))
        child_height = fields[:, 1] + (
            (0.5**k / 0.75**k) * distance.reshape(-1) * child_roughness
        ) * rng.standard_normal(len(children))
        xy = np.concatenate([xy, children])
        roughness = np.concatenate([roughness, child_roughness])
        height = np.concatenate([height, child_height])
    xy = (xy - np.median(xy, axis=0)) / np.std(xy, axis=0)
    axis = np.linspace(-1.0, 1.0, size)
    grid = np.stack(np.meshgrid(axis, axis), axis=-1).reshape(-1, 2)
    return _interpolated(xy, height[:, None], grid)[:, 0].reshape(size, size).astype(np.float32)


def _interpolated(points: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Linear (Delaunay) interpolation of (P, C) values at (Q, 2) places, four far corners at 0."""
    from scipy.interpolate import LinearNDInterpolator

    reach = 10.0 * (np.abs(points).max() + np.abs(at).max() + 1.0)
    corners = reach * np.array([[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]])
    interpolate = LinearNDInterpolator(
        np.concatenate([points, corners]),
        np.concatenate([values, np.zeros((4, values.shape[1]))]),
    )
    return interpolate(at)


def terrain_heights(index: int) -> np.ndarray:
    """(GRID, GRID) heights of generated terrain ``index`` (1..:data:`TERRAINS`), metres.

    Its r0 ~ U[-200, 400] and rr ~ U[100, 900] and all its draws come from the seed
    ``(SUITE_SEED, index)``: the same terrain on every machine.
    """
    rng = np.random.default_rng([SUITE_SEED, index])
    r0, rr = rng.uniform(-200.0, 400.0), rng.uniform(100.0, 900.0)
    return fractal_heights(rng, r0, rr)


def instance_layout(index: int, heights: np.ndarray) -> dict:
    """Threats, start and goal of generated instance ``index`` (1..56) on its terrain.

    Threats (15 on 1..28, 30 on 29..56) are cylinders of radius round(W/15 + U W/30) at
    x = round(min(R, W/10) + U 0.7 W), y = round(min(R, H/10) + U 0.9 H), height ground - 10 + U 40.
    Start and goal are drawn near opposite corners, round((0.02 + 0.17 U) W) and
    round((0.98 - 0.17 U) W) in x and y, at :data:`END_HEIGHT`, again until both lie outside every
    threat's zone R + D + S. Every draw comes from the seed ``(SUITE_SEED, 1000 + index)``.

    Returns:
      ``{"threats": (K, 4), "start": (3,), "goal": (3,)}`` as float64 arrays.
    """
    rng = np.random.default_rng([SUITE_SEED, 1000 + index])
    rows, cols = heights.shape
    count = THREAT_COUNTS[(index - 1) // TERRAINS]
    radius = np.round(cols / 15 + rng.uniform(size=count) * cols / 30)
    x = np.round(np.minimum(radius, 0.1 * cols) + rng.uniform(size=count) * 0.7 * cols)
    y = np.round(np.minimum(radius, 0.1 * rows) + rng.uniform(size=count) * 0.9 * rows)
    ground = heights[
        np.clip(y.astype(int) - 1, 0, rows - 1), np.clip(x.astype(int) - 1, 0, cols - 1)
    ]
    z = ground - 10.0 + rng.uniform(size=count) * 40.0
    threats = np.stack([x, y, z, radius], axis=-1)
    zone = radius + DRONE_SIZE + DANGER_DISTANCE
    while True:
        near, far = 0.02 + 0.17 * rng.uniform(size=2), 0.98 - 0.17 * rng.uniform(size=2)
        start = np.round(near * (cols, rows))
        goal = np.round(far * (cols, rows))
        clear = [
            np.all(np.hypot(*(end[:, None] - threats[:, :2].T)) > zone) for end in (start, goal)
        ]
        if all(clear):
            break
    return {
        "threats": threats,
        "start": np.append(start, END_HEIGHT),
        "goal": np.append(goal, END_HEIGHT),
    }


def generated_scenario(index: int, heights: np.ndarray) -> Scenario:
    """Generated instance ``index`` (1..56) on its terrain (:func:`terrain_heights`)."""
    layout = instance_layout(index, heights)
    return make_scenario(
        terrain_from_array(heights),
        layout["start"],
        layout["goal"],
        layout["threats"],
        weights=WEIGHTS,
        altitude=ALTITUDE,
        drone_size=DRONE_SIZE,
        danger_distance=DANGER_DISTANCE,
    )

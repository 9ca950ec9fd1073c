"""Scenario: the planning problem (terrain, start, goal, threats, bounds, weights) as a pytree."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .terrain import Terrain
from .validation import check_choice

PAPER_START = (200.0, 100.0, 150.0)
PAPER_GOAL = (800.0, 800.0, 150.0)
# Cylinder threats of the paper map: x, y, z, R.
PAPER_THREATS = (
    (400.0, 500.0, 100.0, 80.0),
    (600.0, 200.0, 150.0, 70.0),
    (500.0, 350.0, 150.0, 80.0),
    (350.0, 200.0, 150.0, 70.0),
    (700.0, 550.0, 150.0, 70.0),
    (650.0, 750.0, 150.0, 80.0),
)
PAPER_ALTITUDE = (100.0, 200.0)
# Weights (b1 length, b2 threats, b3 altitude, b4 smoothness) of the seed paper's cases and of
# the reference MATLAB program.
WEIGHT_CASES = {
    "base": (1.0, 5.0, 10.0, 1.0),
    "safer": (1.0, 100.0, 10.0, 1.0),
    "shorter": (1.0, 1.0, 10.0, 1.0),
    "safest": (1.0, 500.0, 10.0, 1.0),
    "reference": (5.0, 1.0, 10.0, 1.0),
}


class Scenario(NamedTuple):
    """A path-planning problem. Every field is an array leaf, so a study can vmap over any of them.

    Coordinates are 1-based grid units for x (columns) and y (rows); z is height above ground
    in metres.

    Attributes:
      terrain: the ground-height grid.
      start: (3,) x, y, z of the start.
      goal: (3,) x, y, z of the goal.
      threats: (K, 4) cylinder threats x, y, z, R (R > 0; K may be 0).
      lower: (3,) lower bounds xmin, ymin, zmin (zmin: minimum altitude above ground).
      upper: (3,) upper bounds xmax, ymax, zmax (zmax: maximum altitude above ground).
      drone_size: () UAV size D.
      danger_distance: () width S of the danger band around each collision zone.
      weights: (4,) b1..b4 of F = b1 J1 + b2 J2 + b3 J3 + b4 J4.
      pinned_nodes: () int, the number of leading free nodes pinned to the start (default 0).
        A re-plan from a checkpoint with fewer nodes left keeps the path's shape: its first
        ``pinned_nodes`` nodes sit on the start, and the cost skips their segments, nodes and
        angles, so it equals the cost of the shorter path.
      threat_velocities: None (default: the threats stand still), or (K, 2) each threat's
        predicted motion in grid units per flown segment. Then the threat cost J2 of segment s
        is taken against the centres moved by ``max(s - pinned_nodes, 0)`` times the velocity:
        where the threats will be when the UAV flies that segment, one segment a checkpoint
        (the predictive planner, :func:`~spso_jax.plan_dynamic`).
    """

    terrain: Terrain
    start: jax.Array
    goal: jax.Array
    threats: jax.Array
    lower: jax.Array
    upper: jax.Array
    drone_size: jax.Array
    danger_distance: jax.Array
    weights: jax.Array
    pinned_nodes: jax.Array | int = 0
    threat_velocities: jax.Array | None = None


def _floats(values, width: int, name: str) -> jax.Array:
    """A float array of shape (width,), or (K, width) for threats, with a clear shape error."""
    array = np.asarray(values, dtype=np.float64)
    if array.shape[-1:] != (width,) or array.ndim > (2 if name == "threats" else 1):
        expected = f"(K, {width})" if name == "threats" else f"({width},)"
        raise ValueError(f"{name} must have shape {expected}, got {array.shape}")
    return jnp.asarray(array)


def make_scenario(
    terrain: Terrain,
    start,
    goal,
    threats=(),
    *,
    weights=WEIGHT_CASES["base"],
    altitude=PAPER_ALTITUDE,
    drone_size: float = 1.0,
    danger_distance: float = 10.0,
    validate: bool = True,
) -> Scenario:
    """Builds a :class:`Scenario` whose map bounds are the whole terrain, x in [1, W], y in [1, H].

    Args:
      terrain: the map.
      start, goal: (3,) x, y, z (z above ground, metres).
      threats: (K, 4) x, y, z, R; empty for none.
      weights: (4,) b1..b4.
      altitude: (zmin, zmax) above ground, metres.
      drone_size, danger_distance: D and S of the threat cost.
      validate: check the values (see :func:`validate_scenario`).
    """
    height, width = terrain.heights.shape
    threats = np.asarray(threats, dtype=np.float64) if np.size(threats) else np.zeros((0, 4))
    scenario = Scenario(
        terrain=terrain,
        start=_floats(start, 3, "start"),
        goal=_floats(goal, 3, "goal"),
        threats=_floats(threats, 4, "threats"),
        lower=jnp.asarray(np.array([1.0, 1.0, altitude[0]])),
        upper=jnp.asarray(np.array([float(width), float(height), altitude[1]])),
        drone_size=jnp.asarray(float(drone_size)),
        danger_distance=jnp.asarray(float(danger_distance)),
        weights=_floats(weights, 4, "weights"),
        pinned_nodes=jnp.asarray(0, jnp.int32),
    )
    if validate:
        validate_scenario(scenario)
    return scenario


def paper_scenario(terrain: Terrain, case: str = "base", *, start=None, goal=None, threats=None, weights=None) -> Scenario:
    """The seed paper's scenario on ``terrain``: its start, goal, six threats and a weight case.

    Args:
      terrain: the map (the paper's is the Christmas map, 879 x 1045).
      case: ``base`` (1, 5, 10, 1), ``safer`` (1, 100, 10, 1), ``shorter`` (1, 1, 10, 1),
        ``safest`` (1, 500, 10, 1) or ``reference`` (5, 1, 10, 1), the MATLAB program's weights.
      start, goal: replace the paper's (200, 100, 150) and (800, 800, 150).
      threats: (K, 4) replacing the paper's six cylinders.
      weights: (4,) replacing the case's weights.

    Raises:
      ValueError: an unknown case or invalid values (see :func:`validate_scenario`).
    """
    check_choice("case", case, WEIGHT_CASES)
    return make_scenario(
        terrain,
        PAPER_START if start is None else start,
        PAPER_GOAL if goal is None else goal,
        PAPER_THREATS if threats is None else threats,
        weights=WEIGHT_CASES[case] if weights is None else weights,
    )


def is_concrete(*arrays) -> bool:
    """True when none of ``arrays`` is a tracer, so their values can be checked in Python."""
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(arrays))


def validate_scenario(scenario: Scenario) -> None:
    """Checks a scenario's values eagerly, in plain Python.

    Skipped for traced scenarios (inside a caller's jit or vmap): validate before tracing.

    Raises:
      ValueError: naming the setting, its value and the allowed range.
    """
    if not is_concrete(scenario):
        return
    heights = np.asarray(scenario.terrain.heights)
    if heights.ndim != 2:
        raise ValueError(f"terrain heights must be a 2-D (H, W) grid, got shape {heights.shape}")
    if not np.isfinite(heights).all():
        raise ValueError(f"terrain heights have {int((~np.isfinite(heights)).sum())} non-finite cells")
    lower, upper = np.asarray(scenario.lower, np.float64), np.asarray(scenario.upper, np.float64)
    if not (lower[2] < upper[2]):
        raise ValueError(f"altitude limits need zmin < zmax, got zmin={lower[2]:g}, zmax={upper[2]:g}")
    if lower[2] < 0:
        raise ValueError(f"zmin must be >= 0 metres above ground, got {lower[2]:g}")
    map_high = (heights.shape[1], heights.shape[0])
    for axis, name in enumerate("xy"):
        if not (1 <= lower[axis] < upper[axis] <= map_high[axis]):
            raise ValueError(
                f"{name} bounds must satisfy 1 <= {name}min < {name}max <= {map_high[axis]}, "
                f"got [{lower[axis]:g}, {upper[axis]:g}]"
            )
    weights = np.asarray(scenario.weights, np.float64)
    if weights.shape != (4,) or not np.isfinite(weights).all() or (weights < 0).any():
        raise ValueError(f"weights must be 4 finite values >= 0, got {weights.tolist()}")
    drone, danger = float(scenario.drone_size), float(scenario.danger_distance)
    if not drone >= 0 or not danger >= 0:
        raise ValueError(f"drone_size and danger_distance must be >= 0, got {drone:g} and {danger:g}")
    threats = np.asarray(scenario.threats, np.float64)
    if threats.ndim != 2 or threats.shape[1] != 4:
        raise ValueError(f"threats must have shape (K, 4) of x, y, z, R, got {threats.shape}")
    if not np.isfinite(threats).all():
        raise ValueError("threats must be finite")
    for k, (_, _, _, radius) in enumerate(threats):
        if not radius > 0:
            raise ValueError(f"threat {k + 1} radius R must be > 0, got {radius:g}")
    if scenario.threat_velocities is not None:
        velocities = np.asarray(scenario.threat_velocities, np.float64)
        if velocities.shape != (threats.shape[0], 2) or not np.isfinite(velocities).all():
            raise ValueError(f"threat_velocities must be None or {threats.shape[0]} finite (vx, vy) rows, "
                             f"got shape {velocities.shape}")
    for name, point in (("start", scenario.start), ("goal", scenario.goal)):
        point = np.asarray(point, np.float64)
        if point.shape != (3,) or not np.isfinite(point).all():
            raise ValueError(f"{name} must be 3 finite values x, y, z, got {point.tolist()}")
        for axis, label in enumerate("xy"):
            if not lower[axis] <= point[axis] <= upper[axis]:
                raise ValueError(
                    f"{name} {label} must be in [{lower[axis]:g}, {upper[axis]:g}], got {point[axis]:g}"
                )
        if point[2] < 0:
            raise ValueError(f"{name} z must be >= 0 metres above ground, got {point[2]:g}")
        for k, (tx, ty, _, radius) in enumerate(threats):
            distance = float(np.hypot(point[0] - tx, point[1] - ty))
            if distance < radius + drone:
                raise ValueError(
                    f"{name} ({point[0]:g}, {point[1]:g}) lies inside threat {k + 1}'s collision "
                    f"zone: distance {distance:.1f} < R + D = {radius + drone:g}"
                )

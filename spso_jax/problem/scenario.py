"""Scenario: the planning problem (terrain, start, goal, threats, bounds, weights) as a pytree."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..validation import check_choice
from .checks import validate_scenario
from .terrain import Terrain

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


class _ScenarioFields(NamedTuple):
    terrain: Terrain
    start: jax.Array
    goal: jax.Array
    threats: jax.Array
    lower: jax.Array
    upper: jax.Array
    drone_size: jax.Array
    danger_distance: jax.Array
    weights: jax.Array
    pinned_nodes: jax.Array
    threat_velocities: jax.Array


class Scenario(_ScenarioFields):
    """A path-planning problem. Every field is an array leaf, so a study can vmap over any of them.

    Coordinates are 1-based grid units for x (columns) and y (rows); z is height above ground
    in metres. However it is built (directly, by :func:`make_scenario`, or by ``_replace``) a
    scenario has one tree structure with the same leaf dtypes: ``pinned_nodes`` becomes an int32
    array and missing ``threat_velocities`` an empty (0, 2) array, so mixing routes never
    retraces a jitted caller.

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
      pinned_nodes: () int32, the number of leading free nodes pinned to the start (default 0).
        A re-plan from a checkpoint with fewer nodes left keeps the path's shape: its first
        ``pinned_nodes`` nodes sit on the start, and the cost skips their segments, nodes and
        angles, so it equals the cost of the shorter path.
      threat_velocities: (K, 2) each threat's predicted motion in grid units per flown segment,
        or (0, 2) (the default, from ``None``) for threats that stand still. With (K, 2) the
        threat cost J2 of segment s is taken against the centres moved by
        ``max(s - pinned_nodes, 0)`` times the velocity: where the threats will be when the UAV
        flies that segment, one segment a checkpoint (the predictive planner,
        :func:`~spso_jax.plan_dynamic`). Standing threats have an empty array rather than zeros
        because moving threats need every segment's own offsets: zeros would give the same
        costs at a much slower kernel, one that offsets every segment from every threat.
    """

    __slots__ = ()

    def __new__(
        cls,
        terrain,
        start,
        goal,
        threats,
        lower,
        upper,
        drone_size,
        danger_distance,
        weights,
        pinned_nodes=0,
        threat_velocities=None,
    ):
        # Only the defaults' Python forms are converted: JAX rebuilds scenarios from tracers and
        # placeholders when it unflattens, and those pass through untouched.
        if isinstance(pinned_nodes, int) and not isinstance(pinned_nodes, bool):
            pinned_nodes = jnp.asarray(pinned_nodes, jnp.int32)
        if threat_velocities is None and hasattr(threats, "shape") and hasattr(threats, "dtype"):
            threat_velocities = _standing(threats)
        return super().__new__(
            cls,
            terrain,
            start,
            goal,
            threats,
            lower,
            upper,
            drone_size,
            danger_distance,
            weights,
            pinned_nodes,
            threat_velocities,
        )

    def _replace(self, **changes) -> Scenario:
        """A copy with ``changes``, made by the constructor (``None`` velocities: standing)."""
        return type(self)(**{**self._asdict(), **changes})


def _standing(threats) -> jax.Array:
    """The (0, 2) velocities of standing threats, of the threats' float dtype."""
    dtype = threats.dtype if jnp.issubdtype(threats.dtype, jnp.floating) else jnp.result_type(float)
    return jnp.zeros((0, 2), dtype)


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
      validate: check the values (see :func:`~spso_jax.validate_scenario`).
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
    )
    if validate:
        validate_scenario(scenario)
    return scenario


def paper_scenario(
    terrain: Terrain, case: str = "base", *, start=None, goal=None, threats=None, weights=None
) -> Scenario:
    """The seed paper's scenario on ``terrain``: its start, goal, six threats and a weight case.

    Args:
      terrain: the map (the paper's is the Christmas map, 879 x 1045).
      case: ``base`` (1, 5, 10, 1), ``safer`` (1, 100, 10, 1), ``shorter`` (1, 1, 10, 1),
        ``safest`` (1, 500, 10, 1) or ``reference`` (5, 1, 10, 1), the MATLAB program's weights.
      start, goal: replace the paper's (200, 100, 150) and (800, 800, 150).
      threats: (K, 4) replacing the paper's six cylinders.
      weights: (4,) replacing the case's weights.

    Raises:
      ValueError: an unknown case or invalid values (see :func:`~spso_jax.validate_scenario`).
    """
    check_choice("case", case, WEIGHT_CASES)
    return make_scenario(
        terrain,
        PAPER_START if start is None else start,
        PAPER_GOAL if goal is None else goal,
        PAPER_THREATS if threats is None else threats,
        weights=WEIGHT_CASES[case] if weights is None else weights,
    )

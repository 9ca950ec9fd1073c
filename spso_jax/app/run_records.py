"""Run records: a flight's or a static plan's outcome as a JSON-ready dict (see results_file)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from ..problem.geometry import segment_clearance
from ..problem.scenario import Scenario


def _float(value) -> float:
    """A finite float, or +inf for any non-finite value (NaN never reaches a result)."""
    value = float(value)
    return value if math.isfinite(value) else math.inf


def _floats(array) -> list:
    return [_float(v) if np.ndim(v) == 0 else _floats(v) for v in np.asarray(array)]


def _step_lengths(waypoints) -> list:
    """(..., W - 1) 3-D lengths of the flown steps of (..., W, 3) way-points (z above ground)."""
    return np.linalg.norm(np.diff(np.asarray(waypoints, np.float64), axis=-2), axis=-1)


def flight_records(flights, indices) -> list[dict]:
    """Records of members ``indices`` of a batch of flights.

    Args:
      flights: a :class:`~spso_jax.DynamicResult` with NumPy leaves, each leading with (F,).
      indices: the members to record, each in [0, F).

    Returns:
      One JSON-ready dict a member: costs, terms, way-points (grid units, metres), clearance.
    """
    records = []
    steps = _step_lengths(flights.waypoints)
    for index in indices:
        records.append(
            dict(
                checkpoint_costs=_floats(flights.checkpoint_costs[index]),
                checkpoint_terms=_floats(flights.checkpoint_terms[index]),
                waypoints=_floats(flights.waypoints[index]),
                feasible=bool(flights.feasible[index]),
                min_clearance=_float(flights.min_clearance[index]),
                flown_length=_float(flights.flown_length[index]),
                collided=bool(flights.collisions[index] > 0),
                collisions=int(flights.collisions[index]),
                flown_cost=_float(flights.flown_cost[index]),
                flown_terms=_floats(flights.flown_terms[index]),
                fallbacks=[int(code) for code in flights.fallbacks[index]],
                step_lengths=_floats(steps[index]),
            )
        )
    return records


def plan_records(plans, scenario: Scenario, indices) -> list[dict]:
    """Records of members ``indices`` of a batch of static plans, as one-checkpoint flights.

    Args:
      plans: a :class:`~spso_jax.PlanResult` whose leaves lead with (F,).
      scenario: the problem the plans were made for (its threats give the clearances).
      indices: the members to record, each in [0, F).

    Returns:
      One JSON-ready dict a member, with the fields of :func:`flight_records`.
    """
    points = plans.best_points  # (F, M, 3)
    layouts = jnp.broadcast_to(scenario.threats, (points.shape[1] - 1,) + scenario.threats.shape)
    clearances = np.asarray(
        jax.vmap(lambda path: segment_clearance(path, layouts, scenario.drone_size))(
            jnp.asarray(points)
        )
    )  # (F, M - 1, K), once for every distinct plan
    records = []
    steps = _step_lengths(points)
    for index in indices:
        min_clearance = _float(clearances[index].min()) if clearances[index].size else math.inf
        collisions = int(np.any(clearances[index] < 0, axis=-1).sum())
        cost = _float(plans.best_cost[index])
        records.append(
            dict(
                checkpoint_costs=[cost],
                checkpoint_terms=[_floats(plans.best_terms[index])],
                waypoints=_floats(points[index]),
                feasible=math.isfinite(cost) and min_clearance >= 0,
                min_clearance=min_clearance,
                flown_length=_float(plans.best_terms[index][0]),
                collided=collisions > 0,
                collisions=collisions,
                flown_cost=cost,
                flown_terms=_floats(plans.best_terms[index]),
                fallbacks=[0],
                step_lengths=_floats(steps[index]),
            )
        )
    return records

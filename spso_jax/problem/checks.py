"""A scenario's checks, written once: eagerly in Python, or under jit through checkify."""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
import numpy as np
from jax.experimental import checkify

if TYPE_CHECKING:
    from .scenario import Scenario


def is_concrete(*arrays) -> bool:
    """True when none of ``arrays`` is a tracer, so their values can be checked in Python."""
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(arrays))


def moving_threats(scenario: Scenario) -> bool:
    """Whether the threats move (``threat_velocities`` (K, 2)) or stand (0, 2).

    Decided from the shapes alone, which are static, so it also answers under jit.

    Raises:
      ValueError: velocities of any other shape.
    """
    count = jnp.shape(scenario.threats)[0]
    shape = jnp.shape(scenario.threat_velocities)
    if shape not in ((count, 2), (0, 2)):
        raise ValueError(
            f"threat_velocities must have shape ({count}, 2), or (0, 2) for standing threats, "
            f"got {shape}"
        )
    return count > 0 and shape[0] > 0


def validate_scenario(scenario: Scenario) -> None:
    """Checks a scenario eagerly, in plain Python.

    The shapes are checked always, traced or not. The values are checked only when the scenario is
    concrete; inside a caller's ``jit`` or ``vmap`` validate before tracing, or use
    :func:`checkify_scenario`.

    Raises:
      ValueError: naming the setting, its value and the allowed range.
    """
    _check_shapes(scenario)
    if not is_concrete(scenario):
        return
    for ok, message, values in _value_rules(scenario, np):
        if not bool(ok):
            raise ValueError(
                message.format(
                    **{
                        name: np.asarray(v).tolist() if np.ndim(v) else np.asarray(v)
                        for name, v in values.items()
                    }
                )
            )


def checkify_scenario(scenario: Scenario) -> None:
    """The checks of :func:`validate_scenario` on a traced scenario, as ``checkify`` checks.

    Call it inside a function transformed by ``jax.experimental.checkify.checkify``; the first
    failed check comes back as its error with the same message as the eager check, for example::

        checked = checkify.checkify(jax.jit(lambda sc: (checkify_scenario(sc), spso(key, sc))[1]))
        error, plan = checked(scenario)
        error.throw()   # ValueError-like JaxRuntimeError naming the setting

    Outside ``checkify`` JAX refuses to trace it. Shape errors raise ``ValueError`` at once.
    """
    _check_shapes(scenario)
    for ok, message, values in _value_rules(scenario, jnp):
        checkify.check(ok, message, **values)


def _check_shapes(scenario: Scenario) -> None:
    """Raises ``ValueError`` for a leaf of the wrong shape or dtype (static, so also under jit)."""
    heights_shape = jnp.shape(scenario.terrain.heights)
    if len(heights_shape) != 2:
        raise ValueError(f"terrain heights must be a 2-D (H, W) grid, got shape {heights_shape}")
    threats_shape = jnp.shape(scenario.threats)
    if len(threats_shape) != 2 or threats_shape[1] != 4:
        raise ValueError(f"threats must have shape (K, 4) of x, y, z, R, got {threats_shape}")
    expected = {
        "start": (3,),
        "goal": (3,),
        "lower": (3,),
        "upper": (3,),
        "weights": (4,),
        "drone_size": (),
        "danger_distance": (),
        "pinned_nodes": (),
    }
    for name, shape in expected.items():
        got = jnp.shape(getattr(scenario, name))
        if got != shape:
            raise ValueError(f"{name} must have shape {shape}, got {got}")
    moving_threats(scenario)  # raises for velocities of another shape
    if not jnp.issubdtype(jnp.result_type(scenario.pinned_nodes), jnp.integer):
        raise ValueError(
            f"pinned_nodes must be an integer, got dtype {jnp.result_type(scenario.pinned_nodes)}"
        )


def _value_rules(scenario: Scenario, xp) -> Iterator[tuple]:
    """Every value rule as (ok, message template, values), in checking order.

    ``xp`` is numpy (the eager check) or jnp (the check under jit).

    Lazy, so that the eager check stops at the first failure before computing the next rule.
    """
    if xp is np:
        leaf = lambda value: np.asarray(value, np.float64)  # noqa: E731 - eager checks in float64
    else:
        leaf = jnp.asarray
    heights = xp.asarray(scenario.terrain.heights)
    finite_cells = xp.isfinite(heights)
    yield (
        finite_cells.all(),
        "terrain heights have {count} non-finite cells",
        {"count": (~finite_cells).sum()},
    )
    lower, upper = leaf(scenario.lower), leaf(scenario.upper)
    limits = {"zmin": lower[2], "zmax": upper[2]}
    yield (
        lower[2] < upper[2],
        "altitude limits need zmin < zmax, got zmin={zmin:g}, zmax={zmax:g}",
        limits,
    )
    yield lower[2] >= 0, "zmin must be >= 0 metres above ground, got {zmin:g}", limits
    map_high = (heights.shape[1], heights.shape[0])
    for axis, name in enumerate("xy"):
        yield (
            (1 <= lower[axis]) & (lower[axis] < upper[axis]) & (upper[axis] <= map_high[axis]),
            f"{name} bounds must satisfy 1 <= {name}min < {name}max <= {map_high[axis]}, "
            "got [{low:g}, {high:g}]",
            {"low": lower[axis], "high": upper[axis]},
        )
    weights = leaf(scenario.weights)
    yield (
        (xp.isfinite(weights) & (weights >= 0)).all(),
        "weights must be 4 finite values >= 0, got {weights}",
        {"weights": weights},
    )
    drone, danger = leaf(scenario.drone_size), leaf(scenario.danger_distance)
    yield (
        (drone >= 0) & (danger >= 0),
        "drone_size and danger_distance must be >= 0, got {drone:g} and {danger:g}",
        {"drone": drone, "danger": danger},
    )
    threats = leaf(scenario.threats)
    yield xp.isfinite(threats).all(), "threats must be finite", {}
    if threats.shape[0]:
        flat = ~(threats[:, 3] > 0)
        first = xp.argmax(flat)
        yield (
            ~flat.any(),
            "threat {index} radius R must be > 0, got {radius:g}",
            {"index": first + 1, "radius": threats[first, 3]},
        )
    yield (
        xp.isfinite(leaf(scenario.threat_velocities)).all(),
        "threat_velocities must be finite",
        {},
    )
    pinned = leaf(scenario.pinned_nodes)
    yield pinned >= 0, "pinned_nodes must be >= 0, got {pinned:g}", {"pinned": pinned}
    for name, point in (("start", leaf(scenario.start)), ("goal", leaf(scenario.goal))):
        yield (
            xp.isfinite(point).all(),
            f"{name} must be 3 finite values x, y, z, got {{point}}",
            {"point": point},
        )
        for axis, label in enumerate("xy"):
            yield (
                (lower[axis] <= point[axis]) & (point[axis] <= upper[axis]),
                f"{name} {label} must be in [{{low:g}}, {{high:g}}], got {{value:g}}",
                {"low": lower[axis], "high": upper[axis], "value": point[axis]},
            )
        yield (
            point[2] >= 0,
            f"{name} z must be >= 0 metres above ground, got {{z:g}}",
            {"z": point[2]},
        )
        if threats.shape[0]:
            distance = xp.hypot(point[0] - threats[:, 0], point[1] - threats[:, 1])
            inside = distance < threats[:, 3] + drone
            first = xp.argmax(inside)
            yield (
                ~inside.any(),
                f"{name} ({{x:g}}, {{y:g}}) lies inside threat {{index}}'s collision zone: "
                "distance {distance:.1f} < R + D = {zone:g}",
                {
                    "x": point[0],
                    "y": point[1],
                    "index": first + 1,
                    "distance": distance[first],
                    "zone": threats[first, 3] + drone,
                },
            )

"""Path encodings: spherical steps decoded into way-points, and the boxes the optimisers search."""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..validation import check_choice
from .scenario import Scenario

AZIMUTH_WINDOWS = ("bearing", "reference")


def _sin_cos_coefficients(degree: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """p and q with sin r ~ r + r^3 p(r^2) and cos r ~ 1 - r^2 / 2 + r^4 q(r^2) on [0, pi/4].

    Both interpolate at the Chebyshev points of z = r^2 in [0, (pi/4)^2]; lowest coefficient first.
    """
    nodes = (np.polynomial.chebyshev.chebpts1(degree + 1) + 1) * (np.pi / 4) ** 2 / 2
    root = np.sqrt(nodes)
    sine = np.polynomial.Polynomial.fit(nodes, (np.sin(root) / root - 1) / nodes, degree)
    cosine = np.polynomial.Polynomial.fit(nodes, (np.cos(root) - 1 + nodes / 2) / nodes**2, degree)
    return tuple(float(c) for c in sine.convert().coef), tuple(
        float(c) for c in cosine.convert().coef
    )


# Degree 2 is within float32 rounding on [0, pi/4] (about 2e-9 from sin and cos).
_SIN_COEFFICIENTS, _COS_COEFFICIENTS = _sin_cos_coefficients(2)
# pi/2 in three parts, the first two with 12 significant bits: k times either is exact in float32
# for quadrant counts |k| < 2^12, angles up to about 6400 radians.
_HALF_PI_PARTS = (1.5703125, 4.837512969970703e-04, 7.549790126404332e-08)


def horner(z, coefficients):
    """sum_k coefficients[k] z^k by Horner's rule (coefficients: Python floats, lowest first)."""
    total = jnp.full_like(z, coefficients[-1])
    for c in coefficients[-2::-1]:
        total = total * z + c
    return total


def sin_cos(angle: jax.Array) -> tuple[jax.Array, jax.Array]:
    """sin and cos of float32 angles in plain arithmetic that vectorises (float64: ``jnp``).

    XLA on CPU evaluates ``jnp.sin`` and ``jnp.cos`` with a scalar library call per element, most
    of the decoder's time inside the swarm; this quadrant reduction and polynomial pair runs in
    the SIMD loop. Within 1e-7 of the true values for |angle| <= 1000 radians (jnp: 3.3e-8).

    Args:
      angle: radians, any shape.

    Returns:
      (sin, cos), each of the shape and dtype of ``angle``.
    """
    angle = jnp.asarray(angle)
    if angle.dtype == jnp.float64:
        return jnp.sin(angle), jnp.cos(angle)
    quadrant = jnp.round(angle * (2 / np.pi))
    reduced = angle
    for part in _HALF_PI_PARTS:
        reduced = reduced - quadrant * part
    z = reduced * reduced
    sine = reduced + reduced * z * horner(z, _SIN_COEFFICIENTS)
    cosine = 1.0 - 0.5 * z + z * z * horner(z, _COS_COEFFICIENTS)
    turn = quadrant.astype(jnp.int32) & 3  # angle = turn x pi/2 + reduced
    sin = jnp.where(
        turn == 0, sine, jnp.where(turn == 1, cosine, jnp.where(turn == 2, -sine, -cosine))
    )
    cos = jnp.where(
        turn == 0, cosine, jnp.where(turn == 1, -sine, jnp.where(turn == 2, -cosine, sine))
    )
    return sin, cos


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
    azimuth_range: float | None = None,
) -> SearchBox:
    """The box of spherical steps (r, psi, phi) for ``n_nodes`` free nodes from the start.

    r in [0, 2 |start - goal| / N] (3-D distance with z above ground), the elevation psi in
    [-angle_range, angle_range] and the azimuth phi within ``azimuth_range`` (default
    ``angle_range``) of phi0, the direction to the goal. With ``azimuth_window="bearing"``
    phi0 = atan2(dx, dy), the bearing in the decoder's convention (x uses sin(phi));
    ``"reference"`` uses the MATLAB program's atan2(dy, dx), which mixes the conventions. With
    ``scenario.pinned_nodes`` = p the first p steps are fixed at r = 0 (the nodes stay on the
    start) and r_max uses the N - p free nodes. ``step_floor`` > 0 raises the lower bound of r to
    that fraction of the even spacing |start - goal| / (N - p) (r_max / 2), so that no free step
    is (nearly) zero: the reference's box is 0.

    Args:
      scenario: the problem; its ``start`` is where the plan begins.
      n_nodes: N >= 1, static.
      angle_range: half-width of the psi and phi windows, radians.
      azimuth_window: ``"bearing"`` or ``"reference"``, static.
      step_floor: lower bound of r as a fraction of r_max / 2, in [0, 2].
      azimuth_range: half-width of the phi window, radians, in (0, pi]; None: ``angle_range``.

    Returns:
      A :class:`SearchBox` with (N, 3) bounds in the order r (grid units), psi, phi (radians).
    """
    check_choice("azimuth_window", azimuth_window, AZIMUTH_WINDOWS)
    delta = scenario.goal - scenario.start
    free = jnp.maximum(n_nodes - jnp.asarray(scenario.pinned_nodes), 1).astype(delta.dtype)
    r_max = 2.0 * jnp.linalg.norm(delta) / free
    if azimuth_window == "bearing":
        phi0 = jnp.arctan2(delta[0], delta[1])
    else:
        phi0 = jnp.arctan2(delta[1], delta[0])
    r_min = 0.5 * step_floor * r_max
    azimuth_range = angle_range if azimuth_range is None else azimuth_range
    lower = jnp.stack([r_min, -angle_range + jnp.zeros_like(r_max), phi0 - azimuth_range])
    upper = jnp.stack([r_max, angle_range + jnp.zeros_like(r_max), phi0 + azimuth_range])
    pinned_step = jnp.stack(
        [jnp.zeros_like(r_max), jnp.zeros_like(r_max), phi0]
    )  # r = 0: stays put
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
    # One trigonometric pass in the input's layout, then one transpose into node-major rows. Fed
    # straight into the chain of clamps, the trigonometry would be recomputed for every node of
    # the output (XLA's concatenation fusion evaluates its operands row by row), multiplying the
    # flops.
    steps = jnp.moveaxis(
        jnp.stack(_steps(omega[..., 0], omega[..., 1], omega[..., 2])), -1, 1
    )  # (3, N, ...)
    path = path_arrays(_clamped_nodes(tuple(steps), scenario), scenario)
    return jnp.stack([jnp.moveaxis(c, 0, -1) for c in path], axis=-1)


def decode_by_axis(omega, scenario: Scenario) -> list[list[jax.Array]]:
    """:func:`decode_spherical` by axis and node, without the ends: steps r, psi, phi (3 arrays
    (N, ...)) to the x, y and z rows of the N free nodes, each row (...).

    The swarm's layout: :func:`path_rows` makes the rows that
    :func:`~spso_jax.problem.cost.terms_of_rows` takes, :func:`path_arrays` the arrays of
    :func:`~spso_jax.problem.cost.terms_by_axis`.
    """
    return _clamped_nodes(_steps(*omega), scenario)


def _steps(r, psi, phi) -> tuple[jax.Array, jax.Array, jax.Array]:
    """The Cartesian steps r cos(psi) sin(phi), r cos(psi) cos(phi), r sin(psi), elementwise."""
    (sin_psi, cos_psi), (sin_phi, cos_phi) = sin_cos(psi), sin_cos(phi)
    horizontal = r * cos_psi
    return horizontal * sin_phi, horizontal * cos_phi, r * sin_psi


def _clamped_nodes(steps, scenario: Scenario) -> list[list[jax.Array]]:
    """Per axis, the N free nodes' rows (...) from N steps (an (N, ...) array or N rows (...)),
    each node clamped to the bounds."""
    # Coordinate by coordinate, node by node (N is small and static: unrolled chains of clamps).
    coordinates = []
    for axis, step in enumerate(steps):
        dtype = step[0].dtype
        lower, upper = scenario.lower[axis].astype(dtype), scenario.upper[axis].astype(dtype)
        node = jnp.broadcast_to(scenario.start[axis].astype(dtype), step[0].shape)
        nodes = []
        for i in range(len(step)):
            node = jnp.clip(node + step[i], lower, upper)
            nodes.append(node)
        coordinates.append(nodes)
    return coordinates


def spherical_rows(omega: jax.Array, scenario: Scenario) -> tuple[list[jax.Array], ...]:
    """:func:`decode_spherical` as rows: per axis x, y, z, the N + 2 rows (...) from start to goal.

    Each node's steps are read straight from ``omega``'s layout, so that in a jitted program the
    decoder runs inside the loop of whatever consumes the rows (see
    :func:`~spso_jax.problem.cost.spherical_path_cost`), with no (..., N + 2, 3) array in between.

    Args:
      omega: (..., N, 3) steps (r, psi, phi), see :func:`decode_spherical`.
      scenario: the problem (start, goal and bounds are used).
    """
    steps = zip(
        *(
            _steps(omega[..., i, 0], omega[..., i, 1], omega[..., i, 2])
            for i in range(omega.shape[-2])
        ),
        strict=True,
    )
    return path_rows(_clamped_nodes([list(axis) for axis in steps], scenario), scenario)


def _stack_rows(rows):
    """jnp.stack(rows), in blocks of at most 8 rows.

    XLA on CPU does not fuse a concatenation of more than 8 arrays: each node of the chain of
    clamps would then be a loop of its own, recomputing the chain before it.
    """
    if len(rows) <= 8:
        return jnp.stack(rows)
    return jnp.concatenate([jnp.stack(rows[i : i + 8]) for i in range(0, len(rows), 8)])


def path_arrays(nodes_by_axis, scenario: Scenario) -> tuple[jax.Array, ...]:
    """Paths by axis from their free nodes' rows: x, y, z, each (N + 2, ...), start and goal added.

    Args:
      nodes_by_axis: per axis x, y, z, a sequence of N free nodes' rows (...).
      scenario: the problem (its start and goal are the ends).
    """
    path = []
    for axis, nodes in enumerate(nodes_by_axis):
        nodes = _stack_rows(list(nodes))
        start, goal = (
            jnp.broadcast_to(end[axis].astype(nodes.dtype), (1,) + nodes.shape[1:])
            for end in (scenario.start, scenario.goal)
        )
        path.append(jnp.concatenate([start, nodes, goal]))
    return tuple(path)


def path_rows(nodes_by_axis, scenario: Scenario) -> tuple[list[jax.Array], ...]:
    """:func:`path_arrays` as rows: per axis, the N + 2 rows (...) from start to goal."""
    path = []
    for axis, nodes in enumerate(nodes_by_axis):
        nodes = list(nodes)
        start, goal = (
            jnp.broadcast_to(end[axis].astype(nodes[0].dtype), nodes[0].shape)
            for end in (scenario.start, scenario.goal)
        )
        path.append([start, *nodes, goal])
    return tuple(path)


def steps_in_box(points: jax.Array, box: SearchBox) -> jax.Array:
    """A path's free nodes as spherical steps inside a search box: a warm start for SPSO.

    Each azimuth is taken on the branch nearest the box's window (phi and phi + 2 pi k are the
    same direction), then every step is clamped into the box; a path found inside the box comes
    back unchanged, up to rounding.

    Args:
      points: (N + 2, 3) a path from the box's start to the goal.
      box: (N, 3) bounds of the steps r, psi, phi.

    Returns:
      (N, 3) steps inside ``box``.
    """
    steps = encode_spherical(points)
    centre = 0.5 * (box.lower[:, 2] + box.upper[:, 2])
    phi = centre + jnp.remainder(steps[:, 2] - centre + jnp.pi, 2 * jnp.pi) - jnp.pi
    return jnp.clip(steps.at[:, 2].set(phi), box.lower, box.upper)


def nodes_in_box(points: jax.Array, box: SearchBox) -> jax.Array:
    """A path's (N, 3) free nodes clamped into a Cartesian box: a warm start for PSO and GA.

    Args:
      points: (N + 2, 3) a path, start and goal included.
      box: (N, 3) bounds of the nodes x, y, z.
    """
    return jnp.clip(points[1:-1], box.lower, box.upper)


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

"""The path cost of the reference implementation (MyCost): length, threat, altitude, smoothness.

One module on purpose: the fused kernel and the reference's four terms it reproduces bit for bit
are read together, so that their order of operations can be checked in one place.
"""

from __future__ import annotations

import functools
import math
import operator

import jax
import jax.numpy as jnp
import numpy as np

from .checks import moving_threats
from .geometry import distance_sq_from_parts
from .paths import decode_by_axis, horner, path_arrays, spherical_rows
from .scenario import Scenario
from .terrain import ground_height

TURNING_MAX_DEG = 45.0
CLIMB_MAX_DEG = 45.0


def _safe_sqrt(squared: jax.Array) -> jax.Array:
    """sqrt with a finite gradient at 0 (the value there is 0)."""
    positive = squared > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, squared, 1.0)), 0.0)


def _sum_rows(values):
    """Sum of a sequence of same-shape arrays, added pairwise (a tree: shorter rounding chains).

    XLA fuses the additions with the elementwise work that produces the rows, so the whole kernel
    becomes one loop over the batch; ``jnp.sum(axis=0)`` over a stacked array would be a separate
    reduction (on CPU a library call) reading a materialised (rows, batch) intermediate, several
    times slower here.
    """
    values = list(values)
    while len(values) > 1:
        # an odd count leaves the last row unpaired: it is carried over by the slice after zip
        pairs = zip(values[::2], values[1::2], strict=False)
        values = [a + b for a, b in pairs] + values[len(values) & ~1 :]
    return values[0]


def _atan_coefficients(degree: int) -> tuple[float, ...]:
    """Coefficients of p with atan(t) ~ t p(t^2) degrees on [0, tan(pi/8)], lowest first.

    p interpolates atan(sqrt(z)) / sqrt(z) at the Chebyshev points of z in [0, tan(pi/8)^2].
    """
    z_max = np.tan(np.pi / 8) ** 2
    nodes = (np.polynomial.chebyshev.chebpts1(degree + 1) + 1) * z_max / 2
    values = np.degrees(np.arctan(np.sqrt(nodes)) / np.sqrt(nodes))
    fit = np.polynomial.Polynomial.fit(nodes, values, degree)
    return tuple(float(c) for c in fit.convert().coef)


# Degree 4 is accurate to 2e-8 relative (float32 rounding), degree 9 to 2e-15 (float64).
_ATAN_COEFFICIENTS = {4: _atan_coefficients(4), 9: _atan_coefficients(9)}
_TAN_PI_8 = float(np.tan(np.pi / 8))


def _angle_deg(y: jax.Array, x: jax.Array) -> jax.Array:
    """``atan2(y, x)`` in degrees for y >= 0, in plain arithmetic that vectorises.

    XLA on CPU evaluates ``jnp.arctan2`` with a scalar library call per element, which would take
    most of the kernel's time; this octant reduction and polynomial runs in the SIMD loop. Same
    special values as atan2 for y >= 0, including atan2(0, -0.0) = 180 and atan2(0, 0) = 0, and
    exactly 45 for y = |x| (the octant offsets are whole degrees).
    """
    coefficients = _ATAN_COEFFICIENTS[9 if x.dtype == jnp.float64 else 4]
    abs_x = jnp.abs(x)
    low, high = jnp.minimum(y, abs_x), jnp.maximum(y, abs_x)
    # t = low / high in [0, 1]; above tan(pi/8) use atan(t) = 45 + atan((t - 1) / (t + 1)). The
    # reciprocal keeps the division single-use, which lets XLA fuse it (a divide feeding two
    # users is "too expensive to duplicate" and would be materialised); 0 / 0 becomes 0 / 1.
    shifted = low > _TAN_PI_8 * high
    denominator = jnp.where(shifted, low + high, jnp.where(high > 0, high, 1.0))
    t = jnp.where(shifted, low - high, low) * (1.0 / denominator)
    t_sq = t * t
    angle = t * horner(t_sq, coefficients) + jnp.where(shifted, 45.0, 0.0)
    angle = jnp.where(y > abs_x, 90.0 - angle, angle)
    return jnp.where(jnp.signbit(x), 180.0 - angle, angle)


@functools.partial(jax.custom_jvp, nondiff_argnums=(0,))
def _sum_blocks(block, stacked, shared):
    """``sum_k block(stacked[k], shared)`` over the leading axis of the arrays in ``stacked``.

    The value is unrolled in Python, so XLA fuses every block into the kernel's one loop over the
    batch. Derivatives run the blocks in a ``lax.scan`` instead, so a gradient program holds one
    block, not K: unrolled, the backward pass of every threat-segment pair is hundreds of small
    fusions, which XLA compiles very slowly.
    """
    count = jax.tree.leaves(stacked)[0].shape[0]
    return _sum_rows(
        [block(jax.tree.map(operator.itemgetter(k), stacked), shared) for k in range(count)]
    )


def _scanned_tangent(block, primals, tangents, value):
    """The tangent of ``sum_k block(stacked[k], shared)``, accumulated block by block in a scan."""
    stacked, shared = primals
    stacked_dot, shared_dot = tangents

    def add_block(total_dot, item):
        _, block_dot = jax.jvp(block, (item[0], shared), (item[1], shared_dot))
        return total_dot + block_dot, None

    total_dot, _ = jax.lax.scan(add_block, jnp.zeros_like(value), (stacked, stacked_dot))
    return total_dot


@_sum_blocks.defjvp
def _sum_blocks_jvp(block, primals, tangents):
    """The unrolled value, and the tangent accumulated block by block in a scan."""
    value = _sum_blocks(block, *primals)
    return value, _scanned_tangent(block, primals, tangents, value)


# Up to this many threats the kernel unrolls every threat-segment pair into its one loop over the
# batch (the paper's map has 6). More threats are taken THREAT_BLOCK at a time in a loop whose
# trip count is set at run time, so that a program's size does not grow with the threat count.
# The blocks' sums, added in order, equal the unrolled pairwise sum for up to 6 threats, bitwise.
UNROLLED_THREATS = 6
THREAT_BLOCK = 2
# A threat of radius -inf is a null threat: no distance is below its zone or inside its band, so
# it costs exactly 0 on every path. Instances of different threat counts are padded with them
# into one program, and the threat loop stops after the last block that holds a real threat.
NULL_RADIUS = -np.inf


def _threat_sum(per_threat, path):
    """J2: ``_threat_cost`` summed over the threats, unrolled or in blocks (see above)."""
    if per_threat[0].shape[0] <= UNROLLED_THREATS:
        return _sum_blocks(_threat_cost, per_threat, path)
    return _threat_blocks(per_threat, path)


@jax.custom_jvp
def _threat_blocks(per_threat, path):
    """Sum of the threats' costs, :data:`THREAT_BLOCK` unrolled a trip of a loop that ends after
    the last block holding a threat whose zone is not null; the blocks' sums are added in order.
    Derivatives scan over every threat, as :func:`_sum_blocks`'s do."""
    count, block = per_threat[0].shape[0], THREAT_BLOCK
    blocks = -(-count // block)
    # null fills: centre and velocity 0, inner and outer radius NULL_RADIUS (-inf)
    fills = (0.0, 0.0, NULL_RADIUS, NULL_RADIUS, 0.0, 0.0)[: len(per_threat)]
    padded = tuple(
        jnp.concatenate([a, jnp.full(blocks * block - count, fill, a.dtype)]).reshape(blocks, block)
        for a, fill in zip(per_threat, fills, strict=True)
    )
    real = per_threat[3] > NULL_RADIUS
    last = jnp.max(jnp.where(real, jnp.arange(count), -1))
    trips = (last + block) // block

    def add_block(b, total):
        threats = tuple(jax.lax.dynamic_index_in_dim(a, b, keepdims=False) for a in padded)
        return total + _sum_blocks(_threat_cost, threats, path)

    return jax.lax.fori_loop(0, trips, add_block, jnp.zeros_like(path[0][0]))


@_threat_blocks.defjvp
def _threat_blocks_jvp(primals, tangents):
    """The blocks' value, and the tangent accumulated threat by threat in a scan."""
    value = _threat_blocks(*primals)
    return value, _scanned_tangent(_threat_cost, primals, tangents, value)


def _forward_fill(nonzero, rows):
    """Each segment's rows replaced by the nearest non-zero one's at or before it, or the first."""
    out = [rows[0]]
    for s in range(1, len(rows)):
        out.append(
            tuple(jnp.where(nonzero[s], r, o) for r, o in zip(rows[s], out[-1], strict=True))
        )
    return out


def _backward_fill(nonzero, rows):
    """Each segment's rows replaced by the nearest non-zero one's at or after it, or the last."""
    out = [rows[-1]]
    for s in range(len(rows) - 2, -1, -1):
        out.append(
            tuple(jnp.where(nonzero[s], r, o) for r, o in zip(rows[s], out[-1], strict=True))
        )
    return out[::-1]


def _threat_offsets(threat, xs, ys, ahead):
    """Per segment j, the threat centre minus its two end points, and their squared lengths.

    A standing threat (x, y, inner, outer) shares each point's offset between the point's two
    segments; a moving one (x, y, inner, outer, vx, vy) is moved ``ahead[j]`` velocities for
    segment j, so each segment has offsets of its own.
    """
    tx, ty = threat[0], threat[1]
    if len(threat) == 4:
        ex, ey = [tx - a for a in xs], [ty - b for b in ys]  # threat - each point
        to_point_sq = [a * a + b * b for a, b in zip(ex, ey, strict=True)]
        return [(ex[j], ey[j], to_point_sq[j], to_point_sq[j + 1]) for j in range(len(xs) - 1)]
    vx, vy = threat[4], threat[5]
    offsets = []
    for j in range(len(xs) - 1):
        cx, cy = tx + vx * ahead[j], ty + vy * ahead[j]  # scalars: where the threat will be
        ax, ay, bx, by = cx - xs[j], cy - ys[j], cx - xs[j + 1], cy - ys[j + 1]
        offsets.append((ax, ay, ax * ax + ay * ay, bx * bx + by * by))
    return offsets


def _threat_cost(threat, path):
    """J2 of one threat: the banded cost of its 2-D distance to each segment (DistP2S), summed
    over the segments that are costed (``costed[j]``: not a pinned node's); a pair inside the
    collision zone costs +inf, or, ranked, ``collision`` plus its depth."""
    (xs, ys, dx, dy, length_sq, costed, ahead, collision), inner, outer = path, threat[2], threat[3]
    tiny = jnp.finfo(inner.dtype).tiny
    bands = []
    for j, (ex, ey, start_sq, end_sq) in enumerate(_threat_offsets(threat, xs, ys, ahead)):
        # segment from point j (a) to point j + 1 (b); (ex, ey) = threat - a
        along = dx[j] * ex + dy[j] * ey  # (b - a) . (x - a)
        cross = dx[j] * ey - dy[j] * ex
        # One square root per pair, of the squared perpendicular or nearer-end distance (sqrt is
        # monotonic, so sqrt(min) = min(sqrt)); 1 / |b - a|^2 is shared by the threats (CSE).
        # Raising 0 to the smallest normal float keeps the gradient finite and changes no band:
        # such a distance is below inner either way.
        distance_sq = distance_sq_from_parts(along, cross, length_sq[j], start_sq, end_sq)
        distance = jnp.sqrt(jnp.maximum(distance_sq, tiny))
        # outer - distance < 0 exactly when distance > outer, so the clamp is the reference's 0.
        # Ranked (collision not None): a collision costs `collision` plus its depth, finitely.
        inside = jnp.inf if collision is None else collision + (outer - distance)
        band = jnp.where(distance < inner, inside, jnp.maximum(outer - distance, 0.0))
        bands.append(jnp.where(costed[j], band, 0.0))
    return _sum_rows(bands)


def _point_smoothness(point, _):
    """J4 at one interior point: turning and climb-angle change, each counted above 45 degrees."""
    bx, by, b_len, b_dz, ax, ay, a_len, a_dz = point  # horizontal segment before / after, its dz
    turning = _angle_deg(jnp.abs(bx * ay - by * ax), bx * ax + by * ay)
    # |climb_after - climb_before| is the angle between (b_len, b_dz) and (a_len, a_dz): both
    # climbs lie in [-90, 90], so their difference is the angle between the vectors. A zero vector
    # has climb atan2(0, 0) = 0, the climb of (1, 0).
    b_len = jnp.where((b_len == 0) & (b_dz == 0), 1.0, b_len)
    a_len = jnp.where((a_len == 0) & (a_dz == 0), 1.0, a_len)
    climb_change = _angle_deg(jnp.abs(b_len * a_dz - b_dz * a_len), b_len * a_len + b_dz * a_dz)
    return jnp.where(turning > TURNING_MAX_DEG, turning, 0.0) + jnp.where(
        climb_change > CLIMB_MAX_DEG, climb_change, 0.0
    )


def terms_by_axis(
    x: jax.Array, y: jax.Array, z: jax.Array, scenario: Scenario, *, ranked: bool = False
) -> jax.Array:
    """The four cost terms with the points on the leading axis and the batch behind it.

    This is the kernel behind :func:`cost_terms`; the layout keeps the batch on the fast axis.

    Args:
      x, y, z: (M, ...) coordinates of M >= 2 points per path, start and goal included; x and y
        in grid units, z above ground in metres.
      scenario: the problem (terrain, threats, altitude limits, D and S are used; with
        (K, 2) ``threat_velocities``, J2 takes each segment against the threats' predicted centres).
      ranked: finite terms for infeasible paths too, and a fifth row (see
        :func:`ranked_path_cost`), static.

    Returns:
      (4, ...) J1 (length), J2 (threats), J3 (altitude), J4 (smoothness, degrees). +inf marks a
      collision or a node below ground; never NaN for finite input.
    """
    z_abs = z + ground_height(scenario.terrain, x, y).astype(z.dtype)
    m = x.shape[0]
    return jnp.stack(
        _terms_of_rows(*([a[i] for i in range(m)] for a in (x, y, z, z_abs)), scenario, ranked)
    )


def terms_of_rows(xs, ys, zs, scenario: Scenario, *, ranked: bool = False) -> tuple[jax.Array, ...]:
    """:func:`terms_by_axis` of paths given as M rows per coordinate: the swarm's layout.

    Args:
      xs, ys, zs: sequences of M >= 2 same-shape arrays (...): coordinate x, y or z (above
        ground) of each point, start and goal included.
      scenario: the problem.
      ranked: finite terms for infeasible paths too, and a fifth row (see
        :func:`ranked_path_cost`), static.

    Returns:
      The 4 terms J1..J4, each (...). In a jitted program a decoder's rows go straight into the
      kernel's loop, with no (M, ...) array assembled from them (on CPU a concatenation of more
      than 8 rows is a loop of its own, and so is each of its rows).
    """
    dtype = xs[0].dtype
    z_abs = [
        z + ground_height(scenario.terrain, a, b).astype(dtype)
        for a, b, z in zip(xs, ys, zs, strict=True)
    ]
    return _terms_of_rows(list(xs), list(ys), list(zs), z_abs, scenario, ranked)


def _terms_of_rows(
    xs, ys, above_ground, zs, scenario: Scenario, ranked: bool = False
) -> tuple[jax.Array, ...]:
    """J1..J4 from M rows each of x, y, z above ground and z above sea level (``zs``).

    ``ranked``: instead of +inf, a threat-segment pair inside a collision zone adds
    :func:`collision_rank` plus its depth to J2, and a free node below ground its distance from
    mid-altitude to J3, so that infeasible paths rank (feasible ones' terms are the same); a
    fifth row counts the free nodes below ground.
    """
    # Everything below works on rows of the batch shape, one per point, segment or threat-segment
    # pair. Same-shape elementwise work is what XLA fuses into a single loop over the batch; array
    # slices, broadcasts and reductions over the small leading axes would each cut the loop and
    # materialise (rows, batch) intermediates. From terms_by_axis's arrays the terrain gather
    # stays a loop of its own; fused into the main loop (as terms_of_rows's rows are) it stops
    # the loop's vectorisation, which only many paths a call pay for (see spso_jax.problem.layout).
    dtype = xs[0].dtype
    m = len(xs)
    # Pinned nodes (points 1..p, on the start) are skipped: segment j and point i count when
    # j >= p and i > p.
    pinned = jnp.asarray(scenario.pinned_nodes, jnp.int32)
    costed_segment = [j >= pinned for j in range(m - 1)]
    dx = [xs[j + 1] - xs[j] for j in range(m - 1)]
    dy = [ys[j + 1] - ys[j] for j in range(m - 1)]
    dz = [zs[j + 1] - zs[j] for j in range(m - 1)]
    length_sq = [a * a + b * b for a, b in zip(dx, dy, strict=True)]

    # J1: 3-D length with absolute altitudes.
    j1 = _sum_rows([_safe_sqrt(h + c * c) for h, c in zip(length_sq, dz, strict=True)])

    # J2: 2-D distance from each threat centre to each segment, banded cost.
    threats = scenario.threats.astype(dtype)
    if threats.shape[0]:
        inner = threats[:, 3] + jnp.asarray(scenario.drone_size, dtype)
        outer = inner + jnp.asarray(scenario.danger_distance, dtype)
        per_threat = (threats[:, 0], threats[:, 1], inner, outer)
        ahead = None
        if moving_threats(scenario):  # predicted centres: segment j is flown j - p checkpoints on
            velocities = scenario.threat_velocities.astype(dtype)
            per_threat += (velocities[:, 0], velocities[:, 1])
            ahead = [jnp.maximum(j - pinned, 0).astype(dtype) for j in range(m - 1)]
        collision = collision_rank(threats.shape[0], m, scenario, dtype) if ranked else None
        path = (xs, ys, dx, dy, length_sq, costed_segment, ahead, collision)
        j2 = _threat_sum(per_threat, path)
    else:
        j2 = jnp.zeros_like(j1)

    # J3: deviation of the free nodes from mid-altitude; below ground is infinite (ranked: not).
    mid = 0.5 * (scenario.upper[2] + scenario.lower[2]).astype(dtype)

    def free_node(i):
        deviation = jnp.abs(above_ground[i] - mid)  # ranked: it grows with the depth below ground
        if not ranked:
            deviation = jnp.where(above_ground[i] < 0, jnp.inf, deviation)
        return jnp.where(i > pinned, deviation, 0.0)

    free = [free_node(i) for i in range(1, m - 1)]
    j3 = _sum_rows(free) if free else jnp.zeros_like(j1)

    # J4: turning and climb angles above 45 degrees at the interior points, skipping segments
    # whose horizontal projection is exactly zero as the reference does: "before" is the nearest
    # non-zero projection at or before the segment into the point, "after" at or after the one
    # out of it; the climbs keep the point's own dz.
    if m > 2:
        nonzero = [(a != 0) | (b != 0) for a, b in zip(dx, dy, strict=True)]
        segments = list(zip(dx, dy, [_safe_sqrt(h) for h in length_sq], strict=True))
        before, after = _forward_fill(nonzero, segments)[:-1], _backward_fill(nonzero, segments)[1:]
        # a pinned point gets straight, level neighbours: no turn, no climb change, no cost
        neutral = (1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0)
        points = [
            tuple(
                jnp.where(i + 1 > pinned, value, fill)
                for value, fill in zip((*b, b_dz, *a, a_dz), neutral, strict=True)
            )
            for i, (b, a, b_dz, a_dz) in enumerate(zip(before, after, dz[:-1], dz[1:], strict=True))
        ]
        stacked = tuple(jnp.stack(rows) for rows in zip(*points, strict=True))
        j4 = _sum_blocks(_point_smoothness, stacked, ())
    else:
        j4 = jnp.zeros_like(j1)
    if ranked:  # and how many free nodes are below ground, where J3 is +inf unranked
        sunk = [((i > pinned) & (above_ground[i] < 0)).astype(dtype) for i in range(1, m - 1)]
        return j1, j2, j3, j4, _sum_rows(sunk) if sunk else jnp.zeros_like(j1)
    return j1, j2, j3, j4


def _checked_triples(values, name: str = "points", count: str = "M", minimum: int = 2) -> jax.Array:
    """(..., count, 3) ``values`` (``count >= minimum``) as a float array.

    Any other shape raises a ``ValueError`` that names the argument and the shape it needs.
    """
    values = jnp.asarray(values)
    if values.ndim < 2 or values.shape[-1] != 3 or values.shape[-2] < minimum:
        raise ValueError(
            f"{name} must have shape (..., {count}, 3) with {count} >= {minimum}, "
            f"got {values.shape}"
        )
    if not jnp.issubdtype(values.dtype, jnp.floating):
        values = values.astype(jnp.result_type(float))
    return values


# From this many paths a call on, the points' rows go straight into the kernel's loop.
ROWS_FROM_PATHS = 10_000


def _terms_of_points(
    points: jax.Array, scenario: Scenario, ranked: bool = False
) -> tuple[jax.Array, ...]:
    """Checks (..., M, 3) points and returns their 4 terms, each (...).

    For at least :data:`ROWS_FROM_PATHS` paths each point's row is read straight from the
    points' layout into the kernel's loop, with the terrain lookup fused into it, which saves
    transposing the points into :func:`terms_by_axis`'s (M, ...) arrays first (see
    ``benchmarks/compare_revisions.py --cost``). Fewer paths take the arrays, which compile faster
    (a smaller call's time is mostly its compilation and launch).
    """
    points = _checked_triples(points)
    if math.prod(points.shape[:-2]) >= ROWS_FROM_PATHS:
        return terms_of_rows(
            *([points[..., i, axis] for i in range(points.shape[-2])] for axis in range(3)),
            scenario,
            ranked=ranked,
        )
    by_axis = jnp.moveaxis(points, (-2, -1), (1, 0))  # (3, M, ...)
    return tuple(terms_by_axis(by_axis[0], by_axis[1], by_axis[2], scenario, ranked=ranked))


@jax.jit
def cost_terms(points: jax.Array, scenario: Scenario) -> jax.Array:
    """The reference's four cost terms of paths (Phung & Ha 2021, eqs. 1-8; MyCost.m).

    Args:
      points: (..., M, 3) paths of M >= 2 points x, y, z including start and goal; x, y in
        1-based grid units, z above ground in metres.
      scenario: the problem.

    Returns:
      (..., 4) J1 length (grid units and metres), J2 threat proximity, J3 altitude deviation
      (metres, free nodes only), J4 smoothness (degrees). Infeasible terms are +inf.
    """
    return jnp.stack(_terms_of_points(points, scenario), axis=-1)


def _weighted_rows(terms, weights: jax.Array) -> jax.Array:
    """F from the four terms given as a sequence of same-shape arrays (see :func:`weighted_cost`).

    :func:`weighted_cost` and :func:`path_cost` share it, so that both add in the same order.
    """
    weights = weights.astype(terms[0].dtype)
    finite = [jnp.isfinite(term) for term in terms]
    weighted = zip(finite, terms, weights, strict=True)
    total = _sum_rows([jnp.where(f, t, 0.0) * w for f, t, w in weighted])
    # a non-finite weight (possible only unchecked, under a caller's jit) gives +inf, never NaN
    return jnp.where(
        finite[0] & finite[1] & finite[2] & finite[3] & jnp.isfinite(total), total, jnp.inf
    )


def weighted_cost(terms: jax.Array, weights: jax.Array) -> jax.Array:
    """F = b . J over the last axis; +inf where any term is infinite, whatever its weight.

    Args:
      terms: (..., 4) cost terms.
      weights: (4,) b1..b4, >= 0.

    Returns:
      (...) total cost; +inf marks an infeasible path (never NaN, even for a zero weight).
    """
    return _weighted_rows([terms[..., k] for k in range(4)], weights)


@jax.jit
def path_cost(points: jax.Array, scenario: Scenario) -> jax.Array:
    """The weighted cost F = b1 J1 + b2 J2 + b3 J3 + b4 J4 of paths.

    Args:
      points: (..., M, 3) full paths, see :func:`cost_terms`.
      scenario: the problem; ``scenario.weights`` gives b.

    Returns:
      (...) total cost; +inf for infeasible paths.
    """
    # Straight from the 4 terms' rows: the same arithmetic as weighted_cost(cost_terms(...)),
    # without stacking the terms on the last axis (a fused stack there costs more than the
    # whole kernel on CPU: its loop would run over (..., 4) with one branch per element).
    return _weighted_rows(list(_terms_of_points(points, scenario)), scenario.weights)


def collision_rank(threat_count: int, m: int, scenario: Scenario, dtype) -> jax.Array:
    """() what one collision adds to a ranked J2 (beside its depth): above any feasible J2.

    A threat-segment pair's band is at most the danger distance S, so a feasible path of M
    points among K threats has J2 <= K (M - 1) S; this is twice that, plus 1.
    """
    pairs = jnp.asarray(2 * threat_count * (m - 1), dtype)
    return pairs * jnp.asarray(scenario.danger_distance, dtype) + 1.0


@jax.jit
def ranked_path_cost(points: jax.Array, scenario: Scenario) -> tuple[jax.Array, jax.Array]:
    """:func:`path_cost` of paths and, from the same pass of the kernel, a finite rank.

    The rank orders infeasible paths as well, for optimisers that cannot take +inf: it is the
    weighted sum of the terms with each threat-segment pair inside a collision zone adding
    :func:`collision_rank` plus its depth to J2, and each free node below ground its distance
    from mid-altitude to J3 (which grows with the depth) rather than +inf.

    Args:
      points: (..., M, 3) full paths, see :func:`cost_terms`.
      scenario: the problem; ``scenario.weights`` gives b.

    Returns:
      ``(cost, rank)``, each (...): ``cost`` is :func:`path_cost`'s within float rounding (the
      same arithmetic, fused differently) and +inf exactly where it is; ``rank`` is finite
      (for finite weights) and equals ``cost`` where that is finite.
    """
    points = _checked_triples(points)
    terms = _terms_of_points(points, scenario, ranked=True)
    return _cost_and_rank(terms, points.shape[-2], scenario)


def _cost_and_rank(ranked_terms, m: int, scenario: Scenario) -> tuple[jax.Array, jax.Array]:
    """``(cost, rank)`` from the five ranked terms of paths of ``m`` points."""
    j1, j2, j3, j4, sunk = ranked_terms
    collided = j2 >= collision_rank(scenario.threats.shape[0], m, scenario, j2.dtype)
    # a feasible path's terms are path_cost's, so its rank is its weighted sum, path_cost's
    rank = _weighted_rows([j1, j2, j3, j4], scenario.weights)
    return jnp.where(collided | (sunk > 0), jnp.inf, rank), rank


def ranked_spherical_costs(omega: jax.Array, scenario: Scenario) -> tuple[jax.Array, jax.Array]:
    """:func:`ranked_path_cost` of ``decode_spherical(omega, scenario)``, decoded by axis.

    The steps are decoded as the swarms decode theirs under ``vmap``, into (N + 2, ...) arrays
    per axis (:func:`~spso_jax.problem.paths.path_arrays`) that the kernel reads with the batch
    on the fast axis. Decoded into (..., N + 2, 3) points, the assembly of the points splits on
    CPU into a loop per point, each recomputing the decoder's chain before it. Equal to the two
    calls within float32 rounding, infinite exactly where they are.

    Args:
      omega: (..., N, 3) spherical steps of N >= 1 free nodes, see
        :func:`~spso_jax.decode_spherical`.
      scenario: the problem; ``scenario.weights`` gives b.

    Returns:
      ``(cost, rank)``, each (...), as :func:`ranked_path_cost` returns them.
    """
    omega = _checked_triples(omega, "omega", "N", 1)
    kinds = [jnp.moveaxis(omega[..., k], -1, 0) for k in range(3)]  # 3 x (N, ...)
    x, y, z = path_arrays(decode_by_axis(kinds, scenario), scenario)
    terms = terms_by_axis(x, y, z, scenario, ranked=True)
    return _cost_and_rank(tuple(terms), omega.shape[-2] + 2, scenario)


@jax.jit
def spherical_path_cost(omega: jax.Array, scenario: Scenario) -> jax.Array:
    """``path_cost(decode_spherical(omega, scenario), scenario)`` in one loop over the paths.

    The decoder's rows go straight into the cost kernel, as inside the swarm, so the decoded
    (..., N + 2, 3) points are never written out and read back as they are between the two calls
    (see ``benchmarks/compare_revisions.py --spherical``). Equal to the two calls within float32
    rounding (the same operations, fused differently), infinite exactly where they are.

    Args:
      omega: (..., N, 3) spherical steps (r, psi, phi) of N >= 1 free nodes, see
        :func:`~spso_jax.decode_spherical`.
      scenario: the problem; ``scenario.weights`` gives b.

    Returns:
      (...) total cost; +inf for infeasible paths.
    """
    omega = _checked_triples(omega, "omega", "N", 1)
    return cost_of_rows(*spherical_rows(omega, scenario), scenario)


def cost_of_rows(xs, ys, zs, scenario: Scenario) -> jax.Array:
    """:func:`path_cost` of paths given as rows (see :func:`terms_of_rows`); returns (...)."""
    return _weighted_rows(terms_of_rows(xs, ys, zs, scenario), scenario.weights)


def cost_by_axis(x: jax.Array, y: jax.Array, z: jax.Array, scenario: Scenario) -> jax.Array:
    """:func:`path_cost` of paths given by axis: x, y, z of shape (M, ...); returns (...)."""
    return _weighted_rows(list(terms_by_axis(x, y, z, scenario)), scenario.weights)

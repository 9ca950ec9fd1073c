"""Initial populations: uniform draws in a search box, redrawn while wholly infeasible."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .._xla import batched_like
from ..problem.compact_cost import compact_path_cost
from ..problem.paths import SearchBox, with_endpoints


def finite_or_inf(costs: jax.Array) -> jax.Array:
    """NaN costs mapped to +inf, so that they can never become a best."""
    return jnp.where(jnp.isnan(costs), jnp.inf, costs)


def warm_start_path(warm_start: jax.Array, scenario, dtype) -> jax.Array:
    """(N + 2, 3) a warm start's free nodes in ``dtype`` between the scenario's start and goal."""
    return with_endpoints(warm_start[1:-1].astype(dtype), scenario)


def warm_start_member(warm_start: jax.Array, scenario, box: SearchBox, into_box):
    """A warm start as a member of an initial population.

    Args:
      warm_start: (N + 2, 3) a known path; its ends are replaced by the scenario's start and goal.
      scenario: the problem.
      box: the (N, 3) search box.
      into_box: ``(path, box) -> (N, 3)`` the path as a position inside the box.

    Returns:
      ``(member, use)``, the ``first_member`` argument of :func:`initial_population`: the (N, 3)
      position, and the () bool that says its cost is finite (an infeasible path is not used).
    """
    path = warm_start_path(warm_start, scenario, box.lower.dtype)
    return into_box(path, box), jnp.isfinite(compact_path_cost(path, scenario))


def initial_population(
    key, box: SearchBox, population: int, evaluate, max_draws: int, first_member=None
):
    """Uniform positions in the box, redrawn (at most ``max_draws`` draws in all) while every
    member is infeasible, as the reference loops until one is feasible.

    Args:
      key: PRNG key.
      box: (N, 3) bounds.
      population: P, static.
      evaluate: (P, N, 3) -> (P,) costs.
      max_draws: bound on the draws, static.
      first_member: None, or ``(position, use)``: an (N, 3) position inside the box that
        replaces member 0 of every draw where the () bool ``use`` is true (a warm start).

    Returns:
      (P, N, 3) positions, their (P,) costs (NaN mapped to +inf) and the int32 number of draws.
    """
    shape = (population,) + box.lower.shape

    def draw(draw_key):
        position = jax.random.uniform(
            draw_key, shape, box.lower.dtype, box.lower[None], box.upper[None]
        )
        if first_member is not None:
            position = position.at[0].set(
                jnp.where(first_member[1], first_member[0].astype(position.dtype), position[0])
            )
        return position, finite_or_inf(evaluate(position))

    def needs_redraw(carry):
        draws, _, _, costs = carry
        return (draws < max_draws) & ~jnp.any(jnp.isfinite(costs))

    def redraw(carry):
        draws, draw_key, _, _ = carry
        draw_key, sub = jax.random.split(draw_key)
        return (draws + 1, draw_key, *draw(sub))

    # The first draw is the loop's first trip (nothing drawn, no cost finite), so that the program
    # holds one copy of the cost kernel here, not two.
    nothing = (jnp.zeros(shape, box.lower.dtype), jnp.full(shape[:1], jnp.inf, box.lower.dtype))
    draws, nothing = batched_like((jnp.int32(0), nothing), (key, box))
    draws, _, position, costs = jax.lax.while_loop(needs_redraw, redraw, (draws, key, *nothing))
    return position, costs, draws


def stream_seed(key: jax.Array) -> jax.Array:
    """(2,) uint32 seed words of :func:`hashed_uniform`, drawn from ``key`` (any implementation)."""
    return jax.random.bits(key, (2,), jnp.uint32)


def _mix(x: jax.Array) -> jax.Array:
    """murmur3's 32-bit finaliser: a bijective avalanche of every bit into every bit."""
    x = x ^ (x >> 16)
    x = x * jnp.uint32(0x85EBCA6B)
    x = x ^ (x >> 13)
    x = x * jnp.uint32(0xC2B2AE35)
    return x ^ (x >> 16)


# one (..., N, B) array per variable kind, the batch (particles, genomes) last
Rows = tuple[jax.Array, ...]


def by_kind(members: jax.Array) -> Rows:
    """(..., B, N, K) members to their K variable kinds, each (..., N, B).

    Elementwise work on the kinds' rows runs in XLA's SIMD loops along the B members; on
    (B, N, 3) arrays the innermost loop would be 3 long, too short to fill a CPU's vector lanes.
    """
    return tuple(jnp.swapaxes(members[..., k], -1, -2) for k in range(members.shape[-1]))


def uniforms_by_kind(
    seed: jax.Array,
    counter: jax.Array,
    shape: tuple[int, int, int],
    dtype=jnp.float32,
    *,
    first=0,
    start: int = 0,
) -> Rows:
    """``by_kind(hashed_uniform(seed, counter, shape))`` for a (B, N, K) ``shape``, no transpose.

    Args:
      first: the index of member 0 among more members (a traced int, e.g. a group's first particle).
      start: an offset in the element numbering (e.g. the size of the draws before these).

    Returns:
      K arrays of (N, B): element (i, b) of kind k is element ((first + b) N + i) K + k + start of
      the counter's stream.
    """
    members, nodes, kinds = shape
    node, member = (
        jax.lax.broadcasted_iota(jnp.uint32, (nodes, members), axis) for axis in range(2)
    )
    numbered = ((jnp.asarray(first).astype(jnp.uint32) + member) * nodes + node) * kinds + start
    return tuple(uniform_at(seed, counter, numbered + k, dtype) for k in range(kinds))


def hashed_uniform(
    seed: jax.Array, counter: jax.Array, shape: tuple[int, ...], dtype=jnp.float32
) -> jax.Array:
    """Uniforms in [0, 1) from a counter-based hash of (seed, counter, element index).

    The swarm draws 2 x P x N x 3 uniforms every iteration: threefry, JAX's default, costs about
    as much as the cost evaluations for them on a CPU, and philox does not lower under sharding.
    Two rounds of an avalanche mix of plain 32-bit integer arithmetic cost a fraction of either,
    vectorise, and run everywhere; the swarm's random coefficients need no more.

    Args:
      seed: (2,) uint32 from :func:`stream_seed`.
      counter: () int, e.g. the iteration.
      shape: static output shape.
      dtype: float dtype of the output.
    """
    size = 1
    for extent in shape:
        size *= extent
    return uniform_at(seed, counter, jnp.arange(size, dtype=jnp.uint32).reshape(shape), dtype)


def uniform_at(
    seed: jax.Array, counter: jax.Array, index: jax.Array, dtype=jnp.float32
) -> jax.Array:
    """The uniforms of :func:`hashed_uniform` at given element indices, in the shape of ``index``.

    ``hashed_uniform(seed, c, shape)`` is ``uniform_at(seed, c, arange(size).reshape(shape))``;
    with an index array laid out otherwise, the same numbers come out in that layout with no
    transpose (a transpose fused into a consumer's loop can cost more than the consumer).

    Args:
      seed: (2,) uint32 from :func:`stream_seed`.
      counter: () int, e.g. the iteration.
      index: uint32 element indices, any shape.
      dtype: float dtype of the output.
    """
    base = _mix(jnp.asarray(counter).astype(jnp.uint32) ^ seed[1])
    x = _mix(index.astype(jnp.uint32) * jnp.uint32(0x9E3779B9) + base)
    x = _mix(x ^ seed[0])
    return (x >> 8).astype(dtype) * jnp.asarray(2.0**-24, dtype)

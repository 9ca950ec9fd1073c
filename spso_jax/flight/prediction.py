"""Threat prediction for the predictive planner: velocities estimated from past observations."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def observe(
    observed: jax.Array, count: jax.Array, centres: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """Appends the threats' current centres to a window of past observations.

    Args:
      observed: (H, K, 2) the last H observed centres, oldest first; only the last ``count`` rows
        are observations.
      count: () int32 observations held, 0 <= count <= H.
      centres: (K, 2) the centres observed now.

    Returns:
      ``(observed, count)``: the window shifted by one, ``centres`` last, and the new count
      (at most H).
    """
    observed = jnp.concatenate([observed[1:], centres[None].astype(observed.dtype)])
    return observed, jnp.minimum(count + 1, observed.shape[0])


def estimate_velocities(observed: jax.Array, count: jax.Array) -> jax.Array:
    """Each threat's velocity: the least-squares slope of its last ``count`` observed centres.

    The observations are one checkpoint apart, so the slope is in grid units per checkpoint
    (per flown segment). Exact for noiseless constant-velocity motion whatever the window; with
    two observations it is the last displacement.

    Args:
      observed: (H, K, 2) observed centres, oldest first; the last ``count`` rows are used.
      count: () int observations held.

    Returns:
      (K, 2) velocities vx, vy; zero with fewer than two observations.
    """
    history = observed.shape[0]
    dtype = observed.dtype
    used = (jnp.arange(history) >= history - count).astype(dtype)  # (H,)
    times = jnp.arange(history, dtype=dtype)
    weight = jnp.maximum(jnp.sum(used), 1.0)
    centred_time = used * (times - jnp.sum(used * times) / weight)
    mean = jnp.sum(used[:, None, None] * observed, axis=0) / weight  # (K, 2)
    spread = jnp.sum(centred_time * centred_time)
    slope = jnp.sum(centred_time[:, None, None] * (observed - mean[None]), axis=0)
    return jnp.where(spread > 0, slope / jnp.where(spread > 0, spread, 1.0), 0.0)

"""Batched studies: dynamic flights over runs x motion radii x weight cases in one computation."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from .dynamic import DynamicResult, plan_dynamic
from .optimizers import OPTIMIZERS
from .scenario import WEIGHT_CASES, Scenario, validate_scenario
from .validation import check_int, check_range

# The seed paper's three tests (motion radius 50 where the paper leaves it open).
PAPER_TESTS = {
    "fixed_motion": dict(cases=("base", "safer", "shorter"), motion_radii=(50.0,), runs=1),
    "averaged": dict(cases=("base", "safer", "shorter"), motion_radii=(50.0,), runs=10),
    "radius_sweep": dict(cases=("base",), motion_radii=(50.0, 100.0, 200.0), runs=10),
}


def run_study(
    key: jax.Array,
    scenario: Scenario,
    *,
    optimizer: str = "spso",
    cases=("base",),
    motion_radii=(50.0,),
    runs: int = 10,
    motion_key: jax.Array | None = None,
    n_waypoints: int = 10,
    **optimizer_settings,
) -> DynamicResult:
    """Flies ``runs`` dynamic flights for every weight case and motion radius, in one jitted call.

    Run i uses the i-th optimiser key and the i-th motion key in every case and radius (common
    random numbers), and the same ``motion_key`` gives every optimiser the same motion keys (the
    paper's fixed-motion test). The computation is compiled once per optimiser and settings; new
    keys, radii, weights or threat layouts of the same shapes reuse it.

    Args:
      key: PRNG key of the optimisers.
      scenario: the problem; its weights are replaced by each case's.
      optimizer: a name of :data:`~spso_jax.OPTIMIZERS`.
      cases: weight-case names (see :data:`~spso_jax.WEIGHT_CASES`) or (4,) weight vectors.
      motion_radii: radii of the threat motion, >= 0.
      runs: flights per case and radius, >= 1.
      motion_key: PRNG key of the motion; default derived from ``key``.
      n_waypoints: W, static.
      **optimizer_settings: passed to the optimiser (hashable values: ints, floats, strings).

    Returns:
      A :class:`~spso_jax.DynamicResult` whose fields lead with (cases, radii, runs).
    """
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"optimizer must be one of {', '.join(OPTIMIZERS)}, got {optimizer!r}")
    check_int("runs", runs, 1)
    check_int("n_waypoints", n_waypoints, 3)
    if not len(cases) or not len(motion_radii):
        raise ValueError("cases and motion_radii must each name at least one value")
    for radius in motion_radii:
        check_range("motion_radius", radius, 0.0, float("inf"))
    weights = []
    for case in cases:
        if isinstance(case, str):
            if case not in WEIGHT_CASES:
                raise ValueError(f"case must be one of {', '.join(WEIGHT_CASES)}; got {case!r}")
            case = WEIGHT_CASES[case]
        weights.append(case)
    dtype = scenario.start.dtype
    weights = jnp.asarray(weights, dtype)
    for row in weights:
        validate_scenario(scenario._replace(weights=row))
    if motion_key is None:
        key, motion_key = jax.random.split(key)
    return _study(
        jax.random.split(key, runs),
        jax.random.split(motion_key, runs),
        jnp.asarray(motion_radii, dtype),
        weights,
        scenario,
        optimizer=optimizer,
        n_waypoints=int(n_waypoints),
        settings=tuple(sorted(optimizer_settings.items())),
    )


@functools.partial(jax.jit, static_argnames=("optimizer", "n_waypoints", "settings"))
def _study(keys, motion_keys, radii, weights, scenario, *, optimizer, n_waypoints, settings):
    def flight(key, motion_key, radius, case_weights):
        return plan_dynamic(key, scenario._replace(weights=case_weights), optimizer=optimizer,
                            motion_radius=radius, motion_key=motion_key, n_waypoints=n_waypoints, **dict(settings))

    over_runs = jax.vmap(flight, in_axes=(0, 0, None, None))
    over_radii = jax.vmap(over_runs, in_axes=(None, None, 0, None))
    return jax.vmap(over_radii, in_axes=(None, None, None, 0))(keys, motion_keys, radii, weights)

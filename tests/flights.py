"""One compiled SPSO-DPP flight program shared by the tests that fly (test_dynamic, test_study).

The scenario, keys and radius are arguments, so every layout of six threats on a map of the same
shape reuses the program: W = 5 way-points (3 checkpoints), 30 particles, 8 iterations.
"""

import functools

import jax

from spso_jax.flight.dynamic import plan_dynamic

FLY = dict(population=30, iterations=8, n_waypoints=5)


@functools.cache
def fly(**static):
    """``(key, motion_key, motion_radius, scenario) -> DynamicResult``; one jit per ``static``."""
    return jax.jit(
        lambda key, motion_key, radius, scenario: plan_dynamic(
            key, scenario, motion_radius=radius, motion_key=motion_key, **FLY, **static
        )
    )

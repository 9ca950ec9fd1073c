"""The single-path cost terms in array form are the fused kernel's, within float32 rounding, and
so are the swarms' compact kernel (``cost_kernel="compact"``) and its plans.

The kernel itself rounds a few values one or two float32 steps apart from one layout to another
(a batch of 20 paths against each path alone), so the same tolerance holds here: infinite
exactly where the kernel is, and within 1e-6 relative plus 1e-4 absolute (a threat band's
``outer - distance`` cancels digits) elsewhere.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import SMALL
from test_cost import _assert_terms_match, _full_path, _random_case, _scenario

from spso_jax import OPTIMIZERS, cost_terms, make_scenario, path_cost
from spso_jax.problem.compact_cost import (
    compact_cost_terms,
    compact_costs,
    compact_path_cost,
    compact_ranked_costs,
)
from spso_jax.problem.cost import ranked_path_cost


def _assert_same(compact, kernel):
    compact, kernel = np.asarray(compact), np.asarray(kernel)
    np.testing.assert_array_equal(np.isinf(compact), np.isinf(kernel))
    finite = np.isfinite(kernel)
    np.testing.assert_allclose(compact[finite], kernel[finite], rtol=1e-6, atol=1e-4)


def test_reference_rows_term_by_term(christmas, reference_rows):
    """The reference program's own terms, with the kernel's tolerance (tests/test_cost.py)."""
    terms = jax.jit(compact_cost_terms)
    for row in reference_rows:
        _assert_terms_match(
            terms(jnp.asarray(_full_path(row), jnp.float32), _scenario(christmas, row)),
            row["terms"],
            1e-4,
        )


def test_random_paths_pinned_nodes_and_moving_threats_cost_as_the_kernel_does(christmas):
    """Zero steps, repeated nodes, rounded grid nodes, no threats, pinned nodes, moving threats."""
    rng = np.random.default_rng(7)
    heights = np.asarray(christmas.heights)
    batched = jax.jit(jax.vmap(compact_cost_terms, in_axes=(0, None)))
    checked = infinite = moving = 0
    for case in range(8):
        n, threats, start, goal, paths = _random_case(rng, heights)
        scenario = make_scenario(christmas, start, goal, threats, validate=False)
        scenario = scenario._replace(pinned_nodes=jnp.int32(rng.integers(0, n)))
        if case % 2 and threats.shape[0]:  # predicted centres, a velocity per threat
            velocities = jnp.asarray(rng.normal(0, 20, (threats.shape[0], 2)), jnp.float32)
            scenario = scenario._replace(threat_velocities=velocities)
            moving += 1
        paths = jnp.asarray(paths, jnp.float32)
        kernel = cost_terms(paths, scenario)
        _assert_same(batched(paths, scenario), kernel)
        checked += paths.shape[0]
        infinite += int(np.sum(~np.isfinite(np.asarray(kernel))))
    assert (
        checked == 160 and infinite > 0 and moving > 0
    )  # infeasible paths and moving threats were among them


def test_two_point_paths_and_no_threats(christmas):
    path = jnp.asarray([[10.0, 10.0, 150.0], [150.0, 180.0, 120.0]])
    for threats in ([[60.0, 60.0, 100.0, 20.0]], np.zeros((0, 4))):
        scenario = make_scenario(christmas, path[0], path[-1], threats, validate=False)
        _assert_same(compact_cost_terms(path, scenario), cost_terms(path, scenario))
        _assert_same(compact_path_cost(path, scenario), path_cost(path, scenario))


def test_the_swarms_compact_costs_and_ranks_are_the_kernels(christmas):
    """By axis as the swarms hold paths, and ranked as the evosax planner ranks them: pinned
    nodes, moving threats, infeasible paths (their ranks finite and equal too)."""
    rng = np.random.default_rng(11)
    heights = np.asarray(christmas.heights)
    by_axis, ranked = jax.jit(compact_costs), jax.jit(compact_ranked_costs)
    infeasible = 0
    for case in range(6):
        n, threats, start, goal, paths = _random_case(rng, heights)
        scenario = make_scenario(christmas, start, goal, threats, validate=False)
        scenario = scenario._replace(pinned_nodes=jnp.int32(rng.integers(0, n)))
        if case % 2 and threats.shape[0]:
            velocities = jnp.asarray(rng.normal(0, 20, (threats.shape[0], 2)), jnp.float32)
            scenario = scenario._replace(threat_velocities=velocities)
        paths = jnp.asarray(paths, jnp.float32)
        axes = jnp.moveaxis(paths, (-2, -1), (0, 1))  # (M, 3, B)
        kernel = path_cost(paths, scenario)
        _assert_same(by_axis(axes[:, 0], axes[:, 1], axes[:, 2], scenario), kernel)
        (cost, rank), (kernel_cost, kernel_rank) = (
            ranked(paths, scenario),
            ranked_path_cost(paths, scenario),
        )
        _assert_same(cost, kernel_cost)
        assert np.all(np.isfinite(rank))
        np.testing.assert_allclose(rank, kernel_rank, rtol=1e-6, atol=1e-4)
        infeasible += int(np.sum(~np.isfinite(np.asarray(kernel_cost))))
    assert infeasible > 0  # the ranks of infeasible paths were compared


def _plans(optimizer, scenario):
    """Each kernel's plan and the size of its program (characters of its lowered text)."""
    plans, sizes = {}, {}
    for kernel in ("unrolled", "compact"):

        def plan(key, scenario, kernel=kernel):
            return OPTIMIZERS[optimizer](key, scenario, **SMALL, cost_kernel=kernel)

        lowered = jax.jit(plan).lower(jax.random.key(5), scenario)
        sizes[kernel] = len(lowered.as_text())
        plans[kernel] = lowered.compile()(jax.random.key(5), scenario)
    return plans, sizes


def _assert_same_plan(plans, sizes):
    unrolled, compact = plans["unrolled"], plans["compact"]
    assert int(compact.evaluations) == int(unrolled.evaluations)
    np.testing.assert_allclose(compact.history, unrolled.history, rtol=1e-5)
    np.testing.assert_allclose(compact.best_cost, unrolled.best_cost, rtol=1e-5)
    assert np.isfinite(float(compact.best_cost))
    assert sizes["compact"] < 0.7 * sizes["unrolled"], sizes  # the point of it


def test_a_compact_spso_plans_as_the_unrolled_one_from_a_smaller_program(small_scenario):
    """The same plan within float32 rounding (both kernels round alike on these paths), from a
    program under 70% of the size."""
    _assert_same_plan(*_plans("spso", small_scenario))


@pytest.mark.slow  # six programs compiled for this check alone
@pytest.mark.parametrize("optimizer", ["pso", "ga", "evosax"])
def test_every_optimiser_with_the_setting_plans_alike_by_either_kernel(small_scenario, optimizer):
    if optimizer == "evosax":
        pytest.importorskip("evosax")
    _assert_same_plan(*_plans(optimizer, small_scenario))

"""On a GPU, the paper's costs and a short plan agree with the CPU's (skipped without a GPU)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax import cost_terms, make_scenario, paper_scenario, path_cost, spso

pytestmark = pytest.mark.optional  # a machine without a GPU skips these

# Both devices compute in float32: the terms within the tolerance the CPU meets against the
# reference program's float64 numbers (tests/test_cost.py), infinite terms exactly where they are.
TERMS_RTOL = 1e-4
# A short plan from one key draws the same random bits on both devices (counter-based); the
# few iterations keep the rounding differences of the two devices' kernels from choosing other
# global bests, so the plans agree to float32 rounding of the costs and of the node coordinates.
PLAN = dict(n_nodes=5, population=16, iterations=4)
COST_RTOL = 1e-4
NODE_ATOL = 1e-2  # grid units and metres, on coordinates up to about 1000


@pytest.fixture(scope="module")
def devices():
    """(cpu, gpu): a device of each kind; skips where either is unavailable to JAX."""
    try:
        gpu = jax.devices("gpu")[0]
        cpu = jax.devices("cpu")[0]
    except RuntimeError as error:
        pytest.skip(f"needs a GPU and the CPU backend in JAX: {error}")
    return cpu, gpu


def _on(device, function, *arguments):
    """``function(*arguments)`` computed on ``device``, its inputs placed there; numpy results."""
    with jax.default_device(device):
        result = function(*jax.device_put(arguments, device))
    leaves = jax.tree.leaves(result)
    assert all(leaf.devices() == {device} for leaf in leaves), f"not computed on {device}"
    return jax.tree.map(np.asarray, result)


def _assert_terms_agree(ours, expected, rtol):
    np.testing.assert_array_equal(np.isinf(ours), np.isinf(expected))
    finite = np.isfinite(expected)
    np.testing.assert_allclose(ours[finite], expected[finite], rtol=rtol, atol=rtol)


def test_reference_costs_agree_on_gpu_and_cpu(devices, christmas, reference_rows):
    cpu, gpu = devices
    for index, row in enumerate(reference_rows):
        scenario = make_scenario(
            christmas, row["start"], row["goal"], row["threats"], weights=(5, 1, 10, 1)
        )
        path = jnp.asarray(np.concatenate([row["start"][None], row["nodes"], row["goal"][None]]))
        on_cpu = _on(cpu, cost_terms, path, scenario)
        on_gpu = _on(gpu, cost_terms, path, scenario)
        try:
            _assert_terms_agree(on_gpu, on_cpu, TERMS_RTOL)
            _assert_terms_agree(on_gpu, np.asarray(row["terms"]), TERMS_RTOL)
        except AssertionError as error:
            raise AssertionError(f"row {index + 1} (n={row['n']}, kind={row['kind']})") from error


def test_a_short_plan_agrees_on_gpu_and_cpu(devices, christmas):
    cpu, gpu = devices
    scenario = paper_scenario(christmas, "base")
    key = jax.random.key(0)

    def plan(key, scenario):
        return spso(key, scenario, **PLAN)

    on_cpu = _on(cpu, plan, key, scenario)
    on_gpu = _on(gpu, plan, key, scenario)
    assert np.isfinite(on_cpu.best_cost) and np.isfinite(on_gpu.best_cost)
    assert int(on_gpu.evaluations) == int(on_cpu.evaluations)  # the same initial redraws
    np.testing.assert_allclose(on_gpu.best_cost, on_cpu.best_cost, rtol=COST_RTOL)
    np.testing.assert_allclose(on_gpu.history, on_cpu.history, rtol=COST_RTOL)
    np.testing.assert_allclose(on_gpu.best_points, on_cpu.best_points, atol=NODE_ATOL, rtol=0)
    # the GPU's best path costs on the CPU what the GPU says it costs
    np.testing.assert_allclose(
        _on(cpu, path_cost, jnp.asarray(on_gpu.best_points), scenario),
        on_gpu.best_cost,
        rtol=COST_RTOL,
    )

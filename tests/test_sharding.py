"""Flights split across 2 CPU devices equal the same flights run one by one."""

import os
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent("""
    import jax, jax.numpy as jnp, numpy as np
    from spso_jax import paper_scenario, plan_dynamic, synthetic_terrain
    from spso_jax.batching.sharding import spread_over_devices
    from spso_jax.batching.study import run_flights

    assert jax.local_device_count() == 2
    scenario = paper_scenario(synthetic_terrain(), "base")
    keys, motion = jax.random.split(jax.random.key(0), 3), jax.random.split(jax.random.key(1), 3)
    radii, weights = jnp.asarray([50.0, 100.0, 200.0]), jnp.asarray([[1.0, 5, 10, 1]] * 3)
    sharded, count = spread_over_devices((keys, radii))
    assert count == 3 and sharded[1].shape == (4,)  # padded to a multiple of the devices
    assert len(sharded[1].sharding.device_set) == 2
    flights = run_flights(
        keys, motion, radii, weights, scenario, n_waypoints=5, population=10, iterations=3
    )
    assert flights.checkpoint_costs.shape == (3, 3)
    single = jax.jit(
        lambda k, m, r: plan_dynamic(
            k, scenario, motion_key=m, motion_radius=r, n_waypoints=5, population=10, iterations=3
        )
    )
    for i in range(3):
        alone = single(keys[i], motion[i], radii[i])
        np.testing.assert_allclose(flights.checkpoint_costs[i], alone.checkpoint_costs, rtol=1e-5)
        np.testing.assert_allclose(flights.waypoints[i], alone.waypoints, rtol=1e-5, atol=1e-3)
    # static plans too, here the GA's (sorts and gathers: each device runs its own shard)
    from spso_jax import ga
    from spso_jax.batching.study import run_plans
    plans = run_plans(
        keys, weights, scenario, optimizer="ga", n_nodes=4, population=10, iterations=3
    )
    for i in range(3):
        alone = ga(keys[i], scenario, n_nodes=4, population=10, iterations=3)
        np.testing.assert_allclose(plans.best_cost[i], alone.best_cost, rtol=1e-5)
        np.testing.assert_allclose(plans.best_points[i], alone.best_points, rtol=1e-5, atol=1e-3)
    print("sharded ok")
""")


@pytest.mark.slow  # a fresh interpreter with two CPU devices compiles its own programs
def test_flights_sharded_over_two_cpu_devices_equal_single_runs():
    environment = {
        **os.environ,
        "JAX_PLATFORMS": "cpu",
        "XLA_FLAGS": "--xla_force_host_platform_device_count=2",
    }
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=environment, timeout=600
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "sharded ok" in done.stdout

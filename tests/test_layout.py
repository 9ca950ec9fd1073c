"""The Cartesian and spherical kernels by layout: the same costs, rows unbatched, arrays vmapped."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spso_jax import _xla, decode_spherical, path_cost, spherical_search_box
from spso_jax.optimizers import swarm
from spso_jax.problem import layout
from spso_jax.problem.paths import cartesian_search_box, with_endpoints


def _particles(box, key, batch):
    """(batch, N, 3) uniform positions in the box and their 3 rows by kind, each (N, batch)."""
    drawn = jax.random.uniform(key, (batch,) + box.lower.shape, minval=box.lower, maxval=box.upper)
    return drawn, swarm.by_kind(drawn)


@pytest.mark.parametrize(
    "encoding", ["spherical", pytest.param("cartesian", marks=pytest.mark.slow)]
)
def test_both_layouts_give_path_cost_and_the_dispatch_picks_rows_unbatched_arrays_vmapped(
    small_scenario, encoding
):
    scenario = small_scenario._replace(
        threat_velocities=jnp.ones((2, 2)), pinned_nodes=1
    )  # moving, pinned
    n_nodes, batch = 5, 7
    if encoding == "spherical":
        box, decode = spherical_search_box(scenario, n_nodes), decode_spherical
        rows_kernel, arrays_kernel = swarm._spherical_rows, swarm._spherical_arrays
    else:
        box, decode = cartesian_search_box(scenario, n_nodes), with_endpoints
        rows_kernel, arrays_kernel = layout._cartesian_rows, layout._cartesian_arrays
    drawn, rows = _particles(box, jax.random.key(3), batch)
    expected = np.asarray(path_cost(decode(drawn, scenario), scenario))
    assert np.isfinite(expected).sum() >= 2  # the check covers feasible paths, not only +inf

    # unbatched: the rows' program alone; vmapped over the rows and the scenario's weights
    # together: the arrays' program (bitwise), whatever else is traced on the way
    traced = []

    def recorded(name, kernel):
        def run(rows, scenario):
            traced.append(name)
            return kernel(rows, scenario)

        return run

    dispatch = _xla.rows_unless_vmapped(
        recorded("rows", rows_kernel), recorded("arrays", arrays_kernel)
    )
    by_rows = np.asarray(jax.jit(dispatch)(rows, scenario))
    assert traced == ["rows"]
    stacked = jax.tree.map(lambda a: jnp.stack([a, a[..., ::-1]]), rows)
    weights = jnp.stack([scenario.weights, 2.0 * scenario.weights])
    vmapped = jax.jit(jax.vmap(lambda r, w: dispatch(r, scenario._replace(weights=w))))(
        stacked, weights
    )
    assert "arrays" in traced
    reference = jax.jit(jax.vmap(lambda r, w: arrays_kernel(r, scenario._replace(weights=w))))(
        stacked, weights
    )
    np.testing.assert_array_equal(np.asarray(vmapped), np.asarray(reference))

    finite = np.isfinite(expected)
    for costs in (by_rows, np.asarray(vmapped[0])):  # both layouts are path_cost
        np.testing.assert_array_equal(np.isfinite(costs), finite)
        np.testing.assert_allclose(costs[finite], expected[finite], rtol=2e-5)

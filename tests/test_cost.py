"""The cost kernel against the reference program's own numbers and an independent loop port."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import reference_loop

from spso_jax import (
    cost_terms,
    decode_spherical,
    make_scenario,
    paper_scenario,
    path_cost,
    spherical_path_cost,
    spherical_search_box,
    weighted_cost,
)
from spso_jax.problem import cost as cost_module
from spso_jax.problem.cost import ranked_spherical_costs
from spso_jax.problem.paths import sin_cos
from spso_jax.suite.instances import NULL_THREAT


def _scenario(terrain, row):
    return make_scenario(terrain, row["start"], row["goal"], row["threats"], weights=(5, 1, 10, 1))


def _full_path(row):
    return np.concatenate([row["start"][None], row["nodes"], row["goal"][None]])


def _assert_terms_match(ours, reference, rtol):
    ours, reference = np.asarray(ours, np.float64), np.asarray(reference, np.float64)
    np.testing.assert_array_equal(np.isinf(ours), np.isinf(reference))
    finite = np.isfinite(reference)
    np.testing.assert_allclose(ours[finite], reference[finite], rtol=rtol, atol=rtol)


@pytest.mark.parametrize(
    "x64, rtol", [(False, 1e-4), pytest.param(True, 1e-9, marks=pytest.mark.slow)]
)  # float64: 10 programs
def test_reference_rows_term_by_term(christmas, reference_rows, x64, rtol):
    with jax.enable_x64(x64):
        terrain = type(christmas)(jnp.asarray(christmas.heights))
        for index, row in enumerate(reference_rows):
            scenario = _scenario(terrain, row)
            terms = cost_terms(
                jnp.asarray(_full_path(row)), scenario
            )  # jitted: one program a shape
            assert terms.dtype == (jnp.float64 if x64 else jnp.float32)
            try:
                _assert_terms_match(terms, row["terms"], rtol)
            except AssertionError as error:
                raise AssertionError(
                    f"row {index + 1} (n={row['n']}, kind={row['kind']})"
                ) from error


@pytest.mark.parametrize(
    "x64", [False, pytest.param(True, marks=pytest.mark.slow)]
)  # float64: 10 programs
def test_reference_rows_decoding(christmas, reference_rows, x64):
    with jax.enable_x64(x64):
        terrain = type(christmas)(jnp.asarray(christmas.heights))
        for row in reference_rows:
            points = decode_spherical(jnp.asarray(row["omega"]), _scenario(terrain, row))
            np.testing.assert_allclose(points[1:-1], row["nodes"], atol=1e-3, rtol=0)
            np.testing.assert_allclose(points[0], row["start"], atol=1e-3, rtol=0)
            np.testing.assert_allclose(points[-1], row["goal"], atol=1e-3, rtol=0)


def test_reference_rows_decoded_then_costed(christmas, reference_rows):
    """Decoding and costing in float32 lands on the reference's weighted cost (the weighted
    terms are path_cost's, bitwise: test_batched_over_leading_dimensions)."""
    for row in reference_rows:
        scenario = _scenario(christmas, row)
        cost = weighted_cost(
            cost_terms(decode_spherical(jnp.asarray(row["omega"]), scenario), scenario),
            scenario.weights,
        )
        expected = (
            reference_loop.weighted_cost(row["terms"])
            if np.isfinite(row["terms"]).all()
            else np.inf
        )
        if np.isinf(expected):
            assert np.isinf(cost)
        else:
            np.testing.assert_allclose(cost, expected, rtol=1e-3)


def test_loop_port_reproduces_reference_rows(christmas_heights, reference_rows):
    """The test oracle itself agrees with the reference program, so it can judge random paths."""
    for row in reference_rows:
        lower, upper = np.array([1, 1, 100.0]), np.array([1045, 879, 200.0])
        np.testing.assert_allclose(
            reference_loop.decode(row["start"], row["omega"], lower, upper), row["nodes"], atol=1e-9
        )
        terms = reference_loop.cost_terms(
            row["nodes"], row["start"], row["goal"], row["threats"], christmas_heights, 100.0, 200.0
        )
        _assert_terms_match(terms, row["terms"], 1e-12)


def _random_case(rng, heights):
    """A random scenario and a batch of paths with zero steps, repeated nodes and wide turns."""
    height, width = heights.shape
    n = int(rng.choice([1, 3, 8]))  # few shapes, so that few programs compile
    k = int(rng.choice([0, 3, 6]))
    threats = np.column_stack(
        [
            rng.uniform(1, width, k),
            rng.uniform(1, height, k),
            rng.uniform(50, 200, k),
            rng.uniform(10, 120, k),
        ]
    )
    start = np.array([rng.uniform(1, width), rng.uniform(1, height), rng.uniform(100, 200)])
    goal = np.array([rng.uniform(1, width), rng.uniform(1, height), rng.uniform(100, 200)])
    paths = []
    for _ in range(20):
        nodes = np.column_stack(
            [rng.uniform(1, width, n), rng.uniform(1, height, n), rng.uniform(100, 200, n)]
        )
        style = rng.integers(0, 4)
        if style == 1:  # short steps around the start
            nodes = start + np.cumsum(rng.normal(0, 15, (n, 3)), axis=0)
            nodes = np.clip(nodes, [1, 1, 100], [width, height, 200])
        elif style == 2:  # zero-length horizontal steps: repeated x, y
            repeat = rng.random(n) < 0.5
            for i in np.nonzero(repeat)[0]:
                nodes[i, :2] = nodes[i - 1, :2] if i else start[:2]
            if rng.random() < 0.3:
                nodes[-1, :2] = goal[:2]
        elif style == 3:  # integer grid nodes: exact .5 roundings and shared cells
            nodes = np.round(nodes * 2) / 2
        paths.append(np.concatenate([start[None], nodes, goal[None]]))
    return n, threats, start, goal, np.stack(paths)


def test_kernel_matches_loop_port_on_random_paths(christmas):
    """Thousands of random paths and scenarios, float64, against the loop port."""
    rng = np.random.default_rng(1234)
    heights = np.asarray(christmas.heights)
    checked = 0
    with jax.enable_x64(True):
        terrain = type(christmas)(jnp.asarray(heights))
        kernel = cost_terms
        for _ in range(100):
            n, threats, start, goal, paths = _random_case(rng, heights)
            scenario = make_scenario(terrain, start, goal, threats, validate=False)
            ours = np.asarray(kernel(jnp.asarray(paths), scenario))
            for path, terms in zip(paths, ours, strict=True):
                expected = reference_loop.cost_terms(
                    path[1:-1], start, goal, threats, heights, 100.0, 200.0
                )
                _assert_terms_match(terms, expected, 1e-9)
                checked += 1
    assert checked == 2000


@pytest.mark.slow  # 18 programs
def test_float32_agrees_with_float64_on_random_paths(christmas):
    rng = np.random.default_rng(7)
    heights = np.asarray(christmas.heights)
    for _ in range(20):
        n, threats, start, goal, paths = _random_case(rng, heights)
        paths = paths.astype(np.float32).astype(np.float64)  # same inputs in both precisions
        scenario = make_scenario(christmas, start, goal, threats, validate=False)
        low = np.asarray(cost_terms(jnp.asarray(paths, jnp.float32), scenario), np.float64)
        with jax.enable_x64(True):
            high = np.asarray(
                cost_terms(
                    jnp.asarray(paths),
                    make_scenario(christmas, start, goal, threats, validate=False),
                )
            )
        # a float32 rounding can tip a distance across the collision edge or an angle across 45
        # degrees; such flips are rare, and the continuous terms agree closely
        assert (np.isinf(low) == np.isinf(high)).mean() > 0.99
        for term, (rtol, atol) in enumerate([(1e-5, 0), (1e-4, 1e-2), (1e-5, 1e-3)]):
            both = np.isfinite(low[:, term]) & np.isfinite(high[:, term])
            np.testing.assert_allclose(low[both, term], high[both, term], rtol=rtol, atol=atol)


def test_batched_over_leading_dimensions(christmas):
    scenario = paper_scenario(christmas)
    rng = np.random.default_rng(0)
    omega = jnp.asarray(rng.uniform([0, -0.7, 0], [150, 0.7, 1.5], (2, 3, 5, 4, 3)), jnp.float32)
    points = decode_spherical(omega, scenario)
    assert points.shape == (2, 3, 5, 6, 3)
    terms = cost_terms(points, scenario)
    assert terms.shape == (2, 3, 5, 4)
    assert (
        np.isfinite(np.asarray(terms)).any() and np.isinf(np.asarray(terms)).any()
    )  # both kinds of path
    flat = jax.vmap(cost_terms, in_axes=(0, None))(points.reshape(-1, 6, 3), scenario)
    np.testing.assert_allclose(terms.reshape(-1, 4), flat, rtol=1e-6)  # layouts sum in other orders
    np.testing.assert_array_equal(
        path_cost(points, scenario), weighted_cost(terms, scenario.weights)
    )


def test_many_paths_take_the_rows_layout_with_the_same_costs(christmas):
    """From ROWS_FROM_PATHS paths on the points' rows go straight into the kernel: the same
    terms as the arrays' layout of smaller calls, within float32 rounding (fusions differ)."""
    scenario = paper_scenario(christmas)
    count = cost_module.ROWS_FROM_PATHS
    box = spherical_search_box(scenario, 4)
    omega = jax.random.uniform(
        jax.random.key(5), (2, count // 2, 4, 3), minval=box.lower, maxval=box.upper
    )
    points = decode_spherical(omega, scenario)
    traced = []
    real_terms_of_rows = cost_module.terms_of_rows

    def recorded(*args, **keywords):
        traced.append("rows")
        return real_terms_of_rows(*args, **keywords)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(cost_module, "terms_of_rows", recorded)
        many = jax.jit(lambda p: cost_terms(p, scenario))(points)  # count paths: rows
        assert traced == ["rows"]
        halves = [
            jax.jit(lambda p: cost_terms(p, scenario))(half) for half in points
        ]  # count / 2: arrays
        assert traced == ["rows"]
    few = np.concatenate([np.asarray(h)[None] for h in halves])
    finite = np.isfinite(few)
    np.testing.assert_array_equal(np.isfinite(np.asarray(many)), finite)
    assert finite.all(axis=-1).sum() > 100 and (~finite).any()  # feasible and infeasible paths both
    np.testing.assert_allclose(np.asarray(many)[finite], few[finite], rtol=2e-6, atol=1e-4)


def test_spherical_costs_are_the_decoded_paths_costs(christmas):
    """spherical_path_cost fuses decode_spherical into path_cost, ranked_spherical_costs into
    ranked_path_cost: the same costs (and ranks) within float32 rounding, infinite exactly where
    the two calls are, over any batch shape; steps reaching past the bounds are clamped the same
    way."""
    scenario = paper_scenario(christmas)
    box = spherical_search_box(scenario, 6)
    span = box.upper - box.lower
    omega = jax.random.uniform(
        jax.random.key(3),
        (4, 250, 6, 3),
        minval=box.lower - 0.5 * span,
        maxval=box.upper + 0.5 * span,
    )
    fused = np.asarray(spherical_path_cost(omega, scenario))
    pair = np.asarray(path_cost(decode_spherical(omega, scenario), scenario))
    assert fused.shape == (4, 250)
    finite = np.isfinite(pair)
    np.testing.assert_array_equal(np.isfinite(fused), finite)
    assert finite.sum() > 20 and (~finite).sum() > 20  # feasible and infeasible paths both
    np.testing.assert_allclose(fused[finite], pair[finite], rtol=1e-5)
    assert not np.isnan(fused).any()
    # ranked, decoded by axis (the evosax planners' kernel): ranked_path_cost's cost and rank
    cost, rank = (np.asarray(a) for a in ranked_spherical_costs(omega, scenario))
    pair_cost, pair_rank = (
        np.asarray(a)
        for a in cost_module.ranked_path_cost(decode_spherical(omega, scenario), scenario)
    )
    np.testing.assert_array_equal(np.isfinite(cost), finite)
    np.testing.assert_array_equal(np.isfinite(pair_cost), finite)
    np.testing.assert_allclose(cost[finite], pair[finite], rtol=1e-5)
    assert np.isfinite(rank).all()
    np.testing.assert_allclose(rank, pair_rank, rtol=1e-5)
    for kernel in (spherical_path_cost, ranked_spherical_costs):
        with pytest.raises(ValueError, match=r"omega must have shape \(\.\.\., N, 3\)"):
            kernel(jnp.zeros((5, 2)), scenario)


@pytest.mark.parametrize(
    "threats", [pytest.param(6, marks=pytest.mark.slow), 30]
)  # unrolled pairs (slow tier); the threat loop, padded
def test_ranked_cost_is_the_cost_and_ranks_infeasible_paths_by_depth(christmas, threats):
    """ranked_path_cost: path_cost within float32 rounding and +inf exactly where it is; its
    rank equals the cost where that is finite, is finite elsewhere, and grows as a node sinks
    below ground or a path runs deeper into a collision zone."""
    scenario = paper_scenario(christmas)
    if threats > 6:
        padding = np.tile(np.asarray(NULL_THREAT, np.float32)[None], (threats - 6, 1))
        scenario = scenario._replace(threats=jnp.concatenate([scenario.threats, padding]))
    box = spherical_search_box(scenario, 6)
    omega = jax.random.uniform(jax.random.key(7), (2000, 6, 3), minval=box.lower, maxval=box.upper)
    points = decode_spherical(omega, scenario)
    points = points.at[::5, 2, 2].set(-3.0)  # a free node below ground on every fifth path
    exact = np.asarray(path_cost(points, scenario))
    cost, rank = (np.asarray(a) for a in cost_module.ranked_path_cost(points, scenario))
    finite = np.isfinite(exact)
    assert finite.sum() > 20 and (~finite).sum() > 100  # feasible and infeasible paths both
    np.testing.assert_array_equal(np.isfinite(cost), finite)
    np.testing.assert_allclose(cost[finite], exact[finite], rtol=1e-6)
    np.testing.assert_array_equal(rank[finite], cost[finite])
    assert np.isfinite(rank).all()
    # deeper below ground, or straight through a threat's centre: a higher rank
    line = jnp.linspace(scenario.start, scenario.goal, 8)
    sunk = [line.at[3, 2].set(-depth) for depth in (1.0, 5.0, 20.0)]
    centre = scenario.threats[2, :2]
    crossing = [line.at[3, :2].set(centre + offset) for offset in (40.0, 20.0, 0.0)]
    for paths in (sunk, crossing):
        cost, rank = cost_module.ranked_path_cost(jnp.stack(paths), scenario)
        assert np.isinf(np.asarray(cost)).all()
        assert np.all(np.diff(np.asarray(rank)) > 0)


def test_weighted_cost_is_inf_not_nan_for_zero_weight():
    terms = jnp.array([[10.0, jnp.inf, 1.0, 2.0], [10.0, 3.0, 1.0, 2.0]])
    cost = weighted_cost(terms, jnp.array([1.0, 0.0, 10.0, 1.0]))
    assert np.isinf(cost[0]) and not np.isnan(cost).any()
    assert float(cost[1]) == pytest.approx(10 + 10 + 2)


@pytest.mark.slow  # a program of its own
def test_gradient_is_finite_on_feasible_paths(christmas):
    scenario = paper_scenario(christmas, threats=np.zeros((0, 4)))
    omega = jnp.asarray(
        np.random.default_rng(3).uniform([20, -0.5, 0.3], [120, 0.5, 1.1], (8, 3)), jnp.float32
    )
    grad = jax.grad(lambda o: path_cost(decode_spherical(o, scenario), scenario))(omega)
    assert grad.shape == omega.shape and np.isfinite(np.asarray(grad)).all()
    assert np.abs(np.asarray(grad)).max() > 0


@pytest.mark.parametrize(
    "pinned", [1, pytest.param(4, marks=pytest.mark.slow), pytest.param(7, marks=pytest.mark.slow)]
)
def test_pinned_nodes_cost_as_the_shorter_path(christmas, pinned):
    """Pinned leading nodes (on the start) are skipped: the cost is the shorter path's."""
    rng = np.random.default_rng(pinned)
    heights = np.asarray(christmas.heights)
    with jax.enable_x64(True):
        terrain = type(christmas)(jnp.asarray(heights))
        for _ in range(10):
            _, threats, start, goal, _ = _random_case(rng, heights)
            nodes = np.column_stack(
                [rng.uniform(1, 1045, 8), rng.uniform(1, 879, 8), rng.uniform(100, 200, 8)]
            )
            nodes[pinned] = (
                start if rng.random() < 0.3 else nodes[pinned]
            )  # a zero step after the pins
            nodes[:pinned] = start
            scenario = make_scenario(terrain, start, goal, threats, validate=False)
            padded = np.concatenate([start[None], nodes, goal[None]])
            shorter = np.concatenate([start[None], nodes[pinned:], goal[None]])
            ours = cost_terms(
                jnp.asarray(padded), scenario._replace(pinned_nodes=jnp.int32(pinned))
            )
            _assert_terms_match(ours, cost_terms(jnp.asarray(shorter), scenario), 1e-9)
            expected = reference_loop.cost_terms(
                nodes[pinned:], start, goal, threats, heights, 100.0, 200.0
            )
            _assert_terms_match(ours, expected, 1e-9)


def test_sin_cos_within_1e_7_of_float64():
    """The decoder's vectorised sin and cos: within 1e-7 of float64 on [-1000, 1000] radians, and
    exactly jnp's in float64."""
    angles = np.concatenate(
        [np.linspace(-1000, 1000, 400_001), np.linspace(-7, 7, 100_001)]
    ).astype(np.float32)
    sine, cosine = jax.jit(sin_cos)(angles)
    exact = angles.astype(np.float64)
    assert np.abs(np.asarray(sine, np.float64) - np.sin(exact)).max() <= 1e-7
    assert np.abs(np.asarray(cosine, np.float64) - np.cos(exact)).max() <= 1e-7
    assert np.all(np.abs(np.asarray(sine)) <= 1) and np.all(np.abs(np.asarray(cosine)) <= 1)
    with jax.enable_x64(True):
        wide = jnp.asarray(exact)
        assert all(
            np.array_equal(a, b)
            for a, b in zip(sin_cos(wide), (jnp.sin(wide), jnp.cos(wide)), strict=True)
        )

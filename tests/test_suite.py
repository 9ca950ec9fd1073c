"""The suite's instances (generated terrains and layouts, stacking, yaml files) and its checks."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import reference_loop
from conftest import DATA

from spso_jax import cost_terms, make_scenario, spherical_path_cost, validate_scenario
from spso_jax.suite.instances import (
    GENERATED_COUNT,
    NULL_THREAT,
    InstancesInTheMaking,
    generated_instances,
    missing_terrains,
    stack_instances,
    suite_instances,
)
from spso_jax.suite.leaderboard import entrant, split_budget, with_cost_kernel
from spso_jax.suite.tracks import Entrant, TrackProgram, check_entrant, prepare

FINGERPRINTS = DATA / "generated_instances.json"  # written by the slow test below, see data/README


def fingerprint(scenario) -> dict:
    """What identifies a generated instance on any machine: its layout exactly, its terrain by
    statistics (the interpolation may differ in the last bits between CPUs)."""
    heights = np.asarray(scenario.terrain.heights, np.float64)
    return {
        "threats": np.asarray(scenario.threats).tolist(),
        "start": np.asarray(scenario.start).tolist(),
        "goal": np.asarray(scenario.goal).tolist(),
        "heights": [heights.mean(), heights.std(), heights.min(), heights.max()],
    }


def assert_matches_fingerprint(name, scenario, expected):
    found = fingerprint(scenario)
    for key in ("threats", "start", "goal"):
        np.testing.assert_array_equal(found[key], expected[key], err_msg=f"{name} {key}")
    np.testing.assert_allclose(found["heights"], expected["heights"], rtol=1e-5, err_msg=name)


@pytest.fixture(scope="module")
def first_terrain():
    """gen01 and gen29: the first terrain with 15 and with 30 threats."""
    return generated_instances([1, 29])


def test_generated_instances_are_the_same_on_every_machine(first_terrain):
    expected = json.loads(FINGERPRINTS.read_text())
    for name, scenario in first_terrain.items():
        assert_matches_fingerprint(name, scenario, expected[name])


def test_generated_layouts_follow_kudelas_rules(first_terrain):
    for name, scenario in first_terrain.items():
        threats = np.asarray(scenario.threats)
        assert len(threats) == (15 if name == "gen01" else 30)
        assert ((threats[:, 3] >= 60) & (threats[:, 3] <= 90)).all()
        assert np.array_equal(
            threats, np.round(threats[:, :4] * [1, 1, 0, 1]) + threats * [0, 0, 1, 0]
        )
        zone = threats[:, 3] + 1.0 + 10.0
        for end in (np.asarray(scenario.start), np.asarray(scenario.goal)):
            assert (np.hypot(end[0] - threats[:, 0], end[1] - threats[:, 1]) > zone).all()
        start, goal = np.asarray(scenario.start), np.asarray(scenario.goal)
        assert (start[:2] <= 0.19 * 900 + 0.5).all() and (goal[:2] >= 0.81 * 900 - 0.5).all()
        validate_scenario(scenario)
    # the two instances share their terrain
    a, b = first_terrain.values()
    assert np.array_equal(np.asarray(a.terrain.heights), np.asarray(b.terrain.heights))


def test_the_kernel_matches_the_loop_port_on_a_generated_instance(first_terrain):
    rng = np.random.default_rng(5)
    scenario = first_terrain["gen01"]
    heights = np.asarray(scenario.terrain.heights)
    threats = np.asarray(scenario.threats, np.float64)
    start, goal = np.asarray(scenario.start, np.float64), np.asarray(scenario.goal, np.float64)
    nodes = np.stack(
        [
            np.column_stack(
                [rng.uniform(1, 900, 4), rng.uniform(1, 900, 4), rng.uniform(100, 200, 4)]
            )
            for _ in range(30)
        ]
    )
    paths = np.concatenate(
        [np.broadcast_to(start, (30, 1, 3)), nodes, np.broadcast_to(goal, (30, 1, 3))], 1
    )
    with jax.enable_x64(True):
        terrain = type(scenario.terrain)(jnp.asarray(heights, jnp.float64))
        ours = np.asarray(
            cost_terms(jnp.asarray(paths), make_scenario(terrain, start, goal, threats))
        )
    for path, terms in zip(paths, ours, strict=True):
        expected = reference_loop.cost_terms(
            path[1:-1], start, goal, threats, heights, 100.0, 200.0
        )
        finite = np.isfinite(expected)
        assert np.array_equal(np.isfinite(terms), finite)
        np.testing.assert_allclose(terms[finite], np.asarray(expected)[finite], rtol=1e-9)


@pytest.mark.slow  # three instances up to 900 x 1045, their costs compiled three ways
def test_stacking_pads_without_changing_a_cost(first_terrain):
    # 6, 15 and 30 threats in one stack: the paper's padded past the unrolled kernel's 6 threats
    paper = suite_instances("paper-base")["paper-base"]
    instances = [paper, first_terrain["gen01"], first_terrain["gen29"]]
    stacked = stack_instances(instances)
    assert stacked.terrain.heights.shape == (3, 900, 1045) and stacked.threats.shape == (3, 30, 4)
    np.testing.assert_array_equal(np.asarray(stacked.threats[0, 6:]), np.tile(NULL_THREAT, (24, 1)))
    rng = np.random.default_rng(0)
    omega = jnp.asarray(rng.uniform([20, -0.5, -0.5], [80, 0.5, 0.5], (3, 64, 8, 3)), jnp.float32)
    # as the leaderboard runs them: vmapped over the stack, each instance's loop its own length
    batched = jax.vmap(spherical_path_cost)(omega, stacked)
    for index, scenario in enumerate(instances):
        high = np.asarray(scenario.upper)
        nodes = rng.uniform([1, 1, 100], [high[0], high[1], 200], (64, 8, 3))
        ends = [np.broadcast_to(np.asarray(p), (64, 1, 3)) for p in (scenario.start, scenario.goal)]
        paths = jnp.asarray(np.concatenate([ends[0], nodes, ends[1]], 1), jnp.float32)
        padded = jax.tree.map(lambda leaf, i=index: leaf[i], stacked)
        np.testing.assert_array_equal(cost_terms(paths, padded), cost_terms(paths, scenario))
        np.testing.assert_array_equal(batched[index], spherical_path_cost(omega[index], scenario))


def test_suites_by_name_and_their_errors():
    paper = suite_instances("paper")
    assert list(paper) == ["paper-base", "paper-safer", "paper-shorter", "paper-safest"]
    assert float(paper["paper-safest"].weights[1]) == 500.0
    with pytest.raises(ValueError, match="suite must be one of default, paper, generated, quick"):
        suite_instances("papers")
    with pytest.raises(ValueError, match="generated instance must be in 1..56"):
        generated_instances([GENERATED_COUNT + 1])


def test_a_yaml_instance_is_checked(tmp_path):
    np.save(tmp_path / "valley.npy", np.full((50, 60), 10.0, np.float32))
    good = (
        "terrain: valley.npy\nstart: [5, 5, 150]\ngoal: [55, 45, 150]\n"
        "threats: [[30, 25, 100, 5]]\n"
    )
    (tmp_path / "valley.yaml").write_text(good + "case: safer\n")
    (scenario,) = suite_instances(tmp_path / "valley.yaml").values()
    assert float(scenario.weights[1]) == 100.0 and scenario.terrain.heights.shape == (50, 60)
    inside = good.replace("[5, 5, 150]", "[30, 26, 150]")
    (tmp_path / "bad.yaml").write_text(inside)
    with pytest.raises(ValueError, match="bad.yaml instance 'bad': start .* inside threat 1"):
        suite_instances(tmp_path / "bad.yaml")
    (tmp_path / "short.yaml").write_text("terrain: valley.npy\nstart: [5, 5, 150]\n")
    with pytest.raises(ValueError, match="missing key 'goal'"):
        suite_instances(tmp_path / "short.yaml")


def test_a_budget_that_cannot_be_split_equally_is_refused():
    assert split_budget(100500, 500, "suite.evaluations") == 200
    with pytest.raises(ValueError, match="suite.evaluations: 100000 evaluations cannot be split"):
        split_budget(100000, 300, "suite.evaluations")
    with pytest.raises(ValueError, match="at least 1000"):
        split_budget(500, 500, "suite.evaluations")


def test_entrants_are_checked_before_any_work(small_scenario):
    from spso_jax.optimizers.registry import OPTIMIZERS
    from spso_jax.suite.leaderboard import custom_optimizer

    budget = dict(n_nodes=5, population=20, iterations=12)
    assert entrant("evosax.CMA_ES") == Entrant("evosax.CMA_ES", "evosax", (("strategy", "CMA_ES"),))
    with pytest.raises(ValueError, match="evosax has no strategy 'CMA'"):
        entrant("evosax.CMA")
    check_entrant(entrant(custom_optimizer("planners:random_search")), small_scenario, budget)
    try:
        with pytest.raises(ValueError, match="reports no evaluation count"):
            check_entrant(entrant(custom_optimizer("planners:uncounted")), small_scenario, budget)
        with pytest.raises(ValueError, match="not callable"):
            custom_optimizer("planners:not_a_planner")
        with pytest.raises(ValueError, match="cannot import"):
            custom_optimizer("planners:missing")
        with pytest.raises(ValueError, match="module:function"):
            custom_optimizer("planners")
    finally:
        for name in ("planners:random_search", "planners:uncounted"):
            OPTIMIZERS.pop(name, None)


@pytest.mark.slow  # 28 terrains, minutes on a cold cache
def test_all_generated_instances_are_valid_and_the_same_on_every_machine():
    instances = suite_instances("generated")
    assert list(instances) == [f"gen{i:02d}" for i in range(1, 57)]
    counts = [int(np.shape(s.threats)[0]) for s in instances.values()]
    assert counts == [15] * 28 + [30] * 28
    spreads = [float(np.std(np.asarray(s.terrain.heights))) for s in instances.values()]
    assert max(spreads[:28]) > 2 * min(spreads[:28])  # roughness varies
    expected = json.loads(FINGERPRINTS.read_text())
    assert sorted(expected) == sorted(instances)
    for name, scenario in instances.items():
        validate_scenario(scenario)
        assert_matches_fingerprint(name, scenario, expected[name])


def test_stand_ins_have_the_instances_shapes_and_a_program_takes_the_instances(first_terrain):
    """What is compiled against the flat stand-ins runs on the instances: same tree, shapes and
    dtypes; other shapes are refused."""
    stand_ins = suite_instances("gen01,gen29", flat=True)
    for name, scenario in first_terrain.items():
        assert jax.tree.structure(stand_ins[name]) == jax.tree.structure(scenario)
        for flat, made in zip(
            jax.tree.leaves(stand_ins[name]), jax.tree.leaves(scenario), strict=True
        ):
            assert (np.shape(flat), jnp.result_type(flat)) == (
                np.shape(made),
                jnp.result_type(made),
            )
        assert not np.any(np.asarray(stand_ins[name].terrain.heights))
    keys = jnp.zeros((1, 3))
    leaves = tuple(jax.tree.leaves(stack_instances([stand_ins["gen01"]])))
    program = TrackProgram(None, {}, (keys, *leaves), 1, 0.0, False)
    bound = program.on(stack_instances([first_terrain["gen01"]]))
    assert bound.batch[0] is keys
    np.testing.assert_array_equal(bound.batch[1:][0][0], first_terrain["gen01"].terrain.heights)
    with pytest.raises(ValueError, match="do not have the program's shapes"):
        program.on(stack_instances([first_terrain["gen29"]]))  # 30 threats for 15


def test_the_cost_kernel_joins_the_package_optimisers_settings_only():
    spso = with_cost_kernel(entrant("spso"), "compact")
    assert dict(spso.settings) == {"cost_kernel": "compact"}
    assert with_cost_kernel(entrant("spso"), "unrolled") == entrant("spso")  # programs unchanged
    custom = Entrant("mine", "planners:uniform")
    assert with_cost_kernel(custom, "compact") == custom


def test_a_program_at_another_optimisation_level_plans_the_same():
    """XLA's backend optimisation level (the quick suite's 1) changes how the program is compiled,
    not what it computes: the same plans within float32 rounding, and the same counts."""
    keys = jax.random.split(jax.random.key(3), 2)
    budget = dict(n_nodes=3, population=12, iterations=6)
    scenarios = list(suite_instances("paper-base").values())
    runs = [
        prepare(
            "static", entrant("spso"), scenarios, keys, budget=budget, optimization_level=level
        ).run()
        for level in (None, 1)
    ]
    np.testing.assert_array_equal(runs[0].evaluations, runs[1].evaluations)
    np.testing.assert_array_equal(np.isfinite(runs[0].cost), np.isfinite(runs[1].cost))
    np.testing.assert_allclose(runs[1].history, runs[0].history, rtol=1e-5)
    assert np.any(np.isfinite(runs[0].cost))


@pytest.mark.slow  # a terrain made in a second process
def test_instances_in_the_making_are_the_suites_once_their_terrains_are_made(monkeypatch, tmp_path):
    monkeypatch.setenv("SPSO_JAX_CACHE", str(tmp_path))
    made = InstancesInTheMaking("paper-base,gen30")  # gen30 is on terrain 2
    assert list(made) == ["paper-base", "gen30"] and "gen30" in made
    assert made._maker is not None  # the terrain was missing: another process makes it
    expected = json.loads(FINGERPRINTS.read_text())
    assert_matches_fingerprint("gen30", made["gen30"], expected["gen30"])
    assert missing_terrains([2]) == []  # the second process cached it
    assert not made._maker.is_alive()
    again = InstancesInTheMaking("paper-base,gen30")
    assert again.stand_ins is None and again._maker is None  # all cached: made at once
    np.testing.assert_array_equal(again["gen30"].terrain.heights, made["gen30"].terrain.heights)

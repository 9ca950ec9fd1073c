"""The leaderboard's statistics, markdown and figures, on small constructed runs."""

import math
import time

import numpy as np
from scipy import stats

import spso_jax
from spso_jax.app import leaderboard_figures, leaderboard_report
from spso_jax.app.plotting import save_figure
from spso_jax.suite import statistics

INF = math.inf


def _records(costs: dict[str, list[float]], instances=("a", "b", "c")) -> list[dict]:
    """Static records: algorithm -> per-seed costs on instance ``a``; ``b`` and ``c`` shift them."""
    records = []
    for k, instance in enumerate(instances):
        for algorithm, values in costs.items():
            for seed, cost in enumerate(values):
                records.append(
                    {"instance": instance, "track": "static", "algorithm": algorithm,
                     "seed": seed, "best_cost": cost + 10 * k, "success": math.isfinite(cost),
                     "evaluations": 1000, "wall_s": 0.5}
                )  # fmt: skip
    return records


def _no_nan(value) -> None:
    if isinstance(value, dict):
        for item in value.values():
            _no_nan(item)
    else:
        assert not np.isnan(np.asarray(value, dtype=float)).any()


def test_holm_matches_a_hand_computed_example():
    # sorted 0.01, 0.02, 0.03, 0.5 -> 0.04, 0.06, 0.06 (monotone), 0.5; capped at 1
    np.testing.assert_allclose(statistics.holm([0.03, 0.5, 0.01, 0.02]), [0.06, 0.5, 0.04, 0.06])
    np.testing.assert_allclose(statistics.holm([0.4, 0.6]), [0.8, 0.8])
    # 0.045 x 2 = 0.09 would drop below its predecessor's 0.04 x 3 = 0.12: step-down keeps 0.12
    np.testing.assert_allclose(statistics.holm([0.2, 0.045, 0.01, 0.04]), [0.2, 0.12, 0.04, 0.12])
    np.testing.assert_allclose(statistics.holm([0.9, 0.8]), [1.0, 1.0])


def test_mean_ranks_average_ties_and_rank_infinity_last():
    scores = np.array([[1.0, 1.0, 3.0], [2.0, INF, INF], [5.0, 4.0, 3.0]])
    # ranks: (1.5, 1.5, 3), (1, 2.5, 2.5), (3, 2, 1)
    np.testing.assert_allclose(statistics.mean_ranks(scores), [5.5 / 3, 6 / 3, 6.5 / 3])


def test_friedman_matches_scipy_and_handles_degenerate_input():
    scores = np.array([[1.0, 2.0, 3.0], [2.0, 1.0, 3.0], [1.0, 3.0, 2.0], [1.0, 2.0, 4.0]])
    expected = stats.friedmanchisquare(*scores.T)
    np.testing.assert_allclose(statistics.friedman(scores), expected, rtol=1e-12)
    assert statistics.friedman(np.ones((4, 3))) == (0.0, 1.0)
    assert statistics.friedman(scores[:, :2]) is None and statistics.friedman(scores[:1]) is None


def test_posthoc_compares_against_the_best_ranked_with_holm():
    # x beats y everywhere and z on 10 of 16 problems: x is the control
    z = np.arange(16.0) + np.where(np.arange(16) % 8 < 3, -0.5, 0.5)
    scores = np.column_stack([np.arange(16.0), np.arange(16.0) + 5, z])
    comparisons = statistics.posthoc_against_best(scores, ["x", "y", "z"])
    assert [c["algorithm"] for c in comparisons] == ["y", "z"]
    assert {c["control"] for c in comparisons} == {"x"}
    assert comparisons[0]["significant"] and not comparisons[1]["significant"]
    ps = [c["p_value"] for c in comparisons]
    np.testing.assert_allclose([c["p_holm"] for c in comparisons], statistics.holm(ps))
    single = statistics.posthoc_against_best(scores[:1], ["x", "y", "z"])
    assert all(c["p_value"] == 1.0 and not c["significant"] for c in single)


def test_wins_ties_losses_from_mann_whitney():
    base = np.arange(10.0)
    costs = np.stack([
        np.stack([base, base - 100, base + 100, base]),  # problem 1
        np.stack([base, base - 100, base + 100, base[::-1]]),  # problem 2
        np.stack([np.full(10, INF), base, np.full(10, INF), np.full(10, INF)]),  # problem 3
    ])  # fmt: skip
    tally = statistics.wins_ties_losses(costs, ["spso", "better", "worse", "same"])
    assert tally == {"better": (3, 0, 0), "worse": (0, 1, 2), "same": (0, 3, 0)}
    assert statistics.wins_ties_losses(costs, ["a", "b", "c", "d"]) == {}


def test_relative_errors_exclude_infeasible_runs_and_use_the_lower_best():
    costs = np.array([[[10.0, 12.0], [INF, 11.0]], [[20.0, INF], [INF, INF]]])
    result = statistics.relative_errors(costs, ["p", "q"], {"p": 8.0, "q": 25.0})
    np.testing.assert_allclose(result["best"], [8.0, 20.0])  # shipped 8 on p, run 20 on q
    np.testing.assert_allclose(result["mean"], [(0.25 + 0.5 + 0.0) / 3, 3 / 8])
    np.testing.assert_array_equal(result["infeasible"], [1, 3])
    never = statistics.relative_errors(np.full((1, 1, 3), INF), ["p"], {})
    assert never["mean"][0] == INF and never["best"][0] == INF
    found = statistics.beats_best_known(costs, ["p", "q"], ["x", "y"], {"p": 8.0, "q": 25.0})
    assert found == [("q", "x", 20.0, 25.0)]


def test_summaries_hold_no_nan_when_an_algorithm_never_succeeds():
    records = _records({"spso": [1.0, 2.0, 3.0], "never": [INF, INF, INF], "once": [INF, 5.0, INF]})
    problems, algorithms, costs = statistics.cost_matrix(records, "static")
    assert problems == ["a", "b", "c"] and algorithms == ["spso", "never", "once"]
    summary = statistics.instance_summary(costs)
    _no_nan(summary)
    np.testing.assert_allclose(summary["mean"][0], [2.0, INF, 5.0])
    np.testing.assert_allclose(summary["se"][0], [1 / math.sqrt(3), INF, INF])
    np.testing.assert_allclose(summary["median"][0], [2.0, INF, INF])
    np.testing.assert_allclose(summary["success_rate"][0], [1.0, 0.0, 1 / 3])
    scores = summary["median"]
    _no_nan(statistics.mean_ranks(scores))
    _no_nan(statistics.relative_errors(costs, problems, {}))
    _no_nan([c["p_holm"] for c in statistics.posthoc_against_best(scores, algorithms)])
    _no_nan(statistics.friedman(scores))


def test_dynamic_problems_are_keyed_by_instance_and_radius():
    records = [
        {"instance": "m", "track": "dynamic", "algorithm": "spso", "seed": s, "motion_radius": r,
         "flown_cost": 1.0 + r, "success": True, "evaluations": 10, "wall_s": 0.1}
        for r in (0.5, 2.0) for s in (3, 1)
    ]  # fmt: skip
    problems, algorithms, costs = statistics.cost_matrix(records, "dynamic")
    assert problems == ["m R=0.5", "m R=2"] and costs.shape == (2, 1, 2)
    assert statistics.cost_matrix(records, "static")[0] == []
    assert statistics.record_cost({**records[0], "best_cost": None}) == 1.5
    assert statistics.record_cost({**records[0], "success": False}) == INF
    assert statistics.record_cost({**records[0], "flown_cost": float("nan")}) == INF


def test_markdown_holds_the_tables_the_tests_and_the_failures(tmp_path):
    records = _records({"spso": [1.0, 2.0, 3.0], "pso": [4.0, 5.0, 6.0], "ga": [INF, 9.0, INF]})
    markdown = leaderboard_report.leaderboard_markdown(
        records,
        best_known={"a": 1.5, "b": 0.5},
        figures={"Performance profile": "figures/profile.png"},
        failures={"evosax": "ImportError: no module named evosax\nTraceback ..."},
        title="Test board",
        notes=["three seeds"],
    )
    assert markdown.startswith("# Test board\n\n- three seeds\n")
    assert "## Static track" in markdown and "## Dynamic track" not in markdown
    assert "| algorithm | mean rank | mean rel. error | success |" in markdown
    assert "| spso | 1.00 |" in markdown and "W/T/L vs spso" in markdown
    assert "Friedman test over 3 problems and 3 algorithms" in markdown and "chi-square" in markdown
    assert "Post-hoc: each algorithm against spso" in markdown
    assert "#### b" in markdown and "| ga | 19.00 | inf | 19.00 | — | 33% |" in markdown
    assert "- a (static): spso 1.0000 < 1.5000" in markdown
    assert "## Failed\n\n- evosax: ImportError: no module named evosax\n" in markdown
    assert "![Performance profile](figures/profile.png)" in markdown
    assert "nan" not in markdown.lower()
    path = leaderboard_report.write_leaderboard(tmp_path / "board" / "leaderboard.md", markdown)
    assert path.read_text() == markdown
    quiet = leaderboard_report.leaderboard_markdown(records[:3], best_known={}, title="t")
    assert "No run beat a best-known cost." in quiet and "Friedman test: not run" in quiet


def _saved(fig, path) -> None:
    save_figure(fig, path)
    assert path.exists() and path.stat().st_size > 0


def test_performance_profile_draws_a_step_line_per_algorithm(tmp_path):
    scores = np.array([[1.0, 2.0, INF], [3.0, 3.0, 6.0]])
    ratios = leaderboard_figures.performance_ratios(scores)
    np.testing.assert_allclose(ratios, [[1.0, 2.0, INF], [1.0, 1.0, 2.0]])
    fig = leaderboard_figures.performance_profile(scores, ["spso", "pso", "ga"])
    (ax,) = fig.axes
    assert len(ax.lines) == 3 and ax.get_xscale() == "log"
    np.testing.assert_allclose(ax.get_xlim(), (1.0, 2.2))
    np.testing.assert_allclose(ax.lines[2].get_ydata()[-1], 0.5)  # ga: infeasible on one of two
    _saved(fig, tmp_path / "profile.png")


def test_anytime_curves_draw_a_median_per_algorithm(tmp_path):
    history = np.array([[[INF, 12.0, 11.0, 10.0]] * 3, [[INF, INF, 22.0, 20.0]] * 3])
    histories = {"spso": history, "pso": np.full_like(history, INF)}
    evaluations = {name: np.array([10.0, 20.0, 30.0, 40.0]) for name in histories}
    fig = leaderboard_figures.anytime_curves(histories, evaluations, ["spso", "pso"], [10.0, 20.0])
    (ax,) = fig.axes
    assert len(ax.lines) == 2 and ax.get_yscale() == "log"
    median = np.ma.getdata(ax.lines[0].get_ydata())
    np.testing.assert_allclose(median[2:], [0.1, 1e-4])
    assert np.ma.getmaskarray(ax.lines[0].get_ydata()).tolist() == [True, False, False, False]
    _saved(fig, tmp_path / "anytime.png")


def test_instance_thumbnails_draw_one_panel_per_instance(tmp_path):
    heights = np.random.default_rng(0).uniform(0, 100, (60, 80)).astype(np.float32)
    scenario = spso_jax.make_scenario(
        spso_jax.terrain_from_array(heights), (5, 5, 150), (70, 50, 150), [(30, 30, 100, 5)]
    )
    instances = {f"i{k}": scenario for k in range(11)}
    path = np.array([[5.0, 5.0, 150.0], [40.0, 20.0, 150.0], [70.0, 50.0, 150.0]])
    fig = leaderboard_figures.instance_thumbnails(instances, {"i0": path}, columns=4)
    assert len(fig.axes) == 11
    assert [ax.get_title() for ax in fig.axes[:2]] == ["i0", "i1"]
    assert len(fig.axes[0].lines) == 3 and len(fig.axes[1].lines) == 2  # path, start, goal
    assert len(fig.axes[0].collections) == 1 and len(fig.axes[0].images) == 1
    _saved(fig, tmp_path / "thumbnails.png")


def test_sixty_thumbnails_are_fast(tmp_path):
    heights = np.random.default_rng(0).uniform(0, 100, (900, 900)).astype(np.float32)
    scenario = spso_jax.make_scenario(
        spso_jax.terrain_from_array(heights), (5, 5, 150), (800, 800, 150), [(300, 300, 100, 50)]
    )
    started = time.perf_counter()
    fig = leaderboard_figures.instance_thumbnails({f"i{k}": scenario for k in range(60)}, {})
    _saved(fig, tmp_path / "sixty.png")
    assert time.perf_counter() - started < 6.0  # about 2 s here; slack for a loaded CI

"""experiment=leaderboard from the command line: bad input refused before any work, a planner of
one's own beside SPSO and the GA, and the merge of a multirun over optimisers."""

import json
from pathlib import Path

import pytest
from cli_runner import in_process, in_subprocess

TESTS = str(Path(__file__).resolve().parent)  # tests/planners.py: importable as `planners`
TINY = (
    "experiment=leaderboard",
    "suite=quick",
    "suite.instances=[paper-base,gen01]",
    "suite.dynamic_instances=[paper-base]",
    "suite.seeds=4",
    "suite.population=20",
    "suite.evaluations=220",
    "suite.dynamic_seeds=2",
    "suite.dynamic_population=10",
    "suite.dynamic_evaluations=50",
    "n_waypoints=4",
)


@pytest.fixture(autouse=True)
def registry():
    """The optimiser registry as it was: a custom planner registered in this process goes."""
    from spso_jax.optimizers.registry import OPTIMIZERS

    before = dict(OPTIMIZERS)
    yield
    OPTIMIZERS.clear()
    OPTIMIZERS.update(before)


@pytest.mark.parametrize(
    "overrides, message",
    [
        (("suite=nope",), "suite"),
        (("suite.instances=[gen99]",), "suite must be one of default, paper, generated, quick"),
        (("suite.evaluations=1234",), "suite.evaluations: 1234 evaluations cannot be split"),
        (
            ("algorithm=custom", "algorithm.target=planners:uncounted"),
            "reports no evaluation count",
        ),
        (
            ("algorithm=custom", "algorithm.target=planners"),
            "algorithm.target must be module:function",
        ),
        (("experiment.algorithms=[evosax.CMA]",), "evosax has no strategy 'CMA'"),
        (("suite.cost_kernel=fast",), "suite.cost_kernel must be one of unrolled, compact"),
        (("suite.optimization_level=4",), "suite.optimization_level must be null or an integer"),
    ],
)
def test_bad_input_is_refused_before_any_work(monkeypatch, tmp_path, overrides, message):
    monkeypatch.syspath_prepend(TESTS)
    if not any(item.startswith("experiment.algorithms") for item in overrides):
        overrides += ("experiment.algorithms=[spso]",)  # one planner traced before the custom one
    done = in_process(monkeypatch, *TINY, *overrides, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    (line,) = [line for line in done.stderr.splitlines() if line.startswith("spso-jax: error")]
    assert message in line
    assert not (tmp_path / "results.json").exists()


def test_a_yaml_instance_with_its_start_in_a_threat_is_refused(monkeypatch, tmp_path):
    import numpy as np

    np.save(tmp_path / "flat.npy", np.zeros((40, 40), np.float32))
    (tmp_path / "mine.yaml").write_text(
        "terrain: flat.npy\nstart: [10, 10, 150]\ngoal: [35, 35, 150]\nthreats: [[11, 11, 0, 5]]\n"
    )
    mine = f"suite.instances={tmp_path / 'mine.yaml'}"
    done = in_process(monkeypatch, *TINY, mine, "experiment.algorithms=[spso]", cwd=tmp_path)
    assert done.returncode == 2
    assert "instance 'mine': start (10, 10) lies inside threat 1" in done.stderr


@pytest.mark.slow  # a dozen programs compiled
def test_a_custom_planner_joins_the_leaderboard_and_a_multirun_merges(tmp_path):
    env = {"PYTHONPATH": TESTS}
    (tmp_path / "one").mkdir()
    (tmp_path / "sweep").mkdir()
    done = in_subprocess(
        *TINY,
        "algorithm=custom",
        "algorithm.target=planners:random_search",
        "experiment.algorithms=[spso,ga]",
        cwd=tmp_path / "one",
        env=env,
    )
    assert done.returncode == 0, done.stderr
    folder = tmp_path / "one"
    document = json.loads((folder / "results.json").read_text())
    records = document["records"]
    static = [r for r in records if r["track"] == "static"]
    dynamic = [r for r in records if r["track"] == "dynamic"]
    assert len(static) == 2 * 3 * 4 and len(dynamic) == 3 * 3 * 2  # instances, radii, seeds
    for record in records:
        assert set(record) >= {"instance", "track", "algorithm", "seed", "success", "evaluations"}
        assert ("best_cost" if record["track"] == "static" else "flown_cost") in record
        cost = record.get("best_cost" if record["track"] == "static" else "flown_cost")
        assert cost is not None or not record["success"]  # a success has a finite cost
        if record["track"] == "static":  # a flight may fly a finite path and still fail a plan
            assert record["success"] == (cost is not None)
    custom = [r for r in static if r["algorithm"] == "planners:random_search"]
    assert len(custom) == 8 and all(r["evaluations"] == 220 for r in custom)
    markdown = (folder / "leaderboard.md").read_text()
    assert "Friedman test over 2 problems and 3 algorithms (median costs): chi-square =" in markdown
    assert "| planners:random_search |" in markdown
    for figure in ("profile_static.png", "profile_dynamic.png", "anytime.png", "instances.png"):
        assert (folder / figure).stat().st_size > 1000

    sweep = tmp_path / "sweep"
    done = in_subprocess(
        *TINY,
        "suite.dynamic_instances=[]",
        "experiment.algorithms=[spso],[ga]",
        "plots=false",
        cwd=sweep,
        multirun=True,
    )
    assert done.returncode == 0, done.stderr
    from spso_jax.app.report import main as report

    assert report([str(sweep), "--no-plots"]) == 0
    merged = json.loads((sweep / "results.json").read_text())["records"]
    assert {r["algorithm"] for r in merged} == {"spso", "ga"} and len(merged) == 2 * 2 * 4
    spso_alone = [r for r in merged if r["algorithm"] == "spso"]
    spso_before = [r for r in static if r["algorithm"] == "spso"]
    assert [r["best_cost"] for r in spso_alone] == [r["best_cost"] for r in spso_before]
    assert "| ga |" in (sweep / "leaderboard.md").read_text()

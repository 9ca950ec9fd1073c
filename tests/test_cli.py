"""The spso-jax command line: real subprocess runs (the slow tier), results.json against the schema,
multirun + report; in-process runs and config composition (the fast tier)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tifffile
from hydra import compose, initialize_config_module
from matplotlib.image import imread
from omegaconf import OmegaConf

from spso_jax import OPTIMIZERS, SETTINGS
from spso_jax.app.cli import experiment_tests
from spso_jax.app.config import APP_DEFAULTS, algorithm_yaml, check_config, settings_markdown
from spso_jax.app.report import main as report_main
from spso_jax.app.results_file import RUN_KEYS, SCHEMA, read_results
from spso_jax.app.tables import PAPER_FIXED_MOTION, PAPER_RADIUS_SWEEP
from spso_jax.flight.dynamic import MOTION_MODELS, PLANNERS
from spso_jax.optimizers.registry import PAPER_OPTIMIZERS
from spso_jax.problem.scenario import PAPER_GOAL, PAPER_START, WEIGHT_CASES
from spso_jax.problem.terrain import CHRISTMAS_HEIGHTS_SHA256, christmas_path

TINY = ("population=8", "iterations=2")
ROOT = Path(__file__).resolve().parents[1]
PAPER_TESTS = ("fixed_motion", "averaged", "radius_sweep")  # configs/experiment/paper.yaml


OFFLINE = {"HTTPS_PROXY": "http://127.0.0.1:9", "HTTP_PROXY": "http://127.0.0.1:9", "NO_PROXY": ""}


@pytest.fixture(scope="module")
def environment(tmp_path_factory):
    """Subprocess environment: CPU, no network (a dead proxy), and a compilation cache shared by
    this module's runs."""
    return {
        **os.environ,
        **OFFLINE,
        "JAX_PLATFORMS": "cpu",
        "SPSO_JAX_CACHE": str(tmp_path_factory.mktemp("cache")),
    }


def _spso_jax(*overrides, cwd, environment, multirun=False):
    where = f"hydra.sweep.dir={cwd}" if multirun else f"hydra.run.dir={cwd}"
    return subprocess.run(
        [sys.executable, "-m", "spso_jax", *(["-m"] if multirun else []), *overrides, where],
        capture_output=True,
        text=True,
        env=environment,
        cwd=cwd,
        timeout=900,
    )


def _check_flight(record, n_waypoints=10):
    assert len(record["checkpoint_costs"]) == n_waypoints - 2
    assert np.shape(record["checkpoint_terms"]) == (n_waypoints - 2, 4)
    waypoints = np.asarray(record["waypoints"])
    assert waypoints.shape == (n_waypoints, 3)
    np.testing.assert_allclose(waypoints[0, :2], PAPER_START[:2])
    np.testing.assert_allclose(waypoints[-1, :2], PAPER_GOAL[:2])
    costs = np.asarray(record["checkpoint_costs"])
    assert not np.isnan(costs).any() and (costs > 0).all()
    terms = np.asarray(record["checkpoint_terms"])
    finite = np.isfinite(costs)
    np.testing.assert_allclose(
        costs[finite], terms[finite] @ np.asarray(record["weights"]), rtol=1e-4
    )
    assert record["feasible"] == bool(finite.all() and record["min_clearance"] >= 0)
    assert record["flown_length"] >= np.linalg.norm(waypoints[-1, :2] - waypoints[0, :2]) - 1e-3


@pytest.mark.slow
def test_paper_experiment_writes_results_tables_and_summary(tmp_path, environment):
    done = _spso_jax(*TINY, "runs=2", cwd=tmp_path, environment=environment)
    assert done.returncode == 0, done.stderr
    document = read_results(tmp_path / "results.json")  # raises unless it matches the schema
    assert document["schema"] == SCHEMA and document["experiment"] == "paper"
    # the main job runs on the packaged paper map, offline (see the environment fixture)
    assert document["terrain"]["source"] == "christmas" and document["terrain"]["path"] == str(
        christmas_path()
    )
    assert (
        document["terrain"]["shape"] == [879, 1045]
        and document["terrain"]["sha256"] == CHRISTMAS_HEIGHTS_SHA256
    )
    assert document["environment"]["backend"] == "cpu" and document["environment"]["x64"] is False
    runs = document["runs"]
    # per algorithm: Test 1 3 cases x 1 run, Test 2 3 cases x 2 runs, Test 3 3 radii x 2 runs
    assert len(runs) == 3 * (3 + 6 + 6)
    assert {(r["algorithm"], r["test"]) for r in runs} == {
        (a, t) for a in PAPER_OPTIMIZERS for t in PAPER_TESTS
    }
    for record in runs:
        assert set(RUN_KEYS) <= set(record)
        assert record["weights"] == list(WEIGHT_CASES[record["case"]])
        assert record["seed"] == record["run"] and record["motion_seed"] == 100_000 + record["run"]
        _check_flight(record)
    # a flight that two tests share is computed once and reported identically
    by_key = {(r["test"], r["algorithm"], r["case"], r["motion_radius"], r["run"]): r for r in runs}
    assert by_key[("fixed_motion", "ga", "safer", 50.0, 0)] == {
        **by_key[("averaged", "ga", "safer", 50.0, 0)],
        "test": "fixed_motion",
    }
    timing = document["timing"]
    assert timing["evaluations"] > 0 and timing["compile_s"] > 0 and timing["run_s"] > 0
    # every plan costs P x (T + initial draws) evaluations and one for the warm start's known path
    # (10 unique flights x 8 plans per algorithm), fallback searches more
    assert timing["evaluations"] >= 3 * 10 * 8 * (8 * 3 + 1)
    tables = (tmp_path / "tables.md").read_text()
    for test in PAPER_TESTS:
        assert f"## {test}" in tables
    lines = tables.splitlines()
    assert (
        sum(line.startswith("| base | 50 | SPSO | 2 |") for line in lines) == 2
    )  # averaged and radius_sweep
    assert (
        sum(line.startswith("| base | 50 | SPSO (paper) |") for line in lines) == 2
    )  # published beside ours
    assert "radius_sweep base R=200" in done.stdout and "wrote" in done.stdout
    figures = {path.name for path in tmp_path.glob("*.png")} | {
        path.name for path in tmp_path.glob("*.gif")
    }
    assert figures == {f"mean_costs_{t}.png" for t in PAPER_TESTS} | {
        f"convergence_{t}.png" for t in PAPER_TESTS
    } | {f"checkpoints_fixed_motion_{a}.png" for a in PAPER_OPTIMIZERS} | {
        "flight_3d_fixed_motion_spso.png",
        "flight_fixed_motion_spso.gif",
    }
    for name in figures:
        assert f"wrote {tmp_path / name}" in done.stdout
    assert np.asarray(imread(tmp_path / "mean_costs_averaged.png")).std() > 0.05  # not blank
    assert (
        "spso: tracing 10 flights" in done.stderr and "spso: compiling" in done.stderr
    )  # by phase, on stderr
    assert "planning checkpoint" not in done.stderr  # by checkpoint only when asked (next test)


@pytest.mark.slow
def test_flight_programs_reach_the_compilation_cache_unless_checkpoints_report(tmp_path):
    """Per-checkpoint lines are host callbacks inside the flights, which neither JAX's persistent
    cache nor a traced program can hold: off by default, so that a second run loads its programs,
    traced and compiled, and flies the same flights."""
    outputs = {}
    for label, checkpoint_progress in (("reporting", True), ("first", False), ("second", False)):
        cache, run = tmp_path / f"cache_{checkpoint_progress}", tmp_path / f"run_{label}"
        run.mkdir()
        environment = {
            **os.environ,
            **OFFLINE,
            "JAX_PLATFORMS": "cpu",
            "SPSO_JAX_CACHE": str(cache),
        }
        done = _spso_jax(
            *TINY,
            "experiment=dynamic",
            "runs=1",
            "n_waypoints=5",
            "plots=false",
            f"checkpoint_progress={str(checkpoint_progress).lower()}",
            cwd=run,
            environment=environment,
        )
        assert done.returncode == 0, done.stderr
        reported = [
            line.split()[3]
            for line in done.stderr.splitlines()
            if line.startswith("spso: planning checkpoint")
        ]
        cached = list((cache / "jax").glob("jit__flights-*"))
        traced = list((cache / "programs").glob("_flights-*.jaxexport"))
        if checkpoint_progress:
            assert sorted(reported) == [
                f"{k}/3" for k in range(1, 4)
            ]  # each once; a tiny run may report out of order
            assert cached == [] and traced == []
        else:
            assert reported == [] and len(cached) == 1 and len(traced) == 1
        outputs[label] = read_results(run / "results.json")["runs"]
    assert outputs["second"] == outputs["first"]


@pytest.mark.slow
def test_predictive_experiment_compares_planners_on_both_motion_models(tmp_path, environment):
    done = _spso_jax(
        *TINY,
        "experiment=predictive",
        "runs=2",
        "n_waypoints=4",
        "motion_radius=[60]",
        "plots=false",
        cwd=tmp_path,
        environment=environment,
    )
    assert done.returncode == 0, done.stderr
    runs = read_results(tmp_path / "results.json")["runs"]
    assert len(runs) == 4 * 2
    for record in runs:
        _check_flight(record, n_waypoints=4)
        assert record["test"] == f"{record['motion_model']}_{record['planner']}"
        assert record["collided"] == (record["collisions"] > 0) == (record["min_clearance"] < 0)
        assert record["collided"] == (record["flown_cost"] == float("inf"))
        assert 0 <= record["collisions"] <= 3 and len(record["flown_terms"]) == 4
    # common random numbers: both planners see the same motion seeds (the predictive planner's
    # first plan already sees the move before it, so their plans differ from the first on)
    by_key = {(r["motion_model"], r["planner"], r["run"]): r for r in runs}
    for model in MOTION_MODELS:
        for run in range(2):
            reactive, predictive = (
                by_key[(model, "reactive", run)],
                by_key[(model, "predictive", run)],
            )
            assert reactive["motion_seed"] == predictive["motion_seed"]
    tables = (tmp_path / "tables.md").read_text()
    flown = tables[tables.index("## Flown paths") : tables.index("## Flown steps")].splitlines()
    rows = [line for line in flown if line.startswith("| ") and "_" in line.split("|")[1]]
    assert sorted(row.split("|")[1].strip() for row in rows) == sorted(
        f"{model}_{planner}" for model in MOTION_MODELS for planner in PLANNERS
    )
    assert "spso predictive drifting: tracing 2 flights" in done.stderr


@pytest.mark.slow
def test_static_plan_on_a_geotiff_file_with_scenario_overrides(
    tmp_path, christmas_heights, environment
):
    tifffile.imwrite(
        tmp_path / "dem.tif", christmas_heights
    )  # the paper's map as a user's own file
    done = _spso_jax(
        "experiment=plan",
        "case=safer",
        "n_nodes=4",
        "population=20",
        "iterations=5",
        "terrain=file",
        "terrain.path=dem.tif",
        "scenario.start=[150,120,150]",
        "scenario.threats=[[500,400,150,60]]",
        cwd=tmp_path,
        environment=environment,
    )
    assert done.returncode == 0, done.stderr
    document = read_results(tmp_path / "results.json")
    assert document["terrain"]["sha256"] == CHRISTMAS_HEIGHTS_SHA256
    assert document["terrain"]["path"] == str(
        tmp_path / "dem.tif"
    )  # relative to where it ran, made absolute
    (record,) = document["runs"]
    assert (
        record["test"] == "plan"
        and record["motion_radius"] is None
        and record["motion_seed"] is None
    )
    assert len(record["checkpoint_costs"]) == 1 and record["weights"] == [1.0, 100.0, 10.0, 1.0]
    waypoints = np.asarray(record["waypoints"])
    assert waypoints.shape == (6, 3) and waypoints[0, :2].tolist() == [150.0, 120.0]
    cost, terms = record["checkpoint_costs"][0], np.asarray(record["checkpoint_terms"][0])
    assert cost == pytest.approx(terms @ np.asarray([1, 100, 10, 1]), rel=1e-4)
    assert record["flown_length"] == pytest.approx(terms[0])
    # 20 x (5 iterations + initial draws)
    assert document["timing"]["evaluations"] >= 120 and document["timing"]["evaluations"] % 20 == 0


@pytest.mark.slow
def test_multirun_and_report_merge_jobs_and_skip_incomplete_ones(tmp_path, environment):
    done = _spso_jax(
        *TINY,
        "algorithm=spso,ga",
        "experiment=radius_sweep",
        "runs=1",
        "motion_radius=[50,100]",
        "n_waypoints=5",
        "plots=false",
        "terrain=synthetic",
        cwd=tmp_path,
        environment=environment,
        multirun=True,
    )
    assert done.returncode == 0, done.stderr
    assert not list(tmp_path.rglob("*.png"))
    jobs = sorted(tmp_path.glob("*/results.json"))
    assert len(jobs) == 2
    algorithms = [{r["algorithm"] for r in read_results(path)["runs"]} for path in jobs]
    assert sorted(map(sorted, algorithms)) == [["ga"], ["spso"]]
    broken = tmp_path / "2" / "results.json"  # an interrupted job
    broken.parent.mkdir()
    broken.write_text(jobs[0].read_text()[:200])
    report = subprocess.run(
        [sys.executable, "-m", "spso_jax.app.report", str(tmp_path)],
        capture_output=True,
        text=True,
        env=environment,
        timeout=300,
    )
    assert report.returncode == 0, report.stderr
    assert f"skipped incomplete {broken}" in report.stderr
    tables = (tmp_path / "tables.md").read_text()
    for radius in (50, 100):
        for method in ("SPSO", "GA"):
            assert f"| base | {radius} | {method} | 1 | " in tables
    assert "Merged from 2 jobs on the synthetic terrain" in tables
    assert "(paper)" not in tables  # the synthetic map is not the paper's
    assert [path.name for path in tmp_path.glob("*.png")] == [
        "mean_costs_radius_sweep.png"
    ]  # both methods
    missing = subprocess.run(
        [sys.executable, "-m", "spso_jax.app.report", str(tmp_path / "nothing")],
        capture_output=True,
        text=True,
        env=environment,
        timeout=300,
    )
    assert missing.returncode == 2 and "no such directory" in missing.stderr


@pytest.mark.slow
def test_joblib_multirun_in_local_processes(tmp_path, environment):
    done = _spso_jax(
        "experiment=plan",
        "seed=0,1",
        "population=6",
        "iterations=1",
        "n_nodes=3",
        "plots=false",
        "progress=false",
        "hydra/launcher=local_processes",
        cwd=tmp_path,
        environment=environment,
        multirun=True,
    )
    assert done.returncode == 0, done.stderr
    assert "Joblib.Parallel(n_jobs=2" in done.stdout + done.stderr
    seeds = sorted(
        read_results(path)["runs"][0]["seed"] for path in tmp_path.glob("*/results.json")
    )
    assert seeds == [0, 1]


def test_run_in_process_on_the_packaged_map(tmp_path, capsys):
    """The command line's run(), composed as a bare spso-jax with a static plan, in this process."""
    from spso_jax.app.cli import run

    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        config = compose(
            config_name="config",
            overrides=[
                "experiment=plan",
                "population=8",
                "iterations=2",
                "n_nodes=3",
                "runs=2",
                "compilation_cache=false",
            ],
        )
    assert config.terrain.source == "christmas"  # the main job's default map
    printed = run(config, tmp_path)
    document = read_results(tmp_path / "results.json")
    assert document["terrain"] == dict(
        source="christmas",
        path=str(christmas_path()),
        shape=[879, 1045],
        sha256=CHRISTMAS_HEIGHTS_SHA256,
    )
    assert [record["seed"] for record in document["runs"]] == [0, 1]
    assert all(len(record["checkpoint_costs"]) == 1 for record in document["runs"])
    assert document["algorithms"]["spso"]["update_groups"] == 1  # 8 particles: one group, recorded
    tables = (tmp_path / "tables.md").read_text()
    assert (
        "on the christmas terrain (879, 1045); 8 x 2 per plan" in tables
        and "| base | - | SPSO | 2 |" in tables
    )
    assert f"wrote {tmp_path / 'tables.md'}" in printed and "plan base" in printed
    assert "spso" in capsys.readouterr().err  # progress lines, on stderr
    # spso-jax-report merges the run's results again (one job)
    assert report_main([str(tmp_path)]) == 0
    assert "Merged from 1 jobs on the christmas terrain" in (tmp_path / "tables.md").read_text()
    assert f"merged 1 results into {tmp_path / 'tables.md'}" in capsys.readouterr().out
    assert report_main([str(tmp_path / "absent")]) == 2


def test_python_m_spso_jax_runs_from_the_checkout():
    done = subprocess.run(
        [sys.executable, "-m", "spso_jax", "--help"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "JAX_PLATFORMS": "cpu"},
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "terrain: christmas, file, synthetic" in done.stdout and "experiment: " in done.stdout


def test_the_library_imports_neither_hydra_nor_matplotlib():
    # the application's dependencies stay out of `import spso_jax` (a fresh interpreter: this one
    # has them)
    probe = (
        "import sys, spso_jax; "
        "print(sorted(m for m in ('hydra', 'omegaconf', 'matplotlib') if m in sys.modules))"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "JAX_PLATFORMS": "cpu"},
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_python_m_spso_jax_without_the_package_installed_says_what_to_run(tmp_path):
    # -S: no site-packages, as in a fresh virtual environment before the README's install
    environment = {name: value for name, value in os.environ.items() if name != "PYTHONPATH"}
    done = subprocess.run(
        [sys.executable, "-S", "-m", "spso_jax"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=environment,
        timeout=60,
    )
    assert done.returncode == 2 and done.stdout == "", (done.returncode, done.stdout, done.stderr)
    (line,) = done.stderr.splitlines()
    assert (
        line.startswith("spso-jax: error: not installed (")
        and 'python -m pip install -e ".[test]"' in line
    )


def test_config_groups_compose():
    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        config = compose(
            config_name="config", overrides=["case=reference", "terrain=christmas", "runs=3"]
        )
        sweep = compose(
            config_name="config", overrides=["experiment=radius_sweep", "algorithm=pso"]
        )
    assert list(config.case.weights) == [5, 1, 10, 1]
    assert config.terrain.source == "christmas" and config.experiment.name == "paper"
    assert config.population == 500 and config.iterations == 200
    tests = config.experiment.tests
    assert tuple(tests) == PAPER_TESTS
    # the paper experiment flies exactly the rows the paper publishes, with SPSO, PSO and GA
    fixed = {
        (case, radius, algorithm)
        for case in tests.fixed_motion.cases
        for radius in tests.fixed_motion.motion_radius
        for algorithm in config.experiment.algorithms
    }
    assert fixed == {(case, 50.0, algorithm) for case, algorithm in PAPER_FIXED_MOTION}
    sweep_rows = {
        (radius, algorithm)
        for radius in tests.radius_sweep.motion_radius
        for algorithm in config.experiment.algorithms
    }
    assert list(tests.radius_sweep.cases) == ["base"] and sweep_rows == set(PAPER_RADIUS_SWEEP)
    assert list(tests.averaged.cases) == list(tests.fixed_motion.cases)
    assert list(tests.averaged.motion_radius) == list(tests.fixed_motion.motion_radius)
    assert (
        tests.fixed_motion.runs == 1 and tests.averaged.runs == 3 and tests.radius_sweep.runs == 3
    )
    assert list(sweep.experiment.tests.radius_sweep.motion_radius) == [50.0, 100.0, 200.0]
    assert sweep.experiment.tests.radius_sweep.runs == 10 and sweep.algorithm.name == "pso"


EXPERIMENTS = sorted(
    path.stem for path in (Path(__file__).parents[1] / "configs" / "experiment").glob("*.yaml")
)


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_composes_and_follows_the_command_line(experiment):
    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        config = compose(
            config_name="config",
            overrides=[f"experiment={experiment}", "runs=3", "motion_radius=[70]"],
        )
    resolved = OmegaConf.to_container(config, resolve=True)
    if experiment.startswith(
        "leaderboard"
    ):  # the split runs the leaderboard, one job a sweep point
        assert (
            resolved["experiment"]["name"] == "leaderboard" and not resolved["experiment"]["tests"]
        )
        check_config(config)
        return
    assert resolved["experiment"]["name"] == experiment
    for test in resolved["experiment"]["tests"].values():
        # the paper's tests have fixed radii (see test_config_groups_compose)
        if experiment != "paper":
            assert test["runs"] == 3
            assert test["motion_radius"] == (None if test["kind"] == "plan" else [70.0])
    check_config(config)


def test_predictive_experiment_pairs_planners_and_motion_models():
    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        config = compose(config_name="config", overrides=["experiment=predictive"])
    tests = experiment_tests(config)
    pairs = {(test.planner, test.motion_model) for test in tests}
    assert pairs == {(planner, model) for planner in PLANNERS for model in MOTION_MODELS}
    assert all(test.runs == 100 and test.motion_radii == (50.0,) for test in tests)


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_algorithm_configs_are_generated_from_the_settings(name):
    path = ROOT / "configs" / "algorithm" / f"{name}.yaml"
    assert path.read_text() == algorithm_yaml(name), "run python -m spso_jax.app.config"


def test_the_settings_page_is_generated_from_the_settings():
    assert (ROOT / "docs" / "settings.md").read_text() == settings_markdown()


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_algorithm_configs_hold_the_library_defaults(name):
    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        config = compose(config_name="config", overrides=[f"algorithm={name}"])
    defaults = {setting: spec.default for setting, spec in SETTINGS[name].items()}
    for setting, value in config.algorithm.settings.items():
        if setting in APP_DEFAULTS.get(name, {}) and value is None:
            # null: the experiment's floor (experiment.step_floor), see test_experiment_settings.py
            continue
        assert (
            defaults[setting] == pytest.approx(value)
            if isinstance(value, float)
            else defaults[setting] == value
        )


def test_every_config_group_is_packaged():
    import tomllib

    setup = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    groups = {
        str(p.parent.relative_to(ROOT / "configs")).replace("/", ".")
        for p in (ROOT / "configs").rglob("*.yaml")
    }
    assert groups == {".", "algorithm", "case", "experiment", "suite", "terrain", "hydra.launcher"}
    groups.discard(".")
    for group in groups:
        assert f"spso_jax.configs.{group}" in setup["packages"], group
        assert setup["package-data"][f"spso_jax.configs.{group}"] == ["*.yaml"], group
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {
        "spso-jax": "spso_jax.app.cli:main",
        "spso-jax-report": "spso_jax.app.report:main",
    }

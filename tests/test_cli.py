"""The spso-jax command line: a real subprocess run and config composition."""

import os
import re
import subprocess
import sys
from pathlib import Path

from hydra import compose, initialize_config_module

from conftest import CHRISTMAS_PATH


def _run(*overrides, cwd):
    env = {**os.environ, "JAX_PLATFORMS": "cpu"}
    return subprocess.run(
        [sys.executable, "-m", "spso_jax", *overrides, f"hydra.run.dir={cwd}"],
        capture_output=True, text=True, env=env, cwd=cwd, timeout=300,
    )


def test_plan_prints_its_cost_terms(tmp_path):
    done = _run("population=20", "iterations=5", "n_nodes=4", "case=safer", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "case safer weights [1, 100, 10, 1]" in done.stdout
    match = re.search(r"cost F = ([\d.]+) +J1 length ([\d.]+) +J2 threats ([\d.]+) +J3 altitude ([\d.]+) +J4 "
                      r"smoothness ([\d.]+)", done.stdout)
    assert match, done.stdout
    cost, *terms = (float(v) for v in match.groups())
    weights = (1, 100, 10, 1)
    assert abs(cost - sum(w * t for w, t in zip(weights, terms))) <= 0.05 + 1e-4 * cost
    evaluations = int(re.search(r"(\d+) evaluations", done.stdout).group(1))
    assert evaluations >= 120 and evaluations % 20 == 0  # 20 x (5 iterations + initial draws)


def test_file_terrain_relative_path(tmp_path):
    if not CHRISTMAS_PATH.is_file():
        import pytest

        pytest.skip("the shared Christmas map is absent")
    done = _run("terrain=file", f"terrain.path={CHRISTMAS_PATH}", "population=10", "iterations=2", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "file terrain (879, 1045)" in done.stdout


def test_config_groups_compose():
    with initialize_config_module(config_module="spso_jax.configs", version_base="1.3"):
        config = compose(config_name="config", overrides=["case=reference", "terrain=christmas"])
    assert list(config.case.weights) == [5, 1, 10, 1]
    assert config.terrain.source == "christmas"
    assert config.population == 500 and config.iterations == 200 and config.n_nodes == 10
    configs = Path(__file__).resolve().parents[1] / "configs"
    assert {p.stem for p in (configs / "case").glob("*.yaml")} == {"base", "safer", "shorter", "safest", "reference"}


def test_every_config_group_is_packaged():
    import tomllib

    root = Path(__file__).resolve().parents[1]
    setup = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
    groups = {p.name for p in (root / "configs").iterdir() if p.is_dir() and not p.name.startswith("__")}
    for group in groups:
        assert f"spso_jax.configs.{group}" in setup["packages"], group
        assert setup["package-data"][f"spso_jax.configs.{group}"] == ["*.yaml"], group

"""The command line's config: typed dataclasses in Hydra's ConfigStore, checked eagerly."""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_args, get_origin, get_type_hints

from hydra.core.config_store import ConfigStore

from ..validation import check_choice, check_int, check_range

TERRAIN_SOURCES = ("synthetic", "christmas", "file")


@dataclass
class TerrainConf:
    source: str = "christmas"
    seed: int | None = 0
    path: str | None = None


@dataclass
class CaseConf:
    name: str = "base"
    weights: list[float] = field(default_factory=lambda: [1.0, 5.0, 10.0, 1.0])


@dataclass
class AlgorithmConf:
    name: str = "spso"
    settings: dict[str, Any] = field(default_factory=dict)
    target: str | None = None  # algorithm=custom: the planner, module:function


@dataclass
class SuiteConf:
    instances: Any = "default"  # a suite name, a yaml file, or a list of instance names
    seeds: int = 30
    population: int = 500
    evaluations: int = 100500
    dynamic_instances: list[str] = field(default_factory=list)
    dynamic_seeds: int = 10
    dynamic_population: int = 100
    dynamic_evaluations: int = 5100
    motion_radius: list[float] = field(default_factory=lambda: [50.0, 100.0, 200.0])
    one_evosax_program: bool = False
    cost_kernel: str = "unrolled"
    optimization_level: int | None = None  # XLA's backend optimisation level; None: its default


@dataclass
class TestConf:
    kind: str = "dynamic"
    cases: list[str] | None = None
    motion_radius: list[float] | None = None
    runs: int = 1
    planner: str = "reactive"
    motion_model: str | None = None  # null: the top-level motion_model


@dataclass
class ExperimentConf:
    name: str = "paper"
    algorithms: list[str] | None = None
    tests: dict[str, TestConf] = field(default_factory=dict)
    step_floor: float = 0.0  # SPSO's, where algorithm.settings.step_floor is null


@dataclass
class ScenarioConf:
    start: list[float] | None = None
    goal: list[float] | None = None
    threats: list[Any] | None = None  # [[x, y, z, R], ...]


@dataclass
class Config:
    terrain: TerrainConf = field(default_factory=TerrainConf)
    case: CaseConf = field(default_factory=CaseConf)
    algorithm: AlgorithmConf = field(default_factory=AlgorithmConf)
    experiment: ExperimentConf = field(default_factory=ExperimentConf)
    suite: SuiteConf = field(default_factory=SuiteConf)
    seed: int = 0
    motion_seed: int | None = None
    runs: int = 10
    population: int = 500
    iterations: int = 200
    n_nodes: int = 10
    n_waypoints: int = 10
    motion_radius: list[float] = field(default_factory=lambda: [50.0])
    motion_model: str = "random_walk"
    prediction_window: int = 2
    motion_at_start: bool = True
    warm_start: bool = True
    scenario: ScenarioConf = field(default_factory=ScenarioConf)
    plots: bool = True
    progress: bool = True
    checkpoint_progress: bool = False
    compilation_cache: bool = True
    chunk_size: int | None = None
    resume: bool = False


def register() -> None:
    """Registers the schema as ``config_schema``, the first entry of ``config.yaml``'s defaults."""
    ConfigStore.instance().store(name="config_schema", node=Config)


def _unknown_keys(node, schema, where: str = "") -> list[str]:
    """Dotted names of the keys of ``node`` that the dataclass ``schema`` does not define.

    A ``Dict[str, X]`` field holds free keys (``algorithm.settings``, checked against the
    optimiser, and ``experiment.tests``, whose values are checked against ``X``).
    """
    from omegaconf import DictConfig

    kinds = get_type_hints(schema)  # the fields' types, annotations resolved
    unknown = []
    for key in node:
        name = f"{where}{key}"
        if key not in kinds:
            unknown.append(name)
            continue
        kind, value = kinds[key], node[key]
        if dataclasses.is_dataclass(kind) and isinstance(value, DictConfig):
            unknown += _unknown_keys(value, kind, f"{name}.")
        elif get_origin(kind) in (dict, dict) and dataclasses.is_dataclass(get_args(kind)[1]):
            unknown += [
                item
                for test, entry in value.items()
                if isinstance(entry, DictConfig)
                for item in _unknown_keys(entry, get_args(kind)[1], f"{name}.{test}.")
            ]
    return unknown


def check_config(config) -> None:
    """Checks every value with a range or a set of choices, before any work starts.

    A key that the schema does not define (a misspelt ``+key=value`` override) is refused.

    The scenario itself (start, goal and threats against the map and each other, bounds) is
    checked when it is built, also before any work.

    Raises:
      ValueError: naming the setting, its value and the allowed range or choices.
    """
    from ..optimizers.registry import OPTIMIZERS, get_optimizer
    from ..problem.scenario import WEIGHT_CASES

    unknown = _unknown_keys(config, Config)
    if unknown:
        raise ValueError(
            f"unknown setting {', '.join(unknown)}: not a key of the config (see spso-jax --help)"
        )
    check_choice("terrain.source", config.terrain.source, TERRAIN_SOURCES)
    if config.terrain.source == "file" and not config.terrain.path:
        raise ValueError("terrain.path must name a GeoTIFF file with terrain=file")
    check_int("seed", config.seed, 0)
    if config.motion_seed is not None:
        check_int("motion_seed", config.motion_seed, 0)
    check_int("runs", config.runs, 1)
    check_int("population", config.population, 2)
    check_int("iterations", config.iterations, 1)
    check_int("n_nodes", config.n_nodes, 1)
    check_int("n_waypoints", config.n_waypoints, 3)
    if config.chunk_size is not None:
        check_int("chunk_size", config.chunk_size, 1)
    weights = list(config.case.weights)
    if len(weights) != 4 or not all(math.isfinite(w) and w >= 0 for w in weights):
        raise ValueError(f"case.weights must be 4 finite values >= 0 (b1..b4), got {weights}")
    if config.experiment.name == "leaderboard":
        _check_suite(config.suite)
        return
    if config.algorithm.name == "custom":
        raise ValueError("algorithm=custom runs with experiment=leaderboard only")
    if config.algorithm.name == "evosax":
        get_optimizer("evosax")  # names the extra when evosax is missing
    check_choice("algorithm", config.algorithm.name, list(OPTIMIZERS))
    _check_settings(config.algorithm.name, config.algorithm.settings)
    for name in config.experiment.algorithms or ():
        check_choice("experiment.algorithms", name, list(OPTIMIZERS))
    if not config.experiment.tests:
        raise ValueError("experiment.tests must define at least one test")
    from ..flight.dynamic import MOTION_MODELS, PLANNERS
    from .experiment import KINDS

    for name, test in config.experiment.tests.items():
        where = f"experiment.tests.{name}"
        check_choice(f"{where}.kind", test.kind, KINDS)
        check_choice(f"{where}.planner", test.planner, PLANNERS)
        if test.motion_model is not None:
            check_choice(f"{where}.motion_model", test.motion_model, MOTION_MODELS)
        check_int(f"{where}.runs", test.runs, 1)
        for case in test.cases or ():
            check_choice(f"{where}.cases", case, list(WEIGHT_CASES))
        if test.kind == "dynamic":
            if not test.motion_radius:
                raise ValueError(f"{where}.motion_radius must list at least one radius")
            for radius in test.motion_radius:
                check_range(f"{where}.motion_radius", radius, 0.0, math.inf)
    check_choice("motion_model", config.motion_model, MOTION_MODELS)
    check_int("prediction_window", config.prediction_window, 2)
    check_range("experiment.step_floor", config.experiment.step_floor, 0.0, 2.0)
    for radius in config.motion_radius:
        check_range("motion_radius", radius, 0.0, math.inf)


def _check_suite(suite) -> None:
    """The leaderboard's counts and radii (its names and budgets are checked as it starts)."""
    check_int("suite.seeds", suite.seeds, 1)
    check_int("suite.dynamic_seeds", suite.dynamic_seeds, 1)
    check_int("suite.population", suite.population, 2)
    check_int("suite.dynamic_population", suite.dynamic_population, 2)
    if suite.dynamic_instances and not suite.motion_radius:
        raise ValueError("suite.motion_radius must list at least one radius")
    for radius in suite.motion_radius:
        check_range("suite.motion_radius", radius, 0.0, math.inf)


def _check_settings(algorithm: str, settings) -> None:
    """Every ``algorithm.settings`` key must be a setting of the optimiser, in its range (null: the
    default); the shapes come from the top level."""
    from ..optimizers.options import SETTINGS

    table = SETTINGS[algorithm]
    for name, value in settings.items():
        if name not in table:
            raise ValueError(
                f"algorithm.settings.{name} is not a setting of {algorithm}; "
                f"valid: {', '.join(sorted(table))}"
            )
        if value is not None:
            table[name].check(f"algorithm.settings.{name}", value)


# What each generated configs/algorithm/NAME.yaml says of its optimiser
ALGORITHM_TITLES = {
    "spso": "SPSO: particles are spherical steps (magnitude, elevation, azimuth).",
    "pso": "The Cartesian PSO baseline: particles are the free nodes' x, y, z.",
    "ga": "The genetic-algorithm baseline on Cartesian nodes.",
    "spso_plus": "SPSO+: SPSO in two searches, a narrow-windowed one warm-starting the usual one.",
    "evosax": (
        'An evosax 0.3 strategy on SPSO\'s spherical steps (needs `pip install -e ".[evosax]"`).'
    ),
}
# The command line's own defaults where they differ from the library's: (value, meaning)
_EXPERIMENT_STEP_FLOOR = {"step_floor": (None, "null: the experiment's (experiment.step_floor)")}
APP_DEFAULTS = {"spso": _EXPERIMENT_STEP_FLOOR, "spso_plus": _EXPERIMENT_STEP_FLOOR}


def algorithm_yaml(name: str) -> str:
    """The text of ``configs/algorithm/NAME.yaml``, generated from the optimiser's settings
    (:data:`spso_jax.optimizers.options.SETTINGS`): each default with its meaning and range."""
    import json

    from ..optimizers.options import SETTINGS

    lines = [
        f"# {ALGORITHM_TITLES[name]}",
        "# Generated from spso_jax/optimizers/options.py by `python -m spso_jax.app.config`: edit",
        "# the definitions there, not this file. Values are the defaults.",
        f"name: {name}",
        "settings:",
    ]
    for setting, spec in SETTINGS[name].items():
        value, meaning = spec.default, f"{spec.doc}; {spec.allowed}"
        if setting in APP_DEFAULTS.get(name, {}):
            value, meaning = APP_DEFAULTS[name][setting][0], APP_DEFAULTS[name][setting][1]
        text = "null" if value is None else value if isinstance(value, str) else json.dumps(value)
        lines.append(f"  {setting}: {text}  # {meaning}")
    return "\n".join(lines) + "\n"


def settings_markdown() -> str:
    """The optimisers' settings as a Markdown page (``docs/settings.md``): one table each, with
    the default and the allowed range, from :data:`spso_jax.optimizers.options.SETTINGS`."""
    from ..optimizers.options import PLAN_SIZES, SETTINGS

    def table(settings) -> list[str]:
        rows = ["| setting | default | allowed | meaning |", "|---|---|---|---|"]
        for setting, spec in settings.items():
            default = (
                "null"
                if spec.default is None
                else f"{spec.default:g}"
                if isinstance(spec.default, float)
                else str(spec.default)
            )
            rows.append(f"| `{setting}` | {default} | {spec.allowed} | {spec.doc} |")
        return rows

    lines = [
        "# Optimiser settings",
        "",
        "Written by `python -m spso_jax.app.config` from `spso_jax/optimizers/options.py`, the one",
        "definition that the Python API (`spso(key, scenario, **settings)`, ...), the checks, the",
        "Hydra configs (`configs/algorithm/*.yaml`, `algorithm.settings.NAME=...`) and this page",
        "read. Ranges: `[a, b]` closed, `(a, b]` open at a.",
        "",
        (
            "## Budget (every optimiser; top-level `n_nodes`, `population`, `iterations` on the "
            "command line)"
        ),
        "",
        *table(PLAN_SIZES),
    ]
    for name, settings in SETTINGS.items():
        lines += ["", f"## `{name}`", "", ALGORITHM_TITLES[name], "", *table(settings)]
        for setting, (_, meaning) in APP_DEFAULTS.get(name, {}).items():
            lines += ["", f"On the command line `{setting}` defaults to null ({meaning})."]
    return "\n".join(lines) + "\n"


def write_generated(root: Path) -> list[Path]:
    """Writes ``configs/algorithm/*.yaml`` and ``docs/settings.md`` under the checkout ``root``."""
    from ..files import write_atomic
    from ..optimizers.options import SETTINGS

    written = []
    for name in SETTINGS:
        path = root / "configs" / "algorithm" / f"{name}.yaml"
        write_atomic(path, algorithm_yaml(name).encode())
        written.append(path)
    path = root / "docs" / "settings.md"
    write_atomic(path, settings_markdown().encode())
    return written + [path]


if __name__ == "__main__":  # python -m spso_jax.app.config [CHECKOUT]: regenerate those files
    for written in write_generated(Path(sys.argv[1] if len(sys.argv) > 1 else ".")):
        print(written)

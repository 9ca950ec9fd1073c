"""The command line's structured config: typed dataclasses in Hydra's ConfigStore, checked eagerly."""

from __future__ import annotations

import dataclasses
import inspect
import math
from dataclasses import dataclass, field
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
    weights = list(config.case.weights)
    if len(weights) != 4 or not all(math.isfinite(w) and w >= 0 for w in weights):
        raise ValueError(f"case.weights must be 4 finite values >= 0 (b1..b4), got {weights}")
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


def _check_settings(algorithm: str, settings) -> None:
    """Every ``algorithm.settings`` key must be a keyword of the optimiser; shapes come from the top level."""
    from ..optimizers.registry import OPTIMIZERS

    parameters = inspect.signature(OPTIMIZERS[algorithm]).parameters
    reserved = {"key", "scenario", "n_nodes", "population", "iterations", "initial_path"}
    allowed = sorted(
        name for name in parameters if name not in reserved and name != "inertia_schedule"
    )
    for name in settings:
        if name not in allowed:
            raise ValueError(
                f"algorithm.settings.{name} is not a setting of {algorithm}; valid: {', '.join(allowed)}"
            )

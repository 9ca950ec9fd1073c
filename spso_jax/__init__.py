"""spso_jax: spherical-vector particle swarm UAV path planning in JAX."""

import sys as _sys

_INSTALL_COMMAND = 'python -m pip install -e ".[test]"'


def _require_installed() -> None:
    """``python -m spso_jax`` in a checkout that is not installed: one line saying what to run.

    Exits with status 2 when the package or one of its dependencies is missing.
    """
    import importlib.metadata
    import importlib.util

    missing = [
        name
        for name in ("jax", "hydra", "omegaconf", "tifffile", "matplotlib")
        if importlib.util.find_spec(name) is None
    ]
    try:
        importlib.metadata.distribution("spso_jax")
    except importlib.metadata.PackageNotFoundError:
        missing.insert(0, "spso_jax")
    if missing:
        print(
            f"spso-jax: error: not installed ({', '.join(missing)} missing): "
            f"run {_INSTALL_COMMAND} in the checkout first",
            file=_sys.stderr,
        )
        raise SystemExit(2)


if _sys.argv[:1] == [
    "-m"
]:  # python -m spso_jax[.report]: the package is being located, not yet imported
    _require_installed()

from .batching.study import run_flights as run_flights
from .batching.study import run_plans as run_plans
from .batching.study import run_study as run_study
from .flight.dynamic import DynamicResult as DynamicResult
from .flight.dynamic import plan_dynamic as plan_dynamic
from .flight.motion import drift_threats as drift_threats
from .flight.motion import move_threats as move_threats
from .optimizers.driver import Algorithm as Algorithm
from .optimizers.driver import run_algorithm as run_algorithm
from .optimizers.ga import GA as GA
from .optimizers.ga import GAParams as GAParams
from .optimizers.ga import GASettings as GASettings
from .optimizers.ga import GAState as GAState
from .optimizers.ga import ga as ga
from .optimizers.ga import ga_init as ga_init
from .optimizers.ga import ga_params as ga_params
from .optimizers.ga import ga_result as ga_result
from .optimizers.ga import ga_settings as ga_settings
from .optimizers.ga import ga_step as ga_step
from .optimizers.options import SETTINGS as SETTINGS
from .optimizers.pso import pso as pso
from .optimizers.registry import OPTIMIZERS as OPTIMIZERS
from .optimizers.registry import get_optimizer as get_optimizer
from .optimizers.result import PlanResult as PlanResult
from .optimizers.spso import spso as spso
from .optimizers.swarm import SWARM as SWARM
from .optimizers.swarm import SwarmParams as SwarmParams
from .optimizers.swarm import SwarmSettings as SwarmSettings
from .optimizers.swarm import SwarmState as SwarmState
from .optimizers.swarm import inertia_weight as inertia_weight
from .optimizers.swarm import swarm_init as swarm_init
from .optimizers.swarm import swarm_result as swarm_result
from .optimizers.swarm import swarm_step as swarm_step
from .optimizers.swarm_plan import swarm_params as swarm_params
from .optimizers.swarm_plan import swarm_settings as swarm_settings
from .problem.checks import checkify_scenario as checkify_scenario
from .problem.checks import validate_scenario as validate_scenario
from .problem.cost import cost_terms as cost_terms
from .problem.cost import path_cost as path_cost
from .problem.cost import spherical_path_cost as spherical_path_cost
from .problem.cost import weighted_cost as weighted_cost
from .problem.paths import SearchBox as SearchBox
from .problem.paths import cartesian_search_box as cartesian_search_box
from .problem.paths import decode_spherical as decode_spherical
from .problem.paths import spherical_search_box as spherical_search_box
from .problem.scenario import WEIGHT_CASES as WEIGHT_CASES
from .problem.scenario import Scenario as Scenario
from .problem.scenario import make_scenario as make_scenario
from .problem.scenario import paper_scenario as paper_scenario
from .problem.terrain import Terrain as Terrain
from .problem.terrain import christmas_terrain as christmas_terrain
from .problem.terrain import load_geotiff as load_geotiff
from .problem.terrain import open_terrain as open_terrain
from .problem.terrain import synthetic_terrain as synthetic_terrain
from .problem.terrain import terrain_from_array as terrain_from_array
from .suite.instances import stack_instances as stack_instances
from .suite.instances import suite_instances as suite_instances
from .suite.leaderboard import run_leaderboard as run_leaderboard

__version__ = "0.1.0"

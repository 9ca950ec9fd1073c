"""spso_jax: spherical-vector particle swarm UAV path planning in JAX."""

import sys as _sys

_INSTALL_COMMAND = 'python -m pip install -e ".[test]"'


def _require_installed() -> None:
    """``python -m spso_jax`` in a checkout that is not installed: one line saying what to run, exit 2."""
    import importlib.metadata
    import importlib.util

    missing = [name for name in ("jax", "hydra", "omegaconf", "tifffile", "matplotlib")
               if importlib.util.find_spec(name) is None]
    try:
        importlib.metadata.distribution("spso_jax")
    except importlib.metadata.PackageNotFoundError:
        missing.insert(0, "spso_jax")
    if missing:
        print(f"spso-jax: error: not installed ({', '.join(missing)} missing): run {_INSTALL_COMMAND} in the "
              f"checkout first", file=_sys.stderr)
        raise SystemExit(2)


if _sys.argv[:1] == ["-m"]:  # python -m spso_jax[.report]: the package is being located, not yet imported
    _require_installed()

from .cost import cost_terms as cost_terms
from .cost import path_cost as path_cost
from .cost import spherical_path_cost as spherical_path_cost
from .cost import weighted_cost as weighted_cost
from .dynamic import DynamicResult as DynamicResult
from .dynamic import plan_dynamic as plan_dynamic
from .ga import GAParams as GAParams
from .ga import GASettings as GASettings
from .ga import GAState as GAState
from .ga import ga as ga
from .ga import ga_init as ga_init
from .ga import ga_params as ga_params
from .ga import ga_result as ga_result
from .ga import ga_run as ga_run
from .ga import ga_settings as ga_settings
from .ga import ga_step as ga_step
from .ga import known_genome as known_genome
from .motion import drift_threats as drift_threats
from .motion import move_threats as move_threats
from .optimizers import OPTIMIZERS as OPTIMIZERS
from .optimizers import get_optimizer as get_optimizer
from .paths import SearchBox as SearchBox
from .paths import cartesian_search_box as cartesian_search_box
from .paths import decode_spherical as decode_spherical
from .paths import spherical_search_box as spherical_search_box
from .pso import pso as pso
from .plan_result import PlanResult as PlanResult
from .scenario import WEIGHT_CASES as WEIGHT_CASES
from .scenario import Scenario as Scenario
from .scenario import make_scenario as make_scenario
from .scenario import paper_scenario as paper_scenario
from .scenario_checks import checkify_scenario as checkify_scenario
from .scenario_checks import validate_scenario as validate_scenario
from .spso import spso as spso
from .swarm import SwarmParams as SwarmParams
from .swarm import SwarmSettings as SwarmSettings
from .swarm import SwarmState as SwarmState
from .swarm import inertia_weight as inertia_weight
from .swarm import known_particle as known_particle
from .swarm import swarm_init as swarm_init
from .swarm import swarm_result as swarm_result
from .swarm import swarm_step as swarm_step
from .swarm_plan import swarm_params as swarm_params
from .swarm_plan import swarm_run as swarm_run
from .swarm_plan import swarm_settings as swarm_settings
from .study import run_flights as run_flights
from .study import run_plans as run_plans
from .study import run_study as run_study
from .terrain import Terrain as Terrain
from .terrain import christmas_terrain as christmas_terrain
from .terrain import load_geotiff as load_geotiff
from .terrain import open_terrain as open_terrain
from .terrain import synthetic_terrain as synthetic_terrain
from .terrain import terrain_from_array as terrain_from_array

__version__ = "0.1.0"

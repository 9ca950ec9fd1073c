"""The optimiser registry: every planner by name, with one signature."""

from __future__ import annotations

from .ga import ga
from .pso import pso
from .spso import spso

# Each entry is called as OPTIMIZERS[name](key, scenario, *, n_nodes, population, iterations,
# **settings) and returns a PlanResult; the same population and iterations give the same budget.
OPTIMIZERS = {"spso": spso, "pso": pso, "ga": ga}

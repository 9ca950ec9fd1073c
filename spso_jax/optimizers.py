"""The optimiser registry: every planner by name, with one signature."""

from __future__ import annotations

import importlib.util

from .ga import ga
from .pso import pso
from .spso import spso

# Each entry is called as OPTIMIZERS[name](key, scenario, *, n_nodes, population, iterations,
# **settings) and returns a PlanResult; the same population and iterations give the same budget.
OPTIMIZERS = {"spso": spso, "pso": pso, "ga": ga}
# The seed paper's three, which its experiment compares.
PAPER_OPTIMIZERS = ("spso", "pso", "ga")

if importlib.util.find_spec("evosax") is not None:  # the optional extra: any evosax strategy as a planner
    from .evosax_planner import evosax_plan

    OPTIMIZERS["evosax"] = evosax_plan

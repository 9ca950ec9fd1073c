"""The optimiser registry: every planner by name, with one signature."""

from __future__ import annotations

import importlib.util
import inspect
from collections.abc import Callable
from typing import Protocol

import jax

from ..problem.scenario import Scenario
from ..validation import check_choice
from .ga import ga
from .options import SETTINGS
from .pso import pso
from .result import PlanResult
from .spso import spso
from .spso_plus import spso_plus


class Optimizer(Protocol):
    """What every entry of :data:`OPTIMIZERS` is: a planner of one path, checked eagerly, jittable.

    The same ``population`` and ``iterations`` give the same budget, P x (T + 1) evaluations
    (initial redraws counted on top). Each optimiser's other settings are keywords whose defaults
    and ranges are defined once, in :data:`~spso_jax.optimizers.options.SETTINGS` (the Hydra
    configs under ``configs/algorithm/`` are generated from them).
    """

    def __call__(
        self,
        key: jax.Array,
        scenario: Scenario,
        *,
        n_nodes: int = ...,
        population: int = ...,
        iterations: int = ...,
        warm_start: jax.Array | None = ...,
        **settings,
    ) -> PlanResult: ...


OPTIMIZERS: dict[str, Optimizer] = {"spso": spso, "pso": pso, "ga": ga, "spso_plus": spso_plus}
# The seed paper's three, which its experiment compares.
PAPER_OPTIMIZERS = ("spso", "pso", "ga")

# the optional extra: any evosax strategy as a planner
if importlib.util.find_spec("evosax") is not None:
    from .evosax_planner import evosax_plan

    OPTIMIZERS["evosax"] = evosax_plan


def get_optimizer(name: str) -> Optimizer:
    """The optimiser registered as ``name``.

    Raises:
      ValueError: no such optimiser ("optimizer must be one of ..."), or ``"evosax"`` without
        evosax installed (naming the extra to install).
    """
    if name == "evosax" and name not in OPTIMIZERS:
        raise ValueError('optimizer "evosax" needs evosax: python -m pip install -e ".[evosax]"')
    check_choice("optimizer", name, OPTIMIZERS)
    return OPTIMIZERS[name]


def takes_setting(optimizer: Callable, name: str) -> bool:
    """Whether ``optimizer`` (a registered optimiser, a wrapper of one made with
    ``functools.wraps``, or any callable) takes the setting ``name``."""
    for registered, function in OPTIMIZERS.items():
        if optimizer is function and registered in SETTINGS:  # a custom planner has no table
            return name in SETTINGS[registered]
    wrapped = getattr(optimizer, "__wrapped__", None)
    if wrapped is not None:
        return takes_setting(wrapped, name)
    return name in inspect.signature(optimizer).parameters

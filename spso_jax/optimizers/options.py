"""Each optimiser's settings, defaults and allowed ranges, defined once.

The Python API, the checks, the Hydra configs and the docs all read these definitions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..problem.paths import AZIMUTH_WINDOWS
from ..validation import check_choice, check_int, check_range


@dataclass(frozen=True)
class Setting:
    """One setting: its default, what it means and the values it may take.

    Attributes:
      default: the value used when the setting is not given (None: see ``doc``).
      doc: what the setting is, with its unit.
      low, high: the allowed closed range of a number (``low_open``: ``low`` excluded).
      integer: the value must be an integer >= ``low``.
      choices: the allowed values of a string setting.
      nullable: None is allowed (it stands for what ``doc`` says).
    """

    default: Any
    doc: str
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    integer: bool = False
    choices: tuple[str, ...] | None = None
    nullable: bool = False

    def check(self, name: str, value) -> None:
        """Checks ``value`` against this setting.

        Raises:
          ValueError: ``value`` is not allowed; the message names ``name`` and the allowed range.
        """
        if value is None and self.nullable:
            return
        if self.choices is not None:
            check_choice(name, value, self.choices)
        elif self.integer:
            check_int(name, value, int(self.low))
        elif isinstance(self.default, str):
            if not isinstance(value, str):
                raise ValueError(f"{name} must be a name, got {value!r}")
        elif isinstance(value, str):
            raise ValueError(f"{name} must be a number, got {value!r}")
        else:
            check_range(name, value, self.low, self.high, low_open=self.low_open)

    @property
    def allowed(self) -> str:
        """The allowed values in words.

        For example ``"(0, 1]"``, ``"integer >= 1"`` or ``"bearing, reference"``.
        """
        if self.choices is not None:
            text = ", ".join(self.choices)
        elif isinstance(self.default, str):
            text = "a name"
        elif self.integer:
            text = f"integer >= {self.low:g}"
        else:
            text = f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}]"
        return f"{text}, or null" if self.nullable else text


# The budget every optimiser shares: N free nodes, P members, T iterations (GA: generations).
PLAN_SIZES: dict[str, Setting] = {
    "n_nodes": Setting(10, "free nodes N of a path, start and goal excluded", low=1, integer=True),
    "population": Setting(500, "particles (GA: genomes) P", low=2, integer=True),
    "iterations": Setting(200, "iterations (GA: generations) T", low=1, integer=True),
}
N_NODES = PLAN_SIZES["n_nodes"].default
POPULATION = PLAN_SIZES["population"].default
ITERATIONS = PLAN_SIZES["iterations"].default

# The cost kernels an optimiser's members can be costed by (spso_jax.problem.cost and
# spso_jax.problem.compact_cost): the same costs within float32 rounding.
COST_KERNELS = ("unrolled", "compact")
_KERNEL: dict[str, Setting] = {
    "cost_kernel": Setting(
        "unrolled",
        "the members' cost kernel: unrolled (fast to run) or compact (about half the "
        "compile time, slower to run; for small studies)",
        choices=COST_KERNELS,
    ),
}
_SWARM: dict[str, Setting] = {
    "inertia": Setting(1.0, "inertia weight w of iteration 0", low=0.0),
    "inertia_damping": Setting(
        0.98, "factor applied to w each iteration", low=0.0, high=1.0, low_open=True
    ),
    "cognitive": Setting(1.5, "c1, the pull towards a particle's own best", low=0.0),
    "social": Setting(1.5, "c2, the pull towards the swarm's best", low=0.0),
    "velocity_fraction": Setting(
        0.5,
        "velocity limit as a fraction of each variable's search-box width",
        low=0.0,
        high=1.0,
        low_open=True,
    ),
    "max_init_draws": Setting(
        20,
        "bound on the draws of the initial swarm while it is wholly infeasible",
        low=1,
        integer=True,
    ),
    "update_groups": Setting(
        None,
        "groups moved one after another, the global best updated after each; a divisor of P "
        "(1: synchronous, P: particle by particle); null: groups of about 50",
        low=1,
        integer=True,
        nullable=True,
    ),
}
_BOX: dict[str, Setting] = {
    "angle_range": Setting(
        math.pi / 4,
        "half-width of the elevation and azimuth windows, radians",
        low=0.0,
        high=math.pi / 2,
        low_open=True,
    ),
    "azimuth_range": Setting(
        None,
        "half-width of the azimuth window alone, radians; null: angle_range",
        low=0.0,
        high=math.pi,
        low_open=True,
        nullable=True,
    ),
    "step_floor": Setting(
        0.0,
        "smallest step r as a fraction of the even spacing |start - goal| / N (0: the "
        "reference's box)",
        low=0.0,
        high=2.0,
    ),
}

SETTINGS: dict[str, dict[str, Setting]] = {
    "spso": {
        **_SWARM,
        "angle_range": _BOX["angle_range"],
        "azimuth_window": Setting(
            "bearing",
            "centre of the azimuth window: the goal's bearing, or the reference program's "
            "atan2(dy, dx)",
            choices=AZIMUTH_WINDOWS,
        ),
        "polish_steps": Setting(
            0, "Adam steps on the best particle after the swarm (0: none)", low=0, integer=True
        ),
        "polish_learning_rate": Setting(
            1e-3,
            "the polish's Adam step size, in units of each variable's search-box width",
            low=0.0,
            high=1.0,
            low_open=True,
        ),
        "step_floor": _BOX["step_floor"],
        "azimuth_range": _BOX["azimuth_range"],
        "risk_nodes": Setting(
            0,
            "next way-points whose motion risk the search adds to the cost: the expected depth "
            "in a danger band once the threats have moved (0: none)",
            low=0,
            integer=True,
        ),
        "motion_risk": Setting(
            2.0, "the motion risk's weight, in units of the threat weight b2", low=0.0
        ),
        "threat_reach": Setting(
            None,
            "how far a threat may move at each way-point, grid units; null: a dynamic flight's "
            "motion radius (a static plan: no motion risk)",
            low=0.0,
            nullable=True,
        ),
        **_KERNEL,
    },
    "pso": {**_SWARM, **_KERNEL},
    "ga": {
        "tournament_size": Setting(
            2, "entrants of each tournament (at most the population)", low=1, integer=True
        ),
        "crossover_rate": Setting(
            0.9, "probability that a pair of parents is crossed (SBX)", low=0.0, high=1.0
        ),
        "crossover_eta": Setting(
            15.0, "SBX distribution index (larger: children nearer their parents)", low=0.0
        ),
        "mutation_rate": Setting(
            None,
            "probability that a variable mutates (polynomial mutation); null: 1 / (3 N)",
            low=0.0,
            high=1.0,
            nullable=True,
        ),
        "mutation_eta": Setting(20.0, "polynomial mutation's distribution index", low=0.0),
        "elites": Setting(
            2,
            "best genomes kept into the next generation (below the population)",
            low=0,
            integer=True,
        ),
        "max_init_draws": Setting(
            20,
            "bound on the draws of the initial population while it is wholly infeasible",
            low=1,
            integer=True,
        ),
        **_KERNEL,
    },
    "evosax": {
        "strategy": Setting(
            "CMA_ES", "a strategy of evosax.algorithms (CMA_ES, SNES, DifferentialEvolution, ...)"
        ),
        "std_init": Setting(
            0.25,
            "initial standard deviation of a distribution-based strategy, in units of the box",
            low=0.0,
            low_open=True,
        ),
        **_BOX,
        **_KERNEL,
    },
}
SETTINGS["spso_plus"] = {
    **SETTINGS["spso"],
    "first_window": Setting(
        0.3,
        "half-width of both angle windows of a first search of T // 2 iterations, whose best "
        "path warm-starts a second at the usual windows, radians; null: one search",
        low=0.0,
        high=math.pi / 2,
        low_open=True,
        nullable=True,
    ),
    "first_window_step": Setting(
        0.0,
        "radians added to both of the first search's windows while a draw of P paths in them "
        "has no feasible one, up to the usual windows (each draw P evaluations); 0: one window",
        low=0.0,
    ),
    "second_search": Setting(
        "seeded",
        "after a first search: seeded (its best path one of the second search's particles) or "
        "fresh (the second search starts afresh and the cheaper plan of the two is kept)",
        choices=("seeded", "fresh"),
    ),
    "swarms": Setting(
        1, "independent swarms sharing the population, the best plan kept", low=1, integer=True
    ),
    "refine_generations": Setting(
        0,
        "generations of an evosax strategy refining the searches' best path, taken from the "
        "last search's iterations (0: none; needs evosax)",
        low=0,
        integer=True,
    ),
    "refine_strategy": Setting(
        "Sep_CMA_ES",
        "the refinement's distribution-based evosax strategy (Sep_CMA_ES, SNES, ...; CMA_ES's "
        "eigendecomposition can hang where two CPU devices run it at once)",
    ),
    "refine_std": Setting(
        0.02,
        "the refinement's initial standard deviation, in units of the box",
        low=0.0,
        high=1.0,
        low_open=True,
    ),
    "danger_margin": Setting(
        0.0,
        "grid units added to the danger band S while searching, so that plans keep clear of "
        "where the threats may move; the plan's cost is taken at the true S",
        low=0.0,
    ),
}


def defaults(optimizer: str) -> dict[str, Any]:
    """``{setting: default}`` of ``optimizer`` (a key of :data:`SETTINGS`)."""
    return {name: setting.default for name, setting in SETTINGS[optimizer].items()}


def resolve(optimizer: str, given: dict[str, Any]) -> dict[str, Any]:
    """``optimizer``'s settings: the defaults, replaced by the ``given`` ones, each checked.

    Raises:
      ValueError: a setting ``optimizer`` does not have (naming the valid ones), or a value out
        of its range (naming the setting and the range).
    """
    table = SETTINGS[optimizer]
    unknown = sorted(set(given) - set(table))
    if unknown:
        raise ValueError(
            f"{', '.join(unknown)} is not a setting of {optimizer}; valid: {', '.join(table)}"
        )
    settings = {**defaults(optimizer), **given}
    for name, value in given.items():
        table[name].check(name, value)
    return settings


def check_setting(optimizer: str, name: str, value) -> None:
    """Checks one setting of ``optimizer`` against its range (a ``ValueError`` names both)."""
    SETTINGS[optimizer][name].check(name, value)

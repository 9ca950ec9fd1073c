"""Any evosax 0.3 strategy planning SPSO's spherical steps, with SPSO's box, cost and budget."""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from ..problem.checks import validate_scenario
from ..problem.compact_cost import compact_cost_terms, compact_ranked_costs
from ..problem.cost import ranked_spherical_costs
from ..problem.paths import SearchBox, decode_spherical, spherical_search_box, steps_in_box
from ..problem.scenario import Scenario
from ..validation import check_choice, check_plan_sizes
from .driver import Algorithm, checked_warm_start, run_algorithm
from .options import ITERATIONS, N_NODES, POPULATION, check_setting, resolve
from .population import finite_or_inf, warm_start_member
from .result import PlanResult

# An infeasible path's fitness: this offset plus its rank (ranked_path_cost: +inf would break
# evosax's fitness shaping, and a constant would leave a strategy whose candidates are all
# infeasible no direction).
INFEASIBLE_FITNESS = 1e7


def strategy_names() -> tuple[str, ...]:
    """The strategies of the installed evosax (``evosax.algorithms``).

    Returns:
      Their names, sorted, e.g. CMA_ES, DifferentialEvolution, PSO.

    Raises:
      ImportError: evosax is not installed (``pip install -e ".[evosax]"``).
    """
    from evosax.algorithms import algorithms

    return tuple(sorted(algorithms))


class EvosaxParams(NamedTuple):
    """The planner's numeric coefficients, traced leaves.

    Attributes:
      angle_range, azimuth_range, step_floor: () the box's windows (radians) and step floor, as
        for :func:`~spso_jax.spso`.
      std_init: () initial standard deviation of a distribution-based strategy, in cube units.
      strategy_index: () int32, which of the settings' strategies plans (0 for one strategy).
    """

    angle_range: jax.Array
    azimuth_range: jax.Array
    step_floor: jax.Array
    std_init: jax.Array
    strategy_index: jax.Array


class EvosaxSettings(NamedTuple):
    """The planner's static settings: the strategies' names (keys of ``evosax.algorithms``; one
    program for all of them, ``EvosaxParams.strategy_index`` picking the one that plans), N, P
    and T (the state holds a key for each of the T generations), and the cost kernel
    (``"unrolled"`` or ``"compact"``)."""

    strategies: tuple[str, ...]
    n_nodes: int
    population: int
    iterations: int
    cost_kernel: str = "unrolled"


class EvosaxState(NamedTuple):
    """An evosax strategy's run between two generations.

    Attributes:
      strategy_state: a tuple of each of the settings' strategies' own state (only the planning
        one's changes); strategy_params: a tuple of their parameters.
      best_unit: (N x 3,) the best candidate so far, in the unit cube; best_cost: () its cost.
      keys: (T,) the generations' keys; generation: () int32, generations done.
      box: the (N, 3) spherical search box the cube maps onto.
    """

    strategy_state: Any
    strategy_params: Any
    best_unit: jax.Array
    best_cost: jax.Array
    keys: jax.Array
    generation: jax.Array
    box: SearchBox


def evosax_plan(
    key: jax.Array,
    scenario: Scenario,
    *,
    n_nodes: int = N_NODES,
    population: int = POPULATION,
    iterations: int = ITERATIONS,
    warm_start: jax.Array | None = None,
    **settings,
) -> PlanResult:
    """Plans a path with an evosax strategy searching SPSO's spherical steps.

    The strategy searches the unit cube [0, 1]^(N x 3), mapped affinely onto the box
    :func:`~spso_jax.spherical_search_box` gives SPSO for the same settings; its candidates are
    clamped into the cube before they are costed with :func:`~spso_jax.path_cost`. An infeasible
    path is told to the strategy as :data:`INFEASIBLE_FITNESS` plus its rank (its cost with each
    collision and node below ground a finite penalty that grows with its depth,
    :func:`~spso_jax.problem.cost.ranked_path_cost`, from the same pass of the kernel), so that
    all-infeasible candidates still rank. The budget is SPSO's for the same population and
    iterations, P x (T + 1) evaluations: P uniform draws, then T generations of P. A
    population-based strategy (DE, PSO, GA) starts from the draws; a distribution-based one
    (CMA-ES, SNES, ...) starts at the best draw (the cube's centre if none is feasible).

    Args:
      key: PRNG key.
      scenario: the problem.
      n_nodes, population, iterations: N, P and T, static.
      warm_start: (N + 2, 3) a known path, or None: it is draw 0, and the result is never worse
        than the path.
      settings: any of the planner's settings (:data:`spso_jax.optimizers.options.SETTINGS`
        ``["evosax"]``): ``strategy`` (a name of :func:`strategy_names`, static),
        ``std_init``, ``cost_kernel`` (static), and the box's ``angle_range``,
        ``azimuth_range``, ``step_floor`` as for :func:`~spso_jax.spso`.

    Returns:
      A :class:`~spso_jax.PlanResult`; ``history`` is the best cost after each of the T generations.

    Raises:
      ValueError: a setting out of range, or a strategy evosax does not have.
      ImportError: evosax is not installed.
    """
    options = resolve("evosax", settings)
    options["strategy"] = (options["strategy"],)
    return _checked_plan(key, scenario, options, (n_nodes, population, iterations), warm_start)


def evosax_plan_any(
    key: jax.Array,
    scenario: Scenario,
    *,
    strategies: tuple[str, ...],
    strategy_index: jax.Array,
    n_nodes: int = N_NODES,
    population: int = POPULATION,
    iterations: int = ITERATIONS,
    warm_start: jax.Array | None = None,
    **settings,
) -> PlanResult:
    """:func:`evosax_plan` with ``strategies[strategy_index]``, one program for all of them.

    The index is traced: every strategy's ask and tell are in the program, as conditionals, and
    the candidates' cost is one call between them, so one compile serves every strategy (a
    leaderboard's ``one_evosax_program``). The plan is that strategy's :func:`evosax_plan`, with
    the same draws, within float rounding (the same operations, compiled in another program).

    Args:
      strategies: names of :func:`strategy_names`, static.
      strategy_index: () int, which of them plans (traced; out of range: clamped).
      key, scenario, n_nodes, population, iterations, warm_start, settings: as for
        :func:`evosax_plan` (``strategy`` is not among the settings).

    Raises:
      ValueError: a setting out of range, or a strategy evosax does not have.
    """
    if "strategy" in settings:
        raise ValueError("strategy is chosen by strategy_index among strategies")
    options = resolve("evosax", settings)
    options["strategy"] = tuple(strategies)
    sizes = (n_nodes, population, iterations)
    return _checked_plan(key, scenario, options, sizes, warm_start, strategy_index)


def _checked_plan(key, scenario, options, sizes, warm_start, strategy_index=0) -> PlanResult:
    """Checks the settings (``strategy``: a tuple of names) and sizes (N, P, T), then plans
    (:func:`evosax_plan`)."""
    n_nodes, population, iterations = sizes
    check_plan_sizes(n_nodes, population, iterations, 1)
    if options["azimuth_range"] is None:
        options["azimuth_range"] = options["angle_range"]
    validate_scenario(scenario)
    strategies = options["strategy"]
    for name in strategies:  # last: it imports evosax
        check_choice("strategy", name, strategy_names())
    dtype = jnp.result_type(float)
    params = EvosaxParams(
        *(jnp.asarray(options[name], dtype) for name in EvosaxParams._fields[:-1]),
        jnp.asarray(strategy_index, jnp.int32),
    )
    check_setting("evosax", "cost_kernel", options["cost_kernel"])
    static = EvosaxSettings(
        strategies, int(n_nodes), int(population), int(iterations), options["cost_kernel"]
    )
    return _evosax_plan(
        key,
        scenario,
        params,
        static,
        iterations=int(iterations),
        warm_start=checked_warm_start(warm_start, n_nodes),
    )


@functools.partial(jax.jit, static_argnames=("settings", "iterations"))
def _evosax_plan(key, scenario, params, settings, *, iterations, warm_start):
    with jax.numpy_rank_promotion("allow"):  # evosax's own arithmetic broadcasts implicitly
        return run_algorithm(
            EVOSAX,
            key,
            scenario,
            params,
            settings,
            iterations=iterations,
            warm_start=warm_start,
        )


def _strategies(settings: EvosaxSettings) -> tuple:
    """The evosax strategy objects of ``settings``, one per name (static: built again wherever
    they are needed); xNES and DifferentialEvolution with the steps of
    :mod:`~spso_jax.optimizers.evosax_steps`."""
    from evosax.algorithms import algorithms

    from .evosax_steps import STEPS

    solution = jnp.zeros(settings.n_nodes * 3, jnp.result_type(float))
    return tuple(
        STEPS.get(name, algorithms[name])(population_size=settings.population, solution=solution)
        for name in settings.strategies
    )


def _switch(index: jax.Array, branches: list, *operands):
    """``branches[index](*operands)``: a conditional on the traced, unbatched index; one branch
    is called as it is."""
    if len(branches) == 1:
        return branches[0](*operands)
    return jax.lax.switch(index, branches, *operands)


def _box(scenario: Scenario, params: EvosaxParams, settings: EvosaxSettings) -> SearchBox:
    return spherical_search_box(
        scenario,
        settings.n_nodes,
        angle_range=params.angle_range,
        step_floor=params.step_floor,
        azimuth_range=params.azimuth_range,
    )


def cube_steps(unit: jax.Array, box: SearchBox) -> jax.Array:
    """(..., N x 3) points of the unit cube as (..., N, 3) spherical steps in the box."""
    lower, width = box.lower.reshape(-1), (box.upper - box.lower).reshape(-1)
    dims = lower.size
    lead = (1,) * (unit.ndim - 1)
    return (
        lower.reshape(lead + (dims,)) + jnp.clip(unit, 0.0, 1.0) * width.reshape(lead + (dims,))
    ).reshape(unit.shape[:-1] + box.lower.shape)


def cube_costs(
    units: jax.Array, box: SearchBox, scenario: Scenario, cost_kernel: str = "unrolled"
) -> tuple[jax.Array, jax.Array]:
    """(P, N x 3) candidates -> (P,) costs, +inf where infeasible, and (P,) what the strategy
    ranks: the cost, or the offset rank where it is infeasible; by the ``cost_kernel``'s ranked
    cost (``"unrolled"`` or ``"compact"``, static)."""
    steps = cube_steps(units, box)
    if cost_kernel == "compact":
        cost, rank = compact_ranked_costs(decode_spherical(steps, scenario), scenario)
    else:
        cost, rank = ranked_spherical_costs(steps, scenario)
    fitness = jnp.where(
        jnp.isfinite(cost), cost, INFEASIBLE_FITNESS + jnp.minimum(rank, INFEASIBLE_FITNESS)
    )
    return finite_or_inf(cost), fitness


def keep_best(best, units, cost):
    """The better of ``best`` ((N x 3,) unit, () cost) and the cheapest of (P, N x 3) ``units``."""
    index = jnp.argmin(cost)
    better = cost[index] < best[1]
    return jnp.where(better, units[index], best[0]), jnp.where(better, cost[index], best[1])


def evosax_init(
    key: jax.Array,
    scenario: Scenario,
    params: EvosaxParams,
    settings: EvosaxSettings,
    *,
    warm_start: jax.Array | None = None,
) -> EvosaxState:
    """P uniform draws in the cube (a warm start as draw 0), costed, and the strategy started.

    A population-based strategy starts from the draws; a distribution-based one at the best draw
    (the cube's centre if none is feasible), with ``params.std_init``.
    """
    from evosax.algorithms.distribution_based.base import DistributionBasedAlgorithm

    algorithms = _strategies(settings)
    box = _box(scenario, params, settings)
    lower, width = box.lower.reshape(-1), (box.upper - box.lower).reshape(-1)
    dims = lower.size
    first_member = None
    if warm_start is not None:

        def into_cube(path, box):
            unit = (steps_in_box(path, box).reshape(-1) - lower) / jnp.where(width > 0, width, 1.0)
            return jnp.clip(unit, 0.0, 1.0)

        first_member = warm_start_member(warm_start, scenario, box, into_cube)
    init_key, loop_key = jax.random.split(key)
    best = (jnp.full((dims,), 0.5, lower.dtype), jnp.asarray(jnp.inf, lower.dtype))
    draw_key, init_key = jax.random.split(init_key)
    units = jax.random.uniform(draw_key, (settings.population, dims), lower.dtype)
    if first_member is not None:
        units = units.at[0].set(jnp.where(first_member[1], first_member[0], units[0]))
    first, fitness = cube_costs(units, box, scenario, settings.cost_kernel)
    best = keep_best(best, units, first)
    states, strategy_params = [], []
    for algorithm in algorithms:  # each started: only the planning one's state changes later
        own_params = algorithm.default_params
        if isinstance(algorithm, DistributionBasedAlgorithm):
            if hasattr(own_params, "std_init"):
                own_params = own_params.replace(std_init=params.std_init)
            states.append(algorithm.init(init_key, best[0], own_params))
        else:
            states.append(algorithm.init(init_key, units, fitness, own_params))
        strategy_params.append(own_params)
    return EvosaxState(
        tuple(states),
        tuple(strategy_params),
        *best,
        jax.random.split(loop_key, settings.iterations),
        jnp.int32(0),
        box,
    )


def evosax_step(
    state: EvosaxState, scenario: Scenario, params: EvosaxParams, settings: EvosaxSettings
) -> EvosaxState:
    """One generation: ask P candidates, clamp them into the cube, cost them, tell the strategy.

    With several strategies the ask and the tell are conditionals on ``params.strategy_index``
    and the cost between them is one call: the program holds one cost kernel for all of them.
    """
    algorithms = _strategies(settings)
    ask_key, tell_key = jax.random.split(state.keys[state.generation])

    def replaced(states, index, own):
        return states[:index] + (own,) + states[index + 1 :]

    def ask(index, states):
        units, own = algorithms[index].ask(ask_key, states[index], state.strategy_params[index])
        return units, replaced(states, index, own)

    def tell(index, states, units, fitness):
        own, _ = algorithms[index].tell(
            tell_key, units, fitness, states[index], state.strategy_params[index]
        )
        return replaced(states, index, own)

    count = len(algorithms)
    asks = [functools.partial(ask, index) for index in range(count)]
    units, strategy_state = _switch(params.strategy_index, asks, state.strategy_state)
    units = jnp.clip(units, 0.0, 1.0)
    cost, fitness = cube_costs(units, state.box, scenario, settings.cost_kernel)
    tells = [functools.partial(tell, index) for index in range(count)]
    strategy_state = _switch(params.strategy_index, tells, strategy_state, units, fitness)
    best_unit, best_cost = keep_best((state.best_unit, state.best_cost), units, cost)
    return state._replace(
        strategy_state=strategy_state,
        best_unit=best_unit,
        best_cost=best_cost,
        generation=state.generation + 1,
    )


def evosax_result(
    state: EvosaxState,
    scenario: Scenario,
    params: EvosaxParams,
    settings: EvosaxSettings,
    history: jax.Array,
) -> PlanResult:
    """The best candidate as a :class:`~spso_jax.PlanResult` (P x (T + 1) evaluations)."""
    del params
    omega = cube_steps(state.best_unit, state.box)
    points = decode_spherical(omega, scenario)
    return PlanResult(
        best_omega=omega,
        best_points=points,
        best_cost=state.best_cost,
        best_terms=compact_cost_terms(points, scenario),
        history=history,
        evaluations=(settings.population * (state.generation + 1)).astype(jnp.int32),
    )


def _best_cost(state: EvosaxState) -> jax.Array:
    return state.best_cost


# An evosax strategy for the generic driver (spso_jax.optimizers.driver.run_algorithm)
EVOSAX = Algorithm(evosax_init, evosax_step, evosax_result, _best_cost)

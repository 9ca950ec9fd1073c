"""GA: a real-coded genetic algorithm on the free nodes' Cartesian coordinates (baseline)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..problem.checks import validate_scenario
from ..problem.compact_cost import compact_cost_terms
from ..problem.layout import CARTESIAN_COSTS
from ..problem.paths import (
    SearchBox,
    cartesian_search_box,
    encode_spherical,
    nodes_in_box,
    with_endpoints,
)
from ..problem.scenario import Scenario
from ..validation import check_int, check_plan_sizes
from .driver import Algorithm, checked_warm_start, run_algorithm
from .ga_operators import GA_STREAMS, elites_and_worst, polynomial_mutation, sbx
from .options import ITERATIONS, N_NODES, POPULATION, SETTINGS, check_setting, resolve
from .population import (
    Rows,
    by_kind,
    finite_or_inf,
    hashed_uniform,
    initial_population,
    stream_seed,
    uniforms_by_kind,
    warm_start_member,
)
from .result import PlanResult

_GA = SETTINGS["ga"]


class GAParams(NamedTuple):
    """The GA's numeric coefficients, all traced leaves: a vmap over any of them compiles once.

    Attributes:
      crossover_rate: () probability that a pair of parents is crossed, in [0, 1].
      crossover_eta: () SBX distribution index, >= 0 (larger: children nearer their parents).
      mutation_rate: () probability that a variable mutates, in [0, 1].
      mutation_eta: () polynomial mutation's distribution index, >= 0.
    """

    crossover_rate: jax.Array
    crossover_eta: jax.Array
    mutation_rate: jax.Array
    mutation_eta: jax.Array


class GASettings(NamedTuple):
    """The GA's static settings (hashable; jit's static argument).

    Attributes:
      n_nodes: N free nodes.
      population: P genomes.
      tournament_size: entrants of each tournament, in [1, P].
      elites: the best genomes kept into the next generation, in [0, P - 1].
      max_init_draws: bound on the initial draws while every genome is infeasible.
      cost_kernel: ``"unrolled"`` or ``"compact"`` (the swarms' kernels).
    """

    n_nodes: int
    population: int
    tournament_size: int = 2
    elites: int = 2
    max_init_draws: int = 20
    cost_kernel: str = "unrolled"


class GAState(NamedTuple):
    """A GA between two generations. The children of the last step are evaluated but have not yet
    survived: the next :func:`ga_step` (or :func:`ga_result`) lets them, so ``best_cost`` lags them
    by one generation (used in the step that computes them, their costs would have XLA copy the
    cost kernel's tail into every operator's loop).

    Genomes are stored by variable kind (x, y, z), each an (N, P) array with the genomes last,
    so that the operators run along the population in XLA's SIMD loops.

    Attributes:
      genomes: 3 x (N, P) the surviving population; costs: (P,) its costs.
      children: 3 x (N, P) the evaluated children; child_costs: (P,) their costs.
      best_genome: (N, 3) the best genome that has survived; best_cost: () its cost.
      draws: the next generation's uniforms by stream (drawn one generation ahead, see ``_draws``).
      box: the (N, 3) search box.
      seed: (2,) uint32 counter-hash seed of the draws.
      generation: () int32, the generation whose children are pending (1 after :func:`ga_init`).
      evaluations: () int32, cost evaluations so far, initial draws included.
    """

    genomes: Rows
    costs: jax.Array
    children: Rows
    child_costs: jax.Array
    best_genome: jax.Array
    best_cost: jax.Array
    draws: tuple
    box: SearchBox
    seed: jax.Array
    generation: jax.Array
    evaluations: jax.Array


def ga_params(
    *,
    crossover_rate: float = _GA["crossover_rate"].default,
    crossover_eta: float = _GA["crossover_eta"].default,
    mutation_rate: float,
    mutation_eta: float = _GA["mutation_eta"].default,
) -> GAParams:
    """Checked :class:`GAParams`, float leaves of the default dtype.

    ``mutation_rate`` has no default here: :func:`ga` uses 1 / (3 N).

    Raises:
      ValueError: a coefficient out of range, naming it and the allowed range.
    """
    check_setting("ga", "crossover_rate", crossover_rate)
    if mutation_rate is None:
        raise ValueError("mutation_rate must be a number in [0, 1], got None")
    check_setting("ga", "mutation_rate", mutation_rate)
    check_setting("ga", "crossover_eta", crossover_eta)
    check_setting("ga", "mutation_eta", mutation_eta)
    dtype = jnp.result_type(float)
    return GAParams(
        *(
            jnp.asarray(v, dtype)
            for v in (crossover_rate, crossover_eta, mutation_rate, mutation_eta)
        )
    )


def ga_settings(
    *,
    n_nodes: int,
    population: int,
    tournament_size: int = _GA["tournament_size"].default,
    elites: int = _GA["elites"].default,
    max_init_draws: int = _GA["max_init_draws"].default,
    cost_kernel: str = _GA["cost_kernel"].default,
) -> GASettings:
    """Checked :class:`GASettings`.

    Raises:
      ValueError: a setting out of range, naming it and the allowed range.
    """
    check_plan_sizes(n_nodes, population, 1, max_init_draws)
    check_int("tournament_size", tournament_size, 1)
    if tournament_size > population:
        raise ValueError(
            f"tournament_size must be in [1, population={population}], got {tournament_size}"
        )
    check_int("elites", elites, 0)
    if elites >= population:
        raise ValueError(f"elites must be in [0, population - 1 = {population - 1}], got {elites}")
    check_setting("ga", "cost_kernel", cost_kernel)
    return GASettings(
        int(n_nodes),
        int(population),
        int(tournament_size),
        int(elites),
        int(max_init_draws),
        cost_kernel,
    )


def ga(
    key: jax.Array,
    scenario: Scenario,
    *,
    n_nodes: int = N_NODES,
    population: int = POPULATION,
    iterations: int = ITERATIONS,
    warm_start: jax.Array | None = None,
    **settings,
) -> PlanResult:
    """Plans a path with a real-coded GA searching the free nodes' (x, y, z) in the bounds.

    Operators (the usual real-coded set, as in NSGA-II, Deb et al. 2002):
      - selection: tournaments of ``tournament_size`` drawn with replacement (Goldberg & Deb
        1991); the cheaper member wins.
      - crossover: simulated binary crossover, SBX (Deb & Agrawal 1995), applied to a pair with
        probability ``crossover_rate`` and then to each variable with probability 0.5,
        distribution index ``crossover_eta``.
      - mutation: polynomial mutation (Deb & Goyal 1996) of each variable with probability
        ``mutation_rate`` (default 1 / (3 N), one variable per genome on average), distribution
        index ``mutation_eta``, scaled by the variable's range.
      - clamping of every child to the map and altitude bounds.
      - elitism: the ``elites`` best of a generation replace the worst offspring of the next.
    The initial population is uniform in the bounds (redrawn while wholly infeasible, like the
    swarms). Each generation evaluates P offspring, so the budget, P x (generations + initial
    draws) evaluations, equals the swarms' for the same population and iteration count.

    Args:
      key: PRNG key.
      scenario: the problem.
      n_nodes: N free nodes, >= 1.
      population: P, >= 2.
      iterations: G >= 1 generations (the name every optimiser of the registry shares).
      warm_start: (N + 2, 3) a known path, or None: its free nodes become one genome of the
        initial population, and the result is never worse than the path. Ignored where its cost
        is not finite.
      settings: any of the GA's settings, with their defaults and ranges in
        :data:`spso_jax.optimizers.options.SETTINGS` ``["ga"]``: ``tournament_size`` (in
        [1, P]), ``crossover_rate``, ``crossover_eta``, ``mutation_rate``, ``mutation_eta``,
        ``elites`` (in [0, P - 1]), ``max_init_draws``, ``cost_kernel``.

    Returns:
      A :class:`~spso_jax.PlanResult`; ``best_omega`` holds the spherical steps between the
      best path's nodes; ``history`` the best cost after each generation.
    """
    options = resolve("ga", settings)
    ga_static = ga_settings(
        n_nodes=n_nodes,
        population=population,
        tournament_size=options["tournament_size"],
        elites=options["elites"],
        max_init_draws=options["max_init_draws"],
        cost_kernel=options["cost_kernel"],
    )
    check_int("iterations", iterations, 1)
    mutation_rate = options["mutation_rate"]
    params = ga_params(
        crossover_rate=options["crossover_rate"],
        crossover_eta=options["crossover_eta"],
        mutation_rate=1.0 / (3 * n_nodes) if mutation_rate is None else mutation_rate,
        mutation_eta=options["mutation_eta"],
    )
    validate_scenario(scenario)
    return _ga_plan(
        GA,
        key,
        scenario,
        params,
        ga_static,
        iterations=int(iterations),
        warm_start=checked_warm_start(warm_start, n_nodes),
    )


def _evaluate(genomes: Rows, scenario: Scenario, settings: GASettings) -> jax.Array:
    """(P,) costs of 3 x (N, P) genomes by kind, by the Cartesian swarm's kernel of the settings."""
    return finite_or_inf(CARTESIAN_COSTS[settings.cost_kernel](genomes, scenario))


def _draws(seed: jax.Array, generation: jax.Array, settings: GASettings, dtype) -> tuple:
    """A generation's uniforms, one entry a stream (streams 0-5), from the counter hash (threefry's
    draws cost about three times the generation's evaluations on a CPU). The per-variable streams
    are drawn by kind, 3 x (N, pairs) or 3 x (N, P): the values of ``hashed_uniform`` of shape
    (pairs, N, 3) or (P, N, 3), laid out as the genomes are."""
    pairs, nodes = (settings.population + 1) // 2, settings.n_nodes

    def counter(stream):
        return generation * GA_STREAMS + stream

    by_pair, by_member = (pairs, nodes, 3), (settings.population, nodes, 3)
    return (
        uniforms_by_kind(seed, counter(0), by_pair, dtype),
        hashed_uniform(seed, counter(1), (pairs,), dtype),
        uniforms_by_kind(seed, counter(2), by_pair, dtype),
        uniforms_by_kind(seed, counter(3), by_member, dtype),
        uniforms_by_kind(seed, counter(4), by_member, dtype),
        hashed_uniform(seed, counter(5), (2 * pairs, settings.tournament_size), dtype),
    )


def _breed(
    draws, genomes: Rows, costs, box: SearchBox, params: GAParams, settings: GASettings
) -> Rows:
    """Tournament selection, SBX and polynomial mutation: 3 x (N, P) children by kind, clamped."""
    population, pairs = settings.population, (settings.population + 1) // 2
    u_beta, u_pair, u_variable, u_spread, u_mutate, u_tournament = draws
    picks = jnp.floor(u_tournament * population).astype(jnp.int32)
    entrants = jnp.minimum(picks, population - 1)  # u * P may round up to P
    winners = jnp.take_along_axis(entrants, jnp.argmin(costs[entrants], axis=1)[:, None], axis=1)[
        :, 0
    ]
    pair_crossed = (u_pair < params.crossover_rate)[None]
    children = []
    for k, x in enumerate(genomes):
        parents = x[:, winners]  # (N, 2 pairs): first parents, then second parents
        low, high = sbx(
            u_beta[k],
            pair_crossed,
            u_variable[k],
            parents[:, :pairs],
            parents[:, pairs:],
            params.crossover_eta,
        )
        # pair j's children at j and pairs + j
        child = jnp.concatenate([low, high], axis=-1)[:, :population]
        lower, upper = box.lower[:, k, None], box.upper[:, k, None]
        child = polynomial_mutation(
            u_spread[k], u_mutate[k], child, lower, upper, params.mutation_rate, params.mutation_eta
        )
        children.append(jnp.clip(child, lower, upper))
    return tuple(children)


def _survive(state: GAState, elites: int):
    """The next population (the children, the elites replacing the worst) and the best ever."""
    children, child_costs = state.children, state.child_costs
    if elites:
        elite, worst = elites_and_worst(state.costs, child_costs, elites)
        children = tuple(
            x.at[:, worst].set(kept[:, elite])
            for x, kept in zip(children, state.genomes, strict=True)
        )
        child_costs = child_costs.at[worst].set(state.costs[elite])
    champion = jnp.argmin(child_costs)
    better = child_costs[champion] < state.best_cost  # the best ever, kept even without elites
    best_genome = jnp.where(
        better, jnp.stack([x[:, champion] for x in children], axis=-1), state.best_genome
    )
    best_cost = jnp.where(better, child_costs[champion], state.best_cost)
    return children, child_costs, best_genome, best_cost


def ga_init(
    key: jax.Array,
    scenario: Scenario,
    params: GAParams,
    settings: GASettings,
    *,
    warm_start: jax.Array | None = None,
) -> GAState:
    """A GA's first state: a population uniform in the bounds (redrawn while wholly infeasible, like
    the swarms) and its first children, evaluated. Pure and jittable (``settings`` static).

    Args:
      key: PRNG key of the whole run.
      scenario: the problem.
      params, settings: see :class:`GAParams` and :class:`GASettings`.
      warm_start: None, or (N + 2, 3) a known path (its ends are replaced by the scenario's
        start and goal): its free nodes, clamped into the bounds, become member 0 where its cost
        is finite.
    """
    box = cartesian_search_box(scenario, settings.n_nodes)
    first_member = None
    if warm_start is not None:
        first_member = warm_start_member(warm_start, scenario, box, nodes_in_box)
    init_key, loop_key = jax.random.split(key)
    genomes, costs, init_draws = initial_population(
        init_key,
        box,
        settings.population,
        lambda nodes: _evaluate(by_kind(nodes), scenario, settings),
        settings.max_init_draws,
        first_member,
    )
    seed, dtype = stream_seed(loop_key), box.lower.dtype
    first = jnp.argmin(costs)
    best_genome, genomes = genomes[first], by_kind(genomes)
    # generation 0 starts from the initial population as if it had just survived
    children = _breed(_draws(seed, 0, settings, dtype), genomes, costs, box, params, settings)
    return GAState(
        genomes,
        costs,
        children,
        _evaluate(children, scenario, settings),
        best_genome,
        costs[first],
        _draws(seed, 1, settings, dtype),
        box,
        seed,
        jnp.int32(1),
        ((init_draws + 1) * settings.population).astype(jnp.int32),
    )


def ga_step(state: GAState, scenario: Scenario, params: GAParams, settings: GASettings) -> GAState:
    """One generation: the pending children survive, then the next ones are bred and evaluated.

    Pure and jittable (``settings`` static); the state alone decides the step.
    """
    genomes, costs, best_genome, best_cost = _survive(state, settings.elites)
    children = _breed(state.draws, genomes, costs, state.box, params, settings)
    return GAState(
        genomes,
        costs,
        children,
        _evaluate(children, scenario, settings),
        best_genome,
        best_cost,
        _draws(state.seed, state.generation + 1, settings, state.box.lower.dtype),
        state.box,
        state.seed,
        state.generation + 1,
        state.evaluations + settings.population,
    )


def ga_result(
    state: GAState,
    scenario: Scenario,
    params: GAParams,
    settings: GASettings,
    history: jax.Array,
) -> PlanResult:
    """The plan of a state: its pending children survive, and the best genome becomes the result.

    ``history`` holds the best cost after each earlier generation; the last one is appended.
    ``params`` is not read: every optimiser's result takes the same arguments.
    """
    del params
    _, _, best_genome, best_cost = _survive(state, settings.elites)
    points = with_endpoints(best_genome, scenario)
    return PlanResult(
        best_omega=encode_spherical(points),
        best_points=points,
        best_cost=best_cost,
        best_terms=compact_cost_terms(points, scenario),
        history=jnp.concatenate([history, best_cost[None]]),
        evaluations=state.evaluations,
    )


def _best_cost(state: GAState) -> jax.Array:
    return state.best_cost


# The GA for the generic driver: its init breeds and costs generation 0's children, so a run of
# G generations is the init and G - 1 steps.
GA = Algorithm(ga_init, ga_step, ga_result, _best_cost, init_iterations=1)

_ga_plan = jax.jit(run_algorithm, static_argnames=("algorithm", "settings", "iterations"))

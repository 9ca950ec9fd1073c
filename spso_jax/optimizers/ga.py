"""GA: a real-coded genetic algorithm on the free nodes' Cartesian coordinates (baseline), as init and step.

About 300 lines: the parameters, settings and state, the two functions that read them
(:func:`ga_init` and :func:`ga_step`), and the checked wrapper :func:`ga` change together.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..problem.checks import validate_scenario
from ..problem.compact_cost import compact_cost_terms
from ..problem.layout import cartesian_costs
from ..problem.paths import (
    SearchBox,
    cartesian_search_box,
    encode_spherical,
    nodes_in_box,
    with_endpoints,
)
from ..problem.scenario import Scenario
from ..validation import check_int, check_plan_sizes, check_range
from .ga_operators import GA_STREAMS, elites_and_worst, polynomial_mutation, sbx
from .population import (
    Rows,
    by_kind,
    finite_or_inf,
    hashed_uniform,
    initial_population,
    stream_seed,
    uniforms_by_kind,
    warm_start,
)
from .result import PlanResult, known_path, prefer_known_path


class GAParams(NamedTuple):
    """The GA's numeric coefficients, every one a traced leaf: a vmap over any of them compiles once.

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
    """

    n_nodes: int
    population: int
    tournament_size: int = 2
    elites: int = 2
    max_init_draws: int = 20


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
    crossover_rate: float = 0.9,
    crossover_eta: float = 15.0,
    mutation_rate: float,
    mutation_eta: float = 20.0,
) -> GAParams:
    """Checked :class:`GAParams`, float leaves of the default dtype (``mutation_rate`` has no default:
    :func:`ga` uses 1 / (3 N)).

    Raises:
      ValueError: a coefficient out of range, naming it and the allowed range.
    """
    check_range("crossover_rate", crossover_rate, 0.0, 1.0)
    check_range("mutation_rate", mutation_rate, 0.0, 1.0)
    check_range("crossover_eta", crossover_eta, 0.0, math.inf)
    check_range("mutation_eta", mutation_eta, 0.0, math.inf)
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
    tournament_size: int = 2,
    elites: int = 2,
    max_init_draws: int = 20,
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
    return GASettings(
        int(n_nodes), int(population), int(tournament_size), int(elites), int(max_init_draws)
    )


def ga(
    key: jax.Array,
    scenario: Scenario,
    *,
    n_nodes: int = 10,
    population: int = 500,
    iterations: int = 200,
    tournament_size: int = 2,
    crossover_rate: float = 0.9,
    crossover_eta: float = 15.0,
    mutation_rate: float | None = None,
    mutation_eta: float = 20.0,
    elites: int = 2,
    max_init_draws: int = 20,
    initial_path: jax.Array | None = None,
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
      tournament_size: in [1, P].
      crossover_rate, mutation_rate: probabilities in [0, 1].
      crossover_eta, mutation_eta: distribution indices >= 0 (larger: children nearer parents).
      elites: in [0, P - 1].
      max_init_draws: bound on draws of the initial population while it is wholly infeasible.
      initial_path: (N + 2, 3) a known path (a warm start), or None: its free nodes become one
        genome of the initial population, and the result is never worse than the path. Ignored
        where its cost is not finite.

    Returns:
      A :class:`~spso_jax.PlanResult`; ``best_omega`` holds the spherical steps between the
      best path's nodes; ``history`` the best cost after each generation.
    """
    settings = ga_settings(
        n_nodes=n_nodes,
        population=population,
        tournament_size=tournament_size,
        elites=elites,
        max_init_draws=max_init_draws,
    )
    check_int("iterations", iterations, 1)
    params = ga_params(
        crossover_rate=crossover_rate,
        crossover_eta=crossover_eta,
        mutation_rate=1.0 / (3 * n_nodes) if mutation_rate is None else mutation_rate,
        mutation_eta=mutation_eta,
    )
    validate_scenario(scenario)
    return ga_run(
        key,
        scenario,
        params,
        settings,
        iterations=int(iterations),
        initial_path=known_path(initial_path, n_nodes),
    )


def _evaluate(genomes: Rows, scenario: Scenario) -> jax.Array:
    """(P,) costs of 3 x (N, P) genomes by kind, the Cartesian swarm's kernel."""
    return finite_or_inf(cartesian_costs(genomes, scenario))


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
        child = jnp.concatenate([low, high], axis=-1)[
            :, :population
        ]  # pair j's children at j and pairs + j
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
            x.at[:, worst].set(kept[:, elite]) for x, kept in zip(children, state.genomes)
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
    known: tuple[jax.Array, jax.Array] | None = None,
) -> GAState:
    """A GA's first state: a population uniform in the bounds (redrawn while wholly infeasible, like
    the swarms) and its first children, evaluated. Pure and jittable (``settings`` static).

    Args:
      key: PRNG key of the whole run.
      scenario: the problem.
      params, settings: see :class:`GAParams` and :class:`GASettings`.
      known: None, or ``(genome, use)``: an (N, 3) genome in the bounds that becomes member 0
        where the () bool ``use`` is true (a warm start; :func:`known_genome` makes one from a path).
    """
    box = cartesian_search_box(scenario, settings.n_nodes)
    init_key, loop_key = jax.random.split(key)
    genomes, costs, init_draws = initial_population(
        init_key,
        box,
        settings.population,
        lambda nodes: _evaluate(by_kind(nodes), scenario),
        settings.max_init_draws,
        known,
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
        _evaluate(children, scenario),
        best_genome,
        costs[first],
        _draws(seed, 1, settings, dtype),
        box,
        seed,
        jnp.int32(1),
        ((init_draws + 1) * settings.population).astype(jnp.int32),
    )


def known_genome(path: jax.Array, scenario: Scenario, settings: GASettings):
    """A known (N + 2, 3) path as ``(path, cost, known)``: the ``known`` argument of :func:`ga_init`."""
    box = cartesian_search_box(scenario, settings.n_nodes)
    return warm_start(path, scenario, box, nodes_in_box)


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
        _evaluate(children, scenario),
        best_genome,
        best_cost,
        _draws(state.seed, state.generation + 1, settings, state.box.lower.dtype),
        state.box,
        state.seed,
        state.generation + 1,
        state.evaluations + settings.population,
    )


def ga_result(
    state: GAState, scenario: Scenario, settings: GASettings, history: jax.Array
) -> PlanResult:
    """The plan of a state: its pending children survive, and the best genome becomes the result.

    ``history`` holds the best cost after each earlier generation; the last one is appended.
    """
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


@functools.partial(jax.jit, static_argnames=("settings", "iterations"))
def ga_run(
    key: jax.Array,
    scenario: Scenario,
    params: GAParams,
    settings: GASettings,
    *,
    iterations: int,
    initial_path: jax.Array | None = None,
) -> PlanResult:
    """A whole GA plan, jitted: :func:`ga_init`, ``iterations - 1`` x :func:`ga_step` in a scan, the result.

    :func:`ga` checks its settings and calls this. Every leaf of ``params`` is traced; ``settings``
    and ``iterations`` are static. Inside a caller's ``jit`` nothing is checked.

    Args:
      key: PRNG key.
      scenario: the problem.
      params, settings: see :class:`GAParams` and :class:`GASettings`.
      iterations: G >= 1 generations.
      initial_path: None, or (N + 2, 3) a known path (a warm start): the result is never worse.
    """
    known = None
    if initial_path is not None:
        initial_path, known_cost, known = known_genome(initial_path, scenario, settings)
    state = ga_init(key, scenario, params, settings, known=known)

    def generation(state, _):
        state = ga_step(state, scenario, params, settings)
        return state, state.best_cost

    state, history = jax.lax.scan(generation, state, None, length=iterations - 1)
    result = ga_result(state, scenario, settings, history)
    if initial_path is None:
        return result
    return prefer_known_path(
        result, initial_path, known_cost, compact_cost_terms(initial_path, scenario)
    )

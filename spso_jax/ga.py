"""GA: a real-coded genetic algorithm on the free nodes' Cartesian coordinates (baseline)."""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp

from .cost import cost_terms, path_cost
from .paths import cartesian_search_box, encode_spherical, with_endpoints
from .population import finite_or_inf, hashed_uniform, initial_population, stream_seed, warm_start
from .plan_result import PlanResult, known_path, prefer_known_path
from .scenario import Scenario, validate_scenario
from .validation import check_int, check_plan_sizes, check_range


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
    check_plan_sizes(n_nodes, population, iterations, max_init_draws)
    generations = int(iterations)
    check_int("tournament_size", tournament_size, 1)
    if tournament_size > population:
        raise ValueError(f"tournament_size must be in [1, population={population}], got {tournament_size}")
    check_int("elites", elites, 0)
    if elites >= population:
        raise ValueError(f"elites must be in [0, population - 1 = {population - 1}], got {elites}")
    if mutation_rate is None:
        mutation_rate = 1.0 / (3 * n_nodes)
    check_range("crossover_rate", crossover_rate, 0.0, 1.0)
    check_range("mutation_rate", mutation_rate, 0.0, 1.0)
    check_range("crossover_eta", crossover_eta, 0.0, math.inf)
    check_range("mutation_eta", mutation_eta, 0.0, math.inf)
    validate_scenario(scenario)
    initial_path = known_path(initial_path, n_nodes)
    dtype = jnp.result_type(float)
    return _ga(
        key,
        scenario,
        initial_path,
        *(jnp.asarray(v, dtype) for v in (crossover_rate, crossover_eta, mutation_rate, mutation_eta)),
        n_nodes=int(n_nodes),
        population=int(population),
        generations=int(generations),
        tournament_size=int(tournament_size),
        elites=int(elites),
        max_init_draws=int(max_init_draws),
    )


GA_STREAMS = 6  # uniform streams a generation: SBX 0-2, mutation 3-4, tournaments 5


def _sbx(uniform, first, second, rate, eta):
    """Simulated binary crossover of paired parents (pairs, N, 3), children unclamped.

    ``uniform(stream, shape)`` draws uniforms in [0, 1); streams 0-2 are used.
    """
    u = uniform(0, first.shape)
    exponent = 1.0 / (eta + 1.0)
    beta = jnp.where(u <= 0.5, 2.0 * u, 0.5 / (1.0 - u)) ** exponent  # one power a variable
    crossed = (uniform(1, first.shape[:1]) < rate)[:, None, None] & (uniform(2, first.shape) < 0.5)
    beta = jnp.where(crossed, beta, 1.0)  # beta = 1 leaves both parents as they are
    mean, half_gap = 0.5 * (first + second), 0.5 * (second - first)
    return mean - beta * half_gap, mean + beta * half_gap


def _elites_and_worst(costs, child_costs, elites: int):
    """``argsort(costs)[:elites]`` and ``argsort(child_costs)[-elites:]`` (stable sorts: equal
    costs in index order), without sorting the population: ``top_k`` takes the lower index first
    among equal values, so the worst are taken from the reversed costs."""
    elite = jax.lax.top_k(-costs, elites)[1]
    worst = (child_costs.shape[0] - 1 - jax.lax.top_k(child_costs[::-1], elites)[1])[::-1]
    return elite, worst


def _polynomial_mutation(uniform, genomes, lower, upper, rate, eta):
    """Polynomial mutation of each variable with probability ``rate``, children unclamped.

    ``uniform(stream, shape)`` draws uniforms in [0, 1); streams 3-4 are used.
    """
    u = uniform(3, genomes.shape)
    exponent = 1.0 / (eta + 1.0)
    below = u < 0.5
    power = jnp.where(below, 2.0 * u, 2.0 * (1.0 - u)) ** exponent  # one power a variable
    delta = jnp.where(below, power - 1.0, 1.0 - power)
    mutate = uniform(4, genomes.shape) < rate
    return jnp.where(mutate, genomes + delta * (upper - lower), genomes)


@functools.partial(
    jax.jit, static_argnames=("n_nodes", "population", "generations", "tournament_size", "elites", "max_init_draws")
)
def _ga(key, scenario, initial_path, crossover_rate, crossover_eta, mutation_rate, mutation_eta, *, n_nodes, population,
        generations, tournament_size, elites, max_init_draws):
    box = cartesian_search_box(scenario, n_nodes)
    lower, upper = box.lower[None], box.upper[None]

    def evaluate(nodes):
        return finite_or_inf(path_cost(with_endpoints(nodes, scenario), scenario))

    known = None
    if initial_path is not None:
        initial_path, known_cost, known = warm_start(initial_path, scenario, box,
                                                     lambda path, box: jnp.clip(path[1:-1], box.lower, box.upper))
    init_key, loop_key = jax.random.split(key)
    genomes, costs, init_draws = initial_population(init_key, box, population, evaluate, max_init_draws, known)
    pairs = (population + 1) // 2
    seed = stream_seed(loop_key)
    dtype = box.lower.dtype

    # (stream, shape) of every draw of a generation, in the order the operators take them
    draw_shapes = ((0, (pairs, n_nodes, 3)), (1, (pairs,)), (2, (pairs, n_nodes, 3)), (3, (population, n_nodes, 3)),
                   (4, (population, n_nodes, 3)), (5, (2 * pairs, tournament_size)))

    def draws(generation):
        """The generation's uniforms, one array a stream (streams 0-5), from the counter hash
        (threefry's draws cost about three times the generation's evaluations on a CPU)."""
        return tuple(hashed_uniform(seed, generation * GA_STREAMS + stream, shape, dtype)
                     for stream, shape in draw_shapes)

    def survive(genomes, costs, children, child_costs, best_genome, best_cost):
        """The next population (children, the elites replacing the worst) and the best ever."""
        if elites:
            elite, worst = _elites_and_worst(costs, child_costs, elites)
            children = children.at[worst].set(genomes[elite])
            child_costs = child_costs.at[worst].set(costs[elite])
        champion = jnp.argmin(child_costs)
        better = child_costs[champion] < best_cost  # the best ever, kept even without elites
        best_genome = jnp.where(better, children[champion], best_genome)
        best_cost = jnp.where(better, child_costs[champion], best_cost)
        return children, child_costs, best_genome, best_cost

    def breed(generation_draws, genomes, costs):
        """Tournament selection, SBX and polynomial mutation: (P, N, 3) children, clamped."""

        def uniform(stream, shape):
            assert generation_draws[stream].shape == shape
            return generation_draws[stream]

        picks = jnp.floor(uniform(5, (2 * pairs, tournament_size)) * population).astype(jnp.int32)
        entrants = jnp.minimum(picks, population - 1)  # u * P may round up to P
        winners = jnp.take_along_axis(entrants, jnp.argmin(costs[entrants], axis=1)[:, None], axis=1)[:, 0]
        parents = genomes[winners]
        first, second = _sbx(uniform, parents[:pairs], parents[pairs:], crossover_rate, crossover_eta)
        children = jnp.concatenate([first, second])[:population]
        children = _polynomial_mutation(uniform, children, lower, upper, mutation_rate, mutation_eta)
        return jnp.clip(children, lower, upper)

    # Each step first lets the previous step's children survive, then breeds and evaluates the
    # next ones, so that their costs cross the loop boundary before the sorts and selects use
    # them: used in the step that computes them, they would have XLA copy the cost kernel's tail
    # into every consumer (see swarm.swarm_step).
    # The draws are made one generation ahead for the same reason: consumed in the step that makes
    # them, the hash is copied into each of the operators' loops and computed several times over.
    def generation(carry, index):
        population_now, pending, generation_draws = carry
        genomes, costs, best_genome, best_cost = survive(*population_now, *pending)
        children = breed(generation_draws, genomes, costs)
        pending = (children, evaluate(children), best_genome, best_cost)
        return ((genomes, costs), pending, draws(index + 1)), best_cost

    first = jnp.argmin(costs)
    # generation 0 starts from the initial population as if it had just survived
    children = breed(draws(0), genomes, costs)
    carry = ((genomes, costs), (children, evaluate(children), genomes[first], costs[first]), draws(1))
    (population_now, pending, _), history = jax.lax.scan(generation, carry, jnp.arange(1, generations))
    _, _, best_genome, best_cost = survive(*population_now, *pending)
    history = jnp.concatenate([history, best_cost[None]])
    points = with_endpoints(best_genome, scenario)
    result = PlanResult(
        best_omega=encode_spherical(points),
        best_points=points,
        best_cost=best_cost,
        best_terms=cost_terms(points, scenario),
        history=history,
        evaluations=((init_draws + generations) * population).astype(jnp.int32),
    )
    if initial_path is None:
        return result
    return prefer_known_path(result, initial_path, known_cost, cost_terms(initial_path, scenario))

"""SPSO+: SPSO's budget spent in two searches, a narrow-windowed one warm-starting the usual one."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .._xla import batched_like
from ..problem.paths import spherical_search_box
from ..problem.scenario import Scenario
from ..validation import check_choice, check_int
from .driver import recosted
from .evosax_planner import cube_costs
from .options import ITERATIONS, N_NODES, POPULATION, resolve
from .refine import refine_plan, refine_strategy_names
from .result import PlanResult
from .swarm_plan import plan_with_swarm, weighs_motion_risk


def spso_plus(
    key: jax.Array,
    scenario: Scenario,
    *,
    n_nodes: int = N_NODES,
    population: int = POPULATION,
    iterations: int = ITERATIONS,
    warm_start: jax.Array | None = None,
    **settings,
) -> PlanResult:
    """Plans with SPSO in two searches at SPSO's budget: first with narrow angle windows, then
    with the usual ones, warm-started by the first search's best path.

    With ``first_window`` w, the first search takes T // 2 iterations with both the elevation
    and the azimuth windows +-w around the goal's bearing, where the straighter routes lie; the
    second takes the other T - T // 2 - 1 iterations at the usual windows (``angle_range``,
    ``azimuth_range``), the first's best path one of its particles, so the result is never
    worse than it; with ``second_search="fresh"`` the second search starts afresh (a
    ``warm_start`` joining it too) and the cheaper of the two plans is kept. With
    ``first_window_step`` s > 0 the first search's windows are the narrowest of w, w + s,
    w + 2 s, ... (each capped at its usual window) where a uniform draw of P paths has a
    feasible one, each draw P evaluations more. Each search may split its population into ``swarms``
    independent swarms and keep the best. With ``refine_generations`` G > 0 the searches share
    T - G iterations as above, and G generations of an evosax strategy (``refine_strategy``,
    its spread ``refine_std``) then refine their best path in the usual box
    (:func:`~spso_jax.optimizers.refine.refine_plan`), P candidates each. The budget is SPSO's
    at the same P and T: P x (T + 1) evaluations, one more a swarm for the second search's warm
    start, and the second search's initial redraws (where the first found no feasible path)
    counted on top; the first search draws its swarm once. With ``danger_margin`` m > 0 the
    searches and the refinement run with the danger band S widened to S + m, so that the plan
    keeps clear of where the threats may move, and the plan found is then costed at the true S.
    With ``risk_nodes`` n > 0 (default 0: none) and a ``threat_reach`` (a dynamic flight gives
    its motion radius; a static plan has none) the searches' objective adds to the cost
    ``motion_risk`` x b2 x the expected depth of the next n way-points in the threats' danger
    bands once they have moved (:func:`~spso_jax.problem.motion_risk.motion_risk`), and the
    plan found is then costed without it.

    Args:
      key: PRNG key.
      scenario: the problem.
      n_nodes, population, iterations, warm_start: as :func:`~spso_jax.spso`; a ``warm_start``
        joins the first search.
      settings: SPSO's settings (:func:`~spso_jax.spso`), ``first_window`` (radians, or None
        for one search at the usual windows), ``first_window_step`` (radians),
        ``second_search``, ``swarms``, ``danger_margin`` (grid units) and
        the ``refine_*`` settings, as :data:`~spso_jax.optimizers.options.SETTINGS`
        ``["spso_plus"]`` defines them.

    Returns:
      A :class:`~spso_jax.PlanResult`; its history runs over both searches (the second search's
      initial draws take one entry, holding the first search's best) and the refinement. With a
      ``danger_margin`` or a motion risk the history is the searches' objective and
      ``best_cost`` and ``best_terms`` the plan's cost; a ``warm_start`` is never bettered in
      the objective, not necessarily in the cost.

    Raises:
      ValueError: a setting out of range, ``swarms`` not dividing ``population`` into swarms
        of at least 2 particles, ``refine_generations`` not below ``iterations`` or not 0 with
        a motion risk, or a ``refine_strategy`` evosax does not have among its
        distribution-based strategies.
      ImportError: ``refine_generations`` > 0 without evosax installed.
    """
    settings = resolve("spso_plus", settings)
    swarms = settings.pop("swarms")
    stages = {
        part: settings.pop(part) for part in ("first_window", "first_window_step", "second_search")
    }
    refinement = {
        part: settings.pop(f"refine_{part}") for part in ("generations", "strategy", "std")
    }
    margin = settings.pop("danger_margin")
    check_int("population", population, 2)
    check_int("iterations", iterations, 1)
    if population % swarms or population // swarms < 2:
        raise ValueError(
            f"swarms must divide population into swarms of at least 2 particles, got "
            f"swarms={swarms} for population={population}"
        )
    generations = refinement["generations"]
    if generations >= iterations:
        raise ValueError(
            f"refine_generations must be below iterations ({iterations}), got {generations}"
        )
    if generations:
        check_choice("refine_strategy", refinement["strategy"], refine_strategy_names())
        if weighs_motion_risk(settings):
            raise ValueError(
                f"refine_generations must be 0 with risk_nodes > 0 (the refinement lowers the "
                f"cost alone), got {generations}"
            )
    sizes = dict(n_nodes=n_nodes, population=population, swarms=swarms)
    searched_scenario = _widened(scenario, margin)
    searched = _searches(
        key, searched_scenario, sizes, iterations - generations, warm_start, settings, stages
    )
    if generations:
        searched = _refined(key, searched_scenario, searched, sizes, settings, refinement)
    objective_is_cost = searched_scenario is scenario and not weighs_motion_risk(settings)
    return searched if objective_is_cost else recosted(searched, scenario)


def _widened(scenario: Scenario, margin) -> Scenario:
    """The scenario with its danger band S widened by ``margin``; itself for a margin of 0."""
    if isinstance(margin, (int, float)) and margin == 0:
        return scenario
    danger = scenario.danger_distance
    return scenario._replace(danger_distance=danger + jnp.asarray(margin, danger.dtype))


def _refined(key, scenario, searched, sizes, settings, refinement) -> PlanResult:
    """The searches' best path refined by the evosax strategy of ``refinement``."""
    box = spherical_search_box(
        scenario,
        sizes["n_nodes"],
        angle_range=settings["angle_range"],
        azimuth_window=settings["azimuth_window"],
        step_floor=settings["step_floor"],
        azimuth_range=settings["azimuth_range"],
    )
    return refine_plan(
        jax.random.fold_in(key, 2),
        scenario,
        searched,
        box,
        strategy=refinement["strategy"],
        population=sizes["population"],
        generations=refinement["generations"],
        std_init=refinement["std"],
        cost_kernel=settings["cost_kernel"],
    )


def _searches(key, scenario, sizes, iterations, warm_start, settings, stages) -> PlanResult:
    """One search of ``iterations``, or (``stages["first_window"]``) the narrow one and the
    usual one, as ``stages`` (``first_window``, ``first_window_step``, ``second_search``) say."""
    first_window, window_step = stages["first_window"], stages["first_window_step"]
    if first_window is None or iterations < 3:
        return _search(key, scenario, sizes, iterations, warm_start, settings)
    first_iterations = iterations // 2
    # the first search draws its swarm once (narrow windows are often wholly infeasible on a
    # cluttered map); the second redraws as SPSO does, which it needs only where the first
    # found no feasible path to seed it with
    narrow = {
        **settings,
        "angle_range": first_window,
        "azimuth_range": first_window,
        "max_init_draws": 1,
    }
    first_key, second_key = jax.random.split(key)
    window_draws = jnp.int32(0)
    if not (isinstance(window_step, (int, float)) and window_step == 0):
        elevation, azimuth, window_draws = _feasible_window(
            jax.random.fold_in(key, 3), scenario, sizes, settings, first_window, window_step
        )
        narrow = {**narrow, "angle_range": elevation, "azimuth_range": azimuth}
    first = _search(first_key, scenario, sizes, first_iterations, warm_start, narrow)
    first = first._replace(evaluations=first.evaluations + window_draws * sizes["population"])
    second_seed = first.best_points if stages["second_search"] == "seeded" else warm_start
    second = _search(
        second_key, scenario, sizes, iterations - first_iterations - 1, second_seed, settings
    )
    return _joined(first, second)


def _feasible_window(key, scenario, sizes, settings, first_window, window_step):
    """The narrowest window ``first_window + d * window_step`` (d = 0, 1, ...) where a uniform
    draw of P spherical paths has a feasible one, each angle's capped at its usual window; and
    the draws made.

    Returns:
      ``(elevation, azimuth, draws)``: the () half-widths of the elevation and azimuth windows,
      radians, and the () int32 number of draws (each P evaluations).
    """
    dtype = scenario.start.dtype
    elevation = jnp.asarray(settings["angle_range"], dtype)
    azimuth = settings["azimuth_range"]
    azimuth = elevation if azimuth is None else jnp.asarray(azimuth, dtype)
    widest = jnp.maximum(elevation, azimuth)
    shape = (sizes["population"], 3 * sizes["n_nodes"])

    def windows(window):
        return jnp.minimum(window, elevation), jnp.minimum(window, azimuth)

    def feasible(window, draw_key):
        elevation_window, azimuth_window = windows(window)
        box = spherical_search_box(
            scenario,
            sizes["n_nodes"],
            angle_range=elevation_window,
            azimuth_window=settings["azimuth_window"],
            step_floor=settings["step_floor"],
            azimuth_range=azimuth_window,
        )
        units = jax.random.uniform(draw_key, shape, dtype)
        return jnp.any(jnp.isfinite(cube_costs(units, box, scenario, settings["cost_kernel"])[0]))

    def unfinished(carry):
        window, draws, found = carry
        return ~found & ((draws == 0) | (window < widest))

    def draw(carry):
        window, draws, _ = carry
        window = jnp.where(draws == 0, window, jnp.minimum(window + window_step, widest))
        return window, draws + 1, feasible(window, jax.random.fold_in(key, draws))

    first = jnp.minimum(jnp.asarray(first_window, dtype), widest)
    start = batched_like((first, jnp.int32(0), jnp.bool_(False)), (key, scenario))
    window, draws, _ = jax.lax.while_loop(unfinished, draw, start)
    return (*windows(window), draws)


def _search(key, scenario, sizes, iterations, warm_start, settings) -> PlanResult:
    """SPSO with ``sizes["swarms"]`` independent swarms sharing the population; the best plan."""
    swarms = sizes["swarms"]

    def one_swarm(swarm_key):
        return plan_with_swarm(
            swarm_key,
            scenario,
            encoding="spherical",
            n_nodes=sizes["n_nodes"],
            population=sizes["population"] // swarms,
            iterations=iterations,
            warm_start=warm_start,
            **settings,
        )

    if swarms == 1:
        return one_swarm(key)
    plans = jax.vmap(one_swarm)(jax.random.split(key, swarms))
    index = jnp.argmin(plans.best_cost)
    best = jax.tree.map(lambda leaf: leaf[index], plans)
    return best._replace(
        history=jnp.min(plans.history, axis=0),
        evaluations=jnp.sum(plans.evaluations).astype(jnp.int32),
    )


def _joined(first: PlanResult, second: PlanResult) -> PlanResult:
    """The better of two consecutive searches' plans, their histories and evaluations joined."""
    better = second.best_cost <= first.best_cost
    settled = first.history[-1]
    history = jnp.concatenate([first.history, settled[None], jnp.minimum(second.history, settled)])
    return PlanResult(
        **{
            field: jnp.where(better, getattr(second, field), getattr(first, field))
            for field in ("best_omega", "best_points", "best_cost", "best_terms")
        },
        history=history,
        evaluations=first.evaluations + second.evaluations,
    )

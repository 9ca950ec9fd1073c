"""SPSO-DPP: dynamic planning, re-planning at every way-point while the threats move.

The flight's scan, its result type and the fallback ladder inside each re-plan are one protocol
(DESIGN.md's dynamic planning), kept in one module.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from .._xla import batched_like
from ..optimizers.options import SETTINGS
from ..optimizers.registry import get_optimizer, takes_setting
from ..optimizers.result import PlanResult
from ..problem.checks import validate_scenario
from ..problem.compact_cost import compact_cost_terms
from ..problem.cost import weighted_cost
from ..problem.geometry import segment_clearance
from ..problem.scenario import Scenario
from ..validation import check_choice, check_int, check_range
from .motion import CLEARANCE_MARGIN, drift_threats, initial_headings, move_threats
from .prediction import estimate_velocities, observe

MOTION_MODELS = ("random_walk", "drifting")
PLANNERS = ("reactive", "predictive")
# What a checkpoint's plan needed, by its code in DynamicResult.fallbacks: 0 the plain search;
# 1 and 2 fresh searches (spherical optimisers: azimuth windows of +-90 and +-180 degrees);
# 3 no flyable plan at all (finite, its first segment clear), so the UAV holds for one segment.
FALLBACKS = ("none", "wide", "full", "hold")
HOLD = 3
WIDER_AZIMUTHS = (math.pi / 2, math.pi)  # half-windows of fallbacks 1 and 2, radians
HEADING_STREAM = 1  # fold_in tag of the drifting model's initial headings
START_STREAM = 2  # fold_in tag of the move before the first plan
MOTION_STREAM = 3  # fold_in tag of the default motion key, drawn from the optimiser's key


class DynamicResult(NamedTuple):
    """One dynamic flight of W way-points (C = W - 2 checkpoints, K threats, T iterations).

    Attributes:
      checkpoint_costs: (C,) cost of the plan made at checkpoint k, from way-point k to the goal,
        against the threats as they stood then (the paper's "cost k"; the predictive planner's:
        against their predicted motion); +inf if infeasible.
      checkpoint_terms: (C, 4) J1..J4 of those plans.
      waypoints: (W, 3) the flown way-points, start first and goal last.
      plans: (C, W, 3) each checkpoint's view: the way-points flown so far, then its plan.
      threat_layouts: (C + 1, K, 4) the threats during the flight of each segment: at
        checkpoint k for segment k, and after the last move for the final segment.
      histories: (C, T) each plan's best cost per iteration.
      feasible: () every plan finite and no flown segment inside a collision zone.
      flown_length: () 3-D length of the flown path (absolute altitudes).
      min_clearance: () smallest horizontal distance from a flown segment to a collision zone
        (R + D around a threat), threats as they stood while it was flown; < 0 is a collision,
        +inf without threats.
      collisions: () int32 flown segments (of W - 1) that cross a collision zone, threats as
        they stood while each was flown.
      flown_terms: (4,) J1..J4 of the flown path, each segment's J2 against the threats as they
        stood while it was flown: the same yardstick for every planner.
      flown_cost: () the weighted ``flown_terms``; +inf after a collision.
      evaluations: () int32 cost evaluations of all plans, fallback searches included.
      fallbacks: (C,) int32 what each checkpoint's plan needed: an index of :data:`FALLBACKS`
        (0 the plain search, 1 and 2 fresh searches with a wider azimuth window, 3 holding
        position: no flyable plan was found, so the UAV flew a zero-length step).
    """

    checkpoint_costs: jax.Array
    checkpoint_terms: jax.Array
    waypoints: jax.Array
    plans: jax.Array
    threat_layouts: jax.Array
    histories: jax.Array
    feasible: jax.Array
    flown_length: jax.Array
    min_clearance: jax.Array
    collisions: jax.Array
    flown_terms: jax.Array
    flown_cost: jax.Array
    evaluations: jax.Array
    fallbacks: jax.Array


def flown_path_terms(
    waypoints: jax.Array, layouts: jax.Array, scenario: Scenario
) -> tuple[jax.Array, jax.Array]:
    """J1..J4 of a flown path, each segment's threat cost against the threats of its own flight.

    Args:
      waypoints: (W, 3) flown path (z above ground).
      layouts: (W - 1, K, 4) threats while each segment was flown.
      scenario: the problem (terrain, bounds, D and S; its own threats are not used).

    Returns:
      ``(terms, segment_threat_costs)``: (4,) J1 length, J2 summed over the segments, J3
      altitude, J4 smoothness (+inf marks a collision or a node below ground), and the (W - 1,)
      J2 of each segment, +inf where it crossed a collision zone: the test every plan passes.
    """
    # standing threats: each segment's J2 below replaces the whole path's
    still = scenario._replace(threats=layouts[0], pinned_nodes=0, threat_velocities=None)
    terms = compact_cost_terms(waypoints, still)
    segments = jnp.stack([waypoints[:-1], waypoints[1:]], axis=1)  # (W - 1, 2, 3)
    per_segment = jax.vmap(
        lambda segment, layout: compact_cost_terms(segment, still._replace(threats=layout))[1]
    )
    segment_threat_costs = per_segment(segments, layouts)
    return terms.at[1].set(jnp.sum(segment_threat_costs)), segment_threat_costs


def plan_dynamic(
    key: jax.Array,
    scenario: Scenario,
    *,
    optimizer: str | Callable = "spso",
    motion_radius: float = 50.0,
    n_waypoints: int = 10,
    motion_key: jax.Array | None = None,
    motion_candidates: int = 64,
    motion_model: str = "random_walk",
    turn_noise: float = 0.2,
    planner: str = "reactive",
    prediction_window: int = 2,
    motion_at_start: bool = True,
    warm_start: bool = True,
    on_checkpoint: Callable[[jax.Array], None] | None = None,
    **optimizer_settings,
) -> DynamicResult:
    """Flies from start to goal, re-planning at each of the W - 2 checkpoints (SPSO-DPP).

    The threats move at every way-point, the first included: once before the plan at
    checkpoint 1 (unless ``motion_at_start`` is false, the other reading of the paper's "at each
    path way-point"), then after each flown segment. At checkpoint k (1-based) the UAV is at
    way-point k and the optimiser plans the remaining W - 1 - k free nodes to the goal, against
    the threats as they stand; the first planned node becomes way-point k + 1 and is flown. The
    segment from way-point W - 1 to the goal is flown without planning. Shapes are fixed: every
    plan has W - 2 nodes, of which the first k - 1 are pinned on the UAV
    (``Scenario.pinned_nodes``), so the flight is one ``lax.scan`` and vmaps over keys, motion
    radii and scenario leaves.

    Safety, by construction:

    - A plan is flown only if its cost is finite and its first segment clears every collision
      zone by more than :data:`~spso_jax.flight.motion.CLEARANCE_MARGIN` (the search's kernel
      and the flown path's check round the same distance differently). When the search finds
      no such plan (a threat beside the UAV can block the whole +-45 degree azimuth window),
      fresh searches follow with their own keys: for optimisers with an azimuth window (SPSO)
      the window widens to +-90, then +-180 degrees; the Cartesian ones search their whole box
      again. If none is flyable the UAV holds position for one segment (a zero-length step: the
      motion keeps every threat off the UAV) and the checkpoint's cost is +inf. ``fallbacks``
      records each checkpoint's step on this ladder; the extra searches' evaluations are
      counted. Under ``vmap`` a fallback search runs, masked, for the whole batch whenever one
      member needs it.
    - Each move keeps every collision zone clear of the UAV's current segment, from the UAV to
      the next node of the plan it flies (the final segment to the goal included), and of the
      goal (:func:`~spso_jax.move_threats`). The flown segment is clear of the threats of its
      plan, so a threat that finds no valid place and stays is clear of it too.

    Args:
      key: PRNG key of the optimiser.
      scenario: the problem; its start is way-point 1.
      optimizer: a name of :data:`~spso_jax.OPTIMIZERS` or an optimiser with that signature.
      motion_radius: radius of each threat's random move, grid units, >= 0 (traced).
      n_waypoints: W >= 3, start and goal included, static.
      motion_key: PRNG key of the threat motion (the same key gives the same motion whatever the
        optimiser); default: derived from ``key`` without changing the optimiser's draws.
      motion_candidates: draws per threat move, static.
      motion_model: ``"random_walk"`` (the paper's: a uniform draw in the disc of
        ``motion_radius``, :func:`move_threats`) or ``"drifting"`` (each threat keeps a heading,
        drawn from the motion key, and moves ``motion_radius`` per checkpoint with
        ``turn_noise`` radians of heading noise, turning away at the map's edge:
        :func:`drift_threats`). Static.
      turn_noise: heading noise of the drifting model, radians, >= 0.
      planner: ``"reactive"`` (the paper's: each plan sees the threats where they stand) or
        ``"predictive"``: at each checkpoint every threat's velocity is estimated from its
        centres observed at the last ``prediction_window`` checkpoints
        (:func:`~spso_jax.flight.prediction.estimate_velocities`; the scenario's own layout
        counts as an observation when the threats move before the first plan), and each planned
        segment's threat cost is taken against the centres predicted for when the UAV flies
        it, the segment's index ahead times one velocity (``Scenario.threat_velocities``).
        Static.
      prediction_window: observations the velocity estimate uses, >= 2 (2: the last
        displacement), static.
      motion_at_start: the threats move once before the first plan (the paper's "at each path
        way-point", the first included); false: the first plan sees the scenario's threats
        unmoved. Static.
      warm_start: each re-plan is warm-started with what is left of the previous plan (the
        optimiser's ``warm_start``): one member of the new search, and the plan is never worse
        than that path against the threats as they stand now. Static.
      on_checkpoint: called on the host with the 1-based checkpoint index when its plan starts
        (progress of a long jitted flight); under ``vmap`` it is called once for the whole batch,
        not per flight. Calls are not ordered effects: a very short flight may report out of
        order. Static.
      **optimizer_settings: passed to the optimiser (``population``, ``iterations``, ...). An
        optimiser that takes ``threat_reach`` (SPSO's motion risk) gets ``motion_radius``
        unless the settings give it.

    Returns:
      A :class:`DynamicResult`.
    """
    check_int("n_waypoints", n_waypoints, 3)
    check_int("motion_candidates", motion_candidates, 1)
    check_range("motion_radius", motion_radius, 0.0, float("inf"))
    check_range("turn_noise", turn_noise, 0.0, float("inf"))
    check_int("prediction_window", prediction_window, 2)
    check_choice("planner", planner, PLANNERS)
    check_choice("motion_model", motion_model, MOTION_MODELS)
    if isinstance(optimizer, str):
        optimizer = get_optimizer(optimizer)
    for name in ("n_nodes", "warm_start"):
        if name in optimizer_settings:
            raise ValueError(f"{name} is set by the planner, not by the optimizer settings")
    validate_scenario(scenario)
    if takes_setting(optimizer, "threat_reach") and optimizer_settings.get("threat_reach") is None:
        optimizer_settings = {**optimizer_settings, "threat_reach": motion_radius}
    if motion_key is None:
        motion_key = jax.random.fold_in(key, MOTION_STREAM)
    checkpoints = n_waypoints - 2
    dtype = scenario.start.dtype
    waypoints = (
        jnp.zeros((n_waypoints, 3), dtype).at[0].set(scenario.start).at[-1].set(scenario.goal)
    )
    index = jnp.arange(n_waypoints)[:, None]
    plan_with_fallbacks = _fallback_ladder(optimizer, checkpoints, optimizer_settings)

    def move(move_key, here, uav, segment_end, headings):
        """The threats after one move, and the drifting model's headings."""
        if motion_model == "drifting":
            return drift_threats(
                move_key,
                here,
                uav,
                headings,
                motion_radius,
                segment_end=segment_end,
                turn_noise=turn_noise,
                candidates=motion_candidates,
            )
        return move_threats(
            move_key,
            here,
            uav,
            motion_radius,
            segment_end=segment_end,
            candidates=motion_candidates,
        ), headings

    def checkpoint(carry, inputs):
        waypoints, threats, headings, observed, observations, planned, previous = carry
        if on_checkpoint is not None:
            # runs when this step starts, once the previous plans are done; `planned` is carried,
            # not batched, so a vmapped batch calls once
            jax.debug.callback(on_checkpoint, planned + 1)
        k, plan_key, move_key = inputs  # k: 0-based checkpoint, the UAV is at waypoints[k]
        here = scenario._replace(start=waypoints[k], threats=threats, pinned_nodes=k)
        if planner == "predictive":  # the reactive planner carries the empty window untouched
            observed, observations = observe(observed, observations, threats[:, :2])
            here = here._replace(threat_velocities=estimate_velocities(observed, observations))
        # what is left of the previous plan, from here (none before the first plan: NaN is ignored)
        warm_start_path = (
            jnp.where(k > 0, jnp.where(index <= k, waypoints[k], previous), jnp.nan)
            if warm_start
            else None
        )
        result, fallback = plan_with_fallbacks(plan_key, here, warm_start_path)
        hold = fallback == HOLD
        plan = jnp.where(index <= k, waypoints, result.best_points.astype(dtype))
        plan = plan.at[k + 1].set(jnp.where(hold, waypoints[k], plan[k + 1]))  # a zero-length step
        waypoints = waypoints.at[k + 1].set(plan[k + 1])
        # the segment the UAV flies next: the plan's (after the last checkpoint, the final one to
        # the goal); after a hold, no plan says where it goes, so only its position
        segment_end = jnp.where(hold & (k < checkpoints - 1), plan[k + 1], plan[k + 2])
        moved, headings = move(move_key, here, plan[k + 1], segment_end, headings)
        outputs = (
            result.best_cost,
            result.best_terms,
            plan,
            threats,
            result.history,
            result.evaluations,
            fallback,
        )
        return (waypoints, moved, headings, observed, observations, planned + 1, plan), outputs

    # the headings' own stream, leaving the random walk's draws from motion_key as they are
    headings = initial_headings(
        jax.random.fold_in(motion_key, HEADING_STREAM), scenario.threats.shape[0], dtype
    )
    observed = jnp.zeros((prediction_window,) + scenario.threats[:, :2].shape, dtype)
    observations = jnp.int32(0)
    threats = scenario.threats
    if motion_at_start:
        if planner == "predictive":
            observed, observations = observe(observed, observations, threats[:, :2])
        threats, headings = move(
            jax.random.fold_in(motion_key, START_STREAM),
            scenario,
            scenario.start,
            scenario.start,
            headings,
        )
    steps = (
        jnp.arange(checkpoints),
        jax.random.split(key, checkpoints),
        jax.random.split(motion_key, checkpoints),
    )
    # batched from the start where the flights are (the count of plans made stays unbatched)
    waypoints, threats, headings, observed, previous = batched_like(
        (waypoints, threats, headings, observed, waypoints),
        (key, motion_key, motion_radius, scenario),
    )
    carry = (waypoints, threats, headings, observed, observations, jnp.int32(0), previous)
    (waypoints, last_layout, *_), outputs = jax.lax.scan(checkpoint, carry, steps)
    costs, terms, plans, layouts, histories, evaluations, fallbacks = outputs
    layouts = jnp.concatenate([layouts, last_layout[None]])
    clearance = segment_clearance(waypoints, layouts, jnp.asarray(scenario.drone_size, dtype))
    flown_terms, segment_threat_costs = flown_path_terms(waypoints, layouts, scenario)
    collisions = jnp.sum(jnp.isinf(segment_threat_costs)).astype(jnp.int32)
    return DynamicResult(
        checkpoint_costs=costs,
        checkpoint_terms=terms,
        waypoints=waypoints,
        plans=plans,
        threat_layouts=layouts,
        histories=histories,
        feasible=jnp.all(jnp.isfinite(costs)) & (collisions == 0),
        flown_length=flown_terms[0],
        min_clearance=jnp.min(clearance, initial=jnp.inf),
        collisions=collisions,
        flown_terms=flown_terms,
        flown_cost=weighted_cost(flown_terms, scenario.weights),
        evaluations=jnp.sum(evaluations).astype(jnp.int32),
        fallbacks=fallbacks,
    )


def _flyable(plan: PlanResult, scenario: Scenario) -> jax.Array:
    """() bool: the plan is finite and its first segment, the one flown next, clears every
    collision zone by more than :data:`~spso_jax.flight.motion.CLEARANCE_MARGIN`.

    The search's cost kernel and the flown path's check compute the same distances with other
    roundings; a plan that grazes a collision zone could pass the one and fail the other.

    Args:
      plan: a plan from ``scenario.start`` (its node ``pinned_nodes + 1`` is flown to next).
      scenario: the problem at the checkpoint, its threats as the flown segment will see them.
    """
    first = plan.best_points[jnp.asarray(scenario.pinned_nodes) + 1]
    segment = jnp.stack([scenario.start, first.astype(scenario.start.dtype)])
    clearance = segment_clearance(segment, scenario.threats[None], scenario.drone_size)
    return jnp.isfinite(plan.best_cost) & jnp.all(clearance > CLEARANCE_MARGIN)


def _fallback_ladder(optimizer: Callable, n_nodes: int, settings: dict) -> Callable:
    """``(key, scenario, warm_start) -> (PlanResult, fallback)``: a plan, re-searched until flyable.

    Search 0 is the plain one; searches 1 and 2 follow only while no flyable plan
    (:func:`_flyable`) is found, each with its own key (``fold_in(key, search)``) and, for
    optimisers with an azimuth window, the windows of :data:`WIDER_AZIMUTHS`. The fallback code
    is the last search made, or :data:`HOLD` (the plan's cost then +inf) if none was flyable.
    All searches are one ``while_loop`` body, so the program holds the optimiser once; the
    result's evaluations are those of every search.
    """
    widens = takes_setting(optimizer, "azimuth_range")
    first_window = settings.get("azimuth_range")  # a number, or a traced () array
    first_window = (
        settings.get("angle_range", SETTINGS["spso"]["angle_range"].default)
        if first_window is None
        else first_window
    )

    def plan(key, scenario, warm_start):
        first = jnp.asarray(first_window, scenario.start.dtype)
        windows = jnp.stack([first] + [jnp.maximum(first, window) for window in WIDER_AZIMUTHS])

        def search(index):
            extra = {} if warm_start is None else dict(warm_start=warm_start)
            if widens:
                extra["azimuth_range"] = windows[index]
            return optimizer(
                jax.random.fold_in(key, index),
                scenario,
                **{**settings, "n_nodes": n_nodes, **extra},
            )

        def unfinished(carry):
            index, result, _ = carry
            return (index < 0) | ((index < len(WIDER_AZIMUTHS)) & ~_flyable(result, scenario))

        def next_search(carry):
            index, _, evaluations = carry
            result = search(index + 1)
            return index + 1, result, evaluations + result.evaluations

        shapes = jax.eval_shape(lambda: search(jnp.int32(0)))
        nothing = jax.tree.map(
            lambda shape: (
                jnp.full(shape.shape, jnp.inf, shape.dtype)
                if jnp.issubdtype(shape.dtype, jnp.floating)
                else jnp.zeros(shape.shape, shape.dtype)
            ),
            shapes,
        )
        start = batched_like((jnp.int32(-1), nothing, jnp.int32(0)), (key, scenario, warm_start))
        index, result, evaluations = jax.lax.while_loop(unfinished, next_search, start)
        found = _flyable(result, scenario)
        fallback = jnp.where(found, index, HOLD).astype(jnp.int32)
        cost = jnp.where(found, result.best_cost, jnp.inf).astype(result.best_cost.dtype)
        return result._replace(best_cost=cost, evaluations=evaluations), fallback

    return plan
